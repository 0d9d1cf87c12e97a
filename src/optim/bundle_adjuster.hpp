#pragma once
// Bundle adjustment with Ceres on plain arrays (the map layer fills a BundleProblem from its
// keyframes and points and reads the result back): ORB-SLAM2's local BA schedule — a first pass
// with Huber kernels, then observations that are outliers by chi-square (or behind the camera)
// are dropped and a second pass runs without kernels; the final classification is returned.
// Points are eliminated first (Schur). No Ceres types in this header.
#include <vector>

#include <Eigen/Core>

#include "geometry/pinhole_camera.hpp"
#include "geometry/se3.hpp"

namespace interpslam {

struct BundleObservation {
  int pose = 0;            // index into BundleProblem::poses
  int point = 0;           // index into BundleProblem::points
  Eigen::Vector2d uv;      // undistorted keypoint
  double ur = -1.0;        // virtual right u (RGB-D/stereo), < 0 for monocular
  double invSigma2 = 1.0;
};

struct BundleProblem {
  std::vector<SE3> poses;          // T_cw, optimized in place
  std::vector<char> poseFixed;     // per pose
  std::vector<Eigen::Vector3d> points;  // world, optimized in place
  std::vector<char> pointFixed;    // per point (optional: empty = none fixed)
  std::vector<BundleObservation> observations;
};

struct BundleOptions {
  int firstIterations = 5;
  int secondIterations = 10;
  bool secondPass = true;
  double chi2Mono = 5.991;
  double chi2Stereo = 7.815;
  int threads = 1;
  int denseSchurMaxPoses = 60;  // DENSE_SCHUR up to this many cameras, SPARSE_SCHUR above
};

struct BundleResult {
  std::vector<char> outlier;  // per observation, after the final pass
  int outliers = 0;
  double initialCost = 0, finalCost = 0;
};

BundleResult bundleAdjust(BundleProblem& problem, const PinholeCamera& camera, double bf,
                          const BundleOptions& options = {});

}  // namespace interpslam
