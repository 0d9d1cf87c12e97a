#pragma once
// Camera pose from 3-D/2-D correspondences for relocalization: EPnP inside RANSAC
// (cv::solvePnPRansac), then Levenberg-Marquardt refinement on the inliers (cv::solvePnPRefineLM)
// and a final inlier re-selection. Deterministic: OpenCV's RANSAC uses a fixed internal seed, so
// the explicit seed here shuffles the correspondence order it sees (and the mask is mapped back).
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "geometry/pinhole_camera.hpp"
#include "geometry/se3.hpp"

namespace interpslam {

struct PnPParams {
  int maxIterations = 300;
  double maxReprojErrorPx = 2.448;  // sqrt(5.991) at sigma 1 (ORB-SLAM2's relocalization threshold)
  double confidence = 0.99;
  std::uint64_t seed = 0;
  int minInliers = 10;
  bool refine = true;
};

struct PnPResult {
  bool success = false;
  std::string message;        // why it failed, or a one-line summary
  SE3 T_cw;                   // world -> camera
  std::vector<bool> inliers;  // per correspondence
  int numInliers = 0;
  double rmsErrorPx = 0.0;    // over the inliers
};

// points_w[i] (world frame) is seen at undistorted pixel pixels[i]. Throws Error when the two
// lists differ in size.
PnPResult estimatePosePnP(const std::vector<Eigen::Vector3d>& points_w, const std::vector<Eigen::Vector2d>& pixels,
                          const PinholeCamera& camera, const PnPParams& params = {});

}  // namespace interpslam
