#pragma once

// Merging map points that are one and the same, shared by local mapping and loop closing. Internal to the
// SLAM core.

#include <vector>

#include "maskslam/geometry/camera.hpp"
#include "maskslam/slam/map.hpp"

namespace maskslam::detail {

/// Projects `points` into `target` at its current pose and, where a keypoint matches, merges: an
/// unassociated keypoint observes the point, an associated one means two points are one and the better
/// observed survives (ORB-SLAM's Fuse).
void fuse_into(Map& map, const PinholeCamera& camera, KeyFrameId target, const std::vector<MapPointId>& points);

/// The existing map points the keyframe observes, in keypoint order.
std::vector<MapPointId> points_of(const Map& map, KeyFrameId keyframe);

}  // namespace maskslam::detail
