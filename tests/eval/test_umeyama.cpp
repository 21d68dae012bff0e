#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <random>

#include "maskslam/error.hpp"
#include "maskslam/geometry/umeyama.hpp"

using maskslam::AlignmentModel;
using maskslam::umeyama_alignment;

namespace {

Eigen::Matrix3Xd random_points(std::mt19937& rng, int n) {
  std::normal_distribution<double> gauss(0.0, 2.0);
  Eigen::Matrix3Xd points(3, n);
  for (int i = 0; i < n; ++i) points.col(i) = Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
  return points;
}

Eigen::Matrix3d rotation_about(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

}  // namespace

TEST_CASE("umeyama recovers a known similarity exactly", "[eval][umeyama]") {
  std::mt19937 rng(7);
  const Eigen::Matrix3Xd source = random_points(rng, 20);
  const Eigen::Matrix3d R = rotation_about({0.3, -1.0, 0.5}, 2.4);
  const Eigen::Vector3d t(4.0, -2.0, 0.5);
  const double scale = 0.37;
  const Eigen::Matrix3Xd target = ((scale * R) * source).colwise() + t;

  const auto sim3 = umeyama_alignment(source, target, AlignmentModel::kSim3);
  CHECK(sim3.scale() == Approx(scale).epsilon(1e-12));
  CHECK((sim3.rotation() - R).norm() < 1e-12);
  CHECK((sim3.translation() - t).norm() < 1e-12);
  for (int i = 0; i < source.cols(); ++i) CHECK((sim3 * Eigen::Vector3d(source.col(i)) - target.col(i)).norm() < 1e-12);

  const Eigen::Matrix3Xd rigid_target = (R * source).colwise() + t;
  const auto se3 = umeyama_alignment(source, rigid_target, AlignmentModel::kSE3);
  CHECK(se3.scale() == 1.0);
  CHECK((se3.rotation() - R).norm() < 1e-12);
  CHECK((se3.translation() - t).norm() < 1e-12);
  CHECK((se3.to_se3().rotation() - R).norm() < 1e-12);
}

TEST_CASE("umeyama matches Eigen::umeyama on noisy points", "[eval][umeyama]") {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.3);
  const Eigen::Matrix3Xd source = random_points(rng, 50);
  Eigen::Matrix3Xd target = ((1.8 * rotation_about({1, 2, 3}, 0.7)) * source).colwise() + Eigen::Vector3d(1, 2, 3);
  for (int i = 0; i < target.cols(); ++i) target.col(i) += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));

  for (const bool with_scale : {true, false}) {
    const Eigen::Matrix4d reference = Eigen::umeyama(source, target, with_scale);
    const auto ours = umeyama_alignment(source, target, with_scale ? AlignmentModel::kSim3 : AlignmentModel::kSE3);
    const double scale = reference.block<3, 3>(0, 0).col(0).norm();
    CHECK(ours.scale() == Approx(scale).epsilon(1e-10));
    CHECK((ours.matrix().block<3, 3>(0, 0) - reference.block<3, 3>(0, 0)).norm() < 1e-10);
    CHECK((ours.translation() - reference.block<3, 1>(0, 3)).norm() < 1e-10);
  }
}

TEST_CASE("umeyama returns a rotation, not a reflection, for mirrored points", "[eval][umeyama]") {
  std::mt19937 rng(3);
  const Eigen::Matrix3Xd source = random_points(rng, 30);
  // A mirror image cannot be reached by a rotation: the unconstrained SVD solution has det = -1.
  const Eigen::Matrix3d mirror = Eigen::Vector3d(-1.0, 1.0, 1.0).asDiagonal();
  const Eigen::Matrix3Xd target = mirror * source;
  for (const AlignmentModel model : {AlignmentModel::kSE3, AlignmentModel::kSim3}) {
    const auto fit = umeyama_alignment(source, target, model);
    CHECK(fit.rotation().determinant() == Approx(1.0).epsilon(1e-12));
    CHECK((fit.rotation() * fit.rotation().transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-12);
    const Eigen::Matrix4d reference = Eigen::umeyama(source, target, model == AlignmentModel::kSim3);
    CHECK((fit.matrix().block<3, 3>(0, 0) - reference.block<3, 3>(0, 0)).norm() < 1e-10);
  }
}

TEST_CASE("umeyama rejects unusable input", "[eval][umeyama]") {
  const Eigen::Matrix3Xd three = Eigen::Matrix3Xd::Random(3, 3);
  CHECK_THROWS_AS(umeyama_alignment(three, Eigen::Matrix3Xd::Random(3, 4), AlignmentModel::kSE3), maskslam::InputError);
  CHECK_THROWS_AS(umeyama_alignment(three.leftCols(2), three.leftCols(2), AlignmentModel::kSE3), maskslam::InputError);
  Eigen::Matrix3Xd with_nan = three;
  with_nan(1, 1) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(umeyama_alignment(with_nan, three, AlignmentModel::kSE3), maskslam::InputError);
  const Eigen::Matrix3Xd coincident = Eigen::Vector3d(1, 2, 3).replicate(1, 5);
  CHECK_THROWS_WITH(umeyama_alignment(coincident, Eigen::Matrix3Xd::Random(3, 5), AlignmentModel::kSim3),
                    Catch::Contains("coincide"));
}
