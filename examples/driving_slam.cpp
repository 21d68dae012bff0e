// The driving preset's policies spelled out as System<...>, on a TUM-layout folder with its camera.yaml (what
// `maskslam-synth --world driving` writes), mapping on the System's own threads as a live camera would.
// The program with every flag and output is driving-slam.
//   driving_slam DIR [MIN_SHARE]   (exit 1 unless MIN_SHARE, default 0.9, of the frames from
//   initialisation on are tracked; 2 for a bad command line)
#include <concepts>
#include <cstddef>
#include <iostream>
#include <maskslam/io/command_line.hpp>
#include <maskslam/maskslam.hpp>
#include <string>

// Cars and pedestrians are found by moving against the camera's own motion, without a network; the mask
// rejector drops the keypoints on them. The same type as PresetSlam<DrivingPreset>.
using DrivingSystem = maskslam::System<maskslam::MotionSegmenter, maskslam::MaskRejector, maskslam::CeresBackend>;
static_assert(std::same_as<DrivingSystem, maskslam::PresetSlam<maskslam::DrivingPreset>>);

int main(int argc, char** argv) try {
  if (argc != 2 && argc != 3) throw maskslam::UsageError("expected DIR [MIN_SHARE]");
  const std::string folder = argv[1];
  const double min_share = argc == 3 ? maskslam::parse_number("MIN_SHARE", argv[2]) : 0.9;
  // open_dataset also reads kitti:, euroc:, folder: and video:; those bring no camera.yaml of their own.
  maskslam::AnySequence sequence = maskslam::open_dataset("tum:" + folder);
  const maskslam::CameraSettings settings = maskslam::read_settings(folder + "/camera.yaml");
  // The preset's 2000 ORB features (1000 elsewhere), as ORB-SLAM2's KITTI settings: with the traffic masked,
  // 1000 lost the rendered street in its first turn. An ORBextractor.nFeatures key in the file replaces them.
  const maskslam::SystemOptions config = maskslam::apply_settings(settings, maskslam::DrivingPreset::options());
  DrivingSystem slam(settings.camera, config);
  std::size_t frames = 0, tracked = 0;
  for (; auto frame = sequence.next(); ++frames) tracked += slam.track(*frame).state == maskslam::TrackingState::Ok;
  slam.finish();  // waits for the mapper and loop closer, then the final global bundle adjustment

  // trajectory(): the poses of the map's frames, initialisation's first one included, as the BA left them.
  const maskslam::Trajectory estimate = slam.trajectory();
  const std::size_t start = slam.initialization_frame().value_or(frames);
  std::cout.precision(3);
  std::cout << "driving_slam: " << config.extractor.n_features << " ORB features a frame, " << tracked << " of "
            << frames << " frames tracked (initialised at frame " << start << "), "
            << slam.map().keyframe_count() << " keyframes, " << slam.map().point_count() << " points\n";
  // The motion rule misses much of the rendered traffic: on maskslam-synth's driving world the ATE is many times
  // that with the world's own masks (driving-slam --segmenter gt; docs/slam.md, the ATE table).
  if (const maskslam::Trajectory truth = sequence.ground_truth(); !truth.empty() && estimate.size() >= 3) {
    const maskslam::AteResult ate = maskslam::compute_ate(truth, estimate);
    std::cout << "driving_slam: ATE " << ate.error.rmse << " m over " << ate.n << " frames, "
              << 100.0 * ate.error.rmse / maskslam::path_length(truth) << " % of the path\n";
  }
  return start < frames && double(tracked) >= min_share * double(frames - start) ? 0 : 1;
} catch (const maskslam::UsageError& error) {
  std::cerr << "driving_slam: " << error.what() << "\nusage: driving_slam DIR [MIN_SHARE]\n";
  return 2;
} catch (const std::exception& error) {  // InputError: a file missing or malformed; cv::Exception, bad_alloc
  std::cerr << "driving_slam: " << error.what() << "\n";
  return 1;
}
