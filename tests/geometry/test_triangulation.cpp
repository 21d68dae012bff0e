#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "../support/poses.hpp"
#include "maskslam/geometry/triangulation.hpp"

using maskslam::SE3d;
using maskslam::TriangulationView;
using maskslam::test_support::pose;

namespace {

Eigen::Vector2d observe(const SE3d& T_camera_world, const Eigen::Vector3d& p_world) {
  return (T_camera_world * p_world).hnormalized();
}

}  // namespace

TEST_CASE("Two-view DLT recovers the point exactly without noise", "[triangulation]") {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> xy(-2.0, 2.0), z(2.0, 8.0);
  const SE3d T1 = pose(0.02, -0.05, 0.01, 0.1, 0.0, 0.0);
  const SE3d T2 = pose(-0.03, 0.08, 0.02, -0.4, 0.05, 0.1);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p(xy(rng), xy(rng), z(rng));
    const auto from_points = maskslam::triangulate(T1, observe(T1, p).homogeneous(), T2, observe(T2, p).homogeneous());
    REQUIRE(from_points);
    REQUIRE((*from_points - p).norm() < 1e-9);
    // Bearings of any length give the same point.
    const Eigen::Vector3d b1 = (T1 * p).normalized() * 3.0, b2 = (T2 * p).normalized();
    const auto from_bearings = maskslam::triangulate(T1, b1, T2, b2);
    REQUIRE(from_bearings);
    REQUIRE((*from_bearings - p).norm() < 1e-9);
  }
}

TEST_CASE("Multi-view DLT is exact without noise and averages noise", "[triangulation]") {
  std::mt19937 rng(2);
  std::normal_distribution<double> noise(0.0, 1.0 / 500.0);
  const Eigen::Vector3d p(0.5, -0.3, 5.0);
  std::vector<TriangulationView> exact, noisy;
  for (int k = 0; k < 10; ++k) {
    const SE3d T = pose(0.01 * k, -0.02 * k, 0.0, -0.2 * k, 0.05 * k, 0.0);
    exact.push_back({T, observe(T, p).homogeneous()});
    const Eigen::Vector2d x = observe(T, p) + Eigen::Vector2d(noise(rng), noise(rng));
    noisy.push_back({T, x.homogeneous()});
  }
  const auto p_exact = maskslam::triangulate(exact);
  REQUIRE(p_exact);
  REQUIRE((*p_exact - p).norm() < 1e-9);
  const auto p_noisy = maskslam::triangulate(noisy);
  REQUIRE(p_noisy);
  // Baseline 1.8 m at 5 m with 1 px noise at f = 500: a few centimetres.
  REQUIRE((*p_noisy - p).norm() < 0.1);
}

TEST_CASE("Triangulation refuses parallel rays, zero rays and single views", "[triangulation]") {
  const SE3d T1 = SE3d::identity();
  const SE3d T2 = pose(0, 0, 0, -1.0, 0, 0);
  const Eigen::Vector3d ray(0.1, 0.2, 1.0);
  REQUIRE_FALSE(maskslam::triangulate(T1, ray, T2, ray));  // parallel: the point is at infinity
  REQUIRE_FALSE(maskslam::triangulate(T1, Eigen::Vector3d::Zero(), T2, ray));
  const Eigen::Vector3d nan_ray(std::nan(""), 0, 1);
  REQUIRE_FALSE(maskslam::triangulate(T1, nan_ray, T2, ray));
  const TriangulationView one[1] = {{T1, ray}};
  REQUIRE_FALSE(maskslam::triangulate(one));
  // Same centre, different rays: the only common point is the centre itself, which no check accepts.
  const maskslam::TriangulationChecks checks;
  REQUIRE_FALSE(maskslam::triangulate_checked(T1, Eigen::Vector2d(0.1, 0.2), T1, Eigen::Vector2d(0.2, 0.2), checks));
}

TEST_CASE("Parallax, depth and reprojection helpers match hand-computed values", "[triangulation]") {
  const SE3d T1 = SE3d::identity();
  const SE3d T2 = pose(0, 0, 0, -2.0, 0, 0);  // camera 2 centre at x = 2
  const Eigen::Vector3d p(1.0, 0.0, 1.0);     // 45 degrees from each centre: 90 degrees of parallax
  REQUIRE(maskslam::parallax_cosine(p, T1, T2) == Approx(0.0).margin(1e-15));
  REQUIRE(maskslam::depth_in(T2, p) == Approx(1.0));
  REQUIRE(maskslam::reprojection_error_sq(T2, p, Eigen::Vector2d(-1.0, 0.0)) == Approx(0.0).margin(1e-15));
  REQUIRE(maskslam::reprojection_error_sq(T2, p, Eigen::Vector2d(-1.0, 0.3)) == Approx(0.09));
  REQUIRE(std::isinf(maskslam::reprojection_error_sq(T2, Eigen::Vector3d(1.0, 0.0, -1.0), Eigen::Vector2d::Zero())));
}

TEST_CASE("triangulate_checked applies cheirality, reprojection and parallax limits", "[triangulation]") {
  const SE3d T1 = SE3d::identity();
  const SE3d T2 = pose(0, 0, 0, -0.5, 0, 0);
  const Eigen::Vector3d p(0.2, 0.1, 4.0);
  maskslam::TriangulationChecks checks;
  checks.max_reprojection_error_sq = std::pow(2.0 / 500.0, 2);
  const auto good = maskslam::triangulate_checked(T1, observe(T1, p), T2, observe(T2, p), checks);
  REQUIRE(good);
  REQUIRE((*good - p).norm() < 1e-9);
  // A point behind both cameras projects to the same normalized points as its mirror image.
  const Eigen::Vector3d behind(-0.2, -0.1, -4.0);
  REQUIRE_FALSE(maskslam::triangulate_checked(T1, observe(T1, behind), T2, observe(T2, behind), checks));
  // Far away: 0.5 m baseline at 30 km is below the 0.36 degree limit.
  const Eigen::Vector3d far(0.2, 0.1, 3.0e4);
  REQUIRE_FALSE(maskslam::triangulate_checked(T1, observe(T1, far), T2, observe(T2, far), checks));
  // An inconsistent match: rays that nearly meet but reproject 10 px away.
  const Eigen::Vector2d off = observe(T2, p) + Eigen::Vector2d(0.0, 10.0 / 500.0);
  REQUIRE_FALSE(maskslam::triangulate_checked(T1, observe(T1, p), T2, off, checks));
}
