#pragma once

// A small generic RANSAC loop. The estimator supplies the data count, the minimal sample size, a solver
// that turns a sample into zero or more models, and a score (higher is better) that also marks inliers;
// scoring is left to the estimator so that ORB-SLAM's chi-square scores and MSAC truncated costs both fit.
// The iteration count adapts to the best inlier ratio w found so far: log(1 - confidence) / log(1 - w^s).
// Samples come from a std::mt19937 seeded by the options, so a run is repeatable bit for bit.

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace maskslam {

/// RANSAC stopping rule and seed.
struct RansacOptions {
  int max_iterations = 1000;
  int min_iterations = 0;
  /// Probability that at least one all-inlier sample was drawn when the adaptive rule stops the loop.
  double confidence = 0.999;
  std::uint32_t seed = 0;
};

/// The best model of a RANSAC run; success is false when no sample gave a model with an inlier.
template <class Model>
struct RansacResult {
  bool success = false;
  Model model{};
  /// One flag per datum, 1 = inlier of `model`.
  std::vector<char> inliers;
  int num_inliers = 0;
  double score = 0.0;
  int iterations = 0;
};

/// What ransac() needs from a problem. minimal_solve appends the models of a sample (none when the sample is
/// degenerate); score returns a quality (higher is better) and fills inliers with one 0/1 flag per datum.
template <class E>
concept RansacEstimator = requires(const E& estimator, const std::vector<int>& sample,
                                   std::vector<typename E::Model>& models, const typename E::Model& model,
                                   std::vector<char>& inliers) {
  typename E::Model;
  { estimator.sample_size() } -> std::convertible_to<int>;
  { estimator.num_data() } -> std::convertible_to<int>;
  estimator.minimal_solve(sample, models);
  { estimator.score(model, inliers) } -> std::convertible_to<double>;
};

/// Iterations needed to draw an all-inlier sample of `sample_size` with `confidence`, given inlier ratio w.
inline int ransac_required_iterations(double inlier_ratio, int sample_size, double confidence, int max_iterations) {
  if (inlier_ratio >= 1.0) return 0;
  const double all_inlier = std::pow(inlier_ratio, sample_size);
  if (all_inlier <= 0.0) return max_iterations;
  const double needed = std::log1p(-confidence) / std::log1p(-all_inlier);
  if (!(needed < max_iterations)) return max_iterations;
  return static_cast<int>(std::ceil(needed));
}

/// Runs RANSAC; fails (success = false) when there are fewer data than the sample size.
template <RansacEstimator E>
RansacResult<typename E::Model> ransac(const E& estimator, const RansacOptions& options) {
  using Model = typename E::Model;
  RansacResult<Model> best;
  const int n = estimator.num_data();
  const int s = estimator.sample_size();
  if (s <= 0 || n < s) {
    best.inliers.assign(static_cast<std::size_t>(std::max(n, 0)), 0);
    return best;
  }

  std::mt19937 rng(options.seed);
  std::uniform_int_distribution<int> pick(0, n - 1);
  std::vector<int> sample(static_cast<std::size_t>(s));
  std::vector<Model> models;
  std::vector<char> inliers;
  best.score = -std::numeric_limits<double>::infinity();
  int required = options.max_iterations;

  int iteration = 0;
  for (; iteration < std::max(required, options.min_iterations) && iteration < options.max_iterations; ++iteration) {
    for (int k = 0; k < s; ++k) {
      int index;
      do {
        index = pick(rng);
      } while (std::find(sample.begin(), sample.begin() + k, index) != sample.begin() + k);
      sample[static_cast<std::size_t>(k)] = index;
    }
    models.clear();
    estimator.minimal_solve(sample, models);
    for (const Model& model : models) {
      const double score = estimator.score(model, inliers);
      if (!(score > best.score)) continue;
      const int count = static_cast<int>(std::count(inliers.begin(), inliers.end(), char(1)));
      if (count == 0) continue;
      best.success = true;
      best.model = model;
      best.inliers = inliers;
      best.num_inliers = count;
      best.score = score;
      required = ransac_required_iterations(double(count) / n, s, options.confidence, options.max_iterations);
    }
  }
  best.iterations = iteration;
  if (!best.success) {
    best.score = 0.0;
    best.inliers.assign(static_cast<std::size_t>(n), 0);
  }
  return best;
}

}  // namespace maskslam
