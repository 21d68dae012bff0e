#include <catch2/catch.hpp>
#include <opencv2/core.hpp>

#include "maskslam/error.hpp"
#include "maskslam/io/settings_yaml.hpp"
#include "test_support.hpp"

using namespace maskslam;

namespace {

std::string fixture(const std::string& name) { return std::string(MASKSLAM_SOURCE_DIR "/tests/data/settings/") + name; }

const std::string kMinimal =
    "%YAML:1.0\nCamera.fx: 500.0\nCamera.fy: 510.0\nCamera.cx: 320.0\nCamera.cy: 240.0\n";

// The message of the InputError `yaml` raises; it must name the file.
std::string settings_error(const std::string& yaml) {
  try {
    read_settings_from_string(yaml, "cam.yaml");
  } catch (const InputError& e) {
    CHECK(e.file() == "cam.yaml");
    return e.what();
  }
  FAIL("no InputError for:\n" << yaml);
  return {};
}

}  // namespace

TEST_CASE("Settings: ORB-SLAM2 TUM1.yaml loads unchanged", "[io][settings]") {
  const CameraSettings s = read_settings(fixture("orbslam2_TUM1.yaml"));
  CHECK(s.camera.fx == 517.306408);
  CHECK(s.camera.fy == 516.469215);
  CHECK(s.camera.cx == 318.643040);
  CHECK(s.camera.cy == 255.313989);
  CHECK(s.camera.k1 == 0.262383);
  CHECK(s.camera.k2 == -0.953104);
  CHECK(s.camera.p1 == -0.005358);
  CHECK(s.camera.p2 == 0.002628);
  CHECK(s.camera.k3 == 1.163314);
  CHECK(s.camera.width == 0);  // ORB-SLAM2's file does not state the image size
  CHECK(s.camera.height == 0);
  CHECK(s.fps == 30.0);
  CHECK(s.rgb);
  CHECK(s.orb.n_features == 1000);
  CHECK(s.orb.scale_factor == 1.2);
  CHECK(s.orb.n_levels == 8);
  CHECK(s.orb.ini_th_fast == 20);
  CHECK(s.orb.min_th_fast == 7);
}

TEST_CASE("Settings: ORB-SLAM2 KITTI00-02.yaml and EuRoC.yaml load unchanged", "[io][settings]") {
  const CameraSettings kitti = read_settings(fixture("orbslam2_KITTI00-02.yaml"));
  CHECK(kitti.camera.fx == 718.856);
  CHECK(kitti.camera.cx == 607.1928);
  CHECK(kitti.camera.cy == 185.2157);
  CHECK(kitti.camera.k3 == 0.0);  // absent in the file
  CHECK_FALSE(kitti.camera.has_distortion());
  CHECK(kitti.fps == 10.0);
  CHECK(kitti.orb.n_features == 2000);

  const CameraSettings euroc = read_settings(fixture("orbslam2_EuRoC.yaml"));
  CHECK(euroc.camera.fx == 458.654);
  CHECK(euroc.camera.k1 == -0.28340811);
  CHECK(euroc.camera.p2 == 1.76187114e-05);
  CHECK(euroc.fps == 20.0);
}

TEST_CASE("Settings: ORB-SLAM3 versioned TUM1.yaml (Camera1.*, PinHole, size)", "[io][settings]") {
  const CameraSettings s = read_settings(fixture("orbslam3_TUM1.yaml"));
  CHECK(s.camera.fx == 517.306408);
  CHECK(s.camera.cy == 255.313989);
  CHECK(s.camera.k3 == 1.163314);
  CHECK(s.camera.width == 640);
  CHECK(s.camera.height == 480);
  CHECK(s.fps == 30.0);  // written as the integer 30
  CHECK_NOTHROW(s.camera.validate());
}

TEST_CASE("Settings: defaults for optional keys, YAML without the directive", "[io][settings]") {
  const CameraSettings s = read_settings_from_string(kMinimal, "cam.yaml");
  CHECK(s.camera.fx == 500.0);
  CHECK(s.camera.k1 == 0.0);
  CHECK(s.fps == 30.0);
  CHECK(s.rgb);
  // Unstated ORB keys stay empty: the program's preset applies, not ORB-SLAM2's 1000 features.
  CHECK_FALSE(s.orb.n_features);
  CHECK_FALSE(s.orb.scale_factor);
  CHECK_FALSE(s.orb.n_levels);
  CHECK_FALSE(s.orb.ini_th_fast);
  CHECK_FALSE(s.orb.min_th_fast);
  CHECK_FALSE(s.orb.mask_support_radius);
  CHECK_FALSE(s.orb.mask_fill);
  CHECK_FALSE(s.orb.mask_fill_margin);
  // ORB-SLAM2 reads every ORBextractor key, so a written file states them all.
  const std::string written = settings_to_string(s);
  CHECK_THAT(written, Catch::Contains("ORBextractor.nFeatures: 1000\n") && Catch::Contains("ORBextractor.nLevels: 8\n") &&
                          Catch::Contains("ORBextractor.scaleFactor: 1.2\n") && Catch::Contains("ORBextractor.minThFAST: 7\n"));
  CHECK_THAT(written, !Catch::Contains("maskSupportRadius") && !Catch::Contains("maskFill"));
  const CameraSettings plain = read_settings_from_string("Camera.fx: 1\nCamera.fy: 2\nCamera.cx: 3\nCamera.cy: 4\nCamera.RGB: 0\n", "x");
  CHECK(plain.camera.cy == 4.0);
  CHECK_FALSE(plain.rgb);
}

TEST_CASE("Settings: write_settings round trip is exact and ORB-SLAM2 readable", "[io][settings]") {
  CameraSettings s;
  s.camera.fx = 517.306408123456789;
  s.camera.fy = 500;  // integral: must still be written as a real
  s.camera.cx = 318.643040;
  s.camera.cy = 1e-300;
  s.camera.k1 = -0.28340811;
  s.camera.k2 = 1e20;
  s.camera.p1 = 1.0 / 3.0;
  s.camera.p2 = 1.76187114e-05;
  s.camera.k3 = -0.0;
  s.camera.width = 752;
  s.camera.height = 480;
  s.fps = 20;
  s.rgb = false;
  s.orb = {1500, 1.25, 6, 25, 9, 5, false, 4};
  const auto dir = test::scratch_dir("settings_round_trip");
  const std::string path = (dir / "out.yaml").string();
  write_settings(path, s);
  const CameraSettings r = read_settings(path);
  CHECK(r.camera.fx == s.camera.fx);
  CHECK(r.camera.fy == s.camera.fy);
  CHECK(r.camera.cx == s.camera.cx);
  CHECK(r.camera.cy == s.camera.cy);
  CHECK(r.camera.k1 == s.camera.k1);
  CHECK(r.camera.k2 == s.camera.k2);
  CHECK(r.camera.p1 == s.camera.p1);
  CHECK(r.camera.p2 == s.camera.p2);
  CHECK(r.camera.k3 == s.camera.k3);
  CHECK(r.camera.width == 752);
  CHECK(r.camera.height == 480);
  CHECK(r.fps == 20.0);
  CHECK_FALSE(r.rgb);
  CHECK(r.orb.n_features == 1500);
  CHECK(r.orb.scale_factor == 1.25);
  CHECK(r.orb.n_levels == 6);
  CHECK(r.orb.ini_th_fast == 25);
  CHECK(r.orb.min_th_fast == 9);
  CHECK(r.orb.mask_support_radius == 5);
  CHECK(r.orb.mask_fill == false);
  CHECK(r.orb.mask_fill_margin == 4);

  // ORB-SLAM2 opens the file by path and reads each key as a float or int; its check is isOpened().
  cv::FileStorage orbslam2(path, cv::FileStorage::READ);
  REQUIRE(orbslam2.isOpened());
  CHECK(orbslam2["Camera.fx"].isReal());
  CHECK(orbslam2["Camera.fy"].isReal());
  CHECK(static_cast<float>(orbslam2["Camera.fy"]) == 500.0f);
  CHECK(static_cast<int>(orbslam2["ORBextractor.nFeatures"]) == 1500);
  CHECK(static_cast<int>(orbslam2["Camera.RGB"]) == 0);
}

TEST_CASE("Settings: missing or invalid keys name the key and the file", "[io][settings]") {
  CHECK_THAT(settings_error("%YAML:1.0\nCamera.fy: 1\nCamera.cx: 1\nCamera.cy: 1\n"), Catch::Contains("Camera.fx is missing"));
  CHECK_THAT(settings_error("%YAML:1.0\nCamera1.fx: 1\nCamera.fy: 1\nCamera.cx: 1\nCamera.cy: 1\n"),
             Catch::Contains("Camera1.fy is missing"));
  CHECK_THAT(settings_error(kMinimal + "Camera.k1: \"abc\"\n"), Catch::Contains("Camera.k1 must be a number"));
  CHECK_THAT(settings_error(kMinimal + "Camera.k2: .nan\n"), Catch::Contains("Camera.k2 must be finite"));
  CHECK_THAT(settings_error(kMinimal + "Camera.p1: [1, 2]\n"), Catch::Contains("Camera.p1 must be a number"));
  CHECK_THAT(settings_error("Camera.fx: -5\nCamera.fy: 1\nCamera.cx: 1\nCamera.cy: 1\n"), Catch::Contains("Camera.fx must be positive"));
  CHECK_THAT(settings_error(kMinimal + "Camera.width: 640\n"), Catch::Contains("Camera.height is missing"));
  CHECK_THAT(settings_error(kMinimal + "Camera.width: 0\nCamera.height: 480\n"), Catch::Contains("Camera.width must be positive"));
  CHECK_THAT(settings_error(kMinimal + "Camera.width: 640.5\nCamera.height: 480\n"), Catch::Contains("Camera.width must be an integer"));
  CHECK_THAT(settings_error(kMinimal + "Camera.fps: 0\n"), Catch::Contains("Camera.fps must be positive"));
  CHECK_THAT(settings_error(kMinimal + "Camera.RGB: 2\n"), Catch::Contains("Camera.RGB must be 0 or 1"));
  CHECK_THAT(settings_error(kMinimal + "Camera.type: \"KannalaBrandt8\"\n"), Catch::Contains("Camera.type"));
  CHECK_THAT(settings_error(kMinimal + "Camera.type: 3\n"), Catch::Contains("Camera.type must be a string"));
  CHECK_THAT(settings_error(kMinimal + "ORBextractor.nFeatures: 0\n"), Catch::Contains("ORBextractor.nFeatures must be in 1..100000"));
  CHECK_THAT(settings_error(kMinimal + "ORBextractor.nFeatures: 1e12\n"), Catch::Contains("ORBextractor.nFeatures must be an integer"));
  CHECK_THAT(settings_error(kMinimal + "ORBextractor.scaleFactor: 1.0\n"), Catch::Contains("ORBextractor.scaleFactor must be greater than 1"));
  CHECK_THAT(settings_error(kMinimal + "ORBextractor.nLevels: 0\n"), Catch::Contains("ORBextractor.nLevels must be in 1..32"));
  CHECK_THAT(settings_error(kMinimal + "ORBextractor.iniThFAST: -1\n"), Catch::Contains("ORBextractor.iniThFAST must be in 1..255"));
  CHECK_THAT(settings_error(kMinimal + "ORBextractor.minThFAST: 0\n"), Catch::Contains("ORBextractor.minThFAST must be in 1..255"));
  CHECK_THAT(settings_error(kMinimal + "ORBextractor.maskSupportRadius: -1\n"),
             Catch::Contains("ORBextractor.maskSupportRadius must be in 0..19"));
  // The extractor's upper bounds too, so that the error names the key and the file instead of OrbExtractor.
  CHECK_THAT(settings_error(kMinimal + "ORBextractor.nFeatures: 100001\n"), Catch::Contains("nFeatures must be in 1..100000"));
  CHECK_THAT(settings_error(kMinimal + "ORBextractor.nLevels: 33\n"), Catch::Contains("nLevels must be in 1..32"));
  CHECK_THAT(settings_error(kMinimal + "ORBextractor.iniThFAST: 256\n"), Catch::Contains("iniThFAST must be in 1..255"));
  CHECK_THAT(settings_error(kMinimal + "ORBextractor.maskSupportRadius: 20\n"), Catch::Contains("maskSupportRadius must be in 0..19"));
  CHECK_THAT(settings_error(kMinimal + "ORBextractor.maskFillMargin: 20\n"), Catch::Contains("maskFillMargin must be in 0..19"));
  CHECK_THAT(settings_error(kMinimal + "ORBextractor.maskFill: 2\n"), Catch::Contains("ORBextractor.maskFill must be 0 or 1"));
  CHECK_THAT(settings_error(kMinimal + "ORBextractor.maskFillMargin: -1\n"),
             Catch::Contains("ORBextractor.maskFillMargin must be in 0..19"));
  CHECK_THAT(settings_error("%YAML:1.0\nCamera.fx: [1, \n"), Catch::Contains("not readable YAML"));
  CHECK_THAT(settings_error(""), Catch::Contains("cam.yaml"));
  // Text on which OpenCV 4.6's parser never returns, found by fuzzing: refused before it gets there.
  CHECK_THAT(settings_error("----,\nx  -\n "), Catch::Contains("cam.yaml:1: document marker"));
  std::string with_nul = kMinimal;
  with_nul += "Camera.k1: 0";
  with_nul += '\0';
  CHECK_THAT(settings_error(with_nul), Catch::Contains("control character 0"));
  CHECK_THAT(settings_error(": 1\n"), Catch::Contains("cam.yaml"));  // OpenCV's std::length_error
  CHECK_THAT(settings_error("- 1\n- 2\n"), Catch::Contains("not a map"));
  std::string with_marker = "%YAML:1.0\n---\n";
  with_marker += kMinimal.substr(10);
  CHECK(read_settings_from_string(with_marker, "x").camera.fx == 500.0);
  CHECK_THROWS_AS(read_settings(fixture("no_such_file.yaml")), InputError);
  CHECK_THROWS_AS(write_settings("/nonexistent_dir/x.yaml", CameraSettings{}), InputError);
}

TEST_CASE("Settings: Tracker keys are read, checked, written back and laid over the preset", "[io][settings]") {
  const CameraSettings s = read_settings_from_string(kMinimal +
                                                         "Camera.fps: 15\nORBextractor.nFeatures: 1500\n"
                                                         "Tracker.initSearchRadius: 30\nTracker.initMinPoints: 60\n"
                                                         "Tracker.localMapRadius: 2.5\nTracker.resetWhenLostBelowKeyframes: 0\n"
                                                         "Tracker.newMapAfterLostSeconds: 2.5\n"
                                                         "Tracker.redundantKeyframeSkipRatio: 0.75\n",
                                                     "cam.yaml");
  CHECK(s.tracker.init_search_radius == 30.0);
  CHECK(s.tracker.init_min_points == 60);
  CHECK(s.tracker.local_map_radius == 2.5);
  CHECK(s.tracker.reset_when_lost_below_keyframes == 0);
  CHECK(s.tracker.new_map_after_lost_seconds == 2.5);
  CHECK(s.tracker.redundant_keyframe_skip_ratio == 0.75);
  CHECK_FALSE(s.tracker.init_min_matches);
  CHECK_FALSE(s.tracker.motion_model_radius);

  SystemOptions preset;
  preset.extractor.n_features = 2000;
  preset.tracker.init_min_matches = 77;
  const SystemOptions config = apply_settings(s, preset);
  CHECK(config.fps == 15.0);
  CHECK(config.extractor.n_features == 1500);
  CHECK(config.tracker.init_search_radius == 30.0f);
  CHECK(config.tracker.init_min_points == 60);
  CHECK(config.tracker.local_map_radius == 2.5f);
  CHECK(config.tracker.reset_when_lost_below_keyframes == 0);
  CHECK(config.tracker.new_map_after_lost_seconds == 2.5);
  CHECK(config.tracker.redundant_keyframe_skip_ratio == 0.75);
  CHECK(config.tracker.init_min_matches == 77);  // unstated: the preset's
  CHECK(config.tracker.motion_model_radius == preset.tracker.motion_model_radius);
  CHECK_NOTHROW(config.validate());

  const CameraSettings again = read_settings_from_string(settings_to_string(s), "again.yaml");
  CHECK(again.tracker.init_search_radius == 30.0);
  CHECK(again.tracker.init_min_points == 60);
  CHECK(again.tracker.local_map_radius == 2.5);
  CHECK(again.tracker.reset_when_lost_below_keyframes == 0);
  CHECK(again.tracker.new_map_after_lost_seconds == 2.5);
  CHECK(again.tracker.redundant_keyframe_skip_ratio == 0.75);
  CHECK_FALSE(again.tracker.init_min_matches);

  CHECK_THAT(settings_error(kMinimal + "Tracker.initSearchRadius: 0\n"), Catch::Contains("Tracker.initSearchRadius must be positive"));
  CHECK_THAT(settings_error(kMinimal + "Tracker.initMinMatches: 7\n"), Catch::Contains("Tracker.initMinMatches must be at least 8"));
  CHECK_THAT(settings_error(kMinimal + "Tracker.initMinPoints: 3\n"), Catch::Contains("Tracker.initMinPoints must be at least 8"));
  CHECK_THAT(settings_error(kMinimal + "Tracker.localMapRadius: -1\n"), Catch::Contains("Tracker.localMapRadius must be positive"));
  CHECK_THAT(settings_error(kMinimal + "Tracker.minLocalMapInliers: 2.5\n"),
             Catch::Contains("Tracker.minLocalMapInliers must be an integer"));
  CHECK_THAT(settings_error(kMinimal + "Tracker.resetWhenLostBelowKeyframes: -1\n"),
             Catch::Contains("Tracker.resetWhenLostBelowKeyframes must be at least 0"));
  CHECK_THAT(settings_error(kMinimal + "Tracker.motionModelRadius: .inf\n"), Catch::Contains("Tracker.motionModelRadius must be finite"));
  CHECK_THAT(settings_error(kMinimal + "Tracker.newMapAfterLostSeconds: -1\n"),
             Catch::Contains("Tracker.newMapAfterLostSeconds must be at least 0"));
  CHECK_THAT(settings_error(kMinimal + "Tracker.redundantKeyframeSkipRatio: 1.5\n"),
             Catch::Contains("Tracker.redundantKeyframeSkipRatio must be between 0 and 1"));
  CHECK_THAT(settings_error(kMinimal + "Tracker.redundantKeyframeSkipRatio: .nan\n"),
             Catch::Contains("Tracker.redundantKeyframeSkipRatio"));
}
