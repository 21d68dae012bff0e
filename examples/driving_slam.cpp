// The driving domain's SLAM program; see maskslam/app/slam_app.hpp for its command line.
#include "maskslam/app/slam_app.hpp"

int main(int argc, char** argv) {
  return maskslam::run_slam_app({.program = "driving_slam",
                                 .segmenter = "motion",
                                 .rejector = "mask",
                                 .backend = "ceres",
                                 .config = maskslam::driving_config()},
                                argc, argv);
}
