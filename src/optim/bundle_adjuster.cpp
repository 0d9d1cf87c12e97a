#include "optim/bundle_adjuster.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include "optim/se3_cost.hpp"

namespace interpslam {

using optim::ReprojectionCost;

namespace {

void classify(const BundleProblem& p, const PinholeCamera& cam, double bf, const BundleOptions& opt,
              std::vector<char>& outlier) {
  for (std::size_t i = 0; i < p.observations.size(); ++i) {
    const auto& o = p.observations[i];
    bool behind = false;
    double chi2 = optim::reprojectionChi2(p.poses[o.pose], p.points[o.point], o.uv, o.ur, o.invSigma2, cam, bf, &behind);
    double th = hasRightCoordinate(o.ur) ? opt.chi2Stereo : opt.chi2Mono;
    outlier[i] = (behind || chi2 > th) ? 1 : 0;
  }
}

class AbortCallback : public ceres::IterationCallback {
 public:
  explicit AbortCallback(const std::atomic<bool>* abort) : abort_(abort) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return abort_ && abort_->load() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }

 private:
  const std::atomic<bool>* abort_;
};

}  // namespace

BundleResult bundleAdjust(BundleProblem& p, const PinholeCamera& cam, double bf, const BundleOptions& opt) {
  BundleResult res;
  res.outlier.assign(p.observations.size(), 0);
  if (p.observations.empty()) return res;

  std::vector<double> poseParams(7 * p.poses.size());
  for (std::size_t i = 0; i < p.poses.size(); ++i) optim::poseToParams(p.poses[i], &poseParams[7 * i]);
  std::vector<double> pointParams(3 * p.points.size());
  for (std::size_t i = 0; i < p.points.size(); ++i)
    for (int k = 0; k < 3; ++k) pointParams[3 * i + k] = p.points[i][k];

  std::vector<std::unique_ptr<ceres::CostFunction>> costs(p.observations.size());
  for (std::size_t i = 0; i < p.observations.size(); ++i) {
    const auto& o = p.observations[i];
    double w = std::sqrt(o.invSigma2);
    if (hasRightCoordinate(o.ur))
      costs[i] = std::make_unique<ReprojectionCost<3, true>>(Eigen::Vector3d(o.uv.x(), o.uv.y(), o.ur), w, &cam, bf,
                                                                opt.disparityWeight);
    else
      costs[i] = std::make_unique<ReprojectionCost<2, true>>(Eigen::Vector3d(o.uv.x(), o.uv.y(), 0), w, &cam, bf);
  }
  ceres::HuberLoss hMono(std::sqrt(opt.chi2Mono)), hStereo(std::sqrt(opt.chi2Stereo));

  auto runPass = [&](bool robust, int iterations, const std::vector<char>& skip, bool first) {
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    auto* ordering = new ceres::ParameterBlockOrdering;
    std::vector<char> poseUsed(p.poses.size(), 0), pointUsed(p.points.size(), 0);
    int used = 0;
    for (std::size_t i = 0; i < p.observations.size(); ++i) {
      if (skip[i]) continue;
      const auto& o = p.observations[i];
      double* pose = &poseParams[7 * o.pose];
      double* pt = &pointParams[3 * o.point];
      if (!poseUsed[o.pose]) {
        problem.AddParameterBlock(pose, 7, new optim::SE3LeftManifold);
        if (!p.poseFixed.empty() && p.poseFixed[o.pose]) problem.SetParameterBlockConstant(pose);
        ordering->AddElementToGroup(pose, 1);
        poseUsed[o.pose] = 1;
      }
      if (!pointUsed[o.point]) {
        problem.AddParameterBlock(pt, 3);
        if (!p.pointFixed.empty() && p.pointFixed[o.point]) problem.SetParameterBlockConstant(pt);
        ordering->AddElementToGroup(pt, 0);
        pointUsed[o.point] = 1;
      }
      ceres::LossFunction* loss = robust ? (hasRightCoordinate(o.ur) ? static_cast<ceres::LossFunction*>(&hStereo) : &hMono) : nullptr;
      problem.AddResidualBlock(costs[i].get(), loss, pose, pt);
      ++used;
    }
    if (used == 0) {
      delete ordering;
      return;
    }
    ceres::Solver::Options so;
    // a local BA has tens of cameras: the dense Schur complement is small and fastest there
    const bool fewCameras = std::count(poseUsed.begin(), poseUsed.end(), 1) <= opt.denseSchurMaxPoses;
    so.linear_solver_type =
        fewCameras || !ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ? ceres::DENSE_SCHUR
                                                                                            : ceres::SPARSE_SCHUR;
    so.linear_solver_ordering.reset(ordering);
    so.max_num_iterations = iterations;
    so.num_threads = opt.threads;
    so.logging_type = ceres::SILENT;
    AbortCallback abortCallback(opt.abort);
    if (opt.abort) so.callbacks.push_back(&abortCallback);
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (opt.abort && opt.abort->load()) res.aborted = true;
    if (first) res.initialCost = summary.initial_cost;
    res.finalCost = summary.final_cost;
  };

  auto writeBack = [&] {
    for (std::size_t i = 0; i < p.poses.size(); ++i) p.poses[i] = optim::paramsToPose(&poseParams[7 * i]);
    for (std::size_t i = 0; i < p.points.size(); ++i)
      p.points[i] = Eigen::Vector3d(pointParams[3 * i], pointParams[3 * i + 1], pointParams[3 * i + 2]);
  };

  std::vector<char> none(p.observations.size(), 0);
  runPass(true, opt.firstIterations, none, true);
  writeBack();
  if (opt.secondPass) {
    classify(p, cam, bf, opt, res.outlier);
    runPass(false, opt.secondIterations, res.outlier, false);
    writeBack();
  }
  classify(p, cam, bf, opt, res.outlier);
  res.outliers = 0;
  for (char c : res.outlier) res.outliers += c;
  return res;
}

}  // namespace interpslam
