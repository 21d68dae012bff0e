#include "maskslam/segment/driving.hpp"

namespace maskslam {

DrivingSegmenter::DrivingSegmenter() : DrivingSegmenter(Options{}) {}

DrivingSegmenter::DrivingSegmenter(const Options& options)
    : network_([&options] {
        OnnxSegmenter::Options network = icnet_options(options.model_path);
        if (options.reject_classes) network.reject_classes = *options.reject_classes;
        network.threads = options.threads;
        return network;
      }()) {}

}  // namespace maskslam
