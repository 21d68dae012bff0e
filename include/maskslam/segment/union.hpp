#pragma once

#include <future>
#include <opencv2/core.hpp>
#include <string>
#include <utility>

#include "maskslam/concepts/segmenter.hpp"
#include "maskslam/error.hpp"
#include "maskslam/segment/mask_ops.hpp"

namespace maskslam {

/// Rejects a pixel when either segmenter rejects it, e.g. a network for known classes united with a
/// MotionSegmenter for whatever else moves.
template <Segmenter A, Segmenter B>
class UnionSegmenter {
 public:
  struct Options {
    /// Run the two segmenters on separate threads; each still sees frames one at a time, in order.
    bool parallel = false;
  };

  UnionSegmenter() = default;
  UnionSegmenter(A first, B second, const Options& options = Options{})
      : first_(std::move(first)), second_(std::move(second)), options_(options) {}

  /// The pixelwise maximum of both masks; InputError when the two disagree on the mask's size or type.
  cv::Mat segment(const SegmentationInput& input) {
    cv::Mat first_mask, second_mask;
    if (options_.parallel) {
      auto pending = std::async(std::launch::async, [this, &input] { return first_.segment(input); });
      second_mask = second_.segment(input);
      first_mask = pending.get();
    } else {
      first_mask = first_.segment(input);
      second_mask = second_.segment(input);
    }
    if (first_mask.size() != second_mask.size() || first_mask.type() != second_mask.type()) {
      throw InputError("UnionSegmenter: masks " + detail::mat_type_name(first_mask.type()) + " " +
                       std::to_string(first_mask.cols) + "x" + std::to_string(first_mask.rows) + " and " +
                       detail::mat_type_name(second_mask.type()) + " " + std::to_string(second_mask.cols) + "x" +
                       std::to_string(second_mask.rows) + ": one segmenter breaks the Segmenter contract");
    }
    cv::Mat mask;
    cv::bitwise_or(first_mask, second_mask, mask);
    return mask;
  }

  A& first() { return first_; }
  const A& first() const { return first_; }
  B& second() { return second_; }
  const B& second() const { return second_; }
  const Options& options() const { return options_; }

 private:
  A first_;
  B second_;
  Options options_;
};

}  // namespace maskslam
