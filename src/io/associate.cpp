#include "io/associate.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

namespace interpslam {

std::vector<std::pair<std::size_t, std::size_t>> associateTimestamps(const std::vector<double>& a,
                                                                     const std::vector<double>& b,
                                                                     double maxDiff) {
  // candidates within the window, found with a sliding lower bound over the sorted b
  std::vector<std::tuple<double, std::size_t, std::size_t>> cand;
  std::size_t lo = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    while (lo < b.size() && b[lo] <= a[i] - maxDiff) ++lo;
    for (std::size_t j = lo; j < b.size() && b[j] < a[i] + maxDiff; ++j) {
      double d = std::abs(a[i] - b[j]);
      if (d < maxDiff) cand.emplace_back(d, i, j);
    }
  }
  std::stable_sort(cand.begin(), cand.end(),
                   [](const auto& x, const auto& y) { return std::get<0>(x) < std::get<0>(y); });
  std::vector<char> usedA(a.size(), 0), usedB(b.size(), 0);
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (const auto& [d, i, j] : cand) {
    if (usedA[i] || usedB[j]) continue;
    usedA[i] = usedB[j] = 1;
    out.emplace_back(i, j);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace interpslam
