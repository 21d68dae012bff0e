#pragma once

// A folder of images in name order (lexicographic: zero-pad the numbers), with an optional parallel folder
// of masks matched by file stem (frame_0007.jpg <-> frame_0007.png). Timestamps come from a file with one
// per line (as KITTI's times.txt), or are index / fps.

#include <string>

#include "maskslam/io/file_sequence.hpp"

namespace maskslam {

struct ImageFolderOptions {
  /// Masks, one per image with the same stem; empty for none. An image without a mask is an InputError.
  std::string mask_directory;
  /// One timestamp per image; empty to use fps.
  std::string timestamps_path;
  /// Frames per second when there is no timestamps file.
  double fps = 30.0;
};

/// The images of a folder; models Sequence.
class ImageFolderSequence : public FileSequence {
 public:
  explicit ImageFolderSequence(const std::string& directory, const ImageFolderOptions& options = {});
};

}  // namespace maskslam
