#pragma once

// EuRoC MAV layout (ASL format):
//   DIR/mav0/cam0/data.csv                        "#timestamp [ns],filename", then "1403636579763555584,NAME.png"
//   DIR/mav0/cam0/data/NAME.png                   grey images
//   DIR/mav0/cam0/sensor.yaml                     T_BS: the camera's pose in the body (IMU) frame, T_body_cam0
//   DIR/mav0/state_groundtruth_estimate0/data.csv "timestamp [ns], p_RS_R_x y z [m], q_RS_w x y z, ..."
//                                                 (T_world_body; optional)
// Ground truth is the body's pose, so a frame's T_world_camera = T_world_body * T_body_cam0 with the body
// pose nearest in time within max_difference. DIR may also be the mav0 folder itself.

#include <istream>
#include <string>
#include <vector>

#include "maskslam/io/file_sequence.hpp"

namespace maskslam {

struct EurocOptions {
  /// Camera folder inside mav0.
  std::string camera = "cam0";
  /// Largest accepted time difference (s) between an image and its ground-truth pose.
  double max_difference = 0.02;
};

/// A EuRoC MAV sequence; models Sequence.
class EurocSequence : public FileSequence {
 public:
  explicit EurocSequence(const std::string& directory, const EurocOptions& options = {});
};

/// Parses a camera data.csv: nanosecond timestamps (strictly increasing) to seconds, file names as written.
std::vector<TimedFile> read_euroc_image_list(std::istream& in, const std::string& source);
/// Parses state_groundtruth_estimate0/data.csv into T_world_body (seconds; columns after q_RS_z ignored).
Trajectory read_euroc_groundtruth(std::istream& in, const std::string& source);
/// Parses a sensor.yaml's T_BS (row-major 4x4, rigid) into T_body_sensor.
SE3d read_euroc_extrinsic(const std::string& yaml, const std::string& source);

}  // namespace maskslam
