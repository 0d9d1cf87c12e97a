#include "eval/scale_drift.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "geometry/umeyama.hpp"
#include "util/error.hpp"

namespace interpslam {

namespace {

// Largest distance of the points from their centroid.
double extent(const std::vector<Eigen::Vector3d>& pts) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : pts) c += p;
  c /= static_cast<double>(pts.size());
  double r = 0.0;
  for (const auto& p : pts) r = std::max(r, (p - c).norm());
  return r;
}

}  // namespace

ScaleDriftResult computeScaleDrift(const Trajectory& gt, const Trajectory& est,
                                   const std::vector<Association>& matches, double windowSeconds) {
  if (!(windowSeconds > 0.0) || !std::isfinite(windowSeconds)) {
    char buf[128];
    std::snprintf(buf, sizeof buf,
                  "scale windows: the window length must be a positive number of seconds, got %g",
                  windowSeconds);
    throw Error(buf);
  }
  ScaleDriftResult r;
  r.windowSeconds = windowSeconds;
  if (matches.empty()) return r;
  for (const auto& m : matches)
    if (m.first >= gt.size() || m.second >= est.size())
      throw Error("scale windows: association index out of range");

  double t0 = gt[matches.front().first].timestamp;
  for (const auto& m : matches) t0 = std::min(t0, gt[m.first].timestamp);

  // Window index -> the pairs in it, in ground-truth time order.
  std::map<long long, std::vector<Association>> byWindow;
  for (const auto& m : matches) {
    const double k = std::floor((gt[m.first].timestamp - t0) / windowSeconds);
    if (!(k < 1e15)) {
      char buf[128];
      std::snprintf(buf, sizeof buf, "scale windows: a window of %g s is too short for a span of %g s",
                    windowSeconds, gt[m.first].timestamp - t0);
      throw Error(buf);
    }
    byWindow[static_cast<long long>(k)].push_back(m);
  }

  std::vector<double> scales;
  long long previous = -1;
  for (auto& [k, pairs] : byWindow) {
    r.emptyWindows += static_cast<std::size_t>(k - previous - 1);
    previous = k;
    std::sort(pairs.begin(), pairs.end(), [&](const Association& a, const Association& b) {
      return gt[a.first].timestamp < gt[b.first].timestamp;
    });
    ScaleWindow w;
    w.index = static_cast<std::size_t>(k);
    w.start = t0 + static_cast<double>(k) * windowSeconds;
    w.end = t0 + static_cast<double>(k + 1) * windowSeconds;
    w.pairs = pairs.size();
    std::vector<Eigen::Vector3d> src, dst;
    for (const auto& m : pairs) {
      dst.push_back(gt[m.first].T_wc.t);
      src.push_back(est[m.second].T_wc.t);
    }
    char buf[160];
    if (pairs.size() < kScaleWindowMinPairs) {
      std::snprintf(buf, sizeof buf, "%zu pairs (needs at least %zu)", pairs.size(), kScaleWindowMinPairs);
      w.reason = buf;
    } else if (const double e = extent(dst); e < kScaleWindowMinExtent) {
      std::snprintf(buf, sizeof buf, "ground truth moves %.3g mm (needs at least %g mm)", e * 1e3,
                    kScaleWindowMinExtent * 1e3);
      w.reason = buf;
    } else if (!(extent(src) > 0.0)) {
      w.reason = "the estimate does not move";
    } else {
      const Similarity S = alignUmeyama(src, dst, true);
      double sq = 0.0;
      for (std::size_t i = 0; i < src.size(); ++i) sq += (dst[i] - S * src[i]).squaredNorm();
      w.usable = true;
      w.scale = S.scale;
      w.rmse = std::sqrt(sq / static_cast<double>(src.size()));
      scales.push_back(S.scale);
    }
    r.windows.push_back(std::move(w));
  }

  r.usableWindows = scales.size();
  if (!scales.empty()) {
    const auto [lo, hi] = std::minmax_element(scales.begin(), scales.end());
    r.minScale = *lo;
    r.maxScale = *hi;
    std::vector<double> sorted = scales;
    std::sort(sorted.begin(), sorted.end());
    const std::size_t n = sorted.size();
    r.medianScale = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
    if (scales.size() >= 2) r.drift = *hi / *lo;
  }
  return r;
}

}  // namespace interpslam
