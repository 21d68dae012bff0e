// The endoscope preset's System, instantiated directly, on a TUM-layout folder with its camera.yaml (what
// `maskslam-synth --world endoscope` writes). The program with every flag and output is endoscope-slam.
//   endoscope_slam DIR [MIN_SHARE]   (exit 1 unless MIN_SHARE, default 0.9, of the frames from
//   initialisation on are tracked; 2 for a bad command line)
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <maskslam/io/command_line.hpp>
#include <maskslam/io/tum.hpp>
#include <maskslam/maskslam.hpp>

int main(int argc, char** argv) {
  try {
    if (argc < 2 || argc > 3) throw maskslam::UsageError("usage: endoscope_slam DIR [MIN_SHARE]");
    const std::filesystem::path folder = argv[1];
    const double min_share = argc > 2 ? maskslam::parse_number("MIN_SHARE", argv[2]) : 0.9;
    // The file's keys (fps, ORBextractor.*, Tracker.*) laid over the preset, as the programs do.
    const maskslam::CameraSettings settings = maskslam::read_settings((folder / "camera.yaml").string());
    maskslam::SystemOptions config = maskslam::apply_settings(settings, maskslam::EndoscopePreset::options());
    config.deterministic = true;  // mapping on this thread too: every run gives the same numbers
    // System<EndoscopeSegmenter, ChainedRejector<MaskRejector, EpipolarRejector>, CeresBackend>.
    maskslam::PresetSlam<maskslam::EndoscopePreset> slam(settings.camera, config);
    maskslam::TumSequence sequence(folder.string());
    std::int64_t frames = 0, tracked = 0, extracted = 0, rejected = 0;
    for (; auto frame = sequence.next(); ++frames) {
      const maskslam::TrackResult result = slam.track(*frame);
      tracked += result.state == maskslam::TrackingState::Ok;
      // The instruments' corners are masked before extraction; what the rejector still drops is mostly the
      // epipolar check's: keypoints moving against the camera's motion (tissue pushed by a tool, say).
      extracted += result.keypoints_extracted;
      rejected += result.keypoints_rejected;
    }
    slam.finish();  // the final global bundle adjustment moves the poses once more
    const auto start = slam.initialization_frame();
    std::cout.precision(3);
    if (!start) {
      std::cerr << "endoscope_slam: not initialised in " << frames << " frames\n";  // a state, not an error
      return 1;
    }
    const std::int64_t after = frames - std::int64_t(*start);
    std::cout << "endoscope_slam: initialised at frame " << *start << ", tracked " << tracked << " of the " << after
              << " frames from there; the rejector dropped "
              << 100.0 * double(rejected) / double(std::max<std::int64_t>(extracted, 1)) << " % of the keypoints\n";
    const maskslam::Trajectory truth = sequence.ground_truth();
    if (!truth.empty()) {
      std::cout << "endoscope_slam: ATE " << maskslam::compute_ate(truth, slam.trajectory()).error.rmse << " m\n";
    }
    return tracked >= min_share * double(after) ? 0 : 1;
  } catch (const std::exception& error) {  // UsageError, InputError (a file missing or malformed), OpenCV's
    std::cerr << "endoscope_slam: " << error.what() << "\n";
    return dynamic_cast<const maskslam::UsageError*>(&error) ? 2 : 1;
  }
}
