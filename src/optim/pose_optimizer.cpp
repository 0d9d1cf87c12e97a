#include "optim/pose_optimizer.hpp"

#include <cmath>
#include <memory>

#include "optim/se3_cost.hpp"

namespace interpslam {

using optim::ReprojectionCost;

PoseOptimizationResult optimizePose(const SE3& initial, const std::vector<PoseObservation>& obs,
                                    const PinholeCamera& cam, double bf, const PoseOptimizerOptions& opt) {
  PoseOptimizationResult res;
  res.T_cw = initial;
  res.inlier.assign(obs.size(), 1);
  if (obs.size() < 3) {
    std::fill(res.inlier.begin(), res.inlier.end(), 0);
    return res;
  }
  double pose[7];
  optim::poseToParams(initial, pose);

  // cost functions and kernels are owned here and shared across rounds
  std::vector<std::unique_ptr<ceres::CostFunction>> costs(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const auto& o = obs[i];
    double w = std::sqrt(o.invSigma2);
    if (hasRightCoordinate(o.ur))
      costs[i] = std::make_unique<ReprojectionCost<3, false>>(o.Xw, Eigen::Vector3d(o.uv.x(), o.uv.y(), o.ur), w,
                                                              &cam, bf);
    else
      costs[i] = std::make_unique<ReprojectionCost<2, false>>(o.Xw, Eigen::Vector3d(o.uv.x(), o.uv.y(), 0), w, &cam,
                                                              bf);
  }
  ceres::HuberLoss hMono(std::sqrt(opt.chi2Mono)), hStereo(std::sqrt(opt.chi2Stereo));

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = opt.iterationsPerRound;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;

  std::vector<char>& inl = res.inlier;
  for (int round = 0; round < opt.rounds; ++round) {
    bool robust = round < opt.robustRounds;
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    problem.AddParameterBlock(pose, 7, new optim::SE3LeftManifold);
    int used = 0;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      if (!inl[i]) continue;
      ceres::LossFunction* loss = robust ? (hasRightCoordinate(obs[i].ur) ? static_cast<ceres::LossFunction*>(&hStereo) : &hMono)
                                         : nullptr;
      problem.AddResidualBlock(costs[i].get(), loss, pose);
      ++used;
    }
    if (used < 3) break;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);

    SE3 T = optim::paramsToPose(pose);
    int nBad = 0;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const auto& o = obs[i];
      bool behind = false;
      double chi2 = optim::reprojectionChi2(T, o.Xw, o.uv, o.ur, o.invSigma2, cam, bf, &behind);
      double th = hasRightCoordinate(o.ur) ? opt.chi2Stereo : opt.chi2Mono;
      inl[i] = (!behind && chi2 <= th) ? 1 : 0;
      nBad += !inl[i];
    }
    if (static_cast<int>(obs.size()) - nBad < 10) break;
  }
  res.T_cw = optim::paramsToPose(pose);
  res.inliers = 0;
  for (char c : inl) res.inliers += c;
  return res;
}

}  // namespace interpslam
