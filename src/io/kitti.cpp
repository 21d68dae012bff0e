#include "maskslam/io/kitti.hpp"

#include <filesystem>

#include "maskslam/error.hpp"
#include "maskslam/io/trajectory_io.hpp"

namespace maskslam {
namespace {

namespace fs = std::filesystem;

std::string find_poses(const fs::path& directory, const KittiOptions& options) {
  if (!options.poses_path.empty()) return options.poses_path;
  // Without a trailing separator, "seq/00/" would give an empty name.
  const fs::path canonical = fs::weakly_canonical(directory);
  const std::string name = canonical.filename().string() + ".txt";
  for (const fs::path& candidate : {canonical.parent_path().parent_path() / "poses" / name, canonical / "poses" / name}) {
    std::error_code ignored;
    if (fs::is_regular_file(candidate, ignored)) return candidate.string();
  }
  return {};
}

std::vector<FrameRecord> kitti_records(const std::string& directory, const KittiOptions& options) {
  detail::require_directory(directory);
  const std::string times_path = (fs::path(directory) / "times.txt").string();
  const std::vector<double> times = read_timestamps(times_path);
  const std::string image_directory = (fs::path(directory) / options.camera).string();
  const std::vector<std::string> images = detail::list_images(image_directory);
  if (images.size() != times.size()) {
    throw InputError(std::to_string(images.size()) + " images in " + image_directory + " but " +
                         std::to_string(times.size()) + " timestamps",
                     times_path);
  }
  std::vector<FrameRecord> records(images.size());
  for (std::size_t i = 0; i < images.size(); ++i) {
    records[i].timestamp = times[i];
    records[i].image_path = images[i];
  }
  if (const std::string poses_path = find_poses(directory, options); !poses_path.empty()) {
    const Trajectory poses = read_kitti_trajectory(poses_path, times);
    for (std::size_t i = 0; i < records.size(); ++i) records[i].T_world_camera = poses[i].T_world_camera;
  }
  return records;
}

}  // namespace

KittiSequence::KittiSequence(const std::string& sequence_directory, const KittiOptions& options)
    : FileSequence(kitti_records(sequence_directory, options)) {}

}  // namespace maskslam
