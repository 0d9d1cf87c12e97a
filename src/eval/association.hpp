#pragma once
// Timestamp association of two trajectories, with the semantics of TUM RGB-D's associate.py:
// every pair with |a - (b + offset)| < maxDiff is a candidate; candidates are taken greedily in
// order of increasing difference (ties: by a, then b), each timestamp used at most once; the
// result is sorted by the first timestamp.
#include <cstddef>
#include <vector>

#include "io/trajectory.hpp"

namespace interpslam {

struct Association {
  std::size_t first = 0;   // index into the first sequence
  std::size_t second = 0;  // index into the second sequence
};

// Timestamps need not be sorted. Cost O((n + m) log(n + m) + k log k), k = candidate pairs.
// Throws Error when maxDiff is not a positive finite number.
std::vector<Association> matchTimestamps(const std::vector<double>& first, const std::vector<double>& second,
                                             double maxDiff = 0.02, double offset = 0.0);
std::vector<Association> associate(const Trajectory& first, const Trajectory& second, double maxDiff = 0.02,
                                   double offset = 0.0);

}  // namespace interpslam
