#pragma once

// KITTI odometry layout:
//   dataset/sequences/NN/image_0/000000.png ...   grey left camera (image_2: colour)
//   dataset/sequences/NN/times.txt                 one timestamp (s) per image
//   dataset/poses/NN.txt                           T_world_cam0 per image, 12 numbers (optional)
// The poses file is options.poses_path when given, else DIR/../../poses/NN.txt or DIR/poses/NN.txt, NN
// being DIR's name; without one, frames carry no pose.

#include <string>

#include "maskslam/io/file_sequence.hpp"

namespace maskslam {

struct KittiOptions {
  /// Image folder inside the sequence directory.
  std::string camera = "image_0";
  /// Pose file; empty to look in the standard places.
  std::string poses_path;
};

/// A KITTI odometry sequence directory (dataset/sequences/NN); models Sequence.
class KittiSequence : public FileSequence {
 public:
  explicit KittiSequence(const std::string& sequence_directory, const KittiOptions& options = {});
};

}  // namespace maskslam
