#pragma once

// Wilcoxon signed-rank test for paired samples, two-sided, as the endoscope seed uses it to compare two
// segmenters' per-image IoU. Conventions (those of scipy.stats.wilcoxon with zero_method="wilcox" and of
// R's wilcox.test):
// - zero differences are dropped before ranking (Wilcoxon's original method), so n counts the non-zero
//   differences only;
// - |d| are ranked with tied values sharing their mean rank; W+ and W- sum the ranks of the positive and
//   negative differences, W+ + W- = n (n + 1) / 2, and the statistic is T = min(W+, W-);
// - exact p = min(1, 2 P(W+ <= T)) from the permutation distribution of the signs, computed by counting
//   sign patterns (a subset-sum recurrence over the doubled ranks, which are integers even with ties);
// - normal p = 2 (1 - Phi(|z|)), z = (T - mu + 1/2) / sigma with mu = n (n + 1) / 4 and
//   sigma^2 = n (n + 1) (2 n + 1) / 24 - sum over tie groups (t^3 - t) / 48; the 1/2 is the continuity
//   correction (0 when T = mu).
// WilcoxonMethod::kAuto is exact when n <= kWilcoxonExactMaxN and no |d| are tied, normal otherwise.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include "maskslam/error.hpp"

namespace maskslam {

/// Largest n (non-zero differences) for which WilcoxonMethod::kAuto uses the exact distribution.
inline constexpr std::size_t kWilcoxonExactMaxN = 25;
/// Largest n for which the exact distribution may be requested at all (2^n sign patterns in a double).
inline constexpr std::size_t kWilcoxonExactLimit = 200;

/// How wilcoxon_signed_rank computes the p-value.
enum class WilcoxonMethod { kAuto, kExact, kNormal };

/// Outcome of a two-sided Wilcoxon signed-rank test.
struct WilcoxonResult {
  double w_plus = 0.0;     ///< rank sum of the positive differences
  double w_minus = 0.0;    ///< rank sum of the negative differences
  double statistic = 0.0;  ///< min(W+, W-)
  double z = 0.0;          ///< normal-approximation z (continuity and tie corrected), <= 0; 0 when n = 0
  double p_value = 1.0;    ///< two-sided; 1 when n = 0
  std::size_t n = 0;       ///< non-zero differences used
  std::size_t zeros = 0;   ///< zero differences dropped
  bool exact = false;      ///< whether p_value comes from the exact distribution
};

/// Two-sided signed-rank test of the differences x_i - y_i. Throws InputError when a value is not finite,
/// or when kExact is asked for more than kWilcoxonExactLimit non-zero differences.
inline WilcoxonResult wilcoxon_signed_rank(const std::vector<double>& differences,
                                           WilcoxonMethod method = WilcoxonMethod::kAuto) {
  WilcoxonResult result;
  std::vector<double> nonzero;
  for (std::size_t i = 0; i < differences.size(); ++i) {
    if (!std::isfinite(differences[i])) {
      std::ostringstream message;
      message << "wilcoxon_signed_rank: difference #" << i << " is " << differences[i];
      throw InputError(message.str());
    }
    if (differences[i] == 0.0) {
      ++result.zeros;
    } else {
      nonzero.push_back(differences[i]);
    }
  }
  const std::size_t n = nonzero.size();
  result.n = n;
  if (n == 0) return result;
  if (method == WilcoxonMethod::kExact && n > kWilcoxonExactLimit) {
    throw InputError("wilcoxon_signed_rank: the exact distribution is limited to " +
                     std::to_string(kWilcoxonExactLimit) + " non-zero differences, got " + std::to_string(n));
  }

  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return std::abs(nonzero[a]) < std::abs(nonzero[b]); });
  // Doubled ranks: a tie group spanning 1-based ranks a..b shares rank (a + b) / 2, so 2 * rank = a + b.
  std::vector<std::size_t> doubled_rank(n);
  double tie_sum = 0.0;
  bool tied = false;
  for (std::size_t begin = 0; begin < n;) {
    std::size_t end = begin + 1;
    while (end < n && std::abs(nonzero[order[end]]) == std::abs(nonzero[order[begin]])) ++end;
    const std::size_t group = end - begin;
    for (std::size_t k = begin; k < end; ++k) doubled_rank[order[k]] = (begin + 1) + end;
    if (group > 1) {
      tied = true;
      const double t = static_cast<double>(group);
      tie_sum += t * t * t - t;
    }
    begin = end;
  }
  std::size_t doubled_w_plus = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (nonzero[i] > 0.0) doubled_w_plus += doubled_rank[i];
  }
  const std::size_t doubled_total = n * (n + 1);
  const std::size_t doubled_statistic = std::min(doubled_w_plus, doubled_total - doubled_w_plus);
  result.w_plus = 0.5 * static_cast<double>(doubled_w_plus);
  result.w_minus = 0.5 * static_cast<double>(doubled_total - doubled_w_plus);
  result.statistic = 0.5 * static_cast<double>(doubled_statistic);

  const double count = static_cast<double>(n);
  const double mean = count * (count + 1.0) / 4.0;
  const double variance = count * (count + 1.0) * (2.0 * count + 1.0) / 24.0 - tie_sum / 48.0;
  const double correction = result.statistic < mean ? 0.5 : 0.0;
  result.z = (result.statistic - mean + correction) / std::sqrt(variance);

  result.exact =
      method == WilcoxonMethod::kExact || (method == WilcoxonMethod::kAuto && n <= kWilcoxonExactMaxN && !tied);
  if (!result.exact) {
    result.p_value = std::min(1.0, std::erfc(std::abs(result.z) / std::sqrt(2.0)));
    return result;
  }
  // ways[s] = number of sign patterns whose positive doubled ranks sum to s.
  std::vector<double> ways(doubled_total + 1, 0.0);
  ways[0] = 1.0;
  std::size_t reachable = 0;
  for (const std::size_t weight : doubled_rank) {
    reachable += weight;
    for (std::size_t s = reachable; s >= weight; --s) ways[s] += ways[s - weight];
  }
  const double at_or_below =
      std::accumulate(ways.begin(), ways.begin() + static_cast<std::ptrdiff_t>(doubled_statistic) + 1, 0.0);
  result.p_value = std::min(1.0, 2.0 * at_or_below / std::ldexp(1.0, static_cast<int>(n)));
  return result;
}

/// Two-sided signed-rank test of paired samples x and y (tests whether x - y is centred on zero). Throws
/// InputError when the sizes differ, and otherwise as the differences overload does.
inline WilcoxonResult wilcoxon_signed_rank(const std::vector<double>& x, const std::vector<double>& y,
                                           WilcoxonMethod method = WilcoxonMethod::kAuto) {
  if (x.size() != y.size()) {
    throw InputError("wilcoxon_signed_rank: " + std::to_string(x.size()) + " values in x but " +
                     std::to_string(y.size()) + " in y; the samples must be paired");
  }
  std::vector<double> differences(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) differences[i] = x[i] - y[i];
  return wilcoxon_signed_rank(differences, method);
}

}  // namespace maskslam
