#pragma once
// Pose-only optimization (ORB-SLAM2's Optimizer::PoseOptimization) with Ceres: the camera pose
// T_cw is refined against fixed 3-D points; Huber loss; outliers classified by chi-square in rounds
// and excluded from the next round (and re-admitted when they fit again).
// No Ceres types in this header.
#include <vector>

#include <Eigen/Core>

#include "geometry/pinhole_camera.hpp"
#include "geometry/right_coordinate.hpp"
#include "geometry/se3.hpp"

namespace interpslam {

struct PoseObservation {
  Eigen::Vector3d Xw;      // map point, world frame
  Eigen::Vector2d uv;      // undistorted keypoint (pixels)
  double ur = kNoRightCoordinate;  // virtual right-image u (RGB-D/stereo); kNoRightCoordinate: monocular
  double invSigma2 = 1.0;  // 1 / sigma^2 of the keypoint's pyramid level
};

struct PoseOptimizerOptions {
  int rounds = 4;
  int iterationsPerRound = 10;
  double chi2Mono = 5.991;    // 95% of chi-square with 2 dof
  double chi2Stereo = 7.815;  // 95% with 3 dof
  int robustRounds = 2;       // rounds that use the Huber kernel (ORB-SLAM2 drops it in the last rounds)
};

struct PoseOptimizationResult {
  SE3 T_cw;
  std::vector<char> inlier;  // per observation
  int inliers = 0;
};

// Needs at least 3 observations; with fewer the initial pose is returned with no inliers.
PoseOptimizationResult optimizePose(const SE3& initial_T_cw, const std::vector<PoseObservation>& obs,
                                    const PinholeCamera& camera, double bf,
                                    const PoseOptimizerOptions& options = {});

}  // namespace interpslam
