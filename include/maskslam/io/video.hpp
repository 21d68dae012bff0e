#pragma once

// A video file read with cv::VideoCapture through its FFmpeg backend (mp4, avi, mkv, mov, ...). Frame i
// gets timestamp i / fps, fps being the container's unless overridden.

#include <cstddef>
#include <opencv2/videoio.hpp>
#include <optional>
#include <string>

#include "maskslam/concepts/sequence.hpp"

namespace maskslam {

struct VideoOptions {
  /// Frames per second; 0 to use the container's (an InputError if it states none).
  double fps = 0.0;
};

/// The frames of a video file as BGR (or grey) images; models Sequence.
class VideoSequence {
 public:
  /// Throws InputError naming the file if it cannot be opened or has no usable frame rate.
  explicit VideoSequence(const std::string& path, const VideoOptions& options = {});

  std::optional<SequenceFrame> next();
  /// The frame count the container states, if any; containers may be off by a few frames.
  std::optional<std::size_t> size() const { return frame_count_; }
  double fps() const { return fps_; }

 private:
  std::string path_;
  cv::VideoCapture capture_;
  double fps_ = 0.0;
  std::optional<std::size_t> frame_count_;
  std::size_t index_ = 0;
  bool finished_ = false;
  cv::Size image_size_;
};

}  // namespace maskslam
