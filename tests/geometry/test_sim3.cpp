#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "maskslam/geometry/sim3.hpp"

using maskslam::SE3d;
using maskslam::Sim3d;

namespace {

Sim3d::Tangent random_tangent(std::mt19937& rng, double rotation_scale, double scale_scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  Sim3d::Tangent xi;
  for (int i = 0; i < 3; ++i) xi[i] = n(rng);
  for (int i = 3; i < 6; ++i) xi[i] = rotation_scale * n(rng);
  xi[6] = scale_scale * n(rng);
  return xi;
}

// exp by the power series of the 4x4 generator [sigma I + hat(phi), rho; 0 0], independent of the closed forms.
Eigen::Matrix4d series_exp(const Sim3d::Tangent& xi) {
  Eigen::Matrix4d X = Eigen::Matrix4d::Zero();
  X.block<3, 3>(0, 0) = maskslam::hat(Eigen::Vector3d(xi.segment<3>(3))) + xi[6] * Eigen::Matrix3d::Identity();
  X.block<3, 1>(0, 3) = xi.head<3>();
  Eigen::Matrix4d term = Eigen::Matrix4d::Identity(), sum = Eigen::Matrix4d::Identity();
  for (int k = 1; k < 80; ++k) {
    term = term * X / double(k);
    sum += term;
  }
  return sum;
}

double max_abs(const Eigen::Matrix4d& m) { return m.cwiseAbs().maxCoeff(); }

}  // namespace

TEST_CASE("Sim3 exp matches the matrix power series", "[sim3]") {
  std::mt19937 rng(7);
  for (double rotation_scale : {0.0, 1e-9, 1e-4, 6e-3, 2e-2, 0.5, 1.5}) {
    for (double scale_scale : {0.0, 1e-9, 1e-4, 0.1, 1.0, 3.0}) {
      for (int i = 0; i < 20; ++i) {
        const Sim3d::Tangent xi = random_tangent(rng, rotation_scale, scale_scale);
        const Eigen::Matrix4d expected = series_exp(xi);
        REQUIRE(max_abs(Sim3d::exp(xi).matrix() - expected) < 1e-12 * (1.0 + max_abs(expected)));
      }
    }
  }
}

TEST_CASE("Sim3 log inverts exp at all angle and scale magnitudes", "[sim3]") {
  std::mt19937 rng(11);
  for (double rotation_scale : {0.0, 1e-12, 1e-6, 5e-3, 0.3, 1.0}) {
    for (double scale_scale : {0.0, 1e-8, 1e-3, 0.5, 2.0}) {
      for (int i = 0; i < 20; ++i) {
        Sim3d::Tangent xi = random_tangent(rng, rotation_scale, scale_scale);
        if (xi.segment<3>(3).norm() > 3.0) xi.segment<3>(3) *= 3.0 / xi.segment<3>(3).norm();
        REQUIRE((Sim3d::exp(xi).log() - xi).norm() < 1e-10 * (1.0 + xi.norm()));
      }
    }
  }
}

TEST_CASE("Sim3 with zero log-scale is SE3", "[sim3]") {
  std::mt19937 rng(5);
  for (int i = 0; i < 50; ++i) {
    Sim3d::Tangent xi = random_tangent(rng, 1.0, 0.0);
    const SE3d::Tangent twist = xi.head<6>();
    REQUIRE(max_abs(Sim3d::exp(xi).matrix() - SE3d::exp(twist).matrix()) < 1e-12);
  }
}

TEST_CASE("Sim3 composition, inverse and action agree with 4x4 matrices", "[sim3]") {
  std::mt19937 rng(3);
  for (int i = 0; i < 100; ++i) {
    const Sim3d a = Sim3d::exp(random_tangent(rng, 1.0, 0.7));
    const Sim3d b = Sim3d::exp(random_tangent(rng, 1.0, 0.7));
    const Eigen::Vector3d p(0.3, -1.2, 4.0);
    const Eigen::Matrix4d ab = a.matrix() * b.matrix();
    REQUIRE(max_abs((a * b).matrix() - ab) < 1e-12 * (1.0 + max_abs(ab)));
    const Eigen::Matrix4d a_inv = a.matrix().inverse();
    REQUIRE(max_abs(a.inverse().matrix() - a_inv) < 1e-12 * (1.0 + max_abs(a_inv)));
    REQUIRE((a * p - (a.matrix() * p.homogeneous()).head<3>()).norm() < 1e-12 * (1.0 + (a * p).norm()));
    REQUIRE(std::abs((a * b).quaternion().norm() - 1.0) < 1e-15);
    REQUIRE((a * b).scale() == Approx(a.scale() * b.scale()).epsilon(1e-14));
  }
}

TEST_CASE("Sim3 from and to SE3 and 4x4 matrices", "[sim3]") {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(1, 2, 3);
  const SE3d pose(R, t);
  const Sim3d S = Sim3d::from_se3(pose, 2.5);
  REQUIRE(S.scale() == 2.5);
  REQUIRE((S.to_se3().matrix() - pose.matrix()).norm() < 1e-15);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 3>(0, 0) = 2.5 * R;
  m.block<3, 1>(0, 3) = t;
  REQUIRE((S.matrix() - m).norm() < 1e-14);
  const Sim3d back = Sim3d::from_matrix(m);
  REQUIRE(back.scale() == Approx(2.5).epsilon(1e-14));
  REQUIRE((back.matrix() - m).norm() < 1e-13);
  REQUIRE((Sim3d::from_se3(pose).matrix() - pose.matrix()).norm() < 1e-15);
  m.block<3, 3>(0, 0) = -R;
  REQUIRE_THROWS_AS(Sim3d::from_matrix(m), maskslam::InputError);
  m.block<3, 3>(0, 0).setZero();
  REQUIRE_THROWS_AS(Sim3d::from_matrix(m), maskslam::InputError);
}

TEST_CASE("Sim3 interpolation follows the constant twist", "[sim3]") {
  Sim3d::Tangent xi;
  xi << 1.0, 0.0, 0.0, 0.0, 0.0, M_PI / 2, std::log(4.0);
  const Sim3d a = Sim3d::exp(Sim3d::Tangent::Constant(0.1));
  const Sim3d b = a * Sim3d::exp(xi);
  REQUIRE(max_abs(Sim3d::interpolate(a, b, 0.0).matrix() - a.matrix()) < 1e-12);
  REQUIRE(max_abs(Sim3d::interpolate(a, b, 1.0).matrix() - b.matrix()) < 1e-12);
  const Sim3d half = a.inverse() * Sim3d::interpolate(a, b, 0.5);
  REQUIRE(half.scale() == Approx(2.0).epsilon(1e-12));
  REQUIRE(half.to_se3().angle() == Approx(M_PI / 4).margin(1e-12));
  REQUIRE(max_abs((half * half).matrix() - Sim3d::exp(xi).matrix()) < 1e-12);
}

TEST_CASE("Sim3 casts between scalars", "[sim3]") {
  Sim3d::Tangent xi;
  xi << 0.2, -0.1, 0.3, 0.05, 0.1, -0.2, 0.3;
  const Sim3d S = Sim3d::exp(xi);
  const maskslam::Sim3f Sf = S.cast<float>();
  REQUIRE((Sf.matrix().cast<double>() - S.matrix()).cwiseAbs().maxCoeff() < 1e-6);
  const maskslam::Sim3<long double> Sl = S.cast<long double>();
  REQUIRE(static_cast<double>((Sl.log().cast<double>() - xi).norm()) < 1e-12);
}
