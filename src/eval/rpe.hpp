#pragma once
// Relative pose error over pose pairs (i, j) a fixed delta apart (evo_rpe; TUM evaluate_rpe.py
// with --fixed_delta): E = (G_i^-1 G_j)^-1 (E_i^-1 E_j); translational error |t(E)| (m),
// rotational error angle(R(E)).
#include <string>
#include <vector>

#include "eval/association.hpp"
#include "eval/error_stats.hpp"
#include "io/trajectory.hpp"

namespace interpslam {

enum class DeltaUnit { Frames, Seconds };
DeltaUnit parseDeltaUnit(const std::string& name);  // "frames" | "seconds"; throws Error
const char* deltaUnitName(DeltaUnit unit);

struct RpeOptions {
  double delta = 1.0;
  DeltaUnit unit = DeltaUnit::Frames;
};

struct RpeResult {
  RpeOptions options;
  ErrorStats translation;      // m
  ErrorStats rotationRad;      // rad
  ErrorStats rotationDeg;      // the same in degrees
  std::vector<double> timestamps;          // ground-truth timestamp of the first pose of each pair
  std::vector<double> translationErrors;   // m
  std::vector<double> rotationErrors;      // rad
};

// Works on the associated poses (matches from associate(): gt index, est index), in the order of
// the matches. Frames: j = i + delta (delta a positive whole number). Seconds: j is the matched
// pose whose timestamp is closest to t_i + delta, j > i, and pairs whose target time lies beyond
// the last pose by more than half the median frame interval are dropped. Throws Error for a bad
// delta or when no pair fits.
RpeResult computeRpe(const Trajectory& gt, const Trajectory& est, const std::vector<Association>& matches,
                     const RpeOptions& options = {});

}  // namespace interpslam
