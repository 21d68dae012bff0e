// The endoscope domain's SLAM program; see maskslam/app/slam_app.hpp for its command line.
#include "maskslam/app/slam_app.hpp"

// The epipolar check after the mask: on three endoscope worlds (seeds 5, 7, 11) it never did worse than the
// mask alone and took up to half the ATE off, with the weight-free segmenter and with ground-truth masks
// (docs/slam.md). On the driving and underwater worlds it did worse, so their programs keep the mask alone.
int main(int argc, char** argv) {
  return maskslam::run_slam_app({.program = "endoscope_slam",
                                 .segmenter = "endoscope",
                                 .rejector = "mask+epipolar",
                                 .backend = "ceres",
                                 .config = maskslam::endoscope_config()},
                                argc, argv);
}
