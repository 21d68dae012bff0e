#include <catch2/catch.hpp>
#include <random>

#include "maskslam/geometry/se3.hpp"

using maskslam::SE3d;

namespace {

SE3d::Tangent random_twist(std::mt19937& rng, double rotation_scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  SE3d::Tangent xi;
  for (int i = 0; i < 3; ++i) xi[i] = n(rng);
  for (int i = 3; i < 6; ++i) xi[i] = rotation_scale * n(rng);
  return xi;
}

// exp by the power series of the 4x4 twist matrix, independent of the closed forms under test.
Eigen::Matrix4d series_exp(const SE3d::Tangent& xi) {
  Eigen::Matrix4d X = Eigen::Matrix4d::Zero();
  X.block<3, 3>(0, 0) = maskslam::hat(Eigen::Vector3d(xi.tail<3>()));
  X.block<3, 1>(0, 3) = xi.head<3>();
  Eigen::Matrix4d term = Eigen::Matrix4d::Identity(), sum = Eigen::Matrix4d::Identity();
  for (int k = 1; k < 60; ++k) {
    term = term * X / double(k);
    sum += term;
  }
  return sum;
}

}  // namespace

TEST_CASE("SE3 exp matches the matrix power series", "[se3]") {
  std::mt19937 rng(7);
  for (double scale : {1e-9, 1e-4, 1e-2, 0.5, 1.5}) {
    for (int i = 0; i < 50; ++i) {
      const SE3d::Tangent xi = random_twist(rng, scale);
      REQUIRE((SE3d::exp(xi).matrix() - series_exp(xi)).cwiseAbs().maxCoeff() < 1e-12);
    }
  }
}

TEST_CASE("SE3 log inverts exp at all angle scales", "[se3]") {
  std::mt19937 rng(11);
  for (double scale : {0.0, 1e-12, 1e-6, 1e-3, 0.3, 1.0}) {
    for (int i = 0; i < 50; ++i) {
      SE3d::Tangent xi = random_twist(rng, scale);
      if (xi.tail<3>().norm() > 3.0) xi.tail<3>() *= 3.0 / xi.tail<3>().norm();
      REQUIRE((SE3d::exp(xi).log() - xi).norm() < 1e-10 * (1.0 + xi.norm()));
    }
  }
}

TEST_CASE("SE3 composition, inverse and action agree with 4x4 matrices", "[se3]") {
  std::mt19937 rng(3);
  for (int i = 0; i < 100; ++i) {
    const SE3d a = SE3d::exp(random_twist(rng, 1.0));
    const SE3d b = SE3d::exp(random_twist(rng, 1.0));
    const Eigen::Vector3d p(0.3, -1.2, 4.0);
    REQUIRE(((a * b).matrix() - a.matrix() * b.matrix()).cwiseAbs().maxCoeff() < 1e-12);
    REQUIRE((a.inverse().matrix() - a.matrix().inverse()).cwiseAbs().maxCoeff() < 1e-12);
    REQUIRE((a * p - (a.matrix() * p.homogeneous()).head<3>()).norm() < 1e-12);
    REQUIRE(std::abs((a * b).quaternion().norm() - 1.0) < 1e-15);
  }
}

TEST_CASE("SE3 interpolation follows the screw motion", "[se3]") {
  SE3d::Tangent xi;
  xi << 1.0, 0.0, 0.0, 0.0, 0.0, M_PI / 2;
  const SE3d a = SE3d::identity();
  const SE3d b = SE3d::exp(xi);
  REQUIRE((SE3d::interpolate(a, b, 0.0).matrix() - a.matrix()).norm() < 1e-12);
  REQUIRE((SE3d::interpolate(a, b, 1.0).matrix() - b.matrix()).norm() < 1e-12);
  const SE3d half = SE3d::interpolate(a, b, 0.5);
  REQUIRE(half.angle() == Approx(M_PI / 4).margin(1e-12));
  REQUIRE(((half * half).matrix() - b.matrix()).norm() < 1e-12);
}

TEST_CASE("SE3 from a rotation matrix keeps a unit quaternion", "[se3]") {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 3>(0, 0) = R;
  m.block<3, 1>(0, 3) = Eigen::Vector3d(1, 2, 3);
  const SE3d T = SE3d::from_matrix(m);
  REQUIRE((T.matrix() - m).norm() < 1e-12);
  REQUIRE(T.angle() == Approx(0.7).margin(1e-12));
}
