#pragma once

#include <utility>

#include "maskslam/concepts/segmenter.hpp"

namespace maskslam {

/// A slow segmenter (a network, say) with a cheap one for the frames its carried masks no longer cover:
/// System masks a frame with `Fallback` when the newest mask of `Primary` is older than
/// SystemOptions::max_mask_age_s. The two are separate objects, so the fallback may run on the tracking
/// thread while the primary runs on the segmentation thread.
template <Segmenter Primary, Segmenter Fallback>
class WithFallback {
 public:
  WithFallback() = default;
  WithFallback(Primary primary, Fallback fallback) : primary_(std::move(primary)), fallback_(std::move(fallback)) {}

  cv::Mat segment(const SegmentationInput& input) { return primary_.segment(input); }
  cv::Mat segment_fallback(const SegmentationInput& input) { return fallback_.segment(input); }

  Primary& primary() { return primary_; }
  const Primary& primary() const { return primary_; }
  Fallback& fallback() { return fallback_; }
  const Fallback& fallback() const { return fallback_; }

 private:
  Primary primary_;
  Fallback fallback_;
};

}  // namespace maskslam
