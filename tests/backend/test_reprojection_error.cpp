#include <ceres/autodiff_cost_function.h>

#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <catch2/catch.hpp>
#include <random>

#include "maskslam/backend/reprojection_error.hpp"
#include "maskslam/testing/synthetic_bundle.hpp"

using maskslam::ReprojectionError;

namespace {

using Cost = ceres::AutoDiffCostFunction<ReprojectionError, 2, 4, 3, 3>;

struct Blocks {
  std::array<double, 4> q;
  std::array<double, 3> t;
  std::array<double, 3> p;
};

Eigen::Vector2d evaluate(const ReprojectionError& error, const Blocks& blocks) {
  Eigen::Vector2d r;
  error(blocks.q.data(), blocks.t.data(), blocks.p.data(), r.data());
  return r;
}

// Central differences of the functor in double over the ambient coordinates of block `which`.
template <std::size_t N>
Eigen::Matrix<double, 2, int(N)> numeric_jacobian(const ReprojectionError& error, Blocks blocks,
                                                  std::array<double, N> Blocks::*which) {
  constexpr double kStep = 1e-6;
  Eigen::Matrix<double, 2, int(N)> J;
  for (std::size_t k = 0; k < N; ++k) {
    Blocks plus = blocks;
    Blocks minus = blocks;
    (plus.*which)[k] += kStep;
    (minus.*which)[k] -= kStep;
    J.col(int(k)) = (evaluate(error, plus) - evaluate(error, minus)) / (2 * kStep);
  }
  return J;
}

struct RandomObservation {
  maskslam::SE3d T_camera_world;
  Eigen::Vector3d p_camera;
  Eigen::Vector2d pixel;
  double sigma;
  Blocks blocks;
};

// A random pose and a point 3-8 m in front of it, within the field of view, observed with pixel noise at
// one of four octaves' sigma.
RandomObservation random_observation(const maskslam::PinholeCamera& camera, std::mt19937& rng, int trial) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  maskslam::SE3d::Tangent xi;
  for (int k = 0; k < 6; ++k) xi[k] = 0.3 * gauss(rng);
  const maskslam::SE3d T_camera_world = maskslam::SE3d::exp(xi);
  const Eigen::Vector3d p_camera(gauss(rng), 0.7 * gauss(rng), 3.0 + 5.0 * std::abs(gauss(rng)) / 3.0);
  const Eigen::Vector3d p_world = T_camera_world.inverse() * p_camera;
  const Eigen::Vector2d pixel = camera.project(p_camera) + Eigen::Vector2d(gauss(rng), gauss(rng));
  const Eigen::Quaterniond& q = T_camera_world.quaternion();
  return {T_camera_world, p_camera, pixel, std::pow(1.2, trial % 4),
          Blocks{{q.x(), q.y(), q.z(), q.w()},
                 {T_camera_world.translation().x(), T_camera_world.translation().y(), T_camera_world.translation().z()},
                 {p_world.x(), p_world.y(), p_world.z()}}};
}

// A residual with its three Jacobians (row-major, as Ceres lays them out).
struct Evaluated {
  Eigen::Vector2d residual;
  Eigen::Matrix<double, 2, 4, Eigen::RowMajor> J_q;
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> J_t;
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> J_p;
};

// Ceres' automatic differentiation of the functor; nullopt when Ceres reports a failed evaluation.
std::optional<Evaluated> autodiff(const maskslam::PinholeCamera& camera, const Eigen::Vector2d& pixel, double sigma,
                                  const Blocks& blocks) {
  const Cost cost(new ReprojectionError(camera, pixel, sigma));
  Evaluated out;
  const double* parameters[] = {blocks.q.data(), blocks.t.data(), blocks.p.data()};
  double* jacobians[] = {out.J_q.data(), out.J_t.data(), out.J_p.data()};
  if (!cost.Evaluate(parameters, out.residual.data(), jacobians)) return std::nullopt;
  return out;
}

// Central differences of the functor for all three blocks.
struct Numeric {
  Eigen::Matrix<double, 2, 4> J_q;
  Eigen::Matrix<double, 2, 3> J_t;
  Eigen::Matrix<double, 2, 3> J_p;
};

Numeric numeric_jacobians(const ReprojectionError& error, const Blocks& blocks) {
  return {numeric_jacobian(error, blocks, &Blocks::q), numeric_jacobian(error, blocks, &Blocks::t),
          numeric_jacobian(error, blocks, &Blocks::p)};
}

}  // namespace

TEST_CASE("reprojection error: value is the whitened pixel difference", "[backend][reprojection]") {
  const maskslam::PinholeCamera camera = maskslam::synthetic_camera();
  const maskslam::SE3d T_camera_world(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized())),
                                      Eigen::Vector3d(0.1, -0.2, 0.5));
  const Eigen::Vector3d p_world(0.4, 0.3, 5.0);
  const Eigen::Vector2d uv = camera.project(Eigen::Vector3d(T_camera_world * p_world));
  const Eigen::Vector2d pixel = uv + Eigen::Vector2d(3.0, -1.5);
  const ReprojectionError error(camera, pixel, 1.5);
  const Eigen::Quaterniond& q = T_camera_world.quaternion();
  const Blocks blocks{
      {q.x(), q.y(), q.z(), q.w()},
      {T_camera_world.translation().x(), T_camera_world.translation().y(), T_camera_world.translation().z()},
      {p_world.x(), p_world.y(), p_world.z()}};
  const Eigen::Vector2d r = evaluate(error, blocks);
  CHECK(r.x() == Approx(-2.0).epsilon(1e-12));
  CHECK(r.y() == Approx(1.0).epsilon(1e-12));
  CHECK(ReprojectionError::reprojection_depth(blocks.q.data(), blocks.t.data(), blocks.p.data()) ==
        Approx((T_camera_world * p_world).z()));
}

TEST_CASE("reprojection error: Ceres autodiff Jacobians match numeric differentiation", "[backend][reprojection]") {
  const maskslam::PinholeCamera camera = maskslam::synthetic_camera();
  std::mt19937 rng(17);
  for (int trial = 0; trial < 20; ++trial) {
    const auto [T_camera_world, p_camera, pixel, sigma, blocks] = random_observation(camera, rng, trial);
    const std::optional<Evaluated> automatic = autodiff(camera, pixel, sigma, blocks);
    REQUIRE(automatic);
    const auto& [residual, J_q, J_t, J_p] = *automatic;

    const ReprojectionError error(camera, pixel, sigma);
    CHECK((residual - evaluate(error, blocks)).norm() < 1e-12);
    const Numeric numeric = numeric_jacobians(error, blocks);
    CHECK((Eigen::Matrix<double, 2, 4>(J_q) - numeric.J_q).norm() < 1e-5 * (1 + numeric.J_q.norm()));
    CHECK((Eigen::Matrix<double, 2, 3>(J_t) - numeric.J_t).norm() < 1e-5 * (1 + numeric.J_t.norm()));
    CHECK((Eigen::Matrix<double, 2, 3>(J_p) - numeric.J_p).norm() < 1e-5 * (1 + numeric.J_p.norm()));
    // And the point Jacobian against the camera's analytic one: d r / d p_world = J_project R / sigma.
    const Eigen::Matrix<double, 2, 3> analytic = camera.project_jacobian(p_camera) * T_camera_world.rotation() / sigma;
    CHECK((Eigen::Matrix<double, 2, 3>(J_p) - analytic).norm() < 1e-9 * (1 + analytic.norm()));
  }
}

TEST_CASE("reprojection error: the written-out Jacobians match numeric differentiation on the manifold",
          "[backend][reprojection]") {
  const maskslam::PinholeCamera camera = maskslam::synthetic_camera();
  std::mt19937 rng(23);
  for (int trial = 0; trial < 20; ++trial) {
    const auto [T_camera_world, p_camera, pixel, sigma, blocks] = random_observation(camera, rng, trial);
    const Eigen::Quaterniond& q = T_camera_world.quaternion();
    const ReprojectionError error(camera, pixel, sigma);

    Eigen::Matrix<double, 2, 4, Eigen::RowMajor> J_q;
    Eigen::Matrix<double, 2, 3, Eigen::RowMajor> J_t;
    Eigen::Matrix<double, 2, 3, Eigen::RowMajor> J_p;
    Eigen::Vector2d residual;
    REQUIRE(error.evaluate_with_jacobians(blocks.q.data(), blocks.t.data(), blocks.p.data(), residual.data(),
                                          J_q.data(), J_t.data(), J_p.data()));
    CHECK((residual - evaluate(error, blocks)).norm() < 1e-9);
    // The functor normalises its quaternion, so its numeric Jacobian has no radial part; the written-out one
    // must agree along the tangent of the unit sphere, the projector I - q q^T.
    const Eigen::Vector4d q_vector(q.x(), q.y(), q.z(), q.w());
    const Eigen::Matrix4d tangent = Eigen::Matrix4d::Identity() - q_vector * q_vector.transpose();
    const Numeric numeric = numeric_jacobians(error, blocks);
    CHECK((Eigen::Matrix<double, 2, 4>(J_q) * tangent - numeric.J_q).norm() < 1e-5 * (1 + numeric.J_q.norm()));
    CHECK((Eigen::Matrix<double, 2, 3>(J_t) - numeric.J_t).norm() < 1e-5 * (1 + numeric.J_t.norm()));
    CHECK((Eigen::Matrix<double, 2, 3>(J_p) - numeric.J_p).norm() < 1e-5 * (1 + numeric.J_p.norm()));

    // Against Ceres' automatic differentiation of the functor, to rounding: the solver's steps must not
    // depend on which of the two evaluates the residual.
    const std::optional<Evaluated> automatic = autodiff(camera, pixel, sigma, blocks);
    REQUIRE(automatic);
    CHECK((Eigen::Matrix<double, 2, 4>(J_q - automatic->J_q) * tangent).norm() < 1e-9 * (1 + automatic->J_q.norm()));
    CHECK((J_t - automatic->J_t).norm() < 1e-9 * (1 + automatic->J_t.norm()));
    CHECK((J_p - automatic->J_p).norm() < 1e-9 * (1 + automatic->J_p.norm()));

    // Only the requested Jacobians are written (Ceres asks for none of a constant block).
    Eigen::Matrix<double, 2, 3, Eigen::RowMajor> point_only;
    REQUIRE(error.evaluate_with_jacobians(blocks.q.data(), blocks.t.data(), blocks.p.data(), residual.data(), nullptr,
                                          nullptr, point_only.data()));
    CHECK(point_only == J_p);
  }
  // A point in the camera's plane has no projection: reported, not evaluated.
  const ReprojectionError error(camera, Eigen::Vector2d(320, 240), 1.0);
  const std::array<double, 4> identity{0, 0, 0, 1};
  const std::array<double, 3> zero{0, 0, 0};
  const std::array<double, 3> in_plane{1.0, 0.5, 0.0};
  double residual[2];
  CHECK_FALSE(error.evaluate_with_jacobians(identity.data(), zero.data(), in_plane.data(), residual, nullptr, nullptr,
                                            nullptr));
}
