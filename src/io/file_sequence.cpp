#include "maskslam/io/file_sequence.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "maskslam/error.hpp"
#include "maskslam/io/text_records.hpp"

namespace maskslam {
namespace detail {

std::optional<std::size_t> nearest_within(const std::vector<double>& sorted, double t, double max_difference) {
  const auto upper = std::lower_bound(sorted.begin(), sorted.end(), t);
  std::optional<std::size_t> best;
  double best_difference = max_difference;
  const auto consider = [&](std::vector<double>::const_iterator it) {
    const double difference = std::abs(*it - t);
    if (difference <= best_difference) {
      best_difference = difference;
      best = static_cast<std::size_t>(it - sorted.begin());
    }
  };
  if (upper != sorted.end()) consider(upper);
  if (upper != sorted.begin()) consider(std::prev(upper));
  return best;
}

// imread logs a warning for a missing file; the InputError says it better.
void require_file(const std::string& path, const char* what) {
  std::error_code ignored;
  if (!std::filesystem::is_regular_file(path, ignored)) throw InputError(std::string("no such ") + what + " file", path);
}

std::vector<double> timestamps_of(const std::vector<TimedFile>& files) {
  std::vector<double> timestamps;
  timestamps.reserve(files.size());
  for (const auto& file : files) timestamps.push_back(file.timestamp);
  return timestamps;
}

std::vector<double> timestamps_of(const Trajectory& trajectory) {
  std::vector<double> timestamps;
  timestamps.reserve(trajectory.size());
  for (const auto& pose : trajectory) timestamps.push_back(pose.timestamp);
  return timestamps;
}

void attach_nearest_poses(std::vector<FrameRecord>& records, const Trajectory& truth, double max_difference,
                          const SE3d& T_body_camera) {
  const std::vector<double> times = timestamps_of(truth);
  for (auto& record : records) {
    if (const auto index = nearest_within(times, record.timestamp, max_difference)) {
      record.T_world_camera = truth[*index].T_world_camera * T_body_camera;
    }
  }
}

void require_max_difference(double max_difference, const char* reader) {
  if (!(max_difference >= 0) || !std::isfinite(max_difference)) {
    throw InputError(std::string(reader) + ": max_difference must be finite and non-negative, got " +
                     exact_decimal(max_difference));
  }
}

cv::Mat read_image(const std::string& path) {
  require_file(path, "image");
  cv::Mat image;
  try {
    image = cv::imread(path, cv::IMREAD_ANYCOLOR);
  } catch (const cv::Exception& e) {
    throw InputError("cannot decode image: " + e.err, path);
  }
  if (image.empty()) throw InputError("cannot read image", path);
  if (image.type() != CV_8UC1 && image.type() != CV_8UC3) throw InputError("unsupported image type", path);
  return image;
}

void check_frame_size(const cv::Mat& image, cv::Size& expected, const std::string& source) {
  if (expected.empty()) {
    expected = image.size();
    return;
  }
  if (image.size() != expected) {
    throw InputError("image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                         ", earlier frames are " + std::to_string(expected.width) + "x" +
                         std::to_string(expected.height),
                     source);
  }
}

bool is_image_file(const std::string& path) {
  static const char* const kExtensions[] = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".ppm", ".pgm", ".webp"};
  std::string extension = std::filesystem::path(path).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return std::find(std::begin(kExtensions), std::end(kExtensions), extension) != std::end(kExtensions);
}

std::vector<std::string> list_images(const std::string& directory) {
  require_directory(directory);
  std::vector<std::string> images;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(directory, error)) {
    if (entry.is_regular_file(error) && is_image_file(entry.path().string())) images.push_back(entry.path().string());
  }
  if (error) throw InputError("cannot list directory: " + error.message(), directory);
  std::sort(images.begin(), images.end());
  return images;
}

std::vector<std::filesystem::path> image_files(const std::vector<std::string>& paths, const std::string& what) {
  std::vector<std::filesystem::path> files;
  for (const std::string& path : paths) {
    std::error_code error;
    if (std::filesystem::is_directory(path, error)) {
      std::vector<std::filesystem::path> found;
      for (const auto& entry : std::filesystem::recursive_directory_iterator(path, error)) {
        if (entry.is_regular_file(error) && is_image_file(entry.path().string())) found.push_back(entry.path());
      }
      if (found.empty()) throw InputError(what + ": no image files in folder " + path);
      std::sort(found.begin(), found.end());
      files.insert(files.end(), found.begin(), found.end());
    } else if (std::filesystem::is_regular_file(path, error)) {
      files.emplace_back(path);
    } else {
      throw InputError(what + ": no such file or folder: " + path);
    }
  }
  return files;
}

std::string resolve(const std::string& directory, const std::string& path) {
  const std::filesystem::path p(path);
  return p.is_absolute() ? path : (std::filesystem::path(directory) / p).string();
}

void require_directory(const std::string& path) {
  std::error_code ignored;
  if (!std::filesystem::is_directory(path, ignored)) throw InputError("no such directory", path);
}

}  // namespace detail

namespace {

void require_size(const cv::Mat& m, const cv::Mat& image, const char* what, const std::string& path) {
  if (m.size() != image.size()) {
    throw InputError(std::string(what) + " is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                         ", its image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows),
                     path);
  }
}

cv::Mat read_mask(const std::string& path, const cv::Mat& image) {
  detail::require_file(path, "mask");
  cv::Mat mask;
  try {
    mask = cv::imread(path, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    throw InputError("cannot decode mask: " + e.err, path);
  }
  if (mask.empty()) throw InputError("cannot read mask", path);
  require_size(mask, image, "mask", path);
  // Anti-aliased or JPEG-compressed masks carry intermediate values; any evidence of motion counts.
  cv::threshold(mask, mask, 0, 255, cv::THRESH_BINARY);
  return mask;
}

cv::Mat read_depth(const std::string& path, const cv::Mat& image, double depth_scale) {
  detail::require_file(path, "depth image");
  cv::Mat raw;
  try {
    raw = cv::imread(path, cv::IMREAD_ANYDEPTH);
  } catch (const cv::Exception& e) {
    throw InputError("cannot decode depth image: " + e.err, path);
  }
  if (raw.empty()) throw InputError("cannot read depth image", path);
  if (raw.type() != CV_16UC1) throw InputError("depth image must be 16-bit single channel", path);
  require_size(raw, image, "depth image", path);
  cv::Mat depth;
  raw.convertTo(depth, CV_32F, 1.0 / depth_scale);
  return depth;
}

}  // namespace

FileSequence::FileSequence(std::vector<FrameRecord> records, double depth_scale)
    : records_(std::move(records)), depth_scale_(depth_scale) {
  if (!(depth_scale_ > 0) || !std::isfinite(depth_scale_)) {
    throw InputError("depth scale must be positive, got " + detail::exact_decimal(depth_scale_));
  }
  for (std::size_t i = 0; i < records_.size(); ++i) {
    const FrameRecord& record = records_[i];
    if (!std::isfinite(record.timestamp)) throw InputError("timestamp is not finite", record.image_path);
    if (i > 0 && !(record.timestamp > records_[i - 1].timestamp)) {
      throw InputError("timestamp " + detail::exact_decimal(record.timestamp) + " does not increase",
                       record.image_path);
    }
  }
}

std::optional<SequenceFrame> FileSequence::next() {
  if (next_ >= records_.size()) return std::nullopt;
  const FrameRecord& record = records_[next_++];
  SequenceFrame frame;
  frame.image = detail::read_image(record.image_path);
  detail::check_frame_size(frame.image, image_size_, record.image_path);
  frame.timestamp = record.timestamp;
  frame.T_world_camera = record.T_world_camera;
  if (!record.mask_path.empty()) frame.mask = read_mask(record.mask_path, frame.image);
  if (!record.depth_path.empty()) frame.depth = read_depth(record.depth_path, frame.image, depth_scale_);
  frame.source = record.image_path;
  return frame;
}

Trajectory FileSequence::ground_truth() const {
  Trajectory trajectory;
  for (const auto& record : records_) {
    if (record.T_world_camera) trajectory.push_back({record.timestamp, *record.T_world_camera});
  }
  return trajectory;
}

}  // namespace maskslam
