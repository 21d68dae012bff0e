#pragma once

// Rotation helpers on unit quaternions. Templated on the scalar so that ceres::Jet works: every branch on
// a small angle compares squared norms, because sqrt(0) has no usable derivative.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace maskslam {

template <class T>
Eigen::Matrix<T, 3, 3> hat(const Eigen::Matrix<T, 3, 1>& v) {
  Eigen::Matrix<T, 3, 3> m;
  m << T(0), -v.z(), v.y(), v.z(), T(0), -v.x(), -v.y(), v.x(), T(0);
  return m;
}

template <class T>
Eigen::Matrix<T, 3, 1> vee(const Eigen::Matrix<T, 3, 3>& m) {
  return {m(2, 1), m(0, 2), m(1, 0)};
}

/// Below this squared angle (rad^2) the quaternion exp/log switch to first order, exact in double there.
inline constexpr double kSmallAngleSquared = 1e-20;

/// Rotation vector (axis * angle, rad) to unit quaternion.
template <class T>
Eigen::Quaternion<T> so3_exp(const Eigen::Matrix<T, 3, 1>& phi) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta_sq = phi.squaredNorm();
  if (theta_sq < T(kSmallAngleSquared)) {
    Eigen::Quaternion<T> q(T(1), phi.x() / T(2), phi.y() / T(2), phi.z() / T(2));
    return q.normalized();
  }
  const T theta = sqrt(theta_sq);
  const T s = sin(theta / T(2)) / theta;
  return Eigen::Quaternion<T>(cos(theta / T(2)), s * phi.x(), s * phi.y(), s * phi.z());
}

/// Unit quaternion to rotation vector with angle in [0, pi].
template <class T>
Eigen::Matrix<T, 3, 1> so3_log(const Eigen::Quaternion<T>& q_in) {
  using std::atan2;
  using std::sqrt;
  Eigen::Quaternion<T> q = q_in;
  if (q.w() < T(0)) q.coeffs() = -q.coeffs();
  const Eigen::Matrix<T, 3, 1> v = q.vec();
  const T n_sq = v.squaredNorm();
  if (n_sq < T(kSmallAngleSquared)) {
    // atan2(n, w) / n -> 1 / w as n -> 0.
    return v * (T(2) / q.w());
  }
  const T n = sqrt(n_sq);
  return v * (T(2) * atan2(n, q.w()) / n);
}

}  // namespace maskslam
