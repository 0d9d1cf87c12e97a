#pragma once
// Monocular two-view initialization in the manner of ORB-SLAM2's Initializer (Mur-Artal et al.,
// "ORB-SLAM: a Versatile and Accurate Monocular SLAM System", TRO 2015, Sec. IV):
//  1. the same random 8-point sets feed a homography (normalized DLT) and a fundamental matrix
//     (normalized 8-point, rank 2) RANSAC, run side by side; each hypothesis is scored by the
//     symmetric transfer error in both directions (chi-square 5.991 for H, 3.841 for F; a passing
//     direction adds 5.991 - chi2);
//  2. RH = SH / (SH + SF) > 0.40 selects the homography, else the fundamental matrix;
//  3. the selected model is decomposed into motion hypotheses (4 from E = K^T F K, 8 from H by
//     Faugeras' method), the inlier matches are triangulated for each and the hypothesis with the
//     most good points wins if it is unambiguous, triangulates enough points with enough parallax.
// Inputs are undistorted pixel positions; everything is deterministic for a given seed, and
// independent of whether the two models run in parallel.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/types.hpp>

#include "geometry/pinhole_camera.hpp"
#include "geometry/se3.hpp"

namespace interpslam {

// (index into the reference keypoints, index into the current keypoints)
using TwoViewMatch = std::pair<int, int>;

struct TwoViewParams {
  double sigma = 1.0;         // pixel noise of a level-0 keypoint
  int maxIterations = 200;    // RANSAC iterations (the same sets for H and F)
  std::uint64_t seed = 0;     // deterministic PRNG seed
  int minTriangulated = 50;   // fewest good points to accept a reconstruction
  double minParallaxDeg = 1.0;
  double ratioThreshold = 0.40;  // RH above this selects the homography
  bool parallel = true;          // run the H and F searches on two threads (same result either way)
  // Re-estimates the best model from all its inliers (kept only when the score improves). Not in
  // ORB-SLAM2; cheap and makes the motion noticeably more accurate.
  bool refitOnInliers = true;
  // Refines the winning motion of the fundamental-matrix path by Levenberg-Marquardt on the
  // Sampson distance of its inliers (kept only when it triangulates at least as many points).
  // Not in ORB-SLAM2 either; the linear 8-point motion is biased by a degree or more at 1 px noise.
  bool refineMotion = true;
};

enum class TwoViewModel { None, Homography, Fundamental };

enum class TwoViewFailure {
  None,
  TooFewMatches,       // fewer matches than max(8, minTriangulated)
  NoModel,             // neither RANSAC found a model with inliers
  DegenerateModel,     // the selected model could not be decomposed into motions
  TooFewTriangulated,  // the best motion triangulates too few good points
  LowParallax,         // too little parallax (e.g. pure rotation)
  Ambiguous,           // two motion hypotheses explain the data about equally well
};

const char* twoViewModelName(TwoViewModel m);
const char* twoViewFailureName(TwoViewFailure f);

struct TwoViewResult {
  bool success = false;
  TwoViewFailure failure = TwoViewFailure::None;
  std::string message;  // one line: why it failed, or a summary on success

  // Pose of the current camera relative to the reference (x_cur = R x_ref + t), |t| = 1.
  SE3 T_cur_ref;
  // Per match: the point in the reference camera frame (zero where not triangulated), and whether
  // it was triangulated well (accepted and with parallax, as ORB-SLAM2's vbTriangulated).
  std::vector<Eigen::Vector3d> points;
  std::vector<bool> triangulated;
  int numTriangulated = 0;

  // Diagnostics.
  TwoViewModel model = TwoViewModel::None;  // the model selected by RH (also when it then failed)
  double scoreH = 0.0, scoreF = 0.0;
  double ratioH = 0.0;  // SH / (SH + SF)
  int inliersH = 0, inliersF = 0;
  std::vector<bool> inliers;  // per match, inliers of the selected model
  Eigen::Matrix3d H_cur_ref = Eigen::Matrix3d::Zero();  // x_cur ~ H x_ref
  Eigen::Matrix3d F_cur_ref = Eigen::Matrix3d::Zero();  // x_cur^T F x_ref = 0
  int minGoodRequired = 0;         // max(0.9 * inliers of the selected model, minTriangulated)
  int bestGood = 0, secondBestGood = 0;
  double parallaxDeg = 0.0;             // parallax of the best hypothesis (ORB-SLAM2's 51st largest)
  std::vector<int> hypothesisGood;      // good-point count of each motion hypothesis
  std::vector<double> hypothesisParallaxDeg;
};

TwoViewResult initializeTwoView(const std::vector<Eigen::Vector2d>& ref, const std::vector<Eigen::Vector2d>& cur,
                                const std::vector<TwoViewMatch>& matches, const PinholeCamera& camera,
                                const TwoViewParams& params = {});
TwoViewResult initializeTwoView(const std::vector<cv::Point2f>& ref, const std::vector<cv::Point2f>& cur,
                                const std::vector<TwoViewMatch>& matches, const PinholeCamera& camera,
                                const TwoViewParams& params = {});

// --- Building blocks (exposed for tests and other solvers). Point lists are correspondences:
// ref[i] <-> cur[i], in pixels.

// Normalized DLT, >= 4 points: x_cur ~ H x_ref. Scaled to unit Frobenius norm.
Eigen::Matrix3d computeHomography(const std::vector<Eigen::Vector2d>& ref, const std::vector<Eigen::Vector2d>& cur);
// Normalized 8-point, >= 8 points, rank 2 enforced: x_cur^T F x_ref = 0. Unit Frobenius norm.
Eigen::Matrix3d computeFundamental(const std::vector<Eigen::Vector2d>& ref, const std::vector<Eigen::Vector2d>& cur);

struct ModelScore {
  double score = 0.0;
  int inliers = 0;
  std::vector<bool> inlierMask;
};
// Symmetric transfer error scoring as ORB-SLAM2 (see the file comment); sigma in pixels.
ModelScore scoreHomography(const Eigen::Matrix3d& H_cur_ref, const std::vector<Eigen::Vector2d>& ref,
                           const std::vector<Eigen::Vector2d>& cur, double sigma);
ModelScore scoreFundamental(const Eigen::Matrix3d& F_cur_ref, const std::vector<Eigen::Vector2d>& ref,
                            const std::vector<Eigen::Vector2d>& cur, double sigma);

struct MotionHypothesis {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // x_cur = R x_ref + t
  Eigen::Vector3d t = Eigen::Vector3d::Zero();      // unit length
  Eigen::Vector3d n = Eigen::Vector3d::Zero();      // plane normal in the reference frame (H only)
};
// The 4 (R, t) of an essential matrix: (R1, t), (R2, t), (R1, -t), (R2, -t).
std::vector<MotionHypothesis> decomposeEssential(const Eigen::Matrix3d& E);
// The 8 (R, t, n) of a homography (Faugeras & Lustman), H in pixels; empty when two singular
// values of K^-1 H K coincide (degenerate; all three equal: pure rotation).
std::vector<MotionHypothesis> decomposeHomography(const Eigen::Matrix3d& H_cur_ref, const Eigen::Matrix3d& K);

// Deterministic 64-bit PRNG (splitmix64): identical sequences on every platform and compiler.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next();
  // Uniform in [0, n), n > 0, without modulo bias.
  std::uint64_t uniform(std::uint64_t n);

 private:
  std::uint64_t state_;
};

}  // namespace interpslam
