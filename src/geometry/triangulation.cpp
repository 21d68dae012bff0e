#include "maskslam/geometry/triangulation.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <limits>

namespace maskslam {

std::optional<Eigen::Vector3d> triangulate(std::span<const TriangulationView> views) {
  if (views.size() < 2) return std::nullopt;
  Eigen::MatrixXd A(3 * views.size(), 4);
  for (std::size_t i = 0; i < views.size(); ++i) {
    const double norm = views[i].ray.norm();
    if (!(norm > 0) || !std::isfinite(norm)) return std::nullopt;
    const Eigen::Matrix<double, 3, 4> P = views[i].T_camera_world.matrix3x4();
    A.middleRows<3>(3 * static_cast<Eigen::Index>(i)) = hat(Eigen::Vector3d(views[i].ray / norm)) * P;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  // Rows are unit-scaled, so |w| against |xyz| measures how far from infinity the point is.
  if (!(std::abs(X[3]) > 1e-12 * X.head<3>().norm())) return std::nullopt;
  const Eigen::Vector3d p_world = X.head<3>() / X[3];
  if (!p_world.allFinite()) return std::nullopt;
  return p_world;
}

std::optional<Eigen::Vector3d> triangulate(const SE3d& T_camera1_world, const Eigen::Vector3d& ray1,
                                           const SE3d& T_camera2_world, const Eigen::Vector3d& ray2) {
  const TriangulationView views[2] = {{T_camera1_world, ray1}, {T_camera2_world, ray2}};
  return triangulate(views);
}

std::optional<Eigen::Vector3d> triangulate_checked(const SE3d& T_camera1_world, const Eigen::Vector2d& x1,
                                                   const SE3d& T_camera2_world, const Eigen::Vector2d& x2,
                                                   const TriangulationChecks& checks) {
  const std::optional<Eigen::Vector3d> p_world =
      triangulate(T_camera1_world, x1.homogeneous(), T_camera2_world, x2.homogeneous());
  if (!p_world) return std::nullopt;
  if (!(depth_in(T_camera1_world, *p_world) > 0) || !(depth_in(T_camera2_world, *p_world) > 0)) return std::nullopt;
  if (!(parallax_cosine(*p_world, T_camera1_world, T_camera2_world) < checks.max_parallax_cosine)) return std::nullopt;
  if (!(reprojection_error_sq(T_camera1_world, *p_world, x1) <= checks.max_reprojection_error_sq)) return std::nullopt;
  if (!(reprojection_error_sq(T_camera2_world, *p_world, x2) <= checks.max_reprojection_error_sq)) return std::nullopt;
  return p_world;
}

}  // namespace maskslam
