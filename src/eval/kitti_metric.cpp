#include "eval/kitti_metric.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "eval/rotation_error.hpp"
#include "util/error.hpp"

namespace interpslam {

KittiResult computeKittiMetric(const Trajectory& gt, const Trajectory& est, const KittiOptions& options) {
  if (gt.size() != est.size())
    throw Error("KITTI metric: ground truth has " + std::to_string(gt.size()) + " poses but the estimate " +
                std::to_string(est.size()));
  if (options.stepSize == 0) throw Error("KITTI metric: step size must be positive");
  for (double L : options.lengths)
    if (!(L > 0.0) || !std::isfinite(L)) throw Error("KITTI metric: segment lengths must be positive");

  KittiResult r;
  r.frames = gt.size();
  std::vector<double> dist(gt.size(), 0.0);
  for (std::size_t i = 1; i < gt.size(); ++i) dist[i] = dist[i - 1] + (gt[i].T_wc.t - gt[i - 1].T_wc.t).norm();
  r.pathLength = gt.empty() ? 0.0 : dist.back();

  r.perLength.clear();
  std::vector<KittiLengthStats> acc(options.lengths.size());
  for (std::size_t first = 0; first < gt.size(); first += options.stepSize) {
    for (std::size_t li = 0; li < options.lengths.size(); ++li) {
      const double L = options.lengths[li];
      // devkit lastFrameFromSegmentLength: the first frame with dist > dist[first] + L (dist is sorted)
      const auto it = std::upper_bound(dist.begin() + static_cast<std::ptrdiff_t>(first), dist.end(), dist[first] + L);
      const auto last = static_cast<std::size_t>(it - dist.begin());
      if (last == gt.size()) continue;
      SE3 dGt = gt[first].T_wc.inverse() * gt[last].T_wc;
      SE3 dEst = est[first].T_wc.inverse() * est[last].T_wc;
      SE3 err = dGt.inverse() * dEst;
      KittiSegmentError e{first, last, L, err.t.norm() / L, rotationErrorAngle(err.R) / L};
      r.segmentErrors.push_back(e);
      acc[li].length = L;
      acc[li].segments++;
      acc[li].translationPercent += e.translationError;
      acc[li].rotationDegPer100m += e.rotationError;
    }
  }
  const double toDegPer100m = 180.0 / std::numbers::pi * 100.0;
  for (auto& a : acc) {
    if (a.segments == 0) continue;
    a.translationPercent = a.translationPercent / static_cast<double>(a.segments) * 100.0;
    a.rotationDegPer100m = a.rotationDegPer100m / static_cast<double>(a.segments) * toDegPer100m;
    r.perLength.push_back(a);
  }
  r.segments = r.segmentErrors.size();
  if (r.segments == 0) {
    r.pathTooShort = true;
    char buf[200];
    const double shortest = options.lengths.empty() ? 0.0 : *std::min_element(options.lengths.begin(), options.lengths.end());
    std::snprintf(buf, sizeof buf,
                  "path too short for the KITTI metric: ground-truth path is %.1f m, the shortest segment is %.0f m",
                  r.pathLength, shortest);
    r.message = buf;
    return r;
  }
  double t = 0.0, rot = 0.0;
  for (const auto& e : r.segmentErrors) {
    t += e.translationError;
    rot += e.rotationError;
  }
  r.translationPercent = t / static_cast<double>(r.segments) * 100.0;
  r.rotationDegPer100m = rot / static_cast<double>(r.segments) * toDegPer100m;
  return r;
}

KittiResult computeKittiMetric(const Trajectory& gt, const Trajectory& est, const std::vector<Association>& matches,
                               const KittiOptions& options) {
  Trajectory g, e;
  g.reserve(matches.size());
  e.reserve(matches.size());
  for (const auto& m : matches) {
    if (m.first >= gt.size() || m.second >= est.size()) throw Error("KITTI metric: association index out of range");
    g.push_back(gt[m.first]);
    e.push_back(est[m.second]);
  }
  return computeKittiMetric(g, e, options);
}

}  // namespace interpslam
