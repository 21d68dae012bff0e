#include "maskslam/sim/tum_writer.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "maskslam/error.hpp"
#include "maskslam/io/settings_yaml.hpp"
#include "maskslam/io/trajectory_io.hpp"
#include "maskslam/preset_choices.hpp"

namespace maskslam {

namespace {

void write_png(const std::string& path, const cv::Mat& image) {
  if (!cv::imwrite(path, image)) throw InputError("cannot write image", path);
}

std::ofstream open_list(const std::string& path, const char* what) {
  std::ofstream out(path);
  if (!out) throw InputError("cannot write file", path);
  out << "# " << what << "\n# synthetic sequence written by maskslam\n# timestamp filename\n";
  return out;
}

}  // namespace

cv::Mat tum_depth_image(const cv::Mat& depth_metres) {
  CV_Assert(depth_metres.type() == CV_32FC1);
  cv::Mat out(depth_metres.size(), CV_16UC1);
  for (int y = 0; y < out.rows; ++y) {
    const float* d = depth_metres.ptr<float>(y);
    auto* o = out.ptr<std::uint16_t>(y);
    for (int x = 0; x < out.cols; ++x) {
      const double scaled = std::round(d[x] * kTumDepthScale);
      o[x] = scaled > 0 && scaled <= 65535.0 ? static_cast<std::uint16_t>(scaled) : 0;
    }
  }
  return out;
}

cv::Mat preview_image(const RenderedFrame& frame) {
  cv::Mat overlay = frame.image.clone();
  cv::Mat red(frame.image.size(), CV_8UC3, cv::Scalar(0, 0, 255));
  cv::Mat blended;
  cv::addWeighted(frame.image, 0.45, red, 0.55, 0.0, blended);
  blended.copyTo(overlay, frame.mask);
  double max_depth = 0.0;
  cv::minMaxLoc(frame.depth, nullptr, &max_depth);
  cv::Mat scaled;
  // Inverse depth spreads the colours over near structure, where the detail is.
  cv::Mat inverse;
  cv::divide(1.0, cv::max(frame.depth, 1e-6), inverse);
  double min_inverse = max_depth > 0 ? 1.0 / max_depth : 0.0;
  double max_inverse = 0.0;
  cv::minMaxLoc(inverse, nullptr, &max_inverse, nullptr, nullptr, frame.depth > 0);
  inverse.convertTo(scaled, CV_8U, 255.0 / std::max(max_inverse - min_inverse, 1e-9),
                    -255.0 * min_inverse / std::max(max_inverse - min_inverse, 1e-9));
  cv::Mat depth_colour;
  cv::applyColorMap(scaled, depth_colour, cv::COLORMAP_TURBO);
  depth_colour.setTo(cv::Scalar::all(0), frame.depth <= 0);
  cv::Mat out;
  cv::hconcat(std::vector<cv::Mat>{frame.image, overlay, depth_colour}, out);
  return out;
}

void write_tum_sequence(const World& world, const std::string& directory,
                        const std::function<void(const RenderedFrame&)>& progress) {
  namespace fs = std::filesystem;
  std::error_code error;
  for (const char* sub : {"rgb", "depth", "mask"}) {
    fs::create_directories(fs::path(directory) / sub, error);
    if (error) throw InputError("cannot create directory: " + error.message(), (fs::path(directory) / sub).string());
  }
  const std::string root = (fs::path(directory) / "").string();
  std::ofstream rgb_list = open_list(root + "rgb.txt", "color images");
  std::ofstream depth_list = open_list(root + "depth.txt", "depth maps");
  std::ofstream mask_list = open_list(root + "mask.txt", "masks (255 = not to be trusted)");
  for (int i = 0; i < world.frame_count(); ++i) {
    const RenderedFrame frame = world.render(i);
    char stamp[32];
    std::snprintf(stamp, sizeof stamp, "%.6f", frame.timestamp);
    const std::string name = std::string(stamp) + ".png";
    write_png(root + "rgb/" + name, frame.image);
    write_png(root + "depth/" + name, tum_depth_image(frame.depth));
    write_png(root + "mask/" + name, frame.mask);
    rgb_list << stamp << " rgb/" << name << "\n";
    depth_list << stamp << " depth/" << name << "\n";
    mask_list << stamp << " mask/" << name << "\n";
    if (progress) progress(frame);
  }
  for (std::ofstream* list : {&rgb_list, &depth_list, &mask_list}) {
    list->flush();
    if (!*list) throw InputError("cannot write the file lists", directory);
  }
  write_tum_trajectory(root + "groundtruth.txt", world.trajectory());
  CameraSettings settings;
  settings.camera = world.camera();
  settings.fps = world.options().fps;
  settings.rgb = true;
  // The feature budget of the world's preset, if it has one of its own, for the datasets' users who read it here.
  for (const PresetChoice& preset : preset_choices()) {
    const int n_features = preset.options().extractor.n_features;
    if (preset.name == world.name() && n_features != SystemOptions{}.extractor.n_features) {
      settings.orb.n_features = n_features;
    }
  }
  write_settings(root + "camera.yaml", settings);
}

}  // namespace maskslam
