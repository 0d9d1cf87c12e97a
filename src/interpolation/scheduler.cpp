#include "interpolation/scheduler.hpp"

#include <algorithm>
#include <cmath>

#include "util/error.hpp"

namespace interpslam {

InterpolationPolicy parseInterpolationPolicy(const std::string& name) {
  if (name == "off") return InterpolationPolicy::Off;
  if (name == "paper") return InterpolationPolicy::Paper;
  if (name == "always") return InterpolationPolicy::Always;
  if (name == "adaptive") return InterpolationPolicy::Adaptive;
  throw Error("interpolation policy '" + name + "' is not one of off, paper, always, adaptive");
}

std::string toString(InterpolationPolicy p) {
  switch (p) {
    case InterpolationPolicy::Off: return "off";
    case InterpolationPolicy::Paper: return "paper";
    case InterpolationPolicy::Always: return "always";
    case InterpolationPolicy::Adaptive: return "adaptive";
  }
  return "?";
}

int InterpolationScheduler::planned(double thetaLast, double thetaPredicted, double dt) const {
  const RotationThreshold& th = options_.threshold;
  switch (options_.policy) {
    case InterpolationPolicy::Off: return 0;
    case InterpolationPolicy::Always: return 1;
    case InterpolationPolicy::Paper: return thetaLast >= 0 && th.exceeded(thetaLast, dt) ? 1 : 0;
    case InterpolationPolicy::Adaptive: {
      if (thetaPredicted < 0 || !th.exceeded(thetaPredicted, dt)) return 0;
      const int steps = static_cast<int>(std::ceil(thetaPredicted / th.perFrame(dt) - 1e-9));
      return std::clamp(steps - 1, 1, options_.maxFrames);
    }
  }
  return 0;
}

int InterpolationScheduler::fitted(int plannedFrames, double intervalMs, double realMs, double synthesizedMs) const {
  if (!options_.fitFrameInterval || plannedFrames <= 1) return plannedFrames;
  if (!(synthesizedMs > 0)) return 1;  // one first, to measure what a synthesized frame costs
  const double fit = std::floor((intervalMs - std::max(0.0, realMs)) / synthesizedMs);
  if (!(fit < plannedFrames)) return plannedFrames;  // also NaN
  return fit < 1 ? 1 : static_cast<int>(fit);
}

std::vector<int> InterpolationScheduler::retries(int plannedFrames) const {
  std::vector<int> out;
  if (options_.policy != InterpolationPolicy::Adaptive) return out;
  for (int n : options_.retrySchedule)
    if (n > plannedFrames) out.push_back(n);
  return out;
}

bool InterpolationScheduler::collapsed(int inliers, int lastInliers) const {
  if (options_.policy != InterpolationPolicy::Adaptive) return false;
  return inliers < options_.minInliers || (lastInliers > 0 && inliers < options_.collapseRatio * lastInliers);
}

bool InterpolationScheduler::implausible(const SE3& predicted, const SE3& tracked) const {
  return rotationAngle(tracked.R * predicted.R.transpose()) > options_.implausibleRotation;
}

}  // namespace interpslam
