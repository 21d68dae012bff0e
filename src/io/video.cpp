#include "maskslam/io/video.hpp"

#include <cmath>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "maskslam/error.hpp"
#include "maskslam/io/file_sequence.hpp"
#include "maskslam/io/text_records.hpp"

namespace maskslam {

VideoSequence::VideoSequence(const std::string& path, const VideoOptions& options) : path_(path) {
  if (!(options.fps >= 0) || !std::isfinite(options.fps)) {
    throw InputError("VideoSequence: fps must be finite and non-negative, got " + detail::exact_decimal(options.fps));
  }
  std::error_code ignored;
  if (!std::filesystem::is_regular_file(path, ignored)) throw InputError("no such video file", path);
  // FFmpeg reads every common container; letting OpenCV try all backends would also probe GStreamer,
  // cameras and image-sequence patterns, slowly and with leaks inside those libraries.
  try {
    capture_.open(path, cv::CAP_FFMPEG);
  } catch (const cv::Exception& e) {
    throw InputError("cannot open video: " + e.err, path);
  }
  if (!capture_.isOpened()) throw InputError("cannot open video", path);
  fps_ = options.fps > 0 ? options.fps : capture_.get(cv::CAP_PROP_FPS);
  if (!(fps_ > 0) || !std::isfinite(fps_)) throw InputError("video states no frame rate; set VideoOptions::fps", path);
  const double count = capture_.get(cv::CAP_PROP_FRAME_COUNT);
  if (count >= 1 && std::isfinite(count)) frame_count_ = static_cast<std::size_t>(count);
}

std::optional<SequenceFrame> VideoSequence::next() {
  if (finished_) return std::nullopt;
  SequenceFrame frame;
  bool read = false;
  try {
    read = capture_.read(frame.image);
  } catch (const cv::Exception& e) {
    finished_ = true;
    throw InputError("cannot decode frame " + std::to_string(index_) + ": " + e.err, path_);
  }
  if (!read || frame.image.empty()) {
    finished_ = true;
    capture_.release();
    return std::nullopt;
  }
  const std::string source = "video:" + path_ + "#" + std::to_string(index_);
  frame.timestamp = static_cast<double>(index_) / fps_;
  ++index_;
  if (frame.image.type() == CV_8UC4) cv::cvtColor(frame.image, frame.image, cv::COLOR_BGRA2BGR);
  if (frame.image.type() != CV_8UC1 && frame.image.type() != CV_8UC3) throw InputError("unsupported frame type", source);
  detail::check_frame_size(frame.image, image_size_, source);
  frame.source = source;
  return frame;
}

}  // namespace maskslam
