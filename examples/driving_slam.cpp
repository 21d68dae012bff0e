// The driving domain's SLAM program; see maskslam/app/slam_app.hpp for its command line.
#include "maskslam/app/slam_app.hpp"

int main(int argc, char** argv) { return maskslam::run_slam_app({"driving_slam", "motion", "mask", "ceres"}, argc, argv); }
