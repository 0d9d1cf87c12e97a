#pragma once
// Timestamp association as TUM's associate.py does it: every pair (i, j) with |a_i - b_j| < maxDiff
// is a candidate; candidates are taken greedily by smallest difference, each index at most once.
// The result is sorted by i. Inputs must be sorted ascending.
#include <cstddef>
#include <utility>
#include <vector>

namespace interpslam {

std::vector<std::pair<std::size_t, std::size_t>> associateTimestamps(const std::vector<double>& a,
                                                                     const std::vector<double>& b,
                                                                     double maxDiff);

}  // namespace interpslam
