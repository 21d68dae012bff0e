#pragma once

#include <vector>

#include "maskslam/geometry/se3.hpp"

namespace maskslam {

/// One pose of a trajectory; timestamp in seconds.
struct StampedPose {
  double timestamp = 0.0;
  SE3d T_world_camera;
};

/// Poses in increasing timestamp order.
using Trajectory = std::vector<StampedPose>;

}  // namespace maskslam
