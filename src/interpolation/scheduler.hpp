#pragma once
// Interpolation scheduling policies (`--interp`): how many frames to synthesize between the last
// real frame and the next one, and how to retry a real frame that fails to track.
//  - off:      never (the ORB-SLAM2 baseline).
//  - paper:    exactly the paper: when the last real frame was detected rotating fast
//              (theta > beta), one frame is synthesized between it and the next real frame;
//              synthesized frames get no rotation detection.
//  - always:   one synthesized frame between every pair (the paper's TUM experiments).
//  - adaptive: beyond the paper: decided before tracking the next real frame from the rotation
//              the motion model predicts, in steps of at most beta: ceil(theta_pred / beta) - 1
//              synthesized frames (at least 1 when theta_pred > beta, at most maxFrames); and when a
//              real frame fails to track or its inliers collapse, tracking goes back to the last
//              tracked real frame and retries through 1, then 2, then 4 synthesized frames before
//              the frame is declared lost.
#include <string>
#include <vector>

#include "geometry/se3.hpp"
#include "interpolation/rotation_detector.hpp"

namespace interpslam {

enum class InterpolationPolicy { Off, Paper, Always, Adaptive };
InterpolationPolicy parseInterpolationPolicy(const std::string& name);  // throws Error
std::string toString(InterpolationPolicy p);

struct SchedulerOptions {
  InterpolationPolicy policy = InterpolationPolicy::Adaptive;
  RotationThreshold threshold;
  int maxFrames = 4;                          // most synthesized frames between two real frames
  std::vector<int> retrySchedule = {1, 2, 4};  // adaptive: synthesized frames tried after a failure
  double collapseRatio = 0.25;                // inliers below this fraction of the last real frame's: collapse
  int minInliers = 30;
  // Every policy: a real frame tracked after synthesized frames whose rotation differs from the
  // constant-velocity prediction by more than this (rad) is not believed (a 29-degree surprise
  // within one frame interval is a wrong pose, not a camera): the attempt counts as failed, and
  // the frame is retried (adaptive) or tracked directly as without interpolation.
  double implausibleRotation = 0.5;
  // A live camera (`run --realtime`): the planned synthesized frames are cut to as many as fit in
  // the real frame interval beside the real frame's own tracking, at their measured cost (at least
  // one is kept; retries are not cut). Off by default: with it the plan depends on timing, so
  // runs are not repeatable.
  bool fitFrameInterval = false;
  // Adaptive: a real frame tracked directly (nothing planned) that turned by more than beta since
  // the last one (a turn that began within the interval) is tracked again through the synthesized
  // frames planned for that rotation (InterpolatingTracker), kept when accepted. Off by default:
  // measured better on 8 of 14 sequences, worse on 6, the real one among them (docs/measurements.md).
  bool retrackOnset = false;
};

class InterpolationScheduler {
 public:
  explicit InterpolationScheduler(const SchedulerOptions& options) : options_(options) {}
  const SchedulerOptions& options() const { return options_; }

  // Frames to synthesize before tracking the next real frame. thetaLast: rotation measured
  // between the last two tracked real frames (the paper's detection; < 0 when unknown);
  // thetaPredicted: rotation the motion model predicts for the next interval (< 0 when unknown);
  // dt: the real frame interval in seconds.
  int planned(double thetaLast, double thetaPredicted, double dt) const;
  // With fitFrameInterval, the planned count cut to what fits in intervalMs when tracking a real
  // frame costs realMs and a synthesized one (interpolation and tracking) synthesizedMs: at most
  // floor((intervalMs - realMs) / synthesizedMs), at least 1 (0 stays 0); 1 while synthesizedMs
  // is unknown (<= 0), realMs 0 while it is. Unchanged without fitFrameInterval.
  int fitted(int plannedFrames, double intervalMs, double realMs, double synthesizedMs) const;
  // Frame counts to retry with after the planned attempt failed (empty: no retry).
  std::vector<int> retries(int plannedFrames) const;
  // Whether a tracked real frame counts as failed: its inliers collapsed against the last one.
  bool collapsed(int inliers, int lastInliers) const;
  // Whether a real frame's pose T_cw is too far in rotation from the predicted T_cw to be believed
  // (more than implausibleRotation; every policy).
  bool implausible(const SE3& predicted, const SE3& tracked) const;

 private:
  SchedulerOptions options_;
};

}  // namespace interpslam
