#include "synth/planar_motion.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace interpslam {

PlanarMotion::PlanarMotion(std::vector<MotionSegment> segments, Eigen::Vector2d startXZ, double startHeading,
                           bool cyclic)
    : segments_(std::move(segments)), start_(startXZ), heading0_(startHeading), cyclic_(cyclic) {
  if (segments_.empty()) throw std::invalid_argument("PlanarMotion: no segments");
  double s = 0, h = heading0_;
  for (const auto& seg : segments_) {
    if (!(seg.frames > 0)) throw std::invalid_argument("PlanarMotion: segment with non-positive duration");
    starts_.push_back(s);
    headingAtStart_.push_back(h);
    s += seg.frames;
    h += 0.5 * (seg.omega0 + seg.omega1) * seg.frames;
  }
  duration_ = s;
  starts_.push_back(s);
  headingAtStart_.push_back(h);
  // position table by midpoint integration
  const int n = static_cast<int>(std::ceil(duration_ * kSub));
  table_.resize(n + 1);
  table_[0] = start_;
  const double hstep = duration_ / n;
  for (int i = 0; i < n; ++i) {
    double sm = (i + 0.5) * hstep;
    double psi = headingLocal(sm);
    std::size_t k = segmentAt(sm);
    const auto& seg = segments_[k];
    double a = (sm - starts_[k]) / seg.frames;
    double v = seg.speed0 + (seg.speed1 - seg.speed0) * a;
    table_[i + 1] = table_[i] + hstep * v * Eigen::Vector2d(std::sin(psi), std::cos(psi));
  }
}

std::size_t PlanarMotion::segmentAt(double s) const {
  auto it = std::upper_bound(starts_.begin(), starts_.end() - 1, s);
  std::size_t k = it == starts_.begin() ? 0 : static_cast<std::size_t>(it - starts_.begin()) - 1;
  return std::min(k, segments_.size() - 1);
}

double PlanarMotion::headingLocal(double s) const {
  s = std::clamp(s, 0.0, duration_);
  std::size_t k = segmentAt(s);
  const auto& seg = segments_[k];
  double tau = std::min(s - starts_[k], seg.frames);
  return headingAtStart_[k] + seg.omega0 * tau + (seg.omega1 - seg.omega0) * tau * tau / (2 * seg.frames);
}

Eigen::Vector2d PlanarMotion::positionLocal(double s) const {
  s = std::clamp(s, 0.0, duration_);
  const int n = static_cast<int>(table_.size()) - 1;
  double x = s / duration_ * n;
  int i = std::min(n - 1, static_cast<int>(x));
  double a = x - i;
  return table_[i] + a * (table_[i + 1] - table_[i]);
}

double PlanarMotion::heading(double s) const {
  if (!cyclic_ || (s >= 0 && s <= duration_)) return headingLocal(s);
  double laps = std::floor(s / duration_);
  double turn = headingAtStart_.back() - heading0_;
  return headingLocal(s - laps * duration_) + laps * turn;
}

Eigen::Vector2d PlanarMotion::position(double s) const {
  if (!cyclic_ || (s >= 0 && s <= duration_)) return positionLocal(s);
  // lap k starts where lap k-1 ended, rotated by the heading change of a lap
  long laps = static_cast<long>(std::floor(s / duration_));
  double turn = headingAtStart_.back() - heading0_;
  Eigen::Vector2d disp = table_.back() - start_;
  Eigen::Vector2d p = start_;
  double rot = 0;
  auto rotate = [](const Eigen::Vector2d& v, double a) {
    // heading psi maps forward (0, 1) to (sin psi, cos psi): rotation in (x, z)
    return Eigen::Vector2d(std::cos(a) * v.x() + std::sin(a) * v.y(), -std::sin(a) * v.x() + std::cos(a) * v.y());
  };
  for (long k = 0; k < std::abs(laps); ++k) {
    if (laps > 0) {
      p += rotate(disp, rot);
      rot += turn;
    } else {
      rot -= turn;
      p -= rotate(disp, rot);
    }
  }
  return p + rotate(positionLocal(s - laps * duration_) - start_, rot);
}

double PlanarMotion::omega(double s) const {
  if (cyclic_) s -= std::floor(s / duration_) * duration_;
  s = std::clamp(s, 0.0, duration_);
  std::size_t k = segmentAt(s);
  const auto& seg = segments_[k];
  return seg.omega0 + (seg.omega1 - seg.omega0) * std::min(1.0, (s - starts_[k]) / seg.frames);
}

double PlanarMotion::speed(double s) const {
  if (cyclic_) s -= std::floor(s / duration_) * duration_;
  s = std::clamp(s, 0.0, duration_);
  std::size_t k = segmentAt(s);
  const auto& seg = segments_[k];
  return seg.speed0 + (seg.speed1 - seg.speed0) * std::min(1.0, (s - starts_[k]) / seg.frames);
}

}  // namespace interpslam
