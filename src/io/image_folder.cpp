#include "maskslam/io/image_folder.hpp"

#include <cmath>
#include <filesystem>
#include <map>

#include "maskslam/error.hpp"
#include "maskslam/io/text_records.hpp"
#include "maskslam/io/trajectory_io.hpp"

namespace maskslam {
namespace {

namespace fs = std::filesystem;

std::string stem_of(const std::string& path) { return fs::path(path).stem().string(); }

std::map<std::string, std::string> masks_by_stem(const std::string& mask_directory) {
  std::map<std::string, std::string> masks;
  for (const auto& path : detail::list_images(mask_directory)) {
    const auto [it, inserted] = masks.emplace(stem_of(path), path);
    if (!inserted) throw InputError("two masks share the stem of " + it->second, path);
  }
  return masks;
}

std::vector<double> folder_timestamps(const ImageFolderOptions& options, std::size_t count, const std::string& directory) {
  if (!options.timestamps_path.empty()) {
    std::vector<double> times = read_timestamps(options.timestamps_path);
    if (times.size() != count) {
      throw InputError(std::to_string(times.size()) + " timestamps for " + std::to_string(count) + " images in " +
                           directory,
                       options.timestamps_path);
    }
    return times;
  }
  if (!(options.fps > 0) || !std::isfinite(options.fps)) {
    throw InputError("ImageFolderSequence: fps must be positive and finite, got " + detail::exact_decimal(options.fps));
  }
  std::vector<double> times(count);
  for (std::size_t i = 0; i < count; ++i) times[i] = static_cast<double>(i) / options.fps;
  return times;
}

std::vector<FrameRecord> folder_records(const std::string& directory, const ImageFolderOptions& options) {
  const std::vector<std::string> images = detail::list_images(directory);
  if (images.empty()) throw InputError("no images in directory", directory);
  const std::vector<double> times = folder_timestamps(options, images.size(), directory);
  std::vector<FrameRecord> records(images.size());
  const auto masks = options.mask_directory.empty() ? std::map<std::string, std::string>()
                                                    : masks_by_stem(options.mask_directory);
  for (std::size_t i = 0; i < images.size(); ++i) {
    records[i].timestamp = times[i];
    records[i].image_path = images[i];
    if (options.mask_directory.empty()) continue;
    const auto mask = masks.find(stem_of(images[i]));
    if (mask == masks.end()) throw InputError("no mask with this stem in " + options.mask_directory, images[i]);
    records[i].mask_path = mask->second;
  }
  return records;
}

}  // namespace

ImageFolderSequence::ImageFolderSequence(const std::string& directory, const ImageFolderOptions& options)
    : FileSequence(folder_records(directory, options)) {}

}  // namespace maskslam
