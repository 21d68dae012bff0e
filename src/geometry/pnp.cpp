#include "maskslam/geometry/pnp.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <complex>
#include <sstream>

namespace maskslam {

namespace detail {

std::vector<double> real_polynomial_roots(std::span<const double> coefficients) {
  std::size_t first = 0;
  const double largest = std::abs(*std::max_element(coefficients.begin(), coefficients.end(),
                                                    [](double a, double b) { return std::abs(a) < std::abs(b); }));
  while (first < coefficients.size() && !(std::abs(coefficients[first]) > 1e-14 * largest)) ++first;
  std::vector<double> roots;
  const auto degree = static_cast<Eigen::Index>(coefficients.size() - first) - 1;
  if (degree < 1) return roots;
  const std::span<const double> c = coefficients.subspan(first);
  Eigen::MatrixXd companion = Eigen::MatrixXd::Zero(degree, degree);
  for (Eigen::Index j = 0; j < degree; ++j) companion(0, j) = -c[static_cast<std::size_t>(j + 1)] / c[0];
  for (Eigen::Index i = 1; i < degree; ++i) companion(i, i - 1) = 1.0;
  const Eigen::EigenSolver<Eigen::MatrixXd> solver(companion, false);
  if (solver.info() != Eigen::Success) return roots;
  for (const std::complex<double>& z : solver.eigenvalues()) {
    if (!(std::abs(z.imag()) <= 1e-6 * (1.0 + std::abs(z.real())))) continue;
    double x = z.real();
    for (int iteration = 0; iteration < 3; ++iteration) {
      double value = 0.0, derivative = 0.0;
      for (const double coefficient : c) {
        derivative = derivative * x + value;
        value = value * x + coefficient;
      }
      if (!(std::abs(derivative) > 0)) break;
      x -= value / derivative;
    }
    if (std::isfinite(x)) roots.push_back(x);
  }
  return roots;
}

std::optional<Eigen::Matrix3d> triangle_frame(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                              const Eigen::Vector3d& p2) {
  const Eigen::Vector3d e1 = p1 - p0;
  const Eigen::Vector3d normal = e1.cross(p2 - p0);
  if (!(normal.norm() > 1e-12 * e1.squaredNorm()) || !(e1.norm() > 0)) return std::nullopt;
  Eigen::Matrix3d frame;
  frame.col(0) = e1.normalized();
  frame.col(2) = normal.normalized();
  frame.col(1) = frame.col(2).cross(frame.col(0));
  return frame;
}

bool reprojection_residual(const SE3d& T_camera_world, const Eigen::Vector3d& p_world,
                           const Eigen::Vector2d& observed, Eigen::Vector2d& residual,
                           Eigen::Matrix<double, 2, 6>* jacobian) {
  const Eigen::Vector3d p = T_camera_world * p_world;
  if (!(p.z() > 0)) return false;
  const double inv_z = 1.0 / p.z();
  residual = Eigen::Vector2d(p.x() * inv_z, p.y() * inv_z) - observed;
  if (jacobian) {
    Eigen::Matrix<double, 2, 3> d_projection;
    d_projection << inv_z, 0, -p.x() * inv_z * inv_z, 0, inv_z, -p.y() * inv_z * inv_z;
    jacobian->leftCols<3>() = d_projection;
    jacobian->rightCols<3>() = -d_projection * hat(p);
  }
  return true;
}

}  // namespace detail

std::vector<SE3d> p3p(const std::array<Eigen::Vector3d, 3>& points_world,
                      const std::array<Eigen::Vector3d, 3>& bearings) {
  std::vector<SE3d> poses;
  const auto world_frame = detail::triangle_frame(points_world[0], points_world[1], points_world[2]);
  if (!world_frame) return poses;
  std::array<Eigen::Vector3d, 3> j;
  for (int i = 0; i < 3; ++i) {
    const double norm = bearings[static_cast<std::size_t>(i)].norm();
    if (!(norm > 0) || !std::isfinite(norm)) return poses;
    j[static_cast<std::size_t>(i)] = bearings[static_cast<std::size_t>(i)] / norm;
  }
  const double a2 = (points_world[1] - points_world[2]).squaredNorm();
  const double b2 = (points_world[0] - points_world[2]).squaredNorm();
  const double c2 = (points_world[0] - points_world[1]).squaredNorm();
  const double ca = j[1].dot(j[2]), cb = j[0].dot(j[2]), cg = j[0].dot(j[1]);

  // With s2 = u s1 and s3 = v s1 the three laws of cosines reduce to a quartic in v.
  const double q1 = (a2 - c2) / b2, q2 = (a2 + c2) / b2, q3 = (b2 - c2) / b2, q4 = (b2 - a2) / b2;
  const double r1 = c2 / b2, r2 = a2 / b2;
  const double coefficients[5] = {
      (q1 - 1) * (q1 - 1) - 4 * r1 * ca * ca,
      4 * (q1 * (1 - q1) * cb - (1 - q2) * ca * cg + 2 * r1 * ca * ca * cb),
      2 * (q1 * q1 - 1 + 2 * q1 * q1 * cb * cb + 2 * q3 * ca * ca - 4 * q2 * ca * cb * cg + 2 * q4 * cg * cg),
      4 * (-q1 * (1 + q1) * cb + 2 * r2 * cg * cg * cb - (1 - q2) * ca * cg),
      (1 + q1) * (1 + q1) - 4 * r2 * cg * cg};

  for (const double v : detail::real_polynomial_roots(coefficients)) {
    const double u_denominator = 2 * (cg - v * ca);
    if (!(std::abs(u_denominator) > 1e-14)) continue;
    const double u = ((q1 - 1) * v * v - 2 * q1 * cb * v + 1 + q1) / u_denominator;
    const double s1_sq = b2 / (1 + v * v - 2 * v * cb);
    if (!(s1_sq > 0) || !(u > 0) || !(v > 0)) continue;
    Eigen::Vector3d s(std::sqrt(s1_sq), u * std::sqrt(s1_sq), v * std::sqrt(s1_sq));
    // A few Newton steps on the three laws of cosines remove the rounding of the quartic route.
    for (int iteration = 0; iteration < 3; ++iteration) {
      const Eigen::Vector3d f(s[1] * s[1] + s[2] * s[2] - 2 * s[1] * s[2] * ca - a2,
                              s[0] * s[0] + s[2] * s[2] - 2 * s[0] * s[2] * cb - b2,
                              s[0] * s[0] + s[1] * s[1] - 2 * s[0] * s[1] * cg - c2);
      Eigen::Matrix3d J;
      J << 0, 2 * (s[1] - s[2] * ca), 2 * (s[2] - s[1] * ca), 2 * (s[0] - s[2] * cb), 0, 2 * (s[2] - s[0] * cb),
          2 * (s[0] - s[1] * cg), 2 * (s[1] - s[0] * cg), 0;
      const Eigen::FullPivLU<Eigen::Matrix3d> lu(J);
      if (!lu.isInvertible()) break;
      s -= lu.solve(f);
    }
    if (!s.allFinite() || !(s.minCoeff() > 0)) continue;
    const std::array<Eigen::Vector3d, 3> p_camera = {s[0] * j[0], s[1] * j[1], s[2] * j[2]};
    const auto camera_frame = detail::triangle_frame(p_camera[0], p_camera[1], p_camera[2]);
    if (!camera_frame) continue;
    const Eigen::Matrix3d R = *camera_frame * world_frame->transpose();
    poses.emplace_back(R, Eigen::Vector3d(p_camera[0] - R * points_world[0]));
  }
  return poses;
}

PoseRefinementResult refine_pose(const SE3d& T_camera_world, std::span<const Eigen::Vector3d> points_world,
                                 std::span<const Eigen::Vector2d> observed, std::span<const char> use,
                                 const PoseRefinementOptions& options) {
  if (points_world.size() != observed.size() || (!use.empty() && use.size() != observed.size())) {
    std::ostringstream message;
    message << "refine_pose: " << points_world.size() << " points, " << observed.size() << " observations, "
            << use.size() << " flags";
    throw InputError(message.str());
  }
  if (!(options.huber_delta > 0)) {
    std::ostringstream message;
    message << "PoseRefinementOptions::huber_delta = " << options.huber_delta << " must be positive";
    throw InputError(message.str());
  }
  // One normalized unit is about a focal length of pixels: far off the image for any point behind it.
  constexpr double kBehindCameraError = 1.0;
  return detail::refine_pose_with(
      T_camera_world, observed.size(), use, options, kBehindCameraError,
      [&](std::size_t i, const SE3d& T, Eigen::Vector2d& r, Eigen::Matrix<double, 2, 6>* J) {
        return detail::reprojection_residual(T, points_world[i], observed[i], r, J);
      });
}

const char* to_string(PnpStatus status) {
  switch (status) {
    case PnpStatus::Ok: return "ok";
    case PnpStatus::TooFewPoints: return "fewer than four correspondences";
    case PnpStatus::NoModel: return "no P3P sample gave a pose";
    case PnpStatus::TooFewInliers: return "too few inliers";
  }
  return "unknown";
}

namespace detail {

struct PnpEstimator {
  using Model = SE3d;
  std::span<const Eigen::Vector3d> points_world;
  std::span<const Eigen::Vector2d> observed;
  double max_error_sq;
  int sample_size() const { return 3; }
  int num_data() const { return static_cast<int>(observed.size()); }
  void minimal_solve(const std::vector<int>& sample, std::vector<Model>& models) const {
    std::array<Eigen::Vector3d, 3> p, b;
    for (std::size_t k = 0; k < 3; ++k) {
      const auto i = static_cast<std::size_t>(sample[k]);
      p[k] = points_world[i];
      b[k] = observed[i].homogeneous();
    }
    for (const SE3d& pose : p3p(p, b)) models.push_back(pose);
  }
  // MSAC: inliers add max_error^2 - error^2, so among poses with equal support the tighter one wins.
  double score(const Model& T_camera_world, std::vector<char>& inliers) const {
    inliers.assign(observed.size(), 0);
    double score = 0.0;
    Eigen::Vector2d r;
    for (std::size_t i = 0; i < observed.size(); ++i) {
      if (!reprojection_residual(T_camera_world, points_world[i], observed[i], r, nullptr)) continue;
      const double e2 = r.squaredNorm();
      if (!(e2 < max_error_sq)) continue;
      inliers[i] = 1;
      score += max_error_sq - e2;
    }
    return score;
  }
};

}  // namespace detail

PnpResult solve_pnp_ransac(std::span<const Eigen::Vector3d> points_world,
                           std::span<const Eigen::Vector2d> observed, const PnpOptions& options) {
  if (points_world.size() != observed.size()) {
    std::ostringstream message;
    message << "solve_pnp_ransac: " << points_world.size() << " world points but " << observed.size()
            << " observations";
    throw InputError(message.str());
  }
  if (!(options.max_error > 0) || !std::isfinite(options.max_error)) {
    std::ostringstream message;
    message << "PnpOptions::max_error = " << options.max_error << " must be positive and finite";
    throw InputError(message.str());
  }
  PnpResult result;
  result.inliers.assign(observed.size(), 0);
  if (observed.size() < 4) return result;

  const detail::PnpEstimator estimator{points_world, observed, options.max_error * options.max_error};
  const RansacResult<SE3d> sample = ransac(estimator, options.ransac);
  result.iterations = sample.iterations;
  if (!sample.success) {
    result.status = PnpStatus::NoModel;
    return result;
  }
  result.T_camera_world = sample.model;
  result.inliers = sample.inliers;
  if (options.refine) {
    constexpr int kRounds = 2;
    for (int round = 0; round < kRounds; ++round) {
      const PoseRefinementResult refined = refine_pose(result.T_camera_world, points_world, observed, result.inliers,
                                                       PoseRefinementOptions{10, options.max_error});
      result.T_camera_world = refined.T_camera_world;
      estimator.score(result.T_camera_world, result.inliers);
    }
  }
  result.num_inliers = static_cast<int>(std::count(result.inliers.begin(), result.inliers.end(), char(1)));
  result.status = result.num_inliers >= options.min_inliers ? PnpStatus::Ok : PnpStatus::TooFewInliers;
  return result;
}

}  // namespace maskslam
