#include "optim/sim3_optimizer.hpp"

#include <cmath>
#include <memory>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>

namespace interpslam {

namespace {

// A Sim3 as Ceres parameter blocks: quaternion (x y z w, Eigen's order), translation, log scale.
struct Sim3Params {
  double q[4], t[3], logScale[1];
  explicit Sim3Params(const Similarity& S) {
    Eigen::Quaterniond qq(S.R);
    qq.normalize();
    q[0] = qq.x(), q[1] = qq.y(), q[2] = qq.z(), q[3] = qq.w();
    for (int k = 0; k < 3; ++k) t[k] = S.t[k];
    logScale[0] = std::log(S.scale);
  }
  Similarity value() const {
    Eigen::Quaterniond qq(q[3], q[0], q[1], q[2]);
    return {std::exp(logScale[0]), qq.normalized().toRotationMatrix(), Eigen::Vector3d(t[0], t[1], t[2])};
  }
};

template <typename T>
struct Sim3T {
  Eigen::Quaternion<T> q;
  Eigen::Matrix<T, 3, 1> t;
  T s;
  Sim3T(const T* qp, const T* tp, const T* ls) : q(qp[3], qp[0], qp[1], qp[2]), t(tp[0], tp[1], tp[2]), s(exp(ls[0])) {
    q.normalize();
  }
  Sim3T(const Eigen::Quaternion<T>& q_, const Eigen::Matrix<T, 3, 1>& t_, T s_) : q(q_), t(t_), s(s_) {}
  Sim3T operator*(const Sim3T& o) const { return {q * o.q, s * (q * o.t) + t, s * o.s}; }
  Sim3T inverse() const {
    Eigen::Quaternion<T> qi = q.conjugate();
    return {qi, -(qi * t) / s, T(1) / s};
  }
  Eigen::Matrix<T, 3, 1> apply(const Eigen::Matrix<T, 3, 1>& p) const { return s * (q * p) + t; }
};

// The two reprojection errors of one match (either direction, by `forward`).
struct Sim3ReprojectionCost {
  Sim3ReprojectionCost(const Eigen::Vector3d& X, const Eigen::Vector2d& uv, double sigma, const PinholeCamera& cam,
                       bool forward)
      : X_(X), uv_(uv), invSigma_(1.0 / sigma), cam_(cam), forward_(forward) {}
  template <typename T>
  bool operator()(const T* q, const T* t, const T* ls, T* r) const {
    Sim3T<T> S(q, t, ls);
    if (!forward_) S = S.inverse();
    const Eigen::Matrix<T, 3, 1> Xc = S.apply(X_.cast<T>());
    const T u = T(cam_.fx) * Xc.x() / Xc.z() + T(cam_.cx);
    const T v = T(cam_.fy) * Xc.y() / Xc.z() + T(cam_.cy);
    r[0] = (u - T(uv_.x())) * T(invSigma_);
    r[1] = (v - T(uv_.y())) * T(invSigma_);
    return true;
  }
  Eigen::Vector3d X_;
  Eigen::Vector2d uv_;
  double invSigma_;
  PinholeCamera cam_;
  bool forward_;
};

struct PoseGraphCost {
  explicit PoseGraphCost(const Similarity& S_ji) {
    Eigen::Quaterniond q(S_ji.R);
    q.normalize();
    q_ = q;
    t_ = S_ji.t;
    s_ = S_ji.scale;
  }
  template <typename T>
  bool operator()(const T* qi, const T* ti, const T* si, const T* qj, const T* tj, const T* sj, T* r) const {
    const Sim3T<T> Si(qi, ti, si), Sj(qj, tj, sj);
    const Sim3T<T> M(q_.cast<T>(), t_.cast<T>(), T(s_));
    const Sim3T<T> E = M * Si * Sj.inverse();
    Eigen::Quaternion<T> qe = E.q;
    if (qe.w() < T(0)) qe.coeffs() = -qe.coeffs();
    r[0] = T(2) * qe.x();
    r[1] = T(2) * qe.y();
    r[2] = T(2) * qe.z();
    r[3] = E.t.x();
    r[4] = E.t.y();
    r[5] = E.t.z();
    r[6] = log(E.s);
    return true;
  }
  Eigen::Quaterniond q_;
  Eigen::Vector3d t_;
  double s_;
};

}  // namespace

int optimizeSim3(Similarity& S12, const std::vector<Sim3Correspondence>& matches, std::vector<char>& inlier,
                 const PinholeCamera& camera, const Sim3OptimizeOptions& o) {
  if (inlier.size() != matches.size()) inlier.assign(matches.size(), 1);
  Sim3Params params(S12);
  auto solve = [&](int iterations) {
    ceres::Problem::Options po;
    ceres::Problem problem(po);
    problem.AddParameterBlock(params.q, 4, new ceres::EigenQuaternionManifold);
    problem.AddParameterBlock(params.t, 3);
    problem.AddParameterBlock(params.logScale, 1);
    if (o.fixScale) problem.SetParameterBlockConstant(params.logScale);
    int used = 0;
    for (std::size_t k = 0; k < matches.size(); ++k) {
      if (!inlier[k]) continue;
      const Sim3Correspondence& c = matches[k];
      for (bool forward : {true, false}) {
        auto* cost = new ceres::AutoDiffCostFunction<Sim3ReprojectionCost, 2, 4, 3, 1>(new Sim3ReprojectionCost(
            forward ? c.p2 : c.p1, forward ? c.uv1 : c.uv2, std::sqrt(forward ? c.sigma2_1 : c.sigma2_2), camera,
            forward));
        problem.AddResidualBlock(cost, new ceres::HuberLoss(std::sqrt(o.chi2)), params.q, params.t, params.logScale);
      }
      ++used;
    }
    if (used < 3) return false;
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = iterations;
    so.logging_type = ceres::SILENT;
    so.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    return true;
  };
  if (!solve(o.firstIterations)) {
    int n = 0;
    for (char c : inlier) n += c;
    return n < 3 ? 0 : n;
  }
  Similarity S = params.value();
  for (std::size_t k = 0; k < matches.size(); ++k)
    if (inlier[k] && !isSim3Inlier(matches[k], S, camera, o.chi2)) inlier[k] = 0;
  if (o.secondIterations > 0) solve(o.secondIterations);
  S = params.value();
  int n = 0;
  for (std::size_t k = 0; k < matches.size(); ++k) {
    inlier[k] = inlier[k] && isSim3Inlier(matches[k], S, camera, o.chi2);
    n += inlier[k];
  }
  if (S.scale > 0 && S.t.allFinite()) S12 = S;
  return n;
}

PoseGraphResult optimizePoseGraph(PoseGraph& g, const PoseGraphOptions& o) {
  PoseGraphResult res;
  const std::size_t n = g.S_iw.size();
  if (n == 0 || g.edges.empty()) return res;
  std::vector<Sim3Params> params;
  params.reserve(n);
  for (const Similarity& S : g.S_iw) params.emplace_back(S);
  ceres::Problem problem;
  std::vector<char> added(n, 0);
  auto add = [&](int v) {
    if (added[v]) return;
    added[v] = 1;
    problem.AddParameterBlock(params[v].q, 4, new ceres::EigenQuaternionManifold);
    problem.AddParameterBlock(params[v].t, 3);
    problem.AddParameterBlock(params[v].logScale, 1);
    const bool fixed = !g.fixed.empty() && g.fixed[v];
    if (fixed) {
      problem.SetParameterBlockConstant(params[v].q);
      problem.SetParameterBlockConstant(params[v].t);
    }
    if (fixed || o.fixScale) problem.SetParameterBlockConstant(params[v].logScale);
  };
  for (const PoseGraphEdge& e : g.edges) {
    add(e.i);
    add(e.j);
    auto* cost =
        new ceres::AutoDiffCostFunction<PoseGraphCost, 7, 4, 3, 1, 4, 3, 1>(new PoseGraphCost(e.S_ji));
    problem.AddResidualBlock(cost, nullptr, params[e.i].q, params[e.i].t, params[e.i].logScale, params[e.j].q,
                             params[e.j].t, params[e.j].logScale);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)
                              ? ceres::SPARSE_NORMAL_CHOLESKY
                              : ceres::DENSE_QR;
  so.max_num_iterations = o.iterations;
  so.logging_type = ceres::SILENT;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  res.initialCost = summary.initial_cost;
  res.finalCost = summary.final_cost;
  res.iterations = static_cast<int>(summary.iterations.size());
  for (std::size_t v = 0; v < n; ++v) {
    const Similarity S = params[v].value();
    if (S.scale > 0 && S.t.allFinite() && S.R.allFinite()) g.S_iw[v] = S;
  }
  return res;
}

}  // namespace interpslam
