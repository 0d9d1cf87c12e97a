#pragma once
// The KITTI odometry benchmark metric (devkit evaluate_odometry.cpp): for each segment length L in
// 100, 200, ..., 800 m and every 10th first frame f, the last frame l is the first one whose
// ground-truth path length from frame 0 exceeds dist(f) + L; the segment error is
// inverse(delta_gt) * delta_est with delta = inverse(P_f) * P_l; the translational error is
// |t(error)| / L and the rotational error angle(R(error)) / L, averaged over all segments.
#include <cstddef>
#include <string>
#include <vector>

#include "eval/association.hpp"
#include "io/trajectory.hpp"

namespace interpslam {

struct KittiOptions {
  std::vector<double> lengths = {100, 200, 300, 400, 500, 600, 700, 800};  // m
  std::size_t stepSize = 10;  // first frames: 0, step, 2 step, ...
};

struct KittiSegmentError {
  std::size_t firstFrame = 0;
  std::size_t lastFrame = 0;
  double length = 0.0;            // m
  double translationError = 0.0;  // ratio (m/m)
  double rotationError = 0.0;     // rad/m
};

struct KittiLengthStats {
  double length = 0.0;
  std::size_t segments = 0;
  double translationPercent = 0.0;
  double rotationDegPer100m = 0.0;
};

struct KittiResult {
  bool pathTooShort = false;  // no segment fits: the averages are 0 and meaningless
  double pathLength = 0.0;    // ground-truth path length (m)
  std::size_t frames = 0;
  std::size_t segments = 0;
  double translationPercent = 0.0;   // mean t_err / L * 100
  double rotationDegPer100m = 0.0;   // mean r_err / L in deg per 100 m
  std::vector<KittiLengthStats> perLength;  // lengths with at least one segment
  std::vector<KittiSegmentError> segmentErrors;
  std::string message;  // human-readable note, e.g. why the path is too short
};

// Frame-synchronous trajectories (same number of poses, frame k with frame k). Throws Error when
// the sizes differ or the options are invalid.
KittiResult computeKittiMetric(const Trajectory& gt, const Trajectory& est, const KittiOptions& options = {});
// On associated poses (gt index, est index), in the order of the matches.
KittiResult computeKittiMetric(const Trajectory& gt, const Trajectory& est,
                               const std::vector<Association>& matches, const KittiOptions& options = {});

}  // namespace interpslam
