#pragma once

// A synthetic bundle-adjustment scene with known ground truth, for testing and benchmarking a Backend:
// points scattered in a box in front of a row of keyframes that look at it, every point observed by every
// keyframe that sees it inside the image, with optional Gaussian pixel noise (scaled by each observation's
// octave sigma) and gross outliers. Deterministic for a given seed.

#include <Eigen/Geometry>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "maskslam/backend/bundle_problem.hpp"
#include "maskslam/geometry/se3.hpp"

namespace maskslam {

namespace detail {

// Three draws in a fixed order: the order of evaluation of constructor arguments is unspecified.
template <class Distribution>
Eigen::Vector3d draw_vector3(std::mt19937& rng, Distribution& distribution) {
  const double x = distribution(rng);
  const double y = distribution(rng);
  const double z = distribution(rng);
  return {x, y, z};
}

}  // namespace detail

/// What make_synthetic_bundle builds.
struct SyntheticBundleOptions {
  int keyframes = 6;
  int points = 200;
  double baseline = 2.0;          ///< metres between the first and the last keyframe (along world x)
  double pixel_noise = 0.0;       ///< std deviation in units of each observation's sigma
  double outlier_fraction = 0.0;  ///< share of observations replaced by a gross error
  double outlier_pixels = 40.0;   ///< minimum size of a gross error, pixels
  int octaves = 4;                ///< observations get a random octave 0 .. octaves-1, sigma = 1.2^octave
  std::uint32_t seed = 1;
};

/// A scene and its truth: `problem` holds the true poses and points and the measured pixels.
struct SyntheticBundle {
  BundleProblem problem;
  std::vector<SE3d> T_camera_world_truth;
  std::vector<Eigen::Vector3d> p_world_truth;
  std::vector<bool> outlier;  ///< per observation, whether it carries a gross error
};

/// A 640x480 camera with fx = fy = 500 and mild radial-tangential distortion.
inline PinholeCamera synthetic_camera() {
  PinholeCamera camera;
  camera.fx = 500.0;
  camera.fy = 500.0;
  camera.cx = 320.0;
  camera.cy = 240.0;
  camera.k1 = -0.05;
  camera.k2 = 0.01;
  camera.p1 = 0.001;
  camera.p2 = -0.0005;
  camera.width = 640;
  camera.height = 480;
  return camera;
}

/// Builds the scene; see SyntheticBundleOptions.
inline SyntheticBundle make_synthetic_bundle(const SyntheticBundleOptions& options) {
  std::mt19937 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);

  SyntheticBundle scene;
  scene.problem.camera = synthetic_camera();
  const PinholeCamera& camera = scene.problem.camera;
  const Eigen::Vector3d target(0.0, 0.0, 6.0);
  for (int i = 0; i < options.keyframes; ++i) {
    const double along = options.keyframes > 1 ? double(i) / (options.keyframes - 1) - 0.5 : 0.0;
    const double height = 0.2 * gauss(rng);
    const double depth = 0.3 * gauss(rng);
    const Eigen::Vector3d centre(options.baseline * along, height, depth);
    // Look at the middle of the point box, with a little roll so no two keyframes are alike.
    const Eigen::Vector3d z = (target - centre).normalized();
    const Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z).normalized();
    Eigen::Matrix3d R_world_camera;
    R_world_camera << x, z.cross(x), z;
    R_world_camera = R_world_camera * Eigen::AngleAxisd(0.1 * gauss(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const SE3d T_camera_world = SE3d(R_world_camera, centre).inverse();
    scene.T_camera_world_truth.push_back(T_camera_world);
    scene.problem.keyframes.push_back({T_camera_world, false});
  }
  for (int j = 0; j < options.points; ++j) {
    const Eigen::Vector3d u = detail::draw_vector3(rng, unit);
    const Eigen::Vector3d p(4.0 * u.x() - 2.0, 3.0 * u.y() - 1.5, 4.0 + 4.0 * u.z());
    scene.p_world_truth.push_back(p);
    scene.problem.points.push_back({p, false});
  }
  for (std::size_t j = 0; j < scene.p_world_truth.size(); ++j) {
    for (std::size_t i = 0; i < scene.T_camera_world_truth.size(); ++i) {
      const Eigen::Vector3d p_camera = scene.T_camera_world_truth[i] * scene.p_world_truth[j];
      if (!(p_camera.z() > 0.1)) continue;
      const Eigen::Vector2d uv = camera.project(p_camera);
      if (!camera.in_image(uv)) continue;
      const int octave = static_cast<int>(unit(rng) * options.octaves);
      const double sigma = std::pow(1.2, octave);
      const double noise_u = gauss(rng);
      const double noise_v = gauss(rng);
      Eigen::Vector2d pixel = uv + options.pixel_noise * sigma * Eigen::Vector2d(noise_u, noise_v);
      const bool outlier = unit(rng) < options.outlier_fraction;
      if (outlier) {
        const double angle = 2.0 * std::numbers::pi * unit(rng);
        pixel += options.outlier_pixels * (1.0 + unit(rng)) * Eigen::Vector2d(std::cos(angle), std::sin(angle));
      }
      scene.problem.observations.push_back({i, j, pixel, sigma});
      scene.outlier.push_back(outlier);
    }
  }
  return scene;
}

/// Moves every keyframe and point not marked fixed by random amounts of the given sizes (radians, metres).
inline void perturb_bundle(BundleProblem& problem, double rotation, double translation, double point,
                           std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const auto random_vector = [&](double size) -> Eigen::Vector3d { return size * detail::draw_vector3(rng, gauss); };
  for (BundleKeyframe& keyframe : problem.keyframes) {
    if (keyframe.fixed) continue;
    SE3d::Tangent xi;
    xi << random_vector(translation), random_vector(rotation);
    keyframe.T_camera_world = SE3d::exp(xi) * keyframe.T_camera_world;
  }
  for (BundlePoint& p : problem.points) {
    if (!p.fixed) p.p_world += random_vector(point);
  }
}

}  // namespace maskslam
