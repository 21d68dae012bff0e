#pragma once

// Linear (DLT) triangulation and the checks a monocular mapper applies to its result. A view is a pose
// T_camera_world and a ray in that camera: a bearing, or a normalized image point (x, y, 1). Each view adds
// the rows of ray x (R p + t) = 0; rays are scaled to unit length first so every view weighs the same.

#include <Eigen/Core>
#include <cmath>
#include <optional>
#include <span>

#include "maskslam/geometry/se3.hpp"

namespace maskslam {

/// A pose and the ray along which that camera sees the point.
struct TriangulationView {
  SE3d T_camera_world;
  /// Bearing or (x, y, 1) normalized image point, in the camera frame; need not be unit length.
  Eigen::Vector3d ray;
};

/// DLT point from two or more views; std::nullopt when fewer than two views are given, a ray is zero, or
/// the rays are parallel (the point is at infinity: its homogeneous weight vanishes).
std::optional<Eigen::Vector3d> triangulate(std::span<const TriangulationView> views);

/// Two-view DLT point (see the span overload).
std::optional<Eigen::Vector3d> triangulate(const SE3d& T_camera1_world, const Eigen::Vector3d& ray1,
                                           const SE3d& T_camera2_world, const Eigen::Vector3d& ray2);

/// Depth (z in the camera frame) of a world point.
inline double depth_in(const SE3d& T_camera_world, const Eigen::Vector3d& p_world) {
  return (T_camera_world * p_world).z();
}

/// Cosine of the angle at p_world between the rays to the two camera centres (1 = no parallax).
inline double parallax_cosine(const Eigen::Vector3d& p_world, const SE3d& T_camera1_world,
                              const SE3d& T_camera2_world) {
  const Eigen::Vector3d r1 = p_world - T_camera1_world.inverse().translation();
  const Eigen::Vector3d r2 = p_world - T_camera2_world.inverse().translation();
  const double denominator = r1.norm() * r2.norm();
  if (!(denominator > 0)) return 1.0;
  return r1.dot(r2) / denominator;
}

/// Squared distance in the normalized image plane between the projection of p_world and the observed
/// normalized point; +infinity when the point is not in front of the camera.
inline double reprojection_error_sq(const SE3d& T_camera_world, const Eigen::Vector3d& p_world,
                                    const Eigen::Vector2d& observed_normalized) {
  const Eigen::Vector3d p_camera = T_camera_world * p_world;
  if (!(p_camera.z() > 0)) return std::numeric_limits<double>::infinity();
  return (p_camera.hnormalized() - observed_normalized).squaredNorm();
}

/// Limits a freshly triangulated point must meet (squared errors in normalized units).
/// ORB-SLAM's two-view initialiser accepts points whose rays meet at a cosine below this (about 0.36 degrees).
inline constexpr double kInitialiserParallaxCosine = 0.99998;

struct TriangulationChecks {
  double max_reprojection_error_sq = std::numeric_limits<double>::infinity();
  /// Points whose parallax cosine is at or above this are rejected.
  double max_parallax_cosine = kInitialiserParallaxCosine;
};

/// Two-view triangulation of normalized points that returns the point only when it lies in front of both
/// cameras, reprojects within the limit in both, and has enough parallax.
std::optional<Eigen::Vector3d> triangulate_checked(const SE3d& T_camera1_world, const Eigen::Vector2d& x1,
                                                   const SE3d& T_camera2_world, const Eigen::Vector2d& x2,
                                                   const TriangulationChecks& checks);

}  // namespace maskslam
