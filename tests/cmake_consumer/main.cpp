// A user's program against the installed package: a short synthetic run through a shipped preset.
#include <iostream>
#include <maskslam/maskslam.hpp>
#include <maskslam/sim/synthetic_sequence.hpp>
#include <maskslam/sim/world.hpp>

int main() {
  maskslam::WorldOptions options;
  options.width = 320;
  options.height = 240;
  options.frames = 20;
  const maskslam::World world = maskslam::make_world("endoscope", options);
  maskslam::SystemOptions config;
  config.deterministic = true;
  maskslam::GroundTruthMaskSlam slam(world.camera(), config);
  maskslam::SyntheticSequence sequence(world);
  int tracked = 0;
  while (auto frame = sequence.next()) tracked += slam.track(*frame).state == maskslam::TrackingState::Ok;
  slam.finish();
  std::cout << "consumer: tracked " << tracked << " of 20 frames\n";
  try {
    maskslam::read_settings("/nonexistent/camera.yaml");
  } catch (const maskslam::InputError& e) {
    std::cout << "consumer: InputError as expected: " << e.what() << "\n";
    // Initialisation takes the first few frames; the rest must track.
    return tracked >= 5 ? 0 : 1;
  }
  return 1;
}
