#pragma once
// Scale drift of an estimate (monocular SLAM): the associated pairs are cut into consecutive windows
// of a fixed duration (window k covers [t0 + k S, t0 + (k + 1) S), t0 the first associated
// ground-truth timestamp); each window gets its own Sim3 alignment (Umeyama with scale, estimate
// to ground truth, on that window's positions only), whose scale has the convention of
// `--align sim3` (ground truth ~ s R estimate + t). The drift is the largest window scale over
// the smallest one: 1 when the estimate keeps one scale.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "eval/association.hpp"
#include "io/trajectory.hpp"

namespace interpslam {

// Fewer pairs than this in a window and its Sim3 is not fitted (the window is skipped).
inline constexpr std::size_t kScaleWindowMinPairs = 3;
// A window whose ground-truth positions stay within this distance (m) of their centroid has no
// motion to measure a scale on: skipped.
inline constexpr double kScaleWindowMinExtent = 1e-3;

struct ScaleWindow {
  std::size_t index = 0;  // k
  double start = 0.0;     // t0 + k S
  double end = 0.0;       // t0 + (k + 1) S
  std::size_t pairs = 0;  // pairs whose ground-truth timestamp lies in [start, end)
  bool usable = false;    // false: skipped, see reason
  std::string reason;     // why the window was skipped (empty when usable)
  double scale = 0.0;     // Sim3 scale, estimate -> ground truth (usable windows)
  double rmse = 0.0;      // ATE rmse (m) after the window's own Sim3 (usable windows)
};

struct ScaleDriftResult {
  double windowSeconds = 0.0;
  std::vector<ScaleWindow> windows;  // every window holding at least one pair, in time order
  std::size_t emptyWindows = 0;      // windows between the first and last pair without any pair
  std::size_t usableWindows = 0;
  std::optional<double> drift;     // maxScale / minScale; set when usableWindows >= 2
  std::optional<double> minScale;  // set when usableWindows >= 1
  std::optional<double> maxScale;
  std::optional<double> medianScale;
};

// matches: (ground-truth index, estimate index), e.g. from associate(); need not be sorted. Throws
// Error when windowSeconds is not a positive finite number, when it is too small for the time span
// (more than 1e15 windows) or when a match index is out of range. No matches: no windows.
ScaleDriftResult computeScaleDrift(const Trajectory& gt, const Trajectory& est,
                                   const std::vector<Association>& matches, double windowSeconds);

}  // namespace interpslam
