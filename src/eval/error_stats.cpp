#include "eval/error_stats.hpp"

#include <algorithm>
#include <cmath>

namespace interpslam {

ErrorStats computeErrorStats(const std::vector<double>& values) {
  ErrorStats s;
  s.count = values.size();
  if (values.empty()) return s;
  const double n = static_cast<double>(values.size());
  double sum = 0.0, sumSq = 0.0;
  for (double v : values) {
    sum += v;
    sumSq += v * v;
  }
  s.mean = sum / n;
  s.rmse = std::sqrt(sumSq / n);
  double var = 0.0;
  for (double v : values) var += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(var / n);
  std::vector<double> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  s.min = sorted.front();
  s.max = sorted.back();
  const std::size_t mid = sorted.size() / 2;
  s.median = sorted.size() % 2 ? sorted[mid] : 0.5 * (sorted[mid - 1] + sorted[mid]);
  return s;
}

ErrorStats scaled(const ErrorStats& s, double factor) {
  ErrorStats r = s;
  r.rmse *= factor;
  r.mean *= factor;
  r.median *= factor;
  r.std *= factor;
  r.min *= factor;
  r.max *= factor;
  return r;
}

}  // namespace interpslam
