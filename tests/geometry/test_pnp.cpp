#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "../support/gaussian_noise.hpp"
#include "../support/poses.hpp"
#include "maskslam/geometry/pnp.hpp"

using maskslam::SE3d;
using maskslam::test_support::kFocal;
using maskslam::test_support::rotation_error_deg;

namespace {

SE3d random_pose(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  SE3d::Tangent xi;
  for (int i = 0; i < 6; ++i) xi[i] = n(rng);
  return SE3d::exp(xi);
}

struct Correspondences {
  SE3d T_camera_world;
  std::vector<Eigen::Vector3d> points_world;
  std::vector<Eigen::Vector2d> observed;
  std::vector<char> is_outlier;
};

// Points 2-10 m in front of the camera inside a 640x480 view at f = 500, observed with Gaussian pixel
// noise; outliers are observations replaced by random image points.
Correspondences make_correspondences(int n, double noise_px, double outlier_fraction, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.64, 0.64), v(-0.48, 0.48), depth(2.0, 10.0), unit(0.0, 1.0);
  maskslam::test_support::GaussianNoise noise(noise_px / kFocal);
  Correspondences c;
  c.T_camera_world = random_pose(rng);
  const SE3d T_world_camera = c.T_camera_world.inverse();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d p_camera = Eigen::Vector3d(u(rng), v(rng), 1.0) * depth(rng);
    c.points_world.push_back(T_world_camera * p_camera);
    const bool outlier = unit(rng) < outlier_fraction;
    c.is_outlier.push_back(outlier);
    c.observed.push_back(outlier ? Eigen::Vector2d(u(rng), v(rng))
                                 : Eigen::Vector2d(p_camera.hnormalized() + Eigen::Vector2d(noise(rng), noise(rng))));
  }
  return c;
}

maskslam::PnpOptions options_px(double pixels) {
  maskslam::PnpOptions options;
  options.max_error = pixels / kFocal;
  return options;
}

}  // namespace

TEST_CASE("P3P returns the true pose among its solutions", "[pnp]") {
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const SE3d T = random_pose(rng);
    std::array<Eigen::Vector3d, 3> points, bearings;
    for (std::size_t i = 0; i < 3; ++i) {
      const Eigen::Vector3d p_camera(0.5 * n(rng), 0.5 * n(rng), 4.0 + n(rng));
      points[i] = T.inverse() * p_camera;
      bearings[i] = p_camera.normalized();
    }
    const std::vector<SE3d> poses = maskslam::p3p(points, bearings);
    REQUIRE(!poses.empty());
    REQUIRE(poses.size() <= 4);
    double best = 1e9;
    for (const SE3d& pose : poses) {
      best = std::min(best, (pose.matrix() - T.matrix()).norm());
      // Every solution puts the three points on their rays.
      for (std::size_t i = 0; i < 3; ++i) {
        const Eigen::Vector3d p = pose * points[i];
        REQUIRE(p.normalized().dot(bearings[i]) == Approx(1.0).margin(1e-9));
      }
    }
    REQUIRE(best < 1e-9);
  }
}

TEST_CASE("P3P refuses collinear and coincident points", "[pnp]") {
  const std::array<Eigen::Vector3d, 3> collinear = {Eigen::Vector3d(0, 0, 4), Eigen::Vector3d(1, 1, 5),
                                                    Eigen::Vector3d(2, 2, 6)};
  const std::array<Eigen::Vector3d, 3> bearings = {collinear[0].normalized(), collinear[1].normalized(),
                                                   collinear[2].normalized()};
  REQUIRE(maskslam::p3p(collinear, bearings).empty());
  const std::array<Eigen::Vector3d, 3> coincident = {collinear[0], collinear[0], collinear[1]};
  REQUIRE(maskslam::p3p(coincident, bearings).empty());
  const std::array<Eigen::Vector3d, 3> zero_ray = {Eigen::Vector3d::Zero(), bearings[1], bearings[2]};
  const std::array<Eigen::Vector3d, 3> triangle = {Eigen::Vector3d(0, 0, 4), Eigen::Vector3d(1, 0, 4),
                                                   Eigen::Vector3d(0, 1, 4)};
  REQUIRE(maskslam::p3p(triangle, zero_ray).empty());
}

TEST_CASE("Reprojection Jacobian matches central differences", "[pnp]") {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 50; ++trial) {
    const Correspondences c = make_correspondences(1, 0.0, 0.0, 100 + trial);
    Eigen::Vector2d r = Eigen::Vector2d::Zero();
    Eigen::Matrix<double, 2, 6> J = Eigen::Matrix<double, 2, 6>::Zero();
    REQUIRE(maskslam::detail::reprojection_residual(c.T_camera_world, c.points_world[0], c.observed[0], r, &J));
    const double h = 1e-6;
    for (int k = 0; k < 6; ++k) {
      SE3d::Tangent step = SE3d::Tangent::Zero();
      step[k] = h;
      Eigen::Vector2d r_plus = Eigen::Vector2d::Zero(), r_minus = Eigen::Vector2d::Zero();
      REQUIRE(maskslam::detail::reprojection_residual(SE3d::exp(step) * c.T_camera_world, c.points_world[0],
                                                      c.observed[0], r_plus, nullptr));
      REQUIRE(maskslam::detail::reprojection_residual(SE3d::exp(-step) * c.T_camera_world, c.points_world[0],
                                                      c.observed[0], r_minus, nullptr));
      const Eigen::Vector2d numeric = (r_plus - r_minus) / (2 * h);
      REQUIRE((J.col(k) - numeric).norm() < 1e-7 * (1.0 + numeric.norm()));
    }
  }
}

TEST_CASE("PnP-RANSAC is exact without noise", "[pnp]") {
  const Correspondences c = make_correspondences(100, 0.0, 0.0, 3);
  const auto result = maskslam::solve_pnp_ransac(c.points_world, c.observed, options_px(2.0));
  REQUIRE(result.success());
  REQUIRE(result.num_inliers == 100);
  REQUIRE((result.T_camera_world.matrix() - c.T_camera_world.matrix()).norm() < 1e-9);
}

TEST_CASE("PnP-RANSAC with noise and 30-50% outliers", "[pnp]") {
  for (const double outliers : {0.3, 0.5}) {
    const Correspondences c = make_correspondences(500, 1.0, outliers, 4);
    const auto result = maskslam::solve_pnp_ransac(c.points_world, c.observed, options_px(3.0));
    INFO("outlier fraction " << outliers << ": " << maskslam::to_string(result.status));
    REQUIRE(result.success());
    REQUIRE(rotation_error_deg(result.T_camera_world, c.T_camera_world) < 0.2);
    const Eigen::Vector3d centre = result.T_camera_world.inverse().translation();
    const Eigen::Vector3d true_centre = c.T_camera_world.inverse().translation();
    REQUIRE((centre - true_centre).norm() < 0.05);
    int false_inliers = 0, missed = 0;
    for (std::size_t i = 0; i < c.observed.size(); ++i) {
      false_inliers += result.inliers[i] && c.is_outlier[i];
      missed += !result.inliers[i] && !c.is_outlier[i];
    }
    // 3 px at 1 px noise keeps 98.9% of inliers; a random outlier lands within 3 px once in ~2000 tries.
    CHECK(false_inliers <= 3);
    CHECK(missed <= 12);
  }
}

TEST_CASE("Huber refinement converges from a perturbed pose despite an outlier", "[pnp]") {
  Correspondences c = make_correspondences(60, 0.0, 0.0, 5);
  c.observed[7] += Eigen::Vector2d(0.2, -0.1);  // a gross outlier the Huber loss must not follow far
  SE3d::Tangent perturbation;
  perturbation << 0.05, -0.03, 0.04, 0.02, -0.01, 0.015;
  const SE3d start = SE3d::exp(perturbation) * c.T_camera_world;
  const maskslam::PoseRefinementOptions options{20, 2.0 / kFocal};
  const auto refined = maskslam::refine_pose(start, c.points_world, c.observed, {}, options);
  REQUIRE(refined.final_cost < refined.initial_cost);
  REQUIRE(rotation_error_deg(refined.T_camera_world, c.T_camera_world) < 0.05);
  // Without the outlier the refinement lands on the true pose.
  std::vector<char> use(60, 1);
  use[7] = 0;
  const auto clean = maskslam::refine_pose(start, c.points_world, c.observed, use, options);
  REQUIRE((clean.T_camera_world.matrix() - c.T_camera_world.matrix()).norm() < 1e-9);
}

TEST_CASE("PnP-RANSAC reports failure on degenerate input", "[pnp]") {
  const Correspondences c = make_correspondences(3, 0.0, 0.0, 6);
  const auto options = options_px(2.0);
  REQUIRE(maskslam::solve_pnp_ransac(c.points_world, c.observed, options).status == maskslam::PnpStatus::TooFewPoints);

  // All world points on one line: every sample is degenerate.
  std::vector<Eigen::Vector3d> line;
  std::vector<Eigen::Vector2d> observed;
  for (int i = 0; i < 30; ++i) {
    line.emplace_back(0.1 * i, 0.05 * i, 4.0 + 0.1 * i);
    observed.push_back(line.back().hnormalized());
  }
  const auto collinear = maskslam::solve_pnp_ransac(line, observed, options);
  REQUIRE_FALSE(collinear.success());
  REQUIRE(collinear.status == maskslam::PnpStatus::NoModel);
  REQUIRE(collinear.T_camera_world.matrix().allFinite());

  // Pure noise: whatever pose RANSAC finds has too few inliers.
  Correspondences noise = make_correspondences(100, 0.0, 1.0, 7);
  const auto garbage = maskslam::solve_pnp_ransac(noise.points_world, noise.observed, options);
  REQUIRE_FALSE(garbage.success());

  REQUIRE_THROWS_AS(maskslam::solve_pnp_ransac(line, std::span(observed).first(5), options), maskslam::InputError);
  REQUIRE_THROWS_WITH(maskslam::solve_pnp_ransac(line, observed, maskslam::PnpOptions{}), Catch::Contains("max_error = 0"));
}

TEST_CASE("PnpOptions::for_camera converts pixels to normalized units", "[pnp]") {
  maskslam::PinholeCamera camera;
  camera.fx = 450;
  camera.fy = 550;
  REQUIRE(maskslam::PnpOptions::for_camera(camera, 3.0).max_error == Approx(3.0 / 500.0));
}
