#pragma once
// Summary statistics of a list of errors, as evo / numpy compute them (std is the population
// standard deviation, the median of an even count is the mean of the two middle values).
#include <cstddef>
#include <vector>

namespace interpslam {

struct ErrorStats {
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;
  double std = 0.0;
  double min = 0.0;
  double max = 0.0;
  std::size_t count = 0;
};

// All zeros with count 0 for an empty list.
ErrorStats computeErrorStats(const std::vector<double>& values);
// The same statistics with every value multiplied by factor >= 0 (e.g. radians to degrees).
ErrorStats scaled(const ErrorStats& s, double factor);

}  // namespace interpslam
