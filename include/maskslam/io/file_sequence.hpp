#pragma once

// The engine behind the dataset readers that list image files (TUM, KITTI, EuRoC, image folders): the
// reader parses its text files up front into FrameRecords, and FileSequence reads the images lazily, one
// frame per next(), checking them against the Sequence contract (concepts/sequence.hpp).

#include <cstddef>
#include <filesystem>
#include <optional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "maskslam/concepts/sequence.hpp"
#include "maskslam/trajectory.hpp"

namespace maskslam {

/// A file with its timestamp in seconds, e.g. one line of TUM's rgb.txt; `line` is where it was listed.
struct TimedFile {
  double timestamp = 0.0;
  std::string path;
  int line = 0;
};

/// One frame of a file-based dataset before its images are read. Empty paths mean "not available".
struct FrameRecord {
  double timestamp = 0.0;
  std::string image_path;
  std::optional<SE3d> T_world_camera;
  std::string mask_path;
  std::string depth_path;
};

/// Depth PNG units per metre in the TUM RGB-D convention.
inline constexpr double kTumDepthScale = 5000.0;

/// Yields FrameRecords as SequenceFrames. Images are read as 8-bit grey or BGR; masks as 8-bit, every
/// non-zero pixel becoming 255; depth as 16-bit PNG divided by `depth_scale` into CV_32FC1 metres. An
/// unreadable image, a mask or depth of another size than its image, or an image whose size differs from
/// the first frame's throws InputError naming the file; that frame is then skipped by the next call.
class FileSequence {
 public:
  /// Throws InputError unless the timestamps are finite and strictly increase.
  explicit FileSequence(std::vector<FrameRecord> records, double depth_scale = kTumDepthScale);

  std::optional<SequenceFrame> next();
  /// Number of frames in total (not the number left).
  std::size_t size() const { return records_.size(); }
  const std::vector<FrameRecord>& records() const { return records_; }
  /// The ground-truth poses of the frames that have one.
  Trajectory ground_truth() const;

 private:
  std::vector<FrameRecord> records_;
  double depth_scale_;
  std::size_t next_ = 0;
  cv::Size image_size_;
};

namespace detail {

// Index of the element of `sorted` (increasing) nearest to `t`, if it is within `max_difference`.
std::optional<std::size_t> nearest_within(const std::vector<double>& sorted, double t, double max_difference);

// Timestamps of a list, in order.
std::vector<double> timestamps_of(const std::vector<TimedFile>& files);
std::vector<double> timestamps_of(const Trajectory& trajectory);

// Sets each record's T_world_camera to the pose of `truth` nearest in time, if within `max_difference`;
// `T_body_camera` is applied on the right (identity when the poses are already the camera's).
void attach_nearest_poses(std::vector<FrameRecord>& records, const Trajectory& truth, double max_difference,
                          const SE3d& T_body_camera = SE3d());

// Throws InputError unless `max_difference` is finite and non-negative.
void require_max_difference(double max_difference, const char* reader);

// Throws InputError "no such <what> file" naming `path` unless it is a regular file.
void require_file(const std::string& path, const char* what);

// An 8-bit grey or BGR image, or InputError naming the path.
cv::Mat read_image(const std::string& path);

// Throws InputError naming `source` if `image` is not of `expected` size; sets `expected` when empty.
void check_frame_size(const cv::Mat& image, cv::Size& expected, const std::string& source);

// Whether `path` names an image file by its extension: png, jpg, jpeg, bmp, tif, tiff, ppm, pgm, webp, any case.
bool is_image_file(const std::string& path);

// The image files (is_image_file) directly in `directory`, sorted by name; InputError if the directory does
// not exist.
std::vector<std::string> list_images(const std::string& directory);

// The image files of `paths`: a file as it is, a folder's image files (its subfolders too, sorted), in path
// order. InputError starting with `what` (the option's name) for a path that does not exist or a folder
// without images.
std::vector<std::filesystem::path> image_files(const std::vector<std::string>& paths, const std::string& what);

// `path` if absolute, else `directory / path`, as a string.
std::string resolve(const std::string& directory, const std::string& path);

// Throws InputError naming `path` unless it is an existing directory.
void require_directory(const std::string& path);

}  // namespace detail
}  // namespace maskslam
