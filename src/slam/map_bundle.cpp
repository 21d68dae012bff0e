#include "maskslam/slam/map_bundle.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <unordered_map>

namespace maskslam::detail {

MapBundle build_bundle(const Map& map, const PinholeCamera& camera, const std::vector<KeyFrameId>& free_keyframes,
                       const std::vector<KeyFrameId>& fixed_ids) {
  MapBundle bundle;
  bundle.problem.camera = camera;
  std::set<MapPointId> points;
  for (KeyFrameId id : free_keyframes) {
    for (MapPointId point : map.keyframe(id).map_points) {
      if (point != kNoMapPoint && map.has_point(point)) points.insert(point);
    }
  }
  std::set<KeyFrameId> free(free_keyframes.begin(), free_keyframes.end());
  std::set<KeyFrameId> observers = free;
  for (MapPointId point : points) {
    for (const auto& [keyframe, index] : map.point(point).observations) observers.insert(keyframe);
  }
  std::unordered_map<KeyFrameId, std::size_t> keyframe_slot;
  for (KeyFrameId id : observers) {
    const bool fixed = !free.count(id) || std::find(fixed_ids.begin(), fixed_ids.end(), id) != fixed_ids.end();
    keyframe_slot[id] = bundle.problem.keyframes.size();
    bundle.problem.keyframes.push_back({map.keyframe(id).T_camera_world, fixed});
    bundle.keyframe_ids.push_back(id);
  }
  const double scale_factor = map.scale_factor();
  for (MapPointId point : points) {
    const std::size_t point_slot = bundle.problem.points.size();
    const MapPoint& p = map.point(point);
    bundle.problem.points.push_back({p.position_world, false});
    bundle.point_ids.push_back(point);
    for (const auto& [keyframe, index] : p.observations) {
      const cv::KeyPoint& kp = map.keyframe(keyframe).keypoints[std::size_t(index)];
      bundle.problem.observations.push_back({keyframe_slot.at(keyframe), point_slot,
                                             Eigen::Vector2d(kp.pt.x, kp.pt.y), std::pow(scale_factor, kp.octave)});
      bundle.keypoint_indices.push_back(index);
    }
  }
  return bundle;
}

MapBundle build_global_bundle(const Map& map, const PinholeCamera& camera) {
  if (map.keyframe_count() < 2) return {};
  std::vector<KeyFrameId> all;
  for (const auto& [id, keyframe] : map.keyframes()) all.push_back(id);
  return build_bundle(map, camera, all, {all.front()});
}

int apply_bundle(Map& map, const MapBundle& bundle, const BundleSummary& summary) {
  if (!summary.usable) return 0;
  for (std::size_t k = 0; k < bundle.keyframe_ids.size(); ++k) {
    if (bundle.problem.keyframes[k].fixed || !map.has_keyframe(bundle.keyframe_ids[k])) continue;
    map.keyframe(bundle.keyframe_ids[k]).T_camera_world = bundle.problem.keyframes[k].T_camera_world;
  }
  for (std::size_t j = 0; j < bundle.point_ids.size(); ++j) {
    if (map.has_point(bundle.point_ids[j])) map.point(bundle.point_ids[j]).position_world = bundle.problem.points[j].p_world;
  }
  int erased = 0;
  for (std::size_t o = 0; o < bundle.problem.observations.size() && o < summary.inlier.size(); ++o) {
    if (summary.inlier[o]) continue;
    const MapPointId point = bundle.point_ids[bundle.problem.observations[o].point];
    const KeyFrameId keyframe = bundle.keyframe_ids[bundle.problem.observations[o].keyframe];
    if (!map.has_point(point)) continue;
    const auto& observations = map.point(point).observations;
    const auto it = observations.find(keyframe);
    // The mapper may have re-associated the keypoint while the problem was being solved.
    if (it == observations.end() || it->second != bundle.keypoint_indices[o]) continue;
    map.erase_observation(point, keyframe);
    ++erased;
  }
  for (MapPointId point : bundle.point_ids) {
    if (map.has_point(point)) map.update_normal_and_depth(point);
  }
  return erased;
}

}  // namespace maskslam::detail
