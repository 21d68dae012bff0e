// The endoscope domain's SLAM program; see maskslam/app/slam_app.hpp for its command line.
#include "maskslam/app/slam_app.hpp"

int main(int argc, char** argv) {
  return maskslam::run_slam_app({.program = "endoscope_slam",
                                 .segmenter = "endoscope",
                                 .rejector = "mask",
                                 .backend = "ceres",
                                 .config = maskslam::endoscope_config()},
                                argc, argv);
}
