// The driving domain's SLAM program: maskslam-slam with the driving preset (presets.hpp) as its default; see
// maskslam/app/slam_app.hpp for its command line.
#include "maskslam/app/slam_app.hpp"

int main(int argc, char** argv) {
  return maskslam::run_slam_app({.program = "driving-slam", .preset = "driving"}, argc, argv);
}
