#pragma once
// The similarity between two keyframes from matched map points (ORB-SLAM2's Sim3Solver, for loop
// closing): Horn's closed form (here through Umeyama, the same least-squares minimizer) on three
// random correspondences in RANSAC; a correspondence is an inlier when both of its points reproject
// into the other keyframe within chi2 x sigma^2 of its keypoint. The best hypothesis is refitted on
// its inliers. The scale is fixed to 1 for RGB-D (both ends of the loop have metric depth).
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "geometry/pinhole_camera.hpp"
#include "geometry/umeyama.hpp"

namespace interpslam {

// One match: the point in each keyframe's camera frame, and the keypoint it was matched to there
// (undistorted pixels) with that keypoint's pyramid-level sigma^2.
struct Sim3Correspondence {
  Eigen::Vector3d p1, p2;
  Eigen::Vector2d uv1, uv2;
  double sigma2_1 = 1.0, sigma2_2 = 1.0;
};

struct Sim3RansacOptions {
  double probability = 0.99;  // ORB-SLAM2: 0.99, 20, 300
  int minInliers = 20;
  int maxIterations = 300;
  bool fixScale = false;
  double chi2 = 9.210;  // 99% for 2 degrees of freedom
  std::uint64_t seed = 0;
};

struct Sim3RansacResult {
  bool found = false;
  Similarity S12;  // camera 2 -> camera 1: p1 ~ S12 * p2
  std::vector<char> inlier;
  int inliers = 0;
  int iterations = 0;
};

// Whether both reprojections of c through S12 (p2 into image 1, p1 into image 2 by the inverse) lie
// within chi2 x sigma^2 of their keypoints, with positive depth.
bool isSim3Inlier(const Sim3Correspondence& c, const Similarity& S12, const PinholeCamera& camera, double chi2);

// Not found with fewer than 3 correspondences or minInliers inliers.
Sim3RansacResult estimateSim3Ransac(const std::vector<Sim3Correspondence>& matches, const PinholeCamera& camera,
                                    const Sim3RansacOptions& options = {});

}  // namespace interpslam
