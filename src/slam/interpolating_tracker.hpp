#pragma once
// The InterpolationScheduler in the data flow (docs/architecture.md): between the frame source and tracking
// it measures the rotation of the real frames (the paper's detection), asks the scheduling
// policy how many frames to synthesize before the next real frame, makes them with the
// interpolator and tracks them, then the real frame; with the adaptive policy a real frame that
// fails (or whose inliers collapse) is retried from the last tracked real frame through 1, 2, 4
// synthesized frames; a retry takes the rotation between the two real images from the images
// themselves (rotationFromImageShift), as the interpolator's hint and the tracker's motion prior,
// since the motion model has just been wrong. With every policy, an attempt whose synthesized frame fails, whose real
// frame fails, or whose real frame lands more than SchedulerOptions::implausibleRotation from the
// constant-velocity prediction is thrown away, and the real frame is then tracked directly, as
// without interpolation. The motion model is kept per real-frame interval and scaled to each step.
// Synthesized frames never reach the trajectory.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "interpolation/interpolator.hpp"
#include "interpolation/rotation_detector.hpp"
#include "interpolation/scheduler.hpp"
#include "slam/system.hpp"

namespace interpslam {

struct InterpolationConfig {
  SchedulerOptions scheduler;
  std::string interpolator = "flow";
  InterpolatorOptions interpolatorOptions;
};

// What happened to one real frame.
struct RealFrameReport {
  FrameResult result;              // the real frame's tracking in the accepted attempt
  double theta = -1;               // rotation since the previous tracked real frame (rad), -1 unknown
  double thetaPredicted = -1;      // rotation the motion model predicted before tracking, -1 unknown
  bool fired = false;              // any frame was synthesized for it
  int synthesized = 0;             // synthesized frames in the accepted attempt
  int synthesizedTotal = 0;        // in all attempts
  int attempts = 0;                // tracking attempts (1 without retries)
  bool retried = false;
  bool onsetRetracked = false;     // tracked again through synthesized frames at a turn's onset (kept)
  int implausible = 0;             // attempts thrown away for an implausible rotation
  bool planCut = false;            // SchedulerOptions::fitFrameInterval cut the plan
  double interpolationMs = 0;      // time spent synthesizing (all attempts)
  std::vector<FrameResult> syntheticResults;  // accepted attempt
};

class InterpolatingTracker {
 public:
  // camera: for the interpolators' rotation pre-alignment.
  InterpolatingTracker(System& system, const InterpolationConfig& config, const PinholeCamera& camera);
  // Replaces the interpolator the configuration named (e.g. a test's oracle that renders the true
  // intermediate views).
  void setInterpolator(std::unique_ptr<Interpolator> interpolator) { interpolator_ = std::move(interpolator); }
  RealFrameReport process(const cv::Mat& image, const cv::Mat& depth, double timestamp);
  const InterpolationScheduler& scheduler() const { return scheduler_; }

 private:
  struct Attempt {
    bool ok = false;
    FrameResult real;
    std::vector<FrameResult> synthetic;
  };
  // Whether the real frame of an attempt is believed: tracked, rotation not implausibly far from
  // the prediction (Failed otherwise), inliers not collapsed against the last real frame's
  // (Collapsed: tracked, but worth retrying; the best such attempt is kept when nothing better
  // comes).
  enum class Verdict { Accepted, Collapsed, Failed };
  Verdict judge(const Attempt& a, RealFrameReport& report) const;
  // Carries the poses kept between real frames through the map's corrections (loop closing).
  void followMapCorrections();
  // motion: the motion between the real frames to split (default: the motion model's, or in a
  // retry the rotation measured from the images).
  Attempt attempt(int n, const cv::Mat& image, const cv::Mat& depth, double timestamp, bool hint,
                  RealFrameReport& report, const std::optional<SE3>& motion = std::nullopt);

  System& system_;
  InterpolationScheduler scheduler_;
  std::unique_ptr<Interpolator> interpolator_;
  PinholeCamera camera_;
  cv::Mat prevImage_, prevDepth_;
  double prevTime_ = 0;
  bool havePrev_ = false;
  std::optional<SE3> prevPose_, prevPrevPose_;  // T_cw of the last two real frames, when both tracked
  std::optional<SE3> realVelocity_;             // T_prev * T_prevprev^-1 (per real interval)
  int lastInliers_ = 0;
  // rotation between the previous and the current real image measured from the images (retries)
  bool imageRotationTried_ = false;
  std::uint64_t pairKeys_ = 0;  // InterpolationInput::pairKey of the last attempt
  std::optional<Eigen::Matrix3d> imageRotation_;
  std::size_t mapCorrections_ = 0;
  // running means (ms) of tracking a real frame and of making and tracking a synthesized one, for
  // SchedulerOptions::fitFrameInterval (0 until measured)
  double realMs_ = 0, synthesizedMs_ = 0;
};

}  // namespace interpslam
