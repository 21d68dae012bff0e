#pragma once

#include <chrono>
#include <opencv2/core.hpp>
#include <thread>
#include <utility>

#include "maskslam/concepts/segmenter.hpp"
#include "maskslam/error.hpp"

namespace maskslam {

/// Any segmenter made to take a fixed time per frame: its mask is returned `latency` after the call began
/// (or when it is done, if it takes longer). Stands in for a network of known cost, to measure what a slow
/// segmenter does to a run (SystemOptions::segment_every, asynchronous segmentation) without one.
template <Segmenter S>
class DelayedSegmenter {
 public:
  /// InputError for a negative latency or one above a minute.
  DelayedSegmenter(S inner, std::chrono::milliseconds latency) : inner_(std::move(inner)), latency_(latency) {
    if (latency.count() < 0 || latency > std::chrono::minutes(1)) {
      throw InputError("DelayedSegmenter: the latency must be in 0..60000 ms, got " + std::to_string(latency.count()));
    }
  }

  cv::Mat segment(const SegmentationInput& input) {
    const auto start = std::chrono::steady_clock::now();
    cv::Mat mask = inner_.segment(input);
    std::this_thread::sleep_until(start + latency_);
    return mask;
  }

  S& inner() { return inner_; }
  std::chrono::milliseconds latency() const { return latency_; }

 private:
  S inner_;
  std::chrono::milliseconds latency_;
};

}  // namespace maskslam
