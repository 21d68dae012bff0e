// The underwater preset's System with its segmenter built by hand, on a TUM-layout folder with its
// camera.yaml (what `maskslam-synth --world underwater` writes). The program with every flag and output is
// underwater-slam.
//   underwater_slam DIR [MIN_SHARE]   (exit 1 unless MIN_SHARE, default 0.9, of the frames from
//   initialisation on are tracked; 2 for a bad command line)
#include <iostream>
#include <maskslam/io/command_line.hpp>
#include <maskslam/io/tum.hpp>
#include <maskslam/maskslam.hpp>
#include <optional>
#include <string>

int main(int argc, char** argv) {
  try {
    if (argc < 2 || argc > 3) throw maskslam::UsageError("usage: underwater_slam DIR [MIN_SHARE]");
    const std::string folder = argv[1];
    const double min_share = argc == 3 ? maskslam::parse_number("MIN_SHARE", argv[2]) : 0.9;
    maskslam::TumSequence sequence(folder);
    std::optional<maskslam::SequenceFrame> frame = sequence.next();
    if (!frame) throw maskslam::InputError("no frames", folder);
    // The domain's twist: haze. The segmenter dehazes each frame (dark-channel prior) before it keeps the
    // textured structure and masks open water; this is what that step infers from the first frame.
    std::cout.precision(3);
    const maskslam::Dehazer::Estimate haze = maskslam::Dehazer().estimate(frame->image);
    const cv::Scalar water = haze.atmospheric_light;
    std::cout << "underwater_slam: water colour (B, G, R) " << water[0] << ", " << water[1] << ", " << water[2]
              << "; mean transmission " << cv::mean(haze.transmission)[0] << " (1: no haze)\n";
    maskslam::UnderwaterSegmenter::Options options;
    options.dehazer.omega = 0.5;  // the share of haze removed (the default): far rock should still look far

    const maskslam::CameraSettings settings = maskslam::read_settings(folder + "/camera.yaml");
    maskslam::SystemOptions config = maskslam::apply_settings(settings, maskslam::UnderwaterPreset::options());
    config.deterministic = true;  // one thread: the tracked share does not depend on the machine's load
    maskslam::UnderwaterSlam slam(settings.camera, config, maskslam::UnderwaterSegmenter(options));
    int frames = 0, tracked = 0;
    long corners = 0, water_corners = 0;
    for (; frame; frame = sequence.next(), ++frames) {
      const maskslam::TrackResult result = slam.track(*frame);
      if (result.state == maskslam::TrackingState::Ok) ++tracked;
      corners += result.corners_detected;
      water_corners += result.corners_masked;  // on open water and anything smooth: gone before extraction
    }
    slam.finish();

    const int start = int(slam.initialization_frame().value_or(frames));
    std::cout << "underwater_slam: tracked " << tracked << " of the " << frames - start << " frames from frame "
              << start << "; the mask took " << 100.0 * double(water_corners) / double(corners ? corners : 1)
              << " % of the FAST corners\n";
    if (const maskslam::Trajectory truth = sequence.ground_truth(); !truth.empty() && tracked >= 3) {
      std::cout << "underwater_slam: ATE " << maskslam::compute_ate(truth, slam.trajectory()).error.rmse << " m\n";
    }
    return start < frames && tracked >= min_share * (frames - start) ? 0 : 1;
  } catch (const std::exception& error) {  // InputError (a file missing or malformed), cv::Exception, bad_alloc
    std::cerr << "underwater_slam: " << error.what() << "\n";
    return dynamic_cast<const maskslam::UsageError*>(&error) ? 2 : 1;  // 2: a bad command line
  }
}
