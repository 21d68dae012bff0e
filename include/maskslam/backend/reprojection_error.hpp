#pragma once

// The reprojection residual every bundle adjustment in maskslam minimises, with its Jacobians written out
// (what the solver in src/ uses) and as a functor templated on the scalar, the definition the written-out
// Jacobians are tested against with Ceres' automatic differentiation; this header needs nothing but Eigen.
// Parameter blocks, in Ceres' conventions:
//   q_camera_world[4]  unit quaternion of T_camera_world in Eigen's storage order (x, y, z, w),
//   t_camera_world[3]  translation of T_camera_world, metres,
//   p_world[3]         the point, metres,
//   residual[2]        (project(T_camera_world p_world) - pixel) / sigma, whitened pixels.
// The residual is evaluated even for a point behind the camera (its projection is then meaningless but
// finite unless the depth is exactly 0): the solver must not fail on one bad match, and whoever reads the
// result classifies such observations as outliers with reprojection_depth().

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "maskslam/geometry/camera.hpp"
#include "maskslam/geometry/se3.hpp"

namespace maskslam {

/// Whitened reprojection error of one observation; see the comment at the top of this header.
class ReprojectionError {
 public:
  static constexpr int kResiduals = 2;
  static constexpr int kQuaternionSize = 4;
  static constexpr int kTranslationSize = 3;
  static constexpr int kPointSize = 3;

  /// `camera` must outlive the functor; sigma > 0 in pixels.
  ReprojectionError(const PinholeCamera& camera, const Eigen::Vector2d& pixel, double sigma)
      : camera_(&camera), pixel_(pixel), inverse_sigma_(1.0 / sigma) {}

  template <class T>
  bool operator()(const T* q_camera_world, const T* t_camera_world, const T* p_world, T* residual) const {
    const SE3<T> T_camera_world = pose(q_camera_world, t_camera_world);
    const Eigen::Matrix<T, 3, 1> p_camera = T_camera_world * Eigen::Map<const Eigen::Matrix<T, 3, 1>>(p_world);
    const Eigen::Matrix<T, 2, 1> uv = camera_->project(p_camera);
    residual[0] = (uv.x() - T(pixel_.x())) * T(inverse_sigma_);
    residual[1] = (uv.y() - T(pixel_.y())) * T(inverse_sigma_);
    return true;
  }

  /// The residual with its Jacobians, written out: bundle adjustment evaluates it for every observation in
  /// every iteration, and autodiff's jet arithmetic (ten derivative lanes per scalar) was most of the time of
  /// motion-only and local BA. J_q is 2x4 over the quaternion's ambient coordinates and exact along the unit
  /// sphere's tangent, the only directions a quaternion manifold moves in; J_t and J_p are 2x3. Any may be
  /// null. Returns false, leaving the outputs unset, when the point lies in the camera's plane (depth 0) or
  /// the result is not finite.
  bool evaluate_with_jacobians(const double* q_camera_world, const double* t_camera_world, const double* p_world,
                               double* residual, double* J_q_row_major, double* J_t_row_major,
                               double* J_p_row_major) const {
    const Eigen::Vector3d v(q_camera_world[0], q_camera_world[1], q_camera_world[2]);
    const double w = q_camera_world[3];
    const Eigen::Vector3d p(p_world[0], p_world[1], p_world[2]);
    // R(q) p = p + 2w (v x p) + 2 v x (v x p) for a unit quaternion, differentiated term by term.
    const Eigen::Vector3d v_cross_p = v.cross(p);
    const Eigen::Vector3d p_camera =
        p + 2.0 * w * v_cross_p + 2.0 * v.cross(v_cross_p) + Eigen::Map<const Eigen::Vector3d>(t_camera_world);
    if (p_camera.z() == 0.0) return false;
    const Eigen::Vector2d r = (camera_->project(p_camera) - pixel_) * inverse_sigma_;
    if (!r.allFinite()) return false;
    if (J_q_row_major != nullptr || J_t_row_major != nullptr || J_p_row_major != nullptr) {
      const Eigen::Matrix<double, 2, 3> J_camera = camera_->project_jacobian(p_camera) * inverse_sigma_;
      if (!J_camera.allFinite()) return false;
      if (J_t_row_major != nullptr) {
        Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J_t(J_t_row_major);
        J_t = J_camera;
      }
      if (J_q_row_major != nullptr) {
        Eigen::Matrix<double, 3, 4> dp_dq;
        dp_dq.leftCols<3>() = -2.0 * w * hat(p) + 2.0 * (v.dot(p) * Eigen::Matrix3d::Identity() + v * p.transpose() -
                                                          2.0 * p * v.transpose());
        dp_dq.col(3) = 2.0 * v_cross_p;
        Eigen::Map<Eigen::Matrix<double, 2, 4, Eigen::RowMajor>> J_q(J_q_row_major);
        J_q = J_camera * dp_dq;
      }
      if (J_p_row_major != nullptr) {
        const Eigen::Matrix3d v_hat = hat(v);
        const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() + 2.0 * w * v_hat + 2.0 * v_hat * v_hat;
        Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J_p(J_p_row_major);
        J_p = J_camera * R;
      }
    }
    residual[0] = r.x();
    residual[1] = r.y();
    return true;
  }

  /// Depth (camera z, metres) of the point; the observation is usable only when it is positive.
  static double reprojection_depth(const double* q_camera_world, const double* t_camera_world, const double* p_world) {
    return (pose(q_camera_world, t_camera_world) * Eigen::Map<const Eigen::Vector3d>(p_world)).z();
  }

 private:
  template <class T>
  static SE3<T> pose(const T* q_camera_world, const T* t_camera_world) {
    return SE3<T>(Eigen::Quaternion<T>(q_camera_world[3], q_camera_world[0], q_camera_world[1], q_camera_world[2]),
                  Eigen::Matrix<T, 3, 1>(t_camera_world[0], t_camera_world[1], t_camera_world[2]));
  }

  const PinholeCamera* camera_;
  Eigen::Vector2d pixel_;
  double inverse_sigma_;
};

}  // namespace maskslam
