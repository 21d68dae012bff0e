#pragma once

// Camera pose from 2D-3D correspondences: Grunert's P3P (as reviewed by Haralick et al., IJCV 1994) inside
// RANSAC with an MSAC score, then Levenberg-Marquardt on the inliers with a Huber loss. Observations are
// normalized image coordinates (PinholeCamera::normalize_pixel) and every threshold is in those units
// (PnpOptions::for_camera converts pixels). The pose returned is T_camera_world.

#include <Eigen/Core>
#include <array>
#include <optional>
#include <span>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/geometry/camera.hpp"
#include "maskslam/geometry/pose_refinement.hpp"
#include "maskslam/geometry/ransac.hpp"
#include "maskslam/geometry/se3.hpp"

namespace maskslam {

namespace detail {

// Real roots of c[0] x^n + ... + c[n] (leading zeros dropped) as eigenvalues of the companion matrix,
// each polished by Newton's method; roots with a non-negligible imaginary part are discarded.
std::vector<double> real_polynomial_roots(std::span<const double> coefficients);

// An orthonormal frame attached to a triangle (first axis along p0 -> p1, third along its normal); two
// congruent triangles' frames give their relative rotation. nullopt for a degenerate triangle.
std::optional<Eigen::Matrix3d> triangle_frame(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                              const Eigen::Vector3d& p2);

// Reprojection residual (normalized image plane) of one point and its Jacobian with respect to a left
// perturbation T <- exp(delta) T, delta = [rho; phi]. False when the point is not in front of the camera.
bool reprojection_residual(const SE3d& T_camera_world, const Eigen::Vector3d& p_world,
                           const Eigen::Vector2d& observed, Eigen::Vector2d& residual,
                           Eigen::Matrix<double, 2, 6>* jacobian);

}  // namespace detail

/// Grunert's P3P: the (up to four) poses T_camera_world under which the three world points lie on the
/// three rays (bearings of any positive length). Empty for collinear or coincident points.
std::vector<SE3d> p3p(const std::array<Eigen::Vector3d, 3>& points_world,
                      const std::array<Eigen::Vector3d, 3>& bearings);

/// Levenberg-Marquardt on the reprojection errors of the selected correspondences (use empty = all) with a
/// Huber loss, updating T_camera_world by left perturbations exp(delta) T (geometry/pose_refinement.hpp).
PoseRefinementResult refine_pose(const SE3d& T_camera_world, std::span<const Eigen::Vector3d> points_world,
                                 std::span<const Eigen::Vector2d> observed, std::span<const char> use,
                                 const PoseRefinementOptions& options);

/// Settings of PnP-RANSAC. max_error is the inlier reprojection error in normalized units.
struct PnpOptions {
  /// Inlier threshold on the reprojection error (normalized units); must be > 0.
  double max_error = 0.0;
  RansacOptions ransac{1000, 0, 0.999, 0};
  /// Fewer inliers than this is a failure.
  int min_inliers = 10;
  /// Levenberg-Marquardt on the inliers after RANSAC.
  bool refine = true;

  /// Options whose threshold is pixel_error pixels of `camera` (divided by the mean focal length).
  static PnpOptions for_camera(const PinholeCamera& camera, double pixel_error = 2.0) {
    PnpOptions options;
    options.max_error = pixel_error * 2.0 / (camera.fx + camera.fy);
    return options;
  }
};

/// Why PnP did (not) produce a pose.
enum class PnpStatus { Ok, TooFewPoints, NoModel, TooFewInliers };

/// A short English explanation of a status.
const char* to_string(PnpStatus status);

/// Result of PnP-RANSAC.
struct PnpResult {
  PnpStatus status = PnpStatus::TooFewPoints;
  bool success() const { return status == PnpStatus::Ok; }
  SE3d T_camera_world;
  std::vector<char> inliers;
  int num_inliers = 0;
  int iterations = 0;
};

namespace detail {

}  // namespace detail

/// PnP-RANSAC: P3P samples scored by MSAC, then (options.refine) two rounds of Huber LM on the inliers
/// with the inliers recomputed after each. Throws InputError for lists of different sizes or max_error <= 0.
PnpResult solve_pnp_ransac(std::span<const Eigen::Vector3d> points_world,
                           std::span<const Eigen::Vector2d> observed, const PnpOptions& options);

}  // namespace maskslam
