#pragma once

#include <optional>
#include <string>
#include <vector>

#include "maskslam/concepts/segmenter.hpp"
#include "maskslam/segment/network_presets.hpp"
#include "maskslam/segment/onnx_segmenter.hpp"

namespace maskslam {

/// The driving domain's network path: ICNet, rejecting Cityscapes classes that move.
class DrivingSegmenter {
 public:
  struct Options {
    /// Empty: models/driving_icnet_small.onnx (see model_directory()).
    std::string model_path;
    /// Class indices to reject; unset: the model manifest's, else cityscapes::movable_classes().
    std::optional<std::vector<int>> reject_classes;
    /// Forwarded to OnnxSegmenter::Options::threads.
    int threads = 0;
  };

  /// The shipped model, default classes; InputError when the model is missing or does not fit.
  DrivingSegmenter();
  explicit DrivingSegmenter(const Options& options);

  /// As OnnxSegmenter::segment.
  cv::Mat segment(const SegmentationInput& input) { return network_.segment(input); }

  const OnnxSegmenter& network() const { return network_; }

 private:
  OnnxSegmenter network_;
};

}  // namespace maskslam
