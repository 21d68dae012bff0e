#include "maskslam/io/tum.hpp"

#include <filesystem>

#include "maskslam/error.hpp"
#include "maskslam/io/text_records.hpp"
#include "maskslam/io/trajectory_io.hpp"

namespace maskslam {
namespace {

bool exists(const std::string& path) {
  std::error_code ignored;
  return std::filesystem::exists(path, ignored);
}

// For each frame, the path of the nearest listed file within max_difference, resolved against the directory.
std::vector<std::string> associate(const std::vector<TimedFile>& frames, const std::vector<TimedFile>& files,
                                   const std::string& directory, double max_difference) {
  const std::vector<double> times = detail::timestamps_of(files);
  std::vector<std::string> paths;
  paths.reserve(frames.size());
  for (const auto& frame : frames) {
    const auto index = detail::nearest_within(times, frame.timestamp, max_difference);
    paths.push_back(index ? detail::resolve(directory, files[*index].path) : std::string());
  }
  return paths;
}

}  // namespace

std::vector<TimedFile> read_tum_file_list(std::istream& in, const std::string& source) {
  std::vector<TimedFile> files;
  for (const auto& record : detail::read_records(in, source, detail::FieldSeparator::kWhitespace)) {
    detail::require_field_count(record, 2, source, "file list entry 'timestamp path'");
    const double t = detail::parse_double(record.fields[0], source, record.line, "timestamp");
    if (!files.empty()) detail::require_increasing(files.back().timestamp, t, source, record.line);
    files.push_back({t, record.fields[1], record.line});
  }
  return files;
}

std::vector<TimedFile> read_tum_file_list(const std::string& path) {
  auto in = detail::open_input(path);
  return read_tum_file_list(in, path);
}

namespace {

std::vector<FrameRecord> tum_records(const std::string& directory, const TumOptions& options) {
  detail::require_directory(directory);
  detail::require_max_difference(options.max_difference, "TumSequence");
  const auto path_of = [&](const char* name) { return (std::filesystem::path(directory) / name).string(); };
  const std::vector<TimedFile> rgb = read_tum_file_list(path_of("rgb.txt"));
  std::vector<FrameRecord> records(rgb.size());
  for (std::size_t i = 0; i < rgb.size(); ++i) {
    records[i].timestamp = rgb[i].timestamp;
    records[i].image_path = detail::resolve(directory, rgb[i].path);
  }
  if (exists(path_of("depth.txt"))) {
    const auto depth = associate(rgb, read_tum_file_list(path_of("depth.txt")), directory, options.max_difference);
    for (std::size_t i = 0; i < rgb.size(); ++i) records[i].depth_path = depth[i];
  }
  if (exists(path_of("mask.txt"))) {
    const auto mask = associate(rgb, read_tum_file_list(path_of("mask.txt")), directory, options.max_difference);
    for (std::size_t i = 0; i < rgb.size(); ++i) records[i].mask_path = mask[i];
  }
  if (exists(path_of("groundtruth.txt"))) {
    detail::attach_nearest_poses(records, read_tum_trajectory(path_of("groundtruth.txt")), options.max_difference);
  }
  return records;
}

}  // namespace

TumSequence::TumSequence(const std::string& directory, const TumOptions& options)
    : FileSequence(tum_records(directory, options)) {}

}  // namespace maskslam
