// SLAM for footage from any domain: no segmenter and no rejector unless asked for, and SystemConfig's
// defaults (ORB-SLAM2's monocular tracker and mapper). See maskslam/app/slam_app.hpp for its command line.
#include "maskslam/app/slam_app.hpp"

int main(int argc, char** argv) {
  return maskslam::run_slam_app(
      {.program = "generic_slam", .segmenter = "none", .rejector = "none", .backend = "ceres", .config = {}}, argc,
      argv);
}
