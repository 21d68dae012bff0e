#include "maskslam/io/settings_yaml.hpp"

#include <climits>
#include <cmath>
#include <optional>
#include <opencv2/core.hpp>
#include <sstream>

#include "maskslam/error.hpp"
#include "maskslam/features/orb_extractor.hpp"
#include "maskslam/io/text_records.hpp"
#include "maskslam/io/yaml_text.hpp"

namespace maskslam {
namespace {

using detail::exact_decimal;

class SettingsReader {
 public:
  SettingsReader(const std::string& yaml, const std::string& source)
      : storage_(detail::open_yaml(yaml, source)), source_(source) {}

  bool has(const std::string& key) const { return !storage_[key].empty() && !storage_[key].isNone(); }

  std::optional<double> number(const std::string& key) const {
    const cv::FileNode node = storage_[key];
    if (node.empty() || node.isNone()) return std::nullopt;
    const auto value = detail::yaml_number(node);
    if (!value) fail(key, "must be a number");
    if (!std::isfinite(*value)) fail(key, "must be finite");
    return value;
  }

  double required_number(const std::string& key) const {
    const auto value = number(key);
    if (!value) fail(key, "is missing");
    return *value;
  }

  std::optional<int> integer(const std::string& key) const {
    const auto value = number(key);
    if (!value) return std::nullopt;
    if (*value != std::floor(*value) || *value < INT_MIN || *value > INT_MAX) fail(key, "must be an integer");
    return static_cast<int>(*value);
  }

  std::optional<std::string> text(const std::string& key) const {
    const cv::FileNode node = storage_[key];
    if (node.empty() || node.isNone()) return std::nullopt;
    if (!node.isString()) fail(key, "must be a string");
    return static_cast<std::string>(node);
  }

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw InputError("settings key " + key + " " + problem, source_);
  }

 private:
  cv::FileStorage storage_;
  std::string source_;
};

void read_into(const SettingsReader& reader, const std::string& key, double& value) {
  if (const auto v = reader.number(key)) value = *v;
}

void read_into(const SettingsReader& reader, const std::string& key, int& value) {
  if (const auto v = reader.integer(key)) value = *v;
}

void read_into(const SettingsReader& reader, const std::string& key, std::optional<double>& value) {
  if (const auto v = reader.number(key)) value = *v;
}

void read_into(const SettingsReader& reader, const std::string& key, std::optional<int>& value) {
  if (const auto v = reader.integer(key)) value = *v;
}

void require(const SettingsReader& reader, bool condition, const std::string& key, const std::string& requirement) {
  if (!condition) reader.fail(key, "must be " + requirement);
}

template <class T, class InRange>
void read_checked(const SettingsReader& reader, const std::string& key, std::optional<T>& value, InRange in_range,
                  const std::string& requirement) {
  read_into(reader, key, value);
  if (value) require(reader, in_range(*value), key, requirement);
}

// An integer key in [low, high], with the range in the message.
void read_between(const SettingsReader& reader, const std::string& key, std::optional<int>& value, int low, int high) {
  read_checked(reader, key, value, [&](int v) { return v >= low && v <= high; },
               "in " + std::to_string(low) + ".." + std::to_string(high));
}

// A 0-or-1 key as a flag; empty when absent.
std::optional<bool> read_flag(const SettingsReader& reader, const std::string& key) {
  const auto value = reader.integer(key);
  if (!value) return std::nullopt;
  require(reader, *value == 0 || *value == 1, key, "0 or 1");
  return *value == 1;
}

CameraSettings parse(const SettingsReader& reader) {
  // ORB-SLAM3's versioned files number the cameras (Camera1.fx); older ones and ORB-SLAM2 use Camera.fx.
  const std::string prefix = reader.has("Camera1.fx") ? "Camera1." : "Camera.";
  if (const auto type = reader.text("Camera.type"); type && *type != "PinHole") {
    reader.fail("Camera.type", "is \"" + *type + "\"; only \"PinHole\" is supported");
  }
  CameraSettings settings;
  PinholeCamera& camera = settings.camera;
  camera.fx = reader.required_number(prefix + "fx");
  camera.fy = reader.required_number(prefix + "fy");
  camera.cx = reader.required_number(prefix + "cx");
  camera.cy = reader.required_number(prefix + "cy");
  read_into(reader, prefix + "k1", camera.k1);
  read_into(reader, prefix + "k2", camera.k2);
  read_into(reader, prefix + "p1", camera.p1);
  read_into(reader, prefix + "p2", camera.p2);
  read_into(reader, prefix + "k3", camera.k3);
  require(reader, camera.fx > 0, prefix + "fx", "positive");
  require(reader, camera.fy > 0, prefix + "fy", "positive");

  const bool has_width = reader.has("Camera.width");
  const bool has_height = reader.has("Camera.height");
  if (has_width != has_height) reader.fail(has_width ? "Camera.height" : "Camera.width", "is missing (the other is set)");
  read_into(reader, "Camera.width", camera.width);
  read_into(reader, "Camera.height", camera.height);
  if (has_width) {
    require(reader, camera.width > 0, "Camera.width", "positive");
    require(reader, camera.height > 0, "Camera.height", "positive");
  }

  read_into(reader, "Camera.fps", settings.fps);
  require(reader, settings.fps > 0, "Camera.fps", "positive");
  settings.rgb = read_flag(reader, "Camera.RGB").value_or(settings.rgb);

  // Each optional key is read and checked in one place: an absent one leaves the preset's value.
  const auto positive = [](auto v) { return v > 0; };
  const auto at_least = [](double bound) { return [bound](auto v) { return v >= bound; }; };
  // The extractor's own ranges (OrbExtractorOptions), checked here so that the error names the key and file.
  OrbSettings& orb = settings.orb;
  read_between(reader, "ORBextractor.nFeatures", orb.n_features, 1, kMaxOrbFeatures);
  read_checked(reader, "ORBextractor.scaleFactor", orb.scale_factor, [](double v) { return v > 1; }, "greater than 1");
  read_between(reader, "ORBextractor.nLevels", orb.n_levels, 1, kMaxOrbLevels);
  read_between(reader, "ORBextractor.iniThFAST", orb.ini_th_fast, 1, 255);
  read_between(reader, "ORBextractor.minThFAST", orb.min_th_fast, 1, 255);
  read_between(reader, "ORBextractor.maskSupportRadius", orb.mask_support_radius, 0, kOrbEdge);
  orb.mask_fill = read_flag(reader, "ORBextractor.maskFill");
  read_between(reader, "ORBextractor.maskFillMargin", orb.mask_fill_margin, 0, kOrbEdge);

  // The ranges SystemOptions::validate() enforces, checked here so that the error names the key and the file.
  TrackerSettings& tracker = settings.tracker;
  read_checked(reader, "Tracker.initSearchRadius", tracker.init_search_radius, positive, "positive");
  read_checked(reader, "Tracker.initMinMatches", tracker.init_min_matches, at_least(8), "at least 8");
  read_checked(reader, "Tracker.initMinPoints", tracker.init_min_points, at_least(8), "at least 8");
  read_checked(reader, "Tracker.motionModelRadius", tracker.motion_model_radius, positive, "positive");
  read_checked(reader, "Tracker.localMapRadius", tracker.local_map_radius, positive, "positive");
  read_checked(reader, "Tracker.minLocalMapInliers", tracker.min_local_map_inliers, at_least(4), "at least 4");
  read_checked(reader, "Tracker.resetWhenLostBelowKeyframes", tracker.reset_when_lost_below_keyframes, at_least(0),
               "at least 0");
  read_checked(reader, "Tracker.newMapAfterLostSeconds", tracker.new_map_after_lost_seconds, at_least(0),
               "at least 0");
  read_checked(reader, "Tracker.redundantKeyframeSkipRatio", tracker.redundant_keyframe_skip_ratio,
               [](double v) { return v >= 0 && v <= 1; }, "between 0 and 1");
  return settings;
}

// OpenCV's YAML reader types "500" as an integer; ORB-SLAM2 reads every camera value as a float either way,
// but a real stays a real for tools that check the type.
std::string yaml_real(double value) {
  std::string text = exact_decimal(value);
  if (text.find_first_of(".en") == std::string::npos) {
    text += ".0";
  } else if (const auto e = text.find('e'); e != std::string::npos && text.find('.') == std::string::npos) {
    text.insert(e, ".0");
  }
  return text;
}

}  // namespace

CameraSettings read_settings_from_string(const std::string& yaml, const std::string& source) {
  return detail::translate_cv_errors(source, [&] { return parse(SettingsReader(yaml, source)); });
}

CameraSettings read_settings(const std::string& path) {
  return read_settings_from_string(detail::read_text_file(path), path);
}

std::string settings_to_string(const CameraSettings& settings) {
  const PinholeCamera& c = settings.camera;
  const OrbSettings& orb = settings.orb;
  const OrbExtractorOptions preset;
  std::ostringstream out;
  out << "%YAML:1.0\n\n"
      << "# Camera calibration and distortion parameters (OpenCV)\n"
      << "Camera.fx: " << yaml_real(c.fx) << "\n"
      << "Camera.fy: " << yaml_real(c.fy) << "\n"
      << "Camera.cx: " << yaml_real(c.cx) << "\n"
      << "Camera.cy: " << yaml_real(c.cy) << "\n\n"
      << "Camera.k1: " << yaml_real(c.k1) << "\n"
      << "Camera.k2: " << yaml_real(c.k2) << "\n"
      << "Camera.p1: " << yaml_real(c.p1) << "\n"
      << "Camera.p2: " << yaml_real(c.p2) << "\n"
      << "Camera.k3: " << yaml_real(c.k3) << "\n\n";
  if (c.width > 0 && c.height > 0) {
    out << "Camera.width: " << c.width << "\n"
        << "Camera.height: " << c.height << "\n\n";
  }
  out << "# Camera frames per second\n"
      << "Camera.fps: " << yaml_real(settings.fps) << "\n\n"
      << "# Color order of the images (0: BGR, 1: RGB. It is ignored if images are grayscale)\n"
      << "Camera.RGB: " << (settings.rgb ? 1 : 0) << "\n\n"
      << "ORBextractor.nFeatures: " << orb.n_features.value_or(preset.n_features) << "\n"
      << "ORBextractor.scaleFactor: " << yaml_real(orb.scale_factor.value_or(preset.scale_factor)) << "\n"
      << "ORBextractor.nLevels: " << orb.n_levels.value_or(preset.n_levels) << "\n"
      << "ORBextractor.iniThFAST: " << orb.ini_th_fast.value_or(preset.ini_th_fast) << "\n"
      << "ORBextractor.minThFAST: " << orb.min_th_fast.value_or(preset.min_th_fast) << "\n";
  // ORB-SLAM has no such key; written only when stated, so files for it stay as it writes them.
  if (orb.mask_support_radius) out << "ORBextractor.maskSupportRadius: " << *orb.mask_support_radius << "\n";
  if (orb.mask_fill) out << "ORBextractor.maskFill: " << (*orb.mask_fill ? 1 : 0) << "\n";
  if (orb.mask_fill_margin) out << "ORBextractor.maskFillMargin: " << *orb.mask_fill_margin << "\n";
  const TrackerSettings& t = settings.tracker;
  const auto stated = [&](const char* key, const auto& value) {
    if (value) out << "Tracker." << key << ": " << *value << "\n";
  };
  const auto stated_real = [&](const char* key, const std::optional<double>& value) {
    if (value) out << "Tracker." << key << ": " << yaml_real(*value) << "\n";
  };
  stated_real("initSearchRadius", t.init_search_radius);
  stated("initMinMatches", t.init_min_matches);
  stated("initMinPoints", t.init_min_points);
  stated_real("motionModelRadius", t.motion_model_radius);
  stated_real("localMapRadius", t.local_map_radius);
  stated("minLocalMapInliers", t.min_local_map_inliers);
  stated("resetWhenLostBelowKeyframes", t.reset_when_lost_below_keyframes);
  stated_real("newMapAfterLostSeconds", t.new_map_after_lost_seconds);
  stated_real("redundantKeyframeSkipRatio", t.redundant_keyframe_skip_ratio);
  return out.str();
}

SystemOptions apply_settings(const CameraSettings& settings, SystemOptions config) {
  config.fps = settings.fps;
  const OrbSettings& orb = settings.orb;
  OrbExtractorOptions& extractor = config.extractor;
  extractor.n_features = orb.n_features.value_or(extractor.n_features);
  extractor.scale_factor = orb.scale_factor.value_or(extractor.scale_factor);
  extractor.n_levels = orb.n_levels.value_or(extractor.n_levels);
  extractor.ini_th_fast = orb.ini_th_fast.value_or(extractor.ini_th_fast);
  extractor.min_th_fast = orb.min_th_fast.value_or(extractor.min_th_fast);
  extractor.mask_support_radius = orb.mask_support_radius.value_or(extractor.mask_support_radius);
  extractor.mask_fill = orb.mask_fill.value_or(extractor.mask_fill);
  extractor.mask_fill_margin = orb.mask_fill_margin.value_or(extractor.mask_fill_margin);
  const TrackerSettings& from = settings.tracker;
  TrackerOptions& tracker = config.tracker;
  tracker.init_search_radius = float(from.init_search_radius.value_or(tracker.init_search_radius));
  tracker.init_min_matches = from.init_min_matches.value_or(tracker.init_min_matches);
  tracker.init_min_points = from.init_min_points.value_or(tracker.init_min_points);
  tracker.motion_model_radius = float(from.motion_model_radius.value_or(tracker.motion_model_radius));
  tracker.local_map_radius = float(from.local_map_radius.value_or(tracker.local_map_radius));
  tracker.min_local_map_inliers = from.min_local_map_inliers.value_or(tracker.min_local_map_inliers);
  tracker.reset_when_lost_below_keyframes =
      from.reset_when_lost_below_keyframes.value_or(tracker.reset_when_lost_below_keyframes);
  tracker.new_map_after_lost_seconds = from.new_map_after_lost_seconds.value_or(tracker.new_map_after_lost_seconds);
  tracker.redundant_keyframe_skip_ratio =
      from.redundant_keyframe_skip_ratio.value_or(tracker.redundant_keyframe_skip_ratio);
  return config;
}

void write_settings(const std::string& path, const CameraSettings& settings) {
  auto out = detail::open_output(path);
  out << settings_to_string(settings);
  detail::finish_output(out, path);
}

}  // namespace maskslam
