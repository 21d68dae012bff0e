#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "maskslam/error.hpp"
#include "maskslam/eval/wilcoxon.hpp"

using maskslam::wilcoxon_signed_rank;
using maskslam::WilcoxonMethod;

namespace {

// P(W+ <= w) for untied ranks 1..n by listing all 2^n sign patterns, independent of the recurrence.
double brute_force_cdf(int n, double w) {
  std::size_t at_or_below = 0;
  for (std::uint32_t pattern = 0; pattern < (1u << n); ++pattern) {
    int sum = 0;
    for (int rank = 1; rank <= n; ++rank) {
      if (pattern & (1u << (rank - 1))) sum += rank;
    }
    if (sum <= w) ++at_or_below;
  }
  return double(at_or_below) / double(1u << n);
}

}  // namespace

TEST_CASE("Wilcoxon exact test on Darwin's Zea mays differences", "[eval][wilcoxon]") {
  // Fisher's example as in the scipy.stats.wilcoxon documentation: statistic 24, p = 0.041259765625
  // (= 1352 / 32768) from the exact distribution.
  const std::vector<double> d{6, 8, 14, 16, 23, 24, 28, 29, 41, -48, 49, 56, 60, -67, 75};
  const auto result = wilcoxon_signed_rank(d);
  CHECK(result.exact);
  CHECK(result.n == 15);
  CHECK(result.w_minus == 24.0);
  CHECK(result.w_plus == 96.0);
  CHECK(result.statistic == 24.0);
  CHECK(result.p_value == Approx(0.041259765625).epsilon(1e-12));
  CHECK(result.p_value == Approx(2 * brute_force_cdf(15, 24)).epsilon(1e-12));
}

TEST_CASE("Wilcoxon exact test on R's wilcox.test paired example", "[eval][wilcoxon]") {
  // R: wilcox.test(x, y, paired = TRUE, alternative = "greater") gives V = 40, p = 0.01953 (= 10 / 512);
  // the two-sided p-value is twice that.
  const std::vector<double> x{1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30};
  const std::vector<double> y{0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29};
  const auto result = wilcoxon_signed_rank(x, y);
  CHECK(result.exact);
  CHECK(result.w_plus == 40.0);
  CHECK(result.statistic == 5.0);
  CHECK(result.p_value == Approx(20.0 / 512.0).epsilon(1e-12));
  // All five positive: the most extreme of 2^5 patterns, on either side.
  CHECK(wilcoxon_signed_rank({1, 2, 3, 4, 5}).p_value == Approx(2.0 / 32.0));
}

TEST_CASE("Wilcoxon normal approximation with zeros, ties and continuity correction", "[eval][wilcoxon]") {
  // Differences 1.5 -0.5 2 2 -2 3 0 4.5 4.5 4.5 -1 6: the zero is dropped, n = 11. Ranks of |d|:
  // 0.5->1, 1->2, 1.5->3, 2 2 2->5, 3->7, 4.5 4.5 4.5->9, 6->11. W- = 1 + 5 + 2 = 8, W+ = 66 - 8 = 58.
  // mu = 33; sigma^2 = 11*12*23/24 - 2*(27 - 3)/48 = 126.5 - 1 = 125.5;
  // z = (8 - 33 + 0.5) / sqrt(125.5) = -2.1869770291; p = erfc(|z| / sqrt 2) = 0.0287442009.
  const std::vector<double> d{1.5, -0.5, 2.0, 2.0, -2.0, 3.0, 0.0, 4.5, 4.5, 4.5, -1.0, 6.0};
  const auto result = wilcoxon_signed_rank(d);
  CHECK_FALSE(result.exact);  // tied, so kAuto falls back to the normal approximation
  CHECK(result.n == 11);
  CHECK(result.zeros == 1);
  CHECK(result.w_plus == 58.0);
  CHECK(result.w_minus == 8.0);
  CHECK(result.z == Approx(-2.1869770291195136).epsilon(1e-12));
  CHECK(result.p_value == Approx(0.02874420094595954).epsilon(1e-10));

  // The exact conditional distribution of the same tied ranks is close to it.
  const auto exact = wilcoxon_signed_rank(d, WilcoxonMethod::kExact);
  CHECK(exact.exact);
  CHECK(exact.p_value == Approx(result.p_value).margin(0.01));
}

TEST_CASE("Wilcoxon normal approximation approaches the exact distribution", "[eval][wilcoxon]") {
  // 30 untied differences; kAuto is normal above n = 25, and the exact count must agree closely.
  std::vector<double> d;
  for (int k = 1; k <= 30; ++k) d.push_back((k % 3 == 0 ? -1.0 : 1.0) * k);
  const auto normal = wilcoxon_signed_rank(d);
  const auto exact = wilcoxon_signed_rank(d, WilcoxonMethod::kExact);
  CHECK_FALSE(normal.exact);
  CHECK(exact.exact);
  CHECK(normal.statistic == exact.statistic);
  CHECK(normal.statistic == 165.0);  // 3 + 6 + ... + 30
  CHECK(exact.p_value == Approx(normal.p_value).margin(0.005));
  CHECK(wilcoxon_signed_rank(std::vector<double>(12, 0.0), WilcoxonMethod::kNormal).p_value == 1.0);
}

TEST_CASE("Wilcoxon edge cases and bad input", "[eval][wilcoxon]") {
  const auto none = wilcoxon_signed_rank({0.0, 0.0, 0.0});
  CHECK(none.n == 0);
  CHECK(none.zeros == 3);
  CHECK(none.p_value == 1.0);
  // A symmetric sample sits at the centre of the distribution.
  CHECK(wilcoxon_signed_rank({1, -1, 2, -2, 3, -3}, WilcoxonMethod::kExact).p_value == 1.0);
  CHECK_THROWS_AS(wilcoxon_signed_rank({1.0, 2.0}, {1.0}), maskslam::InputError);
  CHECK_THROWS_AS(wilcoxon_signed_rank({1.0, std::numeric_limits<double>::infinity()}), maskslam::InputError);
  CHECK_THROWS_AS(wilcoxon_signed_rank(std::vector<double>(300, 1.0), WilcoxonMethod::kExact), maskslam::InputError);
}
