#include <catch2/catch.hpp>
#include <random>

#include "maskslam/error.hpp"
#include "maskslam/eval/jerk.hpp"

using maskslam::JerkStencil;
using maskslam::Trajectory;

namespace {

template <class Position>
Trajectory sampled(const std::vector<double>& times, Position position) {
  Trajectory trajectory;
  for (const double t : times) trajectory.push_back({t, maskslam::SE3d(Eigen::Quaterniond::Identity(), position(t))});
  return trajectory;
}

}  // namespace

TEST_CASE("jerk of a cubic is exactly 6a", "[eval][jerk]") {
  const Eigen::Vector3d a(0.5, -2.0, 1.0);
  std::vector<double> times;
  for (int k = 0; k < 12; ++k) times.push_back(1.0 + 0.25 * k);
  const auto cubic = [&](double t) -> Eigen::Vector3d { return a * t * t * t + Eigen::Vector3d(1, 2, 3) * t; };
  for (const JerkStencil stencil : {JerkStencil::kEquation23, JerkStencil::kInterpolating}) {
    const auto jerk = maskslam::compute_jerk(sampled(times, cubic), stencil);
    REQUIRE(jerk.jerk.size() == 8);
    CHECK(jerk.timestamps.front() == 1.5);
    CHECK(jerk.timestamps.back() == 3.25);
    for (const auto& j : jerk.jerk) CHECK((j - 6.0 * a).norm() < 1e-9);
    CHECK(jerk.mean_norm == Approx(6.0 * a.norm()).epsilon(1e-10));
  }
}

TEST_CASE("jerk: on uneven keyframe spacing the interpolating stencil stays exact", "[eval][jerk]") {
  const std::vector<double> times{0.0, 0.3, 0.45, 1.1, 1.2, 2.0, 2.05, 3.0};
  // r = b t^4 has jerk 24 b t; the quartic through five samples is r itself.
  const Eigen::Vector3d b(1.0, 0.0, -0.5);
  const auto quartic = [&](double t) -> Eigen::Vector3d { return b * t * t * t * t; };
  const auto exact = maskslam::compute_jerk(sampled(times, quartic), JerkStencil::kInterpolating);
  REQUIRE(exact.jerk.size() == 4);
  for (std::size_t k = 0; k < exact.jerk.size(); ++k) {
    CHECK((exact.jerk[k] - 24.0 * b * exact.timestamps[k]).norm() < 1e-8);
  }
  // Eq. 23 with the window's mean spacing is only an approximation there: keyframe 3 (t = 1.1) has
  // neighbours 0.3, 0.45 | 1.2, 2.0, h = (2.0 - 0.3) / 4 = 0.425, which gives a value far from 24 b t.
  const auto approximate = maskslam::compute_jerk(sampled(times, quartic), JerkStencil::kEquation23);
  const double h = 0.425;
  const Eigen::Vector3d by_hand =
      (-0.5 * quartic(0.3) + quartic(0.45) - quartic(1.2) + 0.5 * quartic(2.0)) / (h * h * h);
  CHECK((approximate.jerk[1] - by_hand).norm() < 1e-9);
  CHECK((approximate.jerk[1] - 24.0 * b * 1.1).norm() > 1.0);
}

TEST_CASE("jerk: both stencils agree on uniform spacing for any data", "[eval][jerk]") {
  std::mt19937 rng(5);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<double> times;
  for (int k = 0; k < 20; ++k) times.push_back(3.0 + 0.1 * k);
  const auto random_walk = [&](double) -> Eigen::Vector3d {
    return Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
  };
  const Trajectory trajectory = sampled(times, random_walk);
  const auto paper = maskslam::compute_jerk(trajectory, JerkStencil::kEquation23);
  const auto interpolating = maskslam::compute_jerk(trajectory, JerkStencil::kInterpolating);
  for (std::size_t k = 0; k < paper.jerk.size(); ++k) {
    CHECK((paper.jerk[k] - interpolating.jerk[k]).norm() < 1e-7 * paper.jerk[k].norm());
  }
  CHECK(paper.mean_norm == Approx(interpolating.mean_norm).epsilon(1e-9));
}

TEST_CASE("jerk rejects short or unordered trajectories", "[eval][jerk]") {
  const auto still = [](double) -> Eigen::Vector3d { return Eigen::Vector3d::Zero(); };
  CHECK_THROWS_AS(maskslam::compute_jerk(sampled({0, 1, 2, 3}, still)), maskslam::InputError);
  CHECK_THROWS_WITH(maskslam::compute_jerk(sampled({0, 1, 2, 2, 3}, still)), Catch::Contains("keyframe #3"));
  CHECK_THROWS_AS(maskslam::compute_jerk(sampled({0, 1, 2, 3, 2.5}, still)), maskslam::InputError);
  CHECK(maskslam::compute_jerk(sampled({0, 1, 2, 3, 4}, still)).mean_norm == 0.0);
}
