#pragma once

// Where a map point should appear in a frame, and how far to search for it: the tracker's and the mapper's
// projection search, public so that bench/ times the code the system runs (namespace detail: no stable API).

#include <optional>

#include "maskslam/features/matcher.hpp"
#include "maskslam/geometry/camera.hpp"
#include "maskslam/slam/map.hpp"

namespace maskslam::detail {

/// ORB-SLAM's descriptor threshold (TH_LOW) for matching that no geometry guides.
inline constexpr int kStrictDistance = 50;
/// The looser one (TH_HIGH) for searches the geometry guides.
inline constexpr int kGuidedDistance = 100;

/// The point's projection into a camera at T_camera_world, when it lies in front, inside the image, within
/// its scale-invariance distances (with ORB-SLAM's 0.8 / 1.2 slack) and seen at most 60 degrees off its
/// mean viewing direction. The radius is radius_factor x the predicted octave's scale.
std::optional<ProjectedPoint> project_for_search(const Map& map, const MapPoint& point, const SE3d& T_camera_world,
                                                 const PinholeCamera& camera, float radius_factor);

/// Stacks the descriptors of the given points, one row each, as the matcher takes them.
cv::Mat stack_descriptors(const Map& map, const std::vector<MapPointId>& points);

}  // namespace maskslam::detail
