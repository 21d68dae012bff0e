#pragma once

// Rigid transforms. A pose names its frames: T_world_camera maps camera coordinates into the world, so
// T_a_c = T_a_b * T_b_c. Tangent vectors are ordered [translation rho; rotation phi], as in Sophus.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "maskslam/geometry/so3.hpp"

namespace maskslam {

namespace detail {

// Coefficients of V(phi) = I + a K + b K^2 (K = hat(phi)), the left Jacobian that maps rho to the
// translation in exp; the exact forms cancel catastrophically near zero, so small angles use series.
template <class T>
void se3_v_coefficients(const T& theta_sq, T& a, T& b) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  if (theta_sq < T(1e-4)) {
    a = T(0.5) - theta_sq / T(24) + theta_sq * theta_sq / T(720);
    b = T(1.0 / 6.0) - theta_sq / T(120) + theta_sq * theta_sq / T(5040);
    return;
  }
  const T theta = sqrt(theta_sq);
  const T half_sin = sin(theta / T(2));
  a = T(2) * half_sin * half_sin / theta_sq;
  b = (theta - sin(theta)) / (theta_sq * theta);
}

// V^-1 = I - K/2 + c K^2.
template <class T>
T se3_v_inverse_coefficient(const T& theta_sq) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  if (theta_sq < T(1e-4)) {
    return T(1.0 / 12.0) + theta_sq / T(720) + theta_sq * theta_sq / T(30240);
  }
  const T theta = sqrt(theta_sq);
  return (T(1) - theta * sin(theta) / (T(2) * (T(1) - cos(theta)))) / theta_sq;
}

}  // namespace detail

/// A rigid transform x -> R x + t, stored as a unit quaternion and a translation.
template <class T>
class SE3 {
 public:
  using Scalar = T;
  using Vector3 = Eigen::Matrix<T, 3, 1>;
  using Matrix3 = Eigen::Matrix<T, 3, 3>;
  using Matrix4 = Eigen::Matrix<T, 4, 4>;
  using Quaternion = Eigen::Quaternion<T>;
  using Tangent = Eigen::Matrix<T, 6, 1>;

  SE3() : q_(Quaternion::Identity()), t_(Vector3::Zero()) {}
  /// The quaternion is normalised here, so any non-zero quaternion is accepted.
  SE3(const Quaternion& q, const Vector3& t) : q_(q.normalized()), t_(t) {}
  SE3(const Matrix3& R, const Vector3& t) : q_(Quaternion(R).normalized()), t_(t) {}

  static SE3 identity() { return SE3(); }
  /// Takes a quaternion that is of unit norm already (a stored pose read back) bit for bit, where the
  /// constructor's normalisation could change its last digits.
  static SE3 from_unit_quaternion(const Quaternion& q, const Vector3& t) {
    SE3 pose;
    pose.q_ = q;
    pose.t_ = t;
    return pose;
  }
  /// From a homogeneous 4x4 (or 3x4 top block) whose rotation part is orthonormal.
  template <class Derived>
  static SE3 from_matrix(const Eigen::MatrixBase<Derived>& m) {
    return SE3(Matrix3(m.template block<3, 3>(0, 0)), Vector3(m.template block<3, 1>(0, 3)));
  }

  const Quaternion& quaternion() const { return q_; }
  Matrix3 rotation() const { return q_.toRotationMatrix(); }
  const Vector3& translation() const { return t_; }
  Vector3& translation() { return t_; }
  void set_quaternion(const Quaternion& q) { q_ = q.normalized(); }

  Matrix4 matrix() const {
    Matrix4 m = Matrix4::Identity();
    m.template block<3, 3>(0, 0) = rotation();
    m.template block<3, 1>(0, 3) = t_;
    return m;
  }
  Eigen::Matrix<T, 3, 4> matrix3x4() const { return matrix().template topRows<3>(); }

  SE3 inverse() const {
    const Quaternion q_inv = q_.conjugate();
    return SE3(q_inv, -(q_inv * t_));
  }

  SE3 operator*(const SE3& other) const { return SE3(q_ * other.q_, q_ * other.t_ + t_); }
  SE3& operator*=(const SE3& other) { return *this = *this * other; }
  Vector3 operator*(const Vector3& p) const { return q_ * p + t_; }

  static SE3 exp(const Tangent& xi) {
    const Vector3 rho = xi.template head<3>();
    const Vector3 phi = xi.template tail<3>();
    T a, b;
    detail::se3_v_coefficients(phi.squaredNorm(), a, b);
    const Matrix3 K = hat(phi);
    const Matrix3 V = Matrix3::Identity() + a * K + b * K * K;
    return SE3(so3_exp(phi), V * rho);
  }

  Tangent log() const {
    const Vector3 phi = so3_log(q_);
    const Matrix3 K = hat(phi);
    const Matrix3 V_inv = Matrix3::Identity() - K / T(2) + detail::se3_v_inverse_coefficient(phi.squaredNorm()) * K * K;
    Tangent xi;
    xi << V_inv * t_, phi;
    return xi;
  }

  /// The point at fraction s in [0, 1] of the geodesic from a to b (screw motion, constant twist).
  static SE3 interpolate(const SE3& a, const SE3& b, const T& s) { return a * exp(s * (a.inverse() * b).log()); }

  template <class U>
  SE3<U> cast() const {
    return SE3<U>(q_.template cast<U>(), t_.template cast<U>());
  }

  /// Rotation angle in radians, in [0, pi].
  T angle() const { return so3_log(q_).norm(); }

 private:
  Quaternion q_;
  Vector3 t_;
};

using SE3d = SE3<double>;
using SE3f = SE3<float>;

}  // namespace maskslam
