#pragma once
// Timestamp association as TUM's associate.py does it: every pair (i, j) with |a_i - (b_j + offset)|
// < maxDiff is a candidate; candidates are taken greedily in order of increasing difference (ties: by
// a, then b), each index used at most once; the result is sorted by the first timestamp. Inputs need
// not be sorted. Cost O((n + m) log(n + m) + k log k) for k candidate pairs. The one implementation:
// the dataset readers (rgb/depth) and the evaluation (eval/association.hpp) both use it.
#include <cstddef>
#include <utility>
#include <vector>

namespace interpslam {

std::vector<std::pair<std::size_t, std::size_t>> associateTimestamps(const std::vector<double>& a,
                                                                     const std::vector<double>& b,
                                                                     double maxDiff, double offset = 0.0);

}  // namespace interpslam
