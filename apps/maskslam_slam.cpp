// maskslam-slam: SLAM on any footage, with a domain's policies and settings chosen by --preset
// (endoscope, driving, underwater, or generic, the default: no segmenter, no rejector); see
// maskslam/app/slam_app.hpp for its command line.
#include "maskslam/app/slam_app.hpp"

int main(int argc, char** argv) { return maskslam::run_slam_app({.program = "maskslam-slam"}, argc, argv); }
