#pragma once

#include <cstddef>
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

/// Distance travelled by the camera centre (metres for metric trajectories): the yardstick that makes an ATE
/// comparable between worlds of different size.
inline double path_length(const Trajectory& trajectory) {
  double length = 0.0;
  for (std::size_t k = 1; k < trajectory.size(); ++k) {
    length += (trajectory[k].T_world_camera.translation() - trajectory[k - 1].T_world_camera.translation()).norm();
  }
  return length;
}

}  // namespace maskslam
