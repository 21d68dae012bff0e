#pragma once

#include <concepts>
#include <memory>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "maskslam/concepts/segmenter.hpp"

namespace maskslam {

/// Any Segmenter behind one type, chosen at run time: what lets the programs pick a segmenter by name with
/// one System instantiation instead of one per combination. Embedders who know their segmenter keep it as
/// System's template argument and pay no virtual call.
class AnySegmenter {
 public:
  template <class S>
    requires(Segmenter<S> && !std::same_as<std::remove_cvref_t<S>, AnySegmenter>)
  AnySegmenter(S segmenter) : model_(std::make_unique<Model<S>>(std::move(segmenter))) {}

  AnySegmenter(AnySegmenter&&) noexcept = default;
  AnySegmenter& operator=(AnySegmenter&&) noexcept = default;

  /// The held segmenter's mask. Throws std::logic_error on a moved-from AnySegmenter.
  cv::Mat segment(const SegmentationInput& input) { return held().segment(input); }
  /// The held segmenter's fallback mask (ProvidesFallbackSegmentation); empty when it has no fallback.
  cv::Mat segment_fallback(const SegmentationInput& input) { return held().segment_fallback(input); }

  /// The held segmenter if it is an S, else nullptr (as std::function::target).
  template <class S>
  S* target() noexcept {
    auto* model = dynamic_cast<Model<S>*>(model_.get());
    return model ? &model->segmenter : nullptr;
  }

 private:
  struct Concept {
    virtual ~Concept() = default;
    virtual cv::Mat segment(const SegmentationInput& input) = 0;
    virtual cv::Mat segment_fallback(const SegmentationInput& input) = 0;
  };
  template <class S>
  struct Model final : Concept {
    explicit Model(S s) : segmenter(std::move(s)) {}
    cv::Mat segment(const SegmentationInput& input) override { return segmenter.segment(input); }
    cv::Mat segment_fallback(const SegmentationInput& input) override {
      if constexpr (ProvidesFallbackSegmentation<S>) return segmenter.segment_fallback(input);
      return cv::Mat();
    }
    S segmenter;
  };

  Concept& held() {
    if (!model_) throw std::logic_error("AnySegmenter: used after it was moved from");
    return *model_;
  }

  std::unique_ptr<Concept> model_;
};

}  // namespace maskslam
