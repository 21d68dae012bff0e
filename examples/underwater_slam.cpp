// The underwater domain's SLAM program; see maskslam/app/slam_app.hpp for its command line.
#include "maskslam/app/slam_app.hpp"

int main(int argc, char** argv) {
  return maskslam::run_slam_app({.program = "underwater_slam",
                                 .segmenter = "underwater",
                                 .rejector = "mask",
                                 .backend = "ceres",
                                 .config = maskslam::SystemConfig{}},
                                argc, argv);
}
