#include "eval/association.hpp"

#include <cmath>

#include "io/associate.hpp"
#include "util/error.hpp"

namespace interpslam {

std::vector<Association> matchTimestamps(const std::vector<double>& first, const std::vector<double>& second,
                                             double maxDiff, double offset) {
  if (!(maxDiff > 0.0) || !std::isfinite(maxDiff))
    throw Error("association: max-diff must be a positive number, got " + std::to_string(maxDiff));
  if (!std::isfinite(offset)) throw Error("association: offset must be finite");

  std::vector<Association> out;
  for (auto [i, j] : associateTimestamps(first, second, maxDiff, offset)) out.push_back({i, j});
  return out;
}

std::vector<Association> associate(const Trajectory& first, const Trajectory& second, double maxDiff,
                                   double offset) {
  std::vector<double> a(first.size()), b(second.size());
  for (std::size_t i = 0; i < first.size(); ++i) a[i] = first[i].timestamp;
  for (std::size_t j = 0; j < second.size(); ++j) b[j] = second[j].timestamp;
  return matchTimestamps(a, b, maxDiff, offset);
}

}  // namespace interpslam
