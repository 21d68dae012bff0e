// The core on real camera footage (tests/data/real: short sequences from Debian packages, SOURCE.md beside
// each). None has ground-truth poses, so these tests pin what can be checked without them: how soon a moving
// camera initialises, how much of the rest is tracked, and that a fixed camera builds no map and says why.
// The initialisation rules were chosen on the other half of the samples (visp-mbt-cube, visp-castel,
// visp-mire2-still, opencv-box-still; docs/slam.md, "Real footage"); these assert on the held-out half.
#include <catch2/catch.hpp>
#include <string>

#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/io/image_folder.hpp"
#include "maskslam/io/settings_yaml.hpp"
#include "maskslam/reject/no_rejector.hpp"
#include "maskslam/segment/no_segmenter.hpp"
#include "maskslam/slam/system.hpp"

using namespace maskslam;

namespace {

struct RealRun {
  std::size_t frames = 0;
  std::optional<std::uint64_t> initialised_at;
  std::size_t tracked_after_init = 0;
  std::size_t frames_after_init = 0;
  std::size_t still_reasons = 0;
  std::size_t keyframes = 0;
};

RealRun run_real(const std::string& name) {
  const std::string folder = std::string(MASKSLAM_SOURCE_DIR "/tests/data/real/") + name;
  const CameraSettings settings = read_settings(folder + "/camera.yaml");
  SystemOptions config = apply_settings(settings, {});
  config.deterministic = true;
  System<NoSegmenter, NoRejector, CeresBackend> slam(settings.camera, config);
  ImageFolderOptions options;
  options.fps = settings.fps;
  ImageFolderSequence sequence(folder + "/images", options);
  RealRun run;
  while (auto frame = sequence.next()) {
    const TrackResult r = slam.track(*frame);
    if (!run.initialised_at && slam.initialization_frame()) run.initialised_at = slam.initialization_frame();
    if (run.initialised_at) {
      ++run.frames_after_init;
      run.tracked_after_init += r.state == TrackingState::Ok;
    }
    run.still_reasons += r.reason.find("does not move") != std::string::npos;
    ++run.frames;
  }
  slam.finish();
  run.keyframes = slam.map().keyframe_count();
  return run;
}

}  // namespace

TEST_CASE("a hand-held camera on real footage initialises soon after it starts to move and keeps tracking",
          "[slam][real]") {
  // Each: the sample, the latest frame initialisation may complete at, the share of later frames tracked.
  // Measured: 20 (visp-cube's camera is still for its first 18 frames), 6 and 11; every later frame tracked.
  const auto [name, latest_init, min_tracked] = GENERATE(table<std::string, std::uint64_t, double>({
      {"visp-cube", 24, 0.95},
      {"imageio-realshort", 9, 0.9},
      {"kivy-city", 16, 0.9},
  }));
  CAPTURE(name);
  const RealRun run = run_real(name);
  REQUIRE(run.initialised_at.has_value());
  CHECK(*run.initialised_at <= latest_init);
  CHECK(double(run.tracked_after_init) / double(run.frames_after_init) >= min_tracked);
  CHECK(run.keyframes >= 3);
}

TEST_CASE("a fixed camera on real footage builds no map and says that it does not move", "[slam][real]") {
  // Pedestrians walk through the view; the first frame has nothing to compare with, every later one names
  // the cause.
  const RealRun run = run_real("opencv-vtest-still");
  CHECK_FALSE(run.initialised_at.has_value());
  CHECK(run.still_reasons == run.frames - 1);
}
