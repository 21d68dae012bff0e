#include "point_fusion.hpp"

#include <cmath>

#include "maskslam/backend/bundle_problem.hpp"
#include "maskslam/slam/projection.hpp"

namespace maskslam::detail {
namespace {

/// Fusion searches this many octave-scaled pixels around a projection (ORB-SLAM's Fuse).
constexpr float kFusionRadius = 3.0f;

}  // namespace

void fuse_into(Map& map, const PinholeCamera& camera, KeyFrameId target, const std::vector<MapPointId>& points) {
  const KeyFrame& kf = map.keyframe(target);
  std::vector<ProjectedPoint> projected;
  std::vector<MapPointId> ids;
  for (MapPointId id : points) {
    if (!map.has_point(id) || map.point(id).observations.count(target)) continue;
    const auto search = project_for_search(map, map.point(id), kf.T_camera_world, camera, kFusionRadius);
    if (!search) continue;
    projected.push_back(*search);
    ids.push_back(id);
  }
  if (projected.empty()) return;
  const KeypointGrid grid(kf.keypoints, cv::Size(camera.width, camera.height));
  MatcherOptions options;
  options.max_distance = kStrictDistance;
  options.ratio = 1.0f;
  options.check_orientation = false;
  const std::vector<cv::DMatch> matches = match_by_projection(
      projected, stack_descriptors(map, ids), FeatureView(kf.keypoints, kf.descriptors), grid, options);
  const double scale_factor = map.scale_factor();
  for (const cv::DMatch& m : matches) {
    const MapPointId id = ids[std::size_t(m.queryIdx)];
    if (!map.has_point(id) || !map.has_keyframe(target)) continue;
    const KeyFrame& keyframe = map.keyframe(target);
    const cv::KeyPoint& kp = keyframe.keypoints[std::size_t(m.trainIdx)];
    const Eigen::Vector3d p_camera = keyframe.T_camera_world * map.point(id).position_world;
    const Eigen::Vector2d error = camera.project(p_camera) - Eigen::Vector2d(kp.pt.x, kp.pt.y);
    const double sigma = std::pow(scale_factor, kp.octave);
    if (error.squaredNorm() > kChi2TwoDof95 * sigma * sigma) continue;
    const MapPointId existing = keyframe.map_points[std::size_t(m.trainIdx)];
    if (existing != kNoMapPoint && map.has_point(existing)) {
      if (existing == id) continue;
      if (map.point(existing).observations.size() >= map.point(id).observations.size()) {
        map.replace_map_point(id, existing);
      } else {
        map.replace_map_point(existing, id);
      }
    } else if (!map.point(id).observations.count(target)) {
      map.add_observation(id, target, m.trainIdx);
    }
  }
}

std::vector<MapPointId> points_of(const Map& map, KeyFrameId keyframe) {
  std::vector<MapPointId> points;
  for (MapPointId point : map.keyframe(keyframe).map_points) {
    if (point != kNoMapPoint && map.has_point(point)) points.push_back(point);
  }
  return points;
}

}  // namespace maskslam::detail
