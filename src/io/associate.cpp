#include "io/associate.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>

namespace interpslam {

std::vector<std::pair<std::size_t, std::size_t>> associateTimestamps(const std::vector<double>& first,
                                                                     const std::vector<double>& second,
                                                                     double maxDiff, double offset) {
  // Second sequence (shifted by offset) sorted, so that the candidates of each first timestamp are a
  // contiguous window found by binary search.
  std::vector<std::size_t> order(second.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::vector<double> shifted(second.size());
  for (std::size_t j = 0; j < second.size(); ++j) shifted[j] = second[j] + offset;
  std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return shifted[x] < shifted[y]; });
  std::vector<double> sortedB(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) sortedB[k] = shifted[order[k]];

  struct Candidate {
    double diff;
    double a;
    double b;
    std::size_t i;
    std::size_t j;
  };
  std::vector<Candidate> cands;
  for (std::size_t i = 0; i < first.size(); ++i) {
    const double a = first[i];
    auto it = std::lower_bound(sortedB.begin(), sortedB.end(), a - maxDiff);
    for (; it != sortedB.end() && *it <= a + maxDiff; ++it) {
      const std::size_t j = order[static_cast<std::size_t>(it - sortedB.begin())];
      const double diff = std::abs(a - (second[j] + offset));  // exactly as associate.py
      if (diff < maxDiff) cands.push_back({diff, a, second[j], i, j});
    }
  }
  std::sort(cands.begin(), cands.end(), [](const Candidate& x, const Candidate& y) {
    return std::tie(x.diff, x.a, x.b, x.i, x.j) < std::tie(y.diff, y.a, y.b, y.i, y.j);
  });

  std::vector<char> usedA(first.size(), 0), usedB(second.size(), 0);
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (const auto& c : cands) {
    if (usedA[c.i] || usedB[c.j]) continue;
    usedA[c.i] = usedB[c.j] = 1;
    out.emplace_back(c.i, c.j);
  }
  std::sort(out.begin(), out.end(), [&](const auto& x, const auto& y) {
    return std::tie(first[x.first], second[x.second]) < std::tie(first[y.first], second[y.second]);
  });
  return out;
}

}  // namespace interpslam
