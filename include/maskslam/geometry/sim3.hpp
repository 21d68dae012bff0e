#pragma once

// Similarity transforms x -> s R x + t, the gauge of monocular SLAM: loop closure and Sim3 alignment
// correct scale drift with them. Tangent vectors are ordered [rho (3); phi (3); sigma = log s], rho and phi
// as in SE3, so exp of [rho; phi; 0] is the SE3 exp. Templated on the scalar so ceres::Jet works; small-
// angle branches compare squared values, because sqrt(0) has no usable derivative.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>

#include "maskslam/error.hpp"
#include "maskslam/geometry/se3.hpp"
#include "maskslam/geometry/so3.hpp"

namespace maskslam {

namespace detail {

// M_n(sigma) = integral_0^1 tau^n e^(sigma tau) dtau for n = 0..count-1 (count <= 7). Near sigma = 0 the closed forms cancel
// catastrophically, so there the Taylor series (terms sigma^k / (k! (n + k + 1))) is summed instead; for
// |sigma| >= 2 the upward recurrence M_n = (e^sigma - n M_(n-1)) / sigma amplifies rounding by at most 6!/2^6.
template <class T>
void sim3_moments(const T& sigma, int count, T (&moments)[7]) {
  using std::exp;
  if (sigma * sigma < T(4)) {
    constexpr int kTerms = 32;
    for (int n = 0; n < count; ++n) {
      T term = T(1);
      T sum = T(1) / T(n + 1);
      for (int k = 1; k < kTerms; ++k) {
        term = term * sigma / T(k);
        sum += term / T(n + k + 1);
      }
      moments[n] = sum;
    }
    return;
  }
  const T e = exp(sigma);
  moments[0] = (e - T(1)) / sigma;
  for (int n = 1; n < count; ++n) moments[n] = (e - T(n) * moments[n - 1]) / sigma;
}

// W = integral_0^1 e^(sigma tau) R(tau phi) dtau = a I + b K + c K^2 (K = hat(phi), theta = |phi|): the
// matrix that maps rho to the translation in Sim3 exp. For theta^2 >= 1e-4 the closed forms are used,
// whose denominators theta^2 + sigma^2 and theta^2 are then bounded away from zero; below, sin(tau theta) /
// theta and (1 - cos(tau theta)) / theta^2 are expanded to theta^4 and integrated against the moments.
template <class T>
void sim3_w_coefficients(const T& sigma, const T& theta_sq, T& a, T& b, T& c) {
  using std::cos;
  using std::exp;
  using std::sin;
  using std::sqrt;
  T m[7];
  if (theta_sq < T(1e-4)) {
    sim3_moments(sigma, 7, m);
    a = m[0];
    b = m[1] - theta_sq * m[3] / T(6) + theta_sq * theta_sq * m[5] / T(120);
    c = m[2] / T(2) - theta_sq * m[4] / T(24) + theta_sq * theta_sq * m[6] / T(720);
    return;
  }
  sim3_moments(sigma, 1, m);
  a = m[0];
  const T theta = sqrt(theta_sq);
  const T e = exp(sigma);
  const T e_sin = e * sin(theta);
  const T e_cos = e * cos(theta);
  const T denominator = theta_sq + sigma * sigma;
  b = (sigma * e_sin + (T(1) - e_cos) * theta) / (theta * denominator);
  c = (a - ((e_cos - T(1)) * sigma + e_sin * theta) / denominator) / theta_sq;
}

template <class T>
Eigen::Matrix<T, 3, 3> sim3_w(const T& sigma, const Eigen::Matrix<T, 3, 1>& phi) {
  T a, b, c;
  sim3_w_coefficients(sigma, phi.squaredNorm(), a, b, c);
  const Eigen::Matrix<T, 3, 3> K = hat(phi);
  return a * Eigen::Matrix<T, 3, 3>::Identity() + b * K + c * K * K;
}

}  // namespace detail

/// A similarity x -> s R x + t (s > 0), stored as scale, unit quaternion and translation.
template <class T>
class Sim3 {
 public:
  using Scalar = T;
  using Vector3 = Eigen::Matrix<T, 3, 1>;
  using Matrix3 = Eigen::Matrix<T, 3, 3>;
  using Matrix4 = Eigen::Matrix<T, 4, 4>;
  using Quaternion = Eigen::Quaternion<T>;
  using Tangent = Eigen::Matrix<T, 7, 1>;

  Sim3() : q_(Quaternion::Identity()), t_(Vector3::Zero()), s_(T(1)) {}
  /// The quaternion is normalised here; the scale must be positive.
  Sim3(const Quaternion& q, const Vector3& t, const T& scale) : q_(q.normalized()), t_(t), s_(scale) {}
  Sim3(const Matrix3& R, const Vector3& t, const T& scale) : q_(Quaternion(R).normalized()), t_(t), s_(scale) {}

  static Sim3 identity() { return Sim3(); }
  /// The similarity with the rotation and translation of `pose` and the given scale.
  static Sim3 from_se3(const SE3<T>& pose, const T& scale = T(1)) {
    return Sim3(pose.quaternion(), pose.translation(), scale);
  }
  /// From a homogeneous 4x4 (or 3x4 top block) [s R, t]; throws InputError unless det(s R) > 0.
  template <class Derived>
  static Sim3 from_matrix(const Eigen::MatrixBase<Derived>& m) {
    using std::cbrt;
    const Matrix3 sR = m.template block<3, 3>(0, 0);
    const T det = sR.determinant();
    if (!(det > T(0))) throw InputError("Sim3::from_matrix: the 3x3 block has a non-positive determinant");
    const T scale = cbrt(det);
    return Sim3(Matrix3(sR / scale), Vector3(m.template block<3, 1>(0, 3)), scale);
  }

  const Quaternion& quaternion() const { return q_; }
  Matrix3 rotation() const { return q_.toRotationMatrix(); }
  const Vector3& translation() const { return t_; }
  Vector3& translation() { return t_; }
  const T& scale() const { return s_; }
  void set_quaternion(const Quaternion& q) { q_ = q.normalized(); }
  void set_scale(const T& scale) { s_ = scale; }

  /// The rigid part (R, t), scale dropped.
  SE3<T> to_se3() const { return SE3<T>(q_, t_); }

  Matrix4 matrix() const {
    Matrix4 m = Matrix4::Identity();
    m.template block<3, 3>(0, 0) = s_ * rotation();
    m.template block<3, 1>(0, 3) = t_;
    return m;
  }

  Sim3 inverse() const {
    const Quaternion q_inv = q_.conjugate();
    const T s_inv = T(1) / s_;
    return Sim3(q_inv, -(s_inv * (q_inv * t_)), s_inv);
  }

  Sim3 operator*(const Sim3& other) const {
    return Sim3(q_ * other.q_, s_ * (q_ * other.t_) + t_, s_ * other.s_);
  }
  Sim3& operator*=(const Sim3& other) { return *this = *this * other; }
  Vector3 operator*(const Vector3& p) const { return s_ * (q_ * p) + t_; }

  static Sim3 exp(const Tangent& xi) {
    using std::exp;
    const Vector3 rho = xi.template head<3>();
    const Vector3 phi = xi.template segment<3>(3);
    const T sigma = xi[6];
    return Sim3(so3_exp(phi), detail::sim3_w(sigma, phi) * rho, exp(sigma));
  }

  Tangent log() const {
    using std::log;
    const Vector3 phi = so3_log(q_);
    const T sigma = log(s_);
    // W is invertible for rotation angles in [0, pi]: its eigenvalues (e^z - 1) / z vanish only at z = 2 pi i k.
    const Matrix3 W = detail::sim3_w(sigma, phi);
    Tangent xi;
    xi << W.inverse() * t_, phi, sigma;
    return xi;
  }

  /// The point at fraction s in [0, 1] of the geodesic from a to b (constant twist in sim(3)).
  static Sim3 interpolate(const Sim3& a, const Sim3& b, const T& s) {
    return a * exp(s * (a.inverse() * b).log());
  }

  template <class U>
  Sim3<U> cast() const {
    return Sim3<U>(q_.template cast<U>(), t_.template cast<U>(), U(s_));
  }

 private:
  Quaternion q_;
  Vector3 t_;
  T s_;
};

using Sim3d = Sim3<double>;
using Sim3f = Sim3<float>;

}  // namespace maskslam
