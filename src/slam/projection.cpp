#include "maskslam/slam/projection.hpp"

#include <cmath>

namespace maskslam::detail {

std::optional<ProjectedPoint> project_for_search(const Map& map, const MapPoint& point, const SE3d& T_camera_world,
                                                 const PinholeCamera& camera, float radius_factor) {
  const Eigen::Vector3d p_camera = T_camera_world * point.position_world;
  if (!(p_camera.z() > 0)) return std::nullopt;
  const Eigen::Vector2d uv = camera.project(p_camera);
  if (!camera.in_image(uv)) return std::nullopt;
  const Eigen::Vector3d ray = point.position_world - T_camera_world.inverse().translation();
  const double distance = ray.norm();
  if (point.max_distance > 0 && (distance < 0.8 * point.min_distance || distance > 1.2 * point.max_distance)) {
    return std::nullopt;
  }
  if (point.normal.squaredNorm() > 0 && ray.dot(point.normal) < 0.5 * distance * point.normal.norm()) return std::nullopt;
  ProjectedPoint projected;
  projected.pixel = cv::Point2f(float(uv.x()), float(uv.y()));
  projected.octave = map.predict_octave(point, distance);
  projected.radius = radius_factor * float(std::pow(map.scale_factor(), projected.octave));
  return projected;
}

cv::Mat stack_descriptors(const Map& map, const std::vector<MapPointId>& points) {
  cv::Mat descriptors(int(points.size()), kOrbDescriptorBytes, CV_8U);
  for (std::size_t i = 0; i < points.size(); ++i) map.point(points[i]).descriptor.copyTo(descriptors.row(int(i)));
  return descriptors;
}

}  // namespace maskslam::detail
