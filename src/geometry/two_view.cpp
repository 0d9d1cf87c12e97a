#include "geometry/two_view.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <future>
#include <limits>
#include <numbers>
#include <sstream>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "geometry/triangulation.hpp"
#include "util/error.hpp"

namespace interpslam {

namespace {

constexpr double kChi2OneDof = 3.841;  // 95%, point to epipolar line
constexpr double kChi2TwoDof = 5.991;  // 95%, point to point
constexpr double kScoreBase = 5.991;   // every passing direction adds kScoreBase - chi2
constexpr double kRad2Deg = 180.0 / std::numbers::pi;

using Points = std::vector<Eigen::Vector2d>;

// Similarity transform taking the points to zero mean and mean distance sqrt(2) (Hartley).
Eigen::Matrix3d normalizingTransform(const Points& p) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& x : p) mean += x;
  mean /= static_cast<double>(p.size());
  double meanDist = 0.0;
  for (const auto& x : p) meanDist += (x - mean).norm();
  meanDist /= static_cast<double>(p.size());
  const double s = meanDist > 0 ? std::sqrt(2.0) / meanDist : 1.0;
  Eigen::Matrix3d T;
  T << s, 0, -s * mean.x(), 0, s, -s * mean.y(), 0, 0, 1;
  return T;
}

Points transformPoints(const Eigen::Matrix3d& T, const Points& p) {
  Points out(p.size());
  for (size_t i = 0; i < p.size(); ++i) out[i] = T.topLeftCorner<2, 2>() * p[i] + T.topRightCorner<2, 1>();
  return out;
}

// Right singular vector of the smallest singular value, as a row-major 3x3 matrix.
Eigen::Matrix3d nullVector3x3(const Eigen::Matrix<double, Eigen::Dynamic, 9>& A) {
  Eigen::JacobiSVD<Eigen::Matrix<double, Eigen::Dynamic, 9>> svd(A, Eigen::ComputeFullV);
  Eigen::Matrix<double, 9, 1> h = svd.matrixV().col(8);
  Eigen::Matrix3d M;
  M << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  return M;
}

// DLT on already normalized points.
Eigen::Matrix3d homographyDltRaw(const Points& a, const Points& b) {
  const int n = static_cast<int>(a.size());
  Eigen::Matrix<double, Eigen::Dynamic, 9> A(2 * n, 9);
  for (int i = 0; i < n; ++i) {
    const double u1 = a[i].x(), v1 = a[i].y(), u2 = b[i].x(), v2 = b[i].y();
    A.row(2 * i) << 0, 0, 0, -u1, -v1, -1, v2 * u1, v2 * v1, v2;
    A.row(2 * i + 1) << u1, v1, 1, 0, 0, 0, -u2 * u1, -u2 * v1, -u2;
  }
  return nullVector3x3(A);
}

// 8-point on already normalized points, rank 2 enforced.
Eigen::Matrix3d fundamentalRaw(const Points& a, const Points& b) {
  const int n = static_cast<int>(a.size());
  Eigen::Matrix<double, Eigen::Dynamic, 9> A(n, 9);
  for (int i = 0; i < n; ++i) {
    const double u1 = a[i].x(), v1 = a[i].y(), u2 = b[i].x(), v2 = b[i].y();
    A.row(i) << u2 * u1, u2 * v1, u2, v2 * u1, v2 * v1, v2, u1, v1, 1;
  }
  Eigen::Matrix3d F = nullVector3x3(A);
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d s = svd.singularValues();
  s(2) = 0.0;
  return svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

Eigen::Matrix3d unitNorm(const Eigen::Matrix3d& M) {
  const double n = M.norm();
  return n > 0 ? Eigen::Matrix3d(M / n) : M;
}

struct Model {
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  ModelScore score;
};

using SampleSets = std::vector<std::array<int, 8>>;

// Shared RANSAC loop: fit(subsetRef, subsetCur) in normalized coordinates -> model in pixels.
template <typename Fit, typename Score, typename Refit>
Model ransac(const SampleSets& sets, const Points& nRef, const Points& nCur, const Points& ref, const Points& cur,
             Fit fit, Score score, Refit refit, bool refitOnInliers, size_t minRefitPoints) {
  Model best;
  best.score.inlierMask.assign(ref.size(), false);
  bool have = false;
  Points a(8), b(8);
  for (const auto& set : sets) {
    for (int j = 0; j < 8; ++j) {
      a[j] = nRef[set[j]];
      b[j] = nCur[set[j]];
    }
    Eigen::Matrix3d M = fit(a, b);
    if (!M.allFinite()) continue;
    ModelScore s = score(M);
    if (!have || s.score > best.score.score) {
      best.M = M;
      best.score = std::move(s);
      have = true;
    }
  }
  if (have && refitOnInliers && static_cast<size_t>(best.score.inliers) >= minRefitPoints) {
    Points ia, ib;
    for (size_t i = 0; i < ref.size(); ++i)
      if (best.score.inlierMask[i]) {
        ia.push_back(ref[i]);
        ib.push_back(cur[i]);
      }
    Eigen::Matrix3d M = refit(ia, ib);
    if (M.allFinite()) {
      ModelScore s = score(M);
      if (s.score > best.score.score) {
        best.M = M;
        best.score = std::move(s);
      }
    }
  }
  return best;
}

struct MotionCheck {
  int nGood = 0;
  double parallaxDeg = 0.0;
  std::vector<Eigen::Vector3d> points;
  std::vector<bool> good;
};

// Triangulates the inlier correspondences for one motion hypothesis and counts the accepted points
// (ORB-SLAM2's CheckRT). Parallax: the 51st largest among accepted points (or the smallest if fewer).
MotionCheck checkMotion(const MotionHypothesis& h, const Points& ref, const Points& cur,
                        const std::vector<bool>& inliers, const PinholeCamera& cam, double sigma2) {
  MotionCheck mc;
  mc.points.assign(ref.size(), Eigen::Vector3d::Zero());
  mc.good.assign(ref.size(), false);
  const Eigen::Matrix3d K = cam.K();
  const SE3 T(h.R, h.t);
  const Matrix34d P1 = projectionMatrix(K, SE3::identity());
  const Matrix34d P2 = projectionMatrix(K, T);
  PointCheckParams pp;
  pp.chi2 = 4.0;
  pp.sigma2Ref = pp.sigma2Cur = sigma2;
  std::vector<double> cosines;
  for (size_t i = 0; i < ref.size(); ++i) {
    if (!inliers[i]) continue;
    const Eigen::Vector3d X = triangulateLinear(P1, P2, ref[i], cur[i]);
    const PointCheck c = checkTriangulatedPoint(X, T, cam, ref[i], cur[i], pp);
    if (!c.accepted()) continue;
    ++mc.nGood;
    cosines.push_back(c.cosParallax);
    mc.points[i] = X;
    mc.good[i] = c.good();
  }
  if (!cosines.empty()) {
    std::sort(cosines.begin(), cosines.end());
    const size_t idx = std::min<size_t>(50, cosines.size() - 1);
    mc.parallaxDeg = std::acos(std::clamp(cosines[idx], -1.0, 1.0)) * kRad2Deg;
  }
  return mc;
}

// Squared Sampson distances (in pixels^2 via the mean focal length) of the masked
// correspondences, given in normalized image coordinates, for E = [t]x R.
void sampsonResiduals(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const std::vector<Eigen::Vector3d>& a,
                      const std::vector<Eigen::Vector3d>& b, double focal, Eigen::VectorXd& res) {
  const Eigen::Matrix3d E = skew(t) * R;
  res.resize(static_cast<Eigen::Index>(a.size()));
  for (size_t i = 0; i < a.size(); ++i) {
    const Eigen::Vector3d Ea = E * a[i], Etb = E.transpose() * b[i];
    const double den = Ea.head<2>().squaredNorm() + Etb.head<2>().squaredNorm();
    res(static_cast<Eigen::Index>(i)) = den > 0 ? focal * b[i].dot(Ea) / std::sqrt(den) : 0.0;
  }
}

// Levenberg-Marquardt on the Sampson distance over (R, t), |t| = 1, with Huber weights; the
// inlier correspondences of the fundamental matrix only. Not in ORB-SLAM2 (which keeps the
// linear estimate): it removes most of the 8-point bias at a negligible cost.
MotionHypothesis refineMotion(const MotionHypothesis& h0, const Points& ref, const Points& cur,
                              const std::vector<bool>& mask, const PinholeCamera& cam) {
  std::vector<Eigen::Vector3d> a, b;
  for (size_t i = 0; i < ref.size(); ++i) {
    if (!mask[i]) continue;
    a.emplace_back((ref[i].x() - cam.cx) / cam.fx, (ref[i].y() - cam.cy) / cam.fy, 1.0);
    b.emplace_back((cur[i].x() - cam.cx) / cam.fx, (cur[i].y() - cam.cy) / cam.fy, 1.0);
  }
  if (a.size() < 8) return h0;
  const double focal = 0.5 * (cam.fx + cam.fy);
  const double huber = 1.5;  // pixels
  auto apply = [](const MotionHypothesis& h, const Eigen::Matrix<double, 5, 1>& d) {
    MotionHypothesis out = h;
    out.R = h.R * expSO3(d.head<3>());
    // Tangent basis of the unit sphere at t.
    Eigen::Vector3d e1 = h.t.unitOrthogonal(), e2 = h.t.cross(e1);
    out.t = (h.t + d(3) * e1 + d(4) * e2).normalized();
    return out;
  };
  auto cost = [&](const Eigen::VectorXd& r) {
    double c = 0;
    for (Eigen::Index i = 0; i < r.size(); ++i) {
      const double e = std::abs(r(i));
      c += e <= huber ? 0.5 * e * e : huber * (e - 0.5 * huber);
    }
    return c;
  };
  MotionHypothesis h = h0;
  Eigen::VectorXd r, rp, rm;
  sampsonResiduals(h.R, h.t, a, b, focal, r);
  double c = cost(r);
  double lambda = 1e-3;
  const Eigen::Index m = r.size();
  Eigen::Matrix<double, Eigen::Dynamic, 5> J(m, 5);
  for (int iter = 0; iter < 20; ++iter) {
    constexpr double step = 1e-6;
    for (int k = 0; k < 5; ++k) {
      Eigen::Matrix<double, 5, 1> d = Eigen::Matrix<double, 5, 1>::Zero();
      d(k) = step;
      const MotionHypothesis hp = apply(h, d), hm = apply(h, -d);
      sampsonResiduals(hp.R, hp.t, a, b, focal, rp);
      sampsonResiduals(hm.R, hm.t, a, b, focal, rm);
      J.col(k) = (rp - rm) / (2 * step);
    }
    Eigen::VectorXd w(m);
    for (Eigen::Index i = 0; i < m; ++i) w(i) = std::abs(r(i)) <= huber ? 1.0 : huber / std::abs(r(i));
    const Eigen::Matrix<double, 5, 5> JtJ = J.transpose() * w.asDiagonal() * J;
    const Eigen::Matrix<double, 5, 1> Jtr = J.transpose() * w.asDiagonal() * r;
    bool improved = false;
    for (int tries = 0; tries < 8 && !improved; ++tries) {
      Eigen::Matrix<double, 5, 5> A = JtJ;
      A.diagonal() += lambda * JtJ.diagonal().cwiseMax(1e-12);
      const Eigen::Matrix<double, 5, 1> d = A.ldlt().solve(-Jtr);
      if (!d.allFinite()) break;
      const MotionHypothesis hn = apply(h, d);
      Eigen::VectorXd rn;
      sampsonResiduals(hn.R, hn.t, a, b, focal, rn);
      const double cn = cost(rn);
      if (cn < c) {
        const double gain = c - cn;
        h = hn;
        r = rn;
        c = cn;
        lambda = std::max(lambda / 10, 1e-9);
        improved = true;
        if (gain < 1e-10 * (1 + c)) iter = 1000;  // converged
      } else {
        lambda *= 10;
      }
    }
    if (!improved) break;
  }
  return h;
}

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(3);
  os << v;
  return os.str();
}

}  // namespace

// ---------------------------------------------------------------------------------------------

std::uint64_t SplitMix64::next() {
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::uint64_t SplitMix64::uniform(std::uint64_t n) {
  // Rejects the top partial bucket so that every value is equally likely.
  const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % n;
  std::uint64_t x;
  do x = next();
  while (x >= limit);
  return x % n;
}

const char* twoViewModelName(TwoViewModel m) {
  switch (m) {
    case TwoViewModel::None: return "none";
    case TwoViewModel::Homography: return "homography";
    case TwoViewModel::Fundamental: return "fundamental";
  }
  return "unknown";
}

const char* twoViewFailureName(TwoViewFailure f) {
  switch (f) {
    case TwoViewFailure::None: return "none";
    case TwoViewFailure::TooFewMatches: return "too few matches";
    case TwoViewFailure::NoModel: return "no model";
    case TwoViewFailure::DegenerateModel: return "degenerate model";
    case TwoViewFailure::TooFewTriangulated: return "too few triangulated points";
    case TwoViewFailure::LowParallax: return "low parallax";
    case TwoViewFailure::Ambiguous: return "ambiguous motion";
  }
  return "unknown";
}

Eigen::Matrix3d computeHomography(const Points& ref, const Points& cur) {
  if (ref.size() != cur.size() || ref.size() < 4)
    throw Error("computeHomography: needs >= 4 correspondences, got " + std::to_string(std::min(ref.size(), cur.size())));
  const Eigen::Matrix3d T1 = normalizingTransform(ref), T2 = normalizingTransform(cur);
  const Eigen::Matrix3d Hn = homographyDltRaw(transformPoints(T1, ref), transformPoints(T2, cur));
  return unitNorm(T2.inverse() * Hn * T1);
}

Eigen::Matrix3d computeFundamental(const Points& ref, const Points& cur) {
  if (ref.size() != cur.size() || ref.size() < 8)
    throw Error("computeFundamental: needs >= 8 correspondences, got " + std::to_string(std::min(ref.size(), cur.size())));
  const Eigen::Matrix3d T1 = normalizingTransform(ref), T2 = normalizingTransform(cur);
  const Eigen::Matrix3d Fn = fundamentalRaw(transformPoints(T1, ref), transformPoints(T2, cur));
  return unitNorm(T2.transpose() * Fn * T1);
}

ModelScore scoreHomography(const Eigen::Matrix3d& H, const Points& ref, const Points& cur, double sigma) {
  ModelScore s;
  s.inlierMask.assign(ref.size(), false);
  const Eigen::Matrix3d Hinv = H.inverse();
  if (!Hinv.allFinite()) return s;
  const double invSigma2 = 1.0 / (sigma * sigma);
  auto transferChi2 = [&](const Eigen::Matrix3d& M, const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
    const Eigen::Vector3d x = M * from.homogeneous();
    if (x.z() == 0.0) return std::numeric_limits<double>::infinity();
    return (x.hnormalized() - to).squaredNorm() * invSigma2;
  };
  for (size_t i = 0; i < ref.size(); ++i) {
    bool in = true;
    const double chi2Cur = transferChi2(H, ref[i], cur[i]);  // error measured in the current image
    if (chi2Cur > kChi2TwoDof || !std::isfinite(chi2Cur)) in = false;
    else s.score += kScoreBase - chi2Cur;
    const double chi2Ref = transferChi2(Hinv, cur[i], ref[i]);
    if (chi2Ref > kChi2TwoDof || !std::isfinite(chi2Ref)) in = false;
    else s.score += kScoreBase - chi2Ref;
    s.inlierMask[i] = in;
    s.inliers += in ? 1 : 0;
  }
  return s;
}

ModelScore scoreFundamental(const Eigen::Matrix3d& F, const Points& ref, const Points& cur, double sigma) {
  ModelScore s;
  s.inlierMask.assign(ref.size(), false);
  const double invSigma2 = 1.0 / (sigma * sigma);
  auto lineChi2 = [&](const Eigen::Vector3d& l, const Eigen::Vector2d& x) {
    const double den = l.x() * l.x() + l.y() * l.y();
    if (!(den > 0)) return std::numeric_limits<double>::infinity();
    const double num = l.dot(x.homogeneous());
    return num * num / den * invSigma2;
  };
  for (size_t i = 0; i < ref.size(); ++i) {
    bool in = true;
    const double chi2Cur = lineChi2(F * ref[i].homogeneous(), cur[i]);  // current point to its epipolar line
    if (chi2Cur > kChi2OneDof || !std::isfinite(chi2Cur)) in = false;
    else s.score += kScoreBase - chi2Cur;
    const double chi2Ref = lineChi2(F.transpose() * cur[i].homogeneous(), ref[i]);
    if (chi2Ref > kChi2OneDof || !std::isfinite(chi2Ref)) in = false;
    else s.score += kScoreBase - chi2Ref;
    s.inlierMask[i] = in;
    s.inliers += in ? 1 : 0;
  }
  return s;
}

std::vector<MotionHypothesis> decomposeEssential(const Eigen::Matrix3d& E) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  Eigen::Vector3d t = U.col(2);
  t.normalize();
  Eigen::Matrix3d W;
  W << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  Eigen::Matrix3d R1 = U * W * V.transpose();
  if (R1.determinant() < 0) R1 = -R1;
  Eigen::Matrix3d R2 = U * W.transpose() * V.transpose();
  if (R2.determinant() < 0) R2 = -R2;
  std::vector<MotionHypothesis> out(4);
  out[0].R = R1, out[0].t = t;
  out[1].R = R2, out[1].t = t;
  out[2].R = R1, out[2].t = -t;
  out[3].R = R2, out[3].t = -t;
  return out;
}

std::vector<MotionHypothesis> decomposeHomography(const Eigen::Matrix3d& H, const Eigen::Matrix3d& K) {
  // Faugeras & Lustman (1988): A = K^-1 H K = U diag(d1, d2, d3) V^T = s U (d' R' + t' n'^T) V^T with
  // s = det U det V, R = s U R' V^T, t = U t', n = V n'. Either d' = d2 or d' = -d2, and the
  // normal's components x1, x3 come with independent signs: 8 solutions.
  const Eigen::Matrix3d A = K.inverse() * H * K;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  const double s = U.determinant() * V.determinant();
  const double d1 = svd.singularValues()(0), d2 = svd.singularValues()(1), d3 = svd.singularValues()(2);
  std::vector<MotionHypothesis> out;
  if (!(d3 > 0) || d1 / d2 < 1.00001 || d2 / d3 < 1.00001) return out;

  const double d1s = d1 * d1, d2s = d2 * d2, d3s = d3 * d3;
  const double x1 = std::sqrt((d1s - d2s) / (d1s - d3s));
  const double x3 = std::sqrt((d2s - d3s) / (d1s - d3s));
  const double root = std::sqrt((d1s - d2s) * (d2s - d3s));
  const double sinTheta = root / ((d1 + d3) * d2), cosTheta = (d2s + d1 * d3) / ((d1 + d3) * d2);
  const double sinPhi = root / ((d1 - d3) * d2), cosPhi = (d1 * d3 - d2s) / ((d1 - d3) * d2);
  const double e1s[4] = {1, 1, -1, -1};
  const double e3s[4] = {1, -1, 1, -1};

  auto push = [&](const Eigen::Matrix3d& Rp, const Eigen::Vector3d& tp, const Eigen::Vector3d& np) {
    MotionHypothesis h;
    h.R = s * U * Rp * V.transpose();
    h.t = (U * tp).normalized();
    h.n = V * np;
    if (h.n.z() < 0) h.n = -h.n;
    out.push_back(h);
  };
  for (int i = 0; i < 4; ++i) {  // d' = d2
    const double e1 = e1s[i], e3 = e3s[i];
    const double st = e1 * e3 * sinTheta;
    Eigen::Matrix3d Rp;
    Rp << cosTheta, 0, -st, 0, 1, 0, st, 0, cosTheta;
    push(Rp, Eigen::Vector3d(e1 * x1, 0, -e3 * x3) * (d1 - d3), Eigen::Vector3d(e1 * x1, 0, e3 * x3));
  }
  for (int i = 0; i < 4; ++i) {  // d' = -d2
    const double e1 = e1s[i], e3 = e3s[i];
    const double sp = e1 * e3 * sinPhi;
    Eigen::Matrix3d Rp;
    Rp << cosPhi, 0, sp, 0, -1, 0, sp, 0, -cosPhi;
    push(Rp, Eigen::Vector3d(e1 * x1, 0, e3 * x3) * (d1 + d3), Eigen::Vector3d(e1 * x1, 0, e3 * x3));
  }
  return out;
}

TwoViewResult initializeTwoView(const Points& refKeys, const Points& curKeys, const std::vector<TwoViewMatch>& matches,
                                const PinholeCamera& camera, const TwoViewParams& params) {
  TwoViewResult r;
  const size_t n = matches.size();
  r.points.assign(n, Eigen::Vector3d::Zero());
  r.triangulated.assign(n, false);
  r.inliers.assign(n, false);
  auto fail = [&r](TwoViewFailure f, const std::string& why) {
    r.success = false;
    r.failure = f;
    r.message = std::string(twoViewFailureName(f)) + ": " + why;
    return r;
  };
  if (!(params.sigma > 0) || params.maxIterations < 1)
    throw Error("initializeTwoView: sigma must be > 0 and maxIterations >= 1");

  const size_t minMatches = static_cast<size_t>(std::max(8, params.minTriangulated));
  if (n < minMatches)
    return fail(TwoViewFailure::TooFewMatches,
                std::to_string(n) + " matches, at least " + std::to_string(minMatches) + " needed");

  Points ref(n), cur(n);
  for (size_t i = 0; i < n; ++i) {
    const auto [a, b] = matches[i];
    if (a < 0 || b < 0 || static_cast<size_t>(a) >= refKeys.size() || static_cast<size_t>(b) >= curKeys.size())
      throw Error("initializeTwoView: match " + std::to_string(i) + " (" + std::to_string(a) + ", " +
                  std::to_string(b) + ") is out of range");
    ref[i] = refKeys[a];
    cur[i] = curKeys[b];
  }

  // The same 8-point sets for both models (drawn without replacement within a set).
  SplitMix64 rng(params.seed);
  SampleSets sets(params.maxIterations);
  std::vector<int> pool(n);
  for (auto& set : sets) {
    for (size_t i = 0; i < n; ++i) pool[i] = static_cast<int>(i);
    size_t avail = n;
    for (int j = 0; j < 8; ++j) {
      const size_t k = static_cast<size_t>(rng.uniform(avail));
      set[j] = pool[k];
      pool[k] = pool[--avail];
    }
  }

  // Normalize once for the minimal fits.
  const Eigen::Matrix3d T1 = normalizingTransform(ref), T2 = normalizingTransform(cur);
  const Points nRef = transformPoints(T1, ref), nCur = transformPoints(T2, cur);
  const Eigen::Matrix3d T2inv = T2.inverse();
  const double sigma = params.sigma;

  auto findH = [&]() {
    return ransac(
        sets, nRef, nCur, ref, cur, [&](const Points& a, const Points& b) { return unitNorm(T2inv * homographyDltRaw(a, b) * T1); },
        [&](const Eigen::Matrix3d& H) { return scoreHomography(H, ref, cur, sigma); },
        [](const Points& a, const Points& b) { return computeHomography(a, b); }, params.refitOnInliers, 4);
  };
  auto findF = [&]() {
    return ransac(
        sets, nRef, nCur, ref, cur,
        [&](const Points& a, const Points& b) { return unitNorm(T2.transpose() * fundamentalRaw(a, b) * T1); },
        [&](const Eigen::Matrix3d& F) { return scoreFundamental(F, ref, cur, sigma); },
        [](const Points& a, const Points& b) { return computeFundamental(a, b); }, params.refitOnInliers, 8);
  };
  Model H, F;
  if (params.parallel) {
    auto futureH = std::async(std::launch::async, findH);
    F = findF();
    H = futureH.get();
  } else {
    H = findH();
    F = findF();
  }
  r.H_cur_ref = H.M;
  r.F_cur_ref = F.M;
  r.scoreH = H.score.score;
  r.scoreF = F.score.score;
  r.inliersH = H.score.inliers;
  r.inliersF = F.score.inliers;
  if (!(r.scoreH + r.scoreF > 0))
    return fail(TwoViewFailure::NoModel, "neither a homography nor a fundamental matrix has inliers");
  r.ratioH = r.scoreH / (r.scoreH + r.scoreF);
  r.model = r.ratioH > params.ratioThreshold ? TwoViewModel::Homography : TwoViewModel::Fundamental;
  const Model& chosen = r.model == TwoViewModel::Homography ? H : F;
  r.inliers = chosen.score.inlierMask;
  std::string modelInfo = std::string(twoViewModelName(r.model)) + " (RH " + fmt(r.ratioH) + ", " +
                          std::to_string(chosen.score.inliers) + "/" + std::to_string(n) + " inliers)";

  const Eigen::Matrix3d K = camera.K();
  std::vector<MotionHypothesis> hyps;
  if (r.model == TwoViewModel::Homography) {
    hyps = decomposeHomography(H.M, K);
    if (hyps.empty()) {
      Eigen::JacobiSVD<Eigen::Matrix3d> svd(K.inverse() * H.M * K);
      const Eigen::Vector3d d = svd.singularValues();
      if (d(2) > 0 && d(0) / d(2) < 1.0001)
        return fail(TwoViewFailure::LowParallax, modelInfo + " is a pure rotation");
      return fail(TwoViewFailure::DegenerateModel, modelInfo + " cannot be decomposed");
    }
  } else {
    hyps = decomposeEssential(K.transpose() * F.M * K);
  }

  const double sigma2 = sigma * sigma;
  std::vector<MotionCheck> checks;
  checks.reserve(hyps.size());
  for (const auto& h : hyps) checks.push_back(checkMotion(h, ref, cur, r.inliers, camera, sigma2));
  size_t best = 0;
  for (size_t i = 0; i < checks.size(); ++i)
    if (checks[i].nGood > checks[best].nGood) best = i;
  int nInliers = chosen.score.inliers;
  if (params.refineMotion && r.model == TwoViewModel::Fundamental) {
    // Refine, re-select the inliers with the refined epipolar geometry, refine again: the RANSAC
    // inlier set is biased towards the linear estimate.
    MotionHypothesis refined = hyps[best];
    std::vector<bool> mask = r.inliers;
    const Eigen::Matrix3d Kinv = K.inverse();
    for (int round = 0; round < 3; ++round) {
      refined = refineMotion(refined, ref, cur, mask, camera);
      const Eigen::Matrix3d Fr = unitNorm(Kinv.transpose() * skew(refined.t) * refined.R * Kinv);
      ModelScore rescored = scoreFundamental(Fr, ref, cur, sigma);
      if (rescored.inlierMask == mask) break;
      mask = std::move(rescored.inlierMask);
    }
    MotionCheck mc = checkMotion(refined, ref, cur, mask, camera, sigma2);
    if (mc.nGood >= checks[best].nGood) {
      hyps[best] = refined;
      checks[best] = std::move(mc);
      r.inliers = std::move(mask);
      nInliers = static_cast<int>(std::count(r.inliers.begin(), r.inliers.end(), true));
    }
  }
  for (size_t i = 0; i < checks.size(); ++i) {
    r.hypothesisGood.push_back(checks[i].nGood);
    r.hypothesisParallaxDeg.push_back(checks[i].parallaxDeg);
  }
  r.bestGood = checks[best].nGood;
  r.parallaxDeg = checks[best].parallaxDeg;
  int similar = 0;
  for (size_t i = 0; i < checks.size(); ++i) {
    if (i != best) r.secondBestGood = std::max(r.secondBestGood, checks[i].nGood);
    if (checks[i].nGood > 0.7 * r.bestGood) ++similar;
  }
  if (nInliers != chosen.score.inliers)
    modelInfo += " (" + std::to_string(nInliers) + " after refinement)";
  r.minGoodRequired = std::max(static_cast<int>(0.9 * nInliers), params.minTriangulated);

  if (r.bestGood < r.minGoodRequired)
    return fail(TwoViewFailure::TooFewTriangulated, modelInfo + ": best motion triangulates " +
                                                        std::to_string(r.bestGood) + " points, " +
                                                        std::to_string(r.minGoodRequired) + " needed");
  if (r.parallaxDeg < params.minParallaxDeg)
    return fail(TwoViewFailure::LowParallax, modelInfo + ": parallax " + fmt(r.parallaxDeg) + " deg < " +
                                                 fmt(params.minParallaxDeg) + " deg");
  const bool ambiguous = r.model == TwoViewModel::Homography ? r.secondBestGood >= 0.75 * r.bestGood : similar > 1;
  if (ambiguous)
    return fail(TwoViewFailure::Ambiguous, modelInfo + ": best motion " + std::to_string(r.bestGood) +
                                               " good points, second " + std::to_string(r.secondBestGood));

  const MotionCheck& mc = checks[best];
  r.T_cur_ref = SE3(hyps[best].R, hyps[best].t.normalized());
  for (size_t i = 0; i < n; ++i) {
    if (!mc.good[i]) continue;
    r.points[i] = mc.points[i];
    r.triangulated[i] = true;
    ++r.numTriangulated;
  }
  if (r.numTriangulated < params.minTriangulated)
    return fail(TwoViewFailure::LowParallax, modelInfo + ": only " + std::to_string(r.numTriangulated) +
                                                 " points have parallax");
  r.success = true;
  r.failure = TwoViewFailure::None;
  r.message = "initialized from " + modelInfo + ": " + std::to_string(r.numTriangulated) +
              " points, parallax " + fmt(r.parallaxDeg) + " deg";
  return r;
}

TwoViewResult initializeTwoView(const std::vector<cv::Point2f>& ref, const std::vector<cv::Point2f>& cur,
                                const std::vector<TwoViewMatch>& matches, const PinholeCamera& camera,
                                const TwoViewParams& params) {
  Points a(ref.size()), b(cur.size());
  for (size_t i = 0; i < ref.size(); ++i) a[i] = {ref[i].x, ref[i].y};
  for (size_t i = 0; i < cur.size(); ++i) b[i] = {cur[i].x, cur[i].y};
  return initializeTwoView(a, b, matches, camera, params);
}

}  // namespace interpslam
