#pragma once
// Bundle adjustment with Ceres on plain arrays (the map layer fills a BundleProblem from its
// keyframes and points and reads the result back): ORB-SLAM2's local BA schedule — a first pass
// with Huber kernels, then observations that are outliers by chi-square (or behind the camera)
// are dropped and a second pass runs without kernels; the final classification is returned.
// Points are eliminated first (Schur). No Ceres types in this header.
#include <atomic>
#include <vector>

#include <Eigen/Core>

#include "geometry/pinhole_camera.hpp"
#include "geometry/right_coordinate.hpp"
#include "geometry/se3.hpp"

namespace interpslam {

struct BundleObservation {
  int pose = 0;            // index into BundleProblem::poses
  int point = 0;           // index into BundleProblem::points
  Eigen::Vector2d uv;      // undistorted keypoint
  double ur = kNoRightCoordinate;  // virtual right u (RGB-D/stereo); kNoRightCoordinate: monocular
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
  // Observations with a right coordinate are optimized as (u, v, disparity u - ur) rather than ORB-SLAM2's
  // (u, v, ur): for RGB-D, ur = u - bf/depth is derived from u, so treating u and ur as independent
  // counts the keypoint's u error twice and gives the depth only half a pixel-weight, which leaves
  // the rotation/lateral-translation ambiguity nearly flat and let local BA pull new keyframes off
  // their (better) tracked poses. The disparity row's square-root information is disparityWeight
  // times the keypoint's. Measured ATE, local BA off / (u,v,ur) / 1 / 2 / 3: spin 150 frames
  // 10.4 / 18.0 / 10.3 / 9.2 / 9.1 mm, slow-pan 150 frames 2.16 / 3.26 / 2.20 / 1.95 / 1.88 mm,
  // 7scenes-a 60.2 / 66.2 / 62.6 / 60.3 / 61.3 mm; 30 (near-exact depth) is best on the perfect
  // synthetic depth but 107 mm on 7scenes-a. The chi-square outlier tests keep ORB-SLAM2's form.
  double disparityWeight = 2.0;
  // Set (by another thread) to stop the solve after the current iteration (a global bundle
  // adjustment that a newer loop closure made obsolete); BundleResult::aborted says so.
  const std::atomic<bool>* abort = nullptr;
};

struct BundleResult {
  std::vector<char> outlier;  // per observation, after the final pass
  int outliers = 0;
  double initialCost = 0, finalCost = 0;
  bool aborted = false;
};

BundleResult bundleAdjust(BundleProblem& problem, const PinholeCamera& camera, double bf,
                          const BundleOptions& options = {});

}  // namespace interpslam
