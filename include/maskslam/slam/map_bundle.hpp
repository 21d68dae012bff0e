#pragma once

// Moving map state into a backend's BundleProblem and the solution back, as the mapper and the loop closer do;
// public so that bench/ times the code the system runs (namespace detail: no stable API).

#include <vector>

#include "maskslam/backend/bundle_problem.hpp"
#include "maskslam/slam/map.hpp"

namespace maskslam::detail {

/// A bundle problem plus which map keyframe / point / keypoint each of its entries came from.
struct MapBundle {
  BundleProblem problem;
  std::vector<KeyFrameId> keyframe_ids;
  std::vector<MapPointId> point_ids;
  std::vector<int> keypoint_indices;  // per observation
};

/// Every point seen by `free_keyframes`, those keyframes free, and every other keyframe observing the
/// points fixed. `fixed_ids` are kept fixed even when listed as free (the gauge).
MapBundle build_bundle(const Map& map, const PinholeCamera& camera, const std::vector<KeyFrameId>& free_keyframes,
                       const std::vector<KeyFrameId>& fixed_ids);

/// Every keyframe free but the oldest, which pins the gauge: the global bundle adjustment's problem. Empty
/// when the map holds fewer than two keyframes.
MapBundle build_global_bundle(const Map& map, const PinholeCamera& camera);

/// Writes the solution back for the keyframes and points that still exist and erases the observations the
/// backend judged outliers. Returns the number of observations erased.
int apply_bundle(Map& map, const MapBundle& bundle, const BundleSummary& summary);

}  // namespace maskslam::detail
