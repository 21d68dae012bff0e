#pragma once

// Camera and feature settings in the YAML layout of ORB-SLAM2 and ORB-SLAM3, read with cv::FileStorage, so
// a settings file a user already has for ORB-SLAM loads unchanged:
//
//   %YAML:1.0
//   Camera.fx: 517.306408        # ORB-SLAM3 (File.version "1.0") writes Camera1.fx ... instead,
//   Camera.fy: 516.469215        # with Camera.type: "PinHole"
//   Camera.cx: 318.643040
//   Camera.cy: 255.313989
//   Camera.k1: 0.262383          # k1 k2 p1 p2 k3: optional, 0 when absent (as ORB-SLAM2 reads them)
//   Camera.width: 640            # optional: ORB-SLAM2's TUM and KITTI files have no image size
//   Camera.height: 480
//   Camera.fps: 30.0
//   Camera.RGB: 1                # 1: colour images are RGB, 0: BGR
//   ORBextractor.nFeatures: 1000 # ORBextractor.*: optional; an absent key leaves the System's preset
//   ORBextractor.scaleFactor: 1.2
//   ORBextractor.nLevels: 8
//   ORBextractor.iniThFAST: 20
//   ORBextractor.minThFAST: 7
//   Tracker.initSearchRadius: 100  # Tracker.*: maskslam's own, optional (TrackerOptions; ORB-SLAM has none)
//
// fx fy cx cy are required; every other camera key falls back to the default below. A missing required key, a
// value of the wrong type or out of range, and an unsupported Camera.type throw InputError naming the key
// and the file. Keys this library does not use (Viewer.*, ThDepth, ...) are ignored.

#include <optional>
#include <string>

#include "maskslam/geometry/camera.hpp"
#include "maskslam/slam/system_options.hpp"

namespace maskslam {

/// ORB extractor parameters the file states. An absent one is empty, so that the preset a program
/// configures (the driving preset's 2000 features, say) is not replaced by ORB-SLAM2's generic default.
struct OrbSettings {
  std::optional<int> n_features;
  std::optional<double> scale_factor;
  std::optional<int> n_levels;
  std::optional<int> ini_th_fast;
  std::optional<int> min_th_fast;
  /// maskslam's own key, ORBextractor.maskSupportRadius: OrbExtractorOptions::mask_support_radius.
  std::optional<int> mask_support_radius;
  /// maskslam's own keys, ORBextractor.maskFill (0 or 1) and ORBextractor.maskFillMargin:
  /// OrbExtractorOptions::mask_fill and mask_fill_margin.
  std::optional<bool> mask_fill;
  std::optional<int> mask_fill_margin;
};

/// Tracker options the file states, under maskslam's own Tracker.* keys (the TrackerOptions member of the
/// same name in camelCase: Tracker.initSearchRadius is init_search_radius). Absent ones are empty.
struct TrackerSettings {
  std::optional<double> init_search_radius;
  std::optional<int> init_min_matches;
  std::optional<int> init_min_points;
  std::optional<double> motion_model_radius;
  std::optional<double> local_map_radius;
  std::optional<int> min_local_map_inliers;
  std::optional<int> reset_when_lost_below_keyframes;
  std::optional<double> new_map_after_lost_seconds;
  std::optional<double> redundant_keyframe_skip_ratio;
};

/// A camera and how to read its images. camera.width and camera.height are 0 when the file does not
/// state them; the first image then decides.
struct CameraSettings {
  PinholeCamera camera;
  double fps = 30;
  bool rgb = true;
  OrbSettings orb;
  TrackerSettings tracker;
};

/// The preset with what the file states laid over it: fps, the ORBextractor.* and Tracker.* keys. The SLAM
/// programs and a library user who follows the README get the same configuration from the same file.
SystemOptions apply_settings(const CameraSettings& settings, SystemOptions preset);

/// Reads an ORB-SLAM2/ORB-SLAM3 settings file.
CameraSettings read_settings(const std::string& path);
/// Reads settings from YAML text; `source` names it in error messages.
CameraSettings read_settings_from_string(const std::string& yaml, const std::string& source);

/// Writes ORB-SLAM2 format ("%YAML:1.0", Camera.*, ORBextractor.*), which ORB-SLAM2 and read_settings read.
/// ORB-SLAM2 needs every ORBextractor key, so an empty one is written with OrbExtractorOptions' default.
void write_settings(const std::string& path, const CameraSettings& settings);
/// The text write_settings writes.
std::string settings_to_string(const CameraSettings& settings);

}  // namespace maskslam
