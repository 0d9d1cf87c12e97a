#include "eval/rpe.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "eval/rotation_error.hpp"
#include "util/error.hpp"

namespace interpslam {

DeltaUnit parseDeltaUnit(const std::string& name) {
  if (name == "frames" || name == "f") return DeltaUnit::Frames;
  if (name == "seconds" || name == "s") return DeltaUnit::Seconds;
  throw Error("unknown delta unit '" + name + "' (expected frames or seconds)");
}

const char* deltaUnitName(DeltaUnit unit) { return unit == DeltaUnit::Frames ? "frames" : "seconds"; }

RpeResult computeRpe(const Trajectory& gt, const Trajectory& est, const std::vector<Association>& matches,
                     const RpeOptions& options) {
  const double delta = options.delta;
  if (!(delta > 0.0) || !std::isfinite(delta))
    throw Error("RPE: delta must be a positive number, got " + std::to_string(delta));
  if (options.unit == DeltaUnit::Frames && delta != std::floor(delta))
    throw Error("RPE: a delta in frames must be a whole number, got " + std::to_string(delta));
  const std::size_t n = matches.size();
  for (const auto& m : matches)
    if (m.first >= gt.size() || m.second >= est.size()) throw Error("RPE: association index out of range");

  std::vector<double> t(n);
  for (std::size_t k = 0; k < n; ++k) t[k] = gt[matches[k].first].timestamp;

  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  if (options.unit == DeltaUnit::Frames) {
    const auto d = static_cast<std::size_t>(delta);
    for (std::size_t i = 0; i + d < n; ++i) pairs.emplace_back(i, i + d);
  } else if (n >= 2) {
    std::vector<double> dt(n - 1);
    for (std::size_t k = 0; k + 1 < n; ++k) dt[k] = t[k + 1] - t[k];
    std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
    const double halfInterval = 0.5 * dt[dt.size() / 2];
    for (std::size_t i = 0; i < n; ++i) {
      const double target = t[i] + delta;
      if (target > t.back() + halfInterval) break;  // t is sorted (matches are sorted by gt time)
      auto it = std::lower_bound(t.begin(), t.end(), target);
      std::size_t j = static_cast<std::size_t>(it - t.begin());
      if (j == n || (j > 0 && target - t[j - 1] <= t[j] - target)) --j;
      if (j > i) pairs.emplace_back(i, j);
    }
  }
  if (pairs.empty())
    throw Error("RPE: no pose pairs " + std::to_string(delta) + " " + deltaUnitName(options.unit) +
                " apart among " + std::to_string(n) + " associated poses (delta too large?)");

  RpeResult r;
  r.options = options;
  for (auto [i, j] : pairs) {
    const SE3& Gi = gt[matches[i].first].T_wc;
    const SE3& Gj = gt[matches[j].first].T_wc;
    const SE3& Ei = est[matches[i].second].T_wc;
    const SE3& Ej = est[matches[j].second].T_wc;
    SE3 E = (Gi.inverse() * Gj).inverse() * (Ei.inverse() * Ej);
    r.timestamps.push_back(t[i]);
    r.translationErrors.push_back(E.t.norm());
    r.rotationErrors.push_back(rotationErrorAngle(E.R));
  }
  r.translation = computeErrorStats(r.translationErrors);
  r.rotationRad = computeErrorStats(r.rotationErrors);
  r.rotationDeg = scaled(r.rotationRad, 180.0 / std::numbers::pi);
  return r;
}

}  // namespace interpslam
