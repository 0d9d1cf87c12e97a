#pragma once
// A planar motion script: segments in which the yaw rate and the forward speed change linearly
// (a jump between segments is a sudden onset). Time is the continuous frame index s; rates are
// per frame. Heading is integrated exactly; the position (x, z) is integrated numerically on a fine
// table (1/64 frame) and interpolated linearly, so position(s) is a fixed deterministic function.
// Forward direction for heading psi: (sin psi, 0, cos psi) in the world (y down); psi grows when
// turning right (towards +x from +z). When cyclic, the script repeats after duration().
#include <vector>

#include <Eigen/Core>

namespace interpslam {

struct MotionSegment {
  double frames = 1.0;              // duration
  double omega0 = 0.0, omega1 = 0.0;  // yaw rate at start / end (rad per frame)
  double speed0 = 0.0, speed1 = 0.0;  // forward speed at start / end (metres per frame)
};

class PlanarMotion {
 public:
  PlanarMotion() = default;
  PlanarMotion(std::vector<MotionSegment> segments, Eigen::Vector2d startXZ, double startHeading, bool cyclic);

  double duration() const { return duration_; }
  double heading(double s) const;
  Eigen::Vector2d position(double s) const;  // (x, z)
  double omega(double s) const;
  double speed(double s) const;
  const std::vector<MotionSegment>& segments() const { return segments_; }
  // Frame index at which segment i starts.
  double segmentStart(std::size_t i) const { return starts_[i]; }

 private:
  // s in [0, duration]
  double headingLocal(double s) const;
  Eigen::Vector2d positionLocal(double s) const;
  std::size_t segmentAt(double s) const;

  std::vector<MotionSegment> segments_;
  std::vector<double> starts_;
  std::vector<double> headingAtStart_;
  Eigen::Vector2d start_ = Eigen::Vector2d::Zero();
  double heading0_ = 0.0;
  double duration_ = 0.0;
  bool cyclic_ = false;
  std::vector<Eigen::Vector2d> table_;
  static constexpr int kSub = 64;
};

}  // namespace interpslam
