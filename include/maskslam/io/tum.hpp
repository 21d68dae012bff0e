#pragma once

// TUM RGB-D benchmark layout, as the dataset ships and as our synthetic worlds write it:
//   DIR/rgb.txt           "timestamp rgb/NAME.png" per line, '#' comments       (required)
//   DIR/depth.txt         same, 16-bit PNGs in units of 1/5000 m                 (optional)
//   DIR/groundtruth.txt   TUM trajectory of the colour camera, T_world_camera    (optional)
//   DIR/mask.txt          same as rgb.txt, 8-bit PNGs, 255 = moving              (optional)
// Every rgb frame is yielded; depth, mask and pose come from the entry of their list nearest in time,
// when it is within max_difference seconds, as the benchmark's associate.py does.

#include <istream>
#include <string>
#include <vector>

#include "maskslam/io/file_sequence.hpp"

namespace maskslam {

struct TumOptions {
  /// Largest accepted time difference (s) between an image and its depth, mask or pose.
  double max_difference = 0.02;
};

/// A TUM RGB-D sequence directory (see above); models Sequence.
class TumSequence : public FileSequence {
 public:
  explicit TumSequence(const std::string& directory, const TumOptions& options = {});
};

/// Parses a TUM file list ("timestamp path" per line, strictly increasing); paths are kept as written.
std::vector<TimedFile> read_tum_file_list(std::istream& in, const std::string& source);
std::vector<TimedFile> read_tum_file_list(const std::string& path);

}  // namespace maskslam
