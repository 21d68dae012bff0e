#include "maskslam/io/dataset.hpp"

#include "maskslam/error.hpp"
#include "maskslam/io/euroc.hpp"
#include "maskslam/io/image_folder.hpp"
#include "maskslam/io/kitti.hpp"
#include "maskslam/io/tum.hpp"
#include "maskslam/io/video.hpp"

namespace maskslam {

namespace {
constexpr double kDefaultFolderFps = 30.0;
}  // namespace

AnySequence open_dataset(const std::string& spec, const DatasetOptions& options) {
  const auto colon = spec.find(':');
  const std::string kind = colon == std::string::npos ? std::string() : spec.substr(0, colon);
  const std::string location = colon == std::string::npos ? std::string() : spec.substr(colon + 1);
  if (location.empty()) {
    throw InputError("dataset '" + spec + "' must be tum:DIR, kitti:DIR, euroc:DIR, folder:DIR or video:FILE");
  }
  if (kind == "tum") return AnySequence(TumSequence(location, {options.max_difference}));
  if (kind == "kitti") return AnySequence(KittiSequence(location));
  if (kind == "euroc") {
    EurocOptions euroc;
    euroc.max_difference = options.max_difference;
    return AnySequence(EurocSequence(location, euroc));
  }
  if (kind == "folder") {
    const double fps = options.fps == 0 ? kDefaultFolderFps : options.fps;
    return AnySequence(ImageFolderSequence(location, {options.mask_directory, options.timestamps_path, fps}));
  }
  if (kind == "video") return AnySequence(VideoSequence(location, {options.fps}));
  throw InputError("unknown dataset kind '" + kind + "' in '" + spec +
                   "'; expected tum, kitti, euroc, folder or video");
}

}  // namespace maskslam
