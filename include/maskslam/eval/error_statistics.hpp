#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "maskslam/error.hpp"

namespace maskslam {

/// Summary of a set of non-negative errors, in the errors' own unit.
struct ErrorStatistics {
  double rmse = 0.0;
  double mean = 0.0;
  /// The middle value; for an even count, the mean of the two middle values.
  double median = 0.0;
  double max = 0.0;
  std::size_t n = 0;
};

/// RMSE, mean, median and max of `errors`. Throws InputError when `errors` is empty or holds a
/// non-finite value; `what` names the metric in the message.
inline ErrorStatistics summarize_errors(std::vector<double> errors, const std::string& what) {
  if (errors.empty()) throw InputError(what + ": no errors to summarise");
  ErrorStatistics statistics;
  statistics.n = errors.size();
  double sum = 0.0;
  double sum_sq = 0.0;
  for (const double e : errors) {
    if (!std::isfinite(e)) throw InputError(what + ": an error value is not finite");
    sum += e;
    sum_sq += e * e;
    statistics.max = std::max(statistics.max, e);
  }
  const double count = static_cast<double>(errors.size());
  statistics.mean = sum / count;
  statistics.rmse = std::sqrt(sum_sq / count);
  const std::size_t middle = errors.size() / 2;
  std::nth_element(errors.begin(), errors.begin() + static_cast<std::ptrdiff_t>(middle), errors.end());
  statistics.median = errors[middle];
  if (errors.size() % 2 == 0) {
    const double lower = *std::max_element(errors.begin(), errors.begin() + static_cast<std::ptrdiff_t>(middle));
    statistics.median = 0.5 * (statistics.median + lower);
  }
  return statistics;
}

}  // namespace maskslam
