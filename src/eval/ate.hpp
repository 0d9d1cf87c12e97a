#pragma once
// Absolute trajectory error: align the estimate to the ground truth on associated positions
// (Umeyama: SE3, Sim3 or none), then statistics of the translational errors |p_gt - S p_est|, and
// of the rotational ones (the angle of R_gt^T R R_est, evo's APE "angle_deg"): for a camera that
// turns on the spot the position error hardly sees a wrong orientation.
#include <string>
#include <vector>

#include "eval/association.hpp"
#include "eval/error_stats.hpp"
#include "geometry/umeyama.hpp"
#include "io/trajectory.hpp"

namespace interpslam {

enum class AlignMode { Se3, Sim3, None };
AlignMode parseAlignMode(const std::string& name);  // "se3" | "sim3" | "none"; throws Error
const char* alignModeName(AlignMode mode);

struct AteResult {
  AlignMode mode = AlignMode::Se3;
  Similarity alignment;  // maps estimate to ground truth; identity for none
  double scale = 1.0;    // alignment.scale (1 for se3 / none)
  ErrorStats stats;      // over the pairs; stats.count == number of pairs
  std::vector<Association> matches;  // first: ground-truth index, second: estimate index
  std::vector<double> timestamps;    // ground-truth timestamp of each pair
  std::vector<double> errors;        // translational error of each pair (m)
  ErrorStats rotationDeg;            // rotational error statistics (degrees)
  std::vector<double> rotationErrorsDeg;
  Trajectory alignedEstimate;        // the whole estimate with the alignment applied
};

// Applies x -> s R x + t to every pose: R_wc' = R R_wc, t' = s R t + t.
Trajectory applySimilarity(const Similarity& S, const Trajectory& traj);

// With given matches (gt index, est index). Throws Error when there are none.
AteResult computeAte(const Trajectory& gt, const Trajectory& est, const std::vector<Association>& matches,
                     AlignMode mode);
// Associates first (associate.py semantics, max time difference maxDiff seconds).
AteResult computeAte(const Trajectory& gt, const Trajectory& est, AlignMode mode, double maxDiff = 0.02);

}  // namespace interpslam
