#pragma once

// A Sequence yields frames one at a time: dataset readers, the synthetic worlds, a video file. The contract:
// - next() returns the following frame, or std::nullopt once the sequence is exhausted (and ever after);
// - image is CV_8UC1 or CV_8UC3 (BGR), never empty; timestamps (seconds) strictly increase;
// - T_world_camera, when present, maps camera coordinates to the world (metres);
// - mask, when not empty, is CV_8UC1 of the image's size, 255 = pixel not to be trusted, 0 = static;
// - depth, when not empty, is CV_32FC1 of the image's size in metres, 0 where unknown.
// A malformed source throws maskslam::InputError with the file and line; it never yields a bad frame.

#include <concepts>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "maskslam/geometry/se3.hpp"

namespace maskslam {

/// What a Sequence yields.
struct SequenceFrame {
  cv::Mat image;
  double timestamp = 0.0;
  std::optional<SE3d> T_world_camera;
  cv::Mat mask;
  cv::Mat depth;
  /// Where the image came from (a path, or "video:FILE#N"), for messages.
  std::string source;
};

template <class S>
concept Sequence = requires(S& sequence) {
  { sequence.next() } -> std::same_as<std::optional<SequenceFrame>>;
};

}  // namespace maskslam
