#pragma once

#include <concepts>
#include <memory>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <vector>

#include "maskslam/concepts/rejector.hpp"

namespace maskslam {

/// Any FeatureRejector behind one type, chosen at run time (see AnySegmenter for why). It always offers
/// extraction_mask: the held rejector's when it has one (ProvidesExtractionMask), else an empty mask, which
/// System treats as unmasked extraction, so a run is the same as with the rejector as template argument.
class AnyRejector {
 public:
  template <class R>
    requires(FeatureRejector<R> && !std::same_as<std::remove_cvref_t<R>, AnyRejector>)
  AnyRejector(R rejector) : model_(std::make_unique<Model<R>>(std::move(rejector))) {}

  AnyRejector(const AnyRejector& other) : model_(other.model_ ? other.model_->clone() : nullptr) {}
  AnyRejector& operator=(const AnyRejector& other) {
    if (this != &other) model_ = other.model_ ? other.model_->clone() : nullptr;
    return *this;
  }
  AnyRejector(AnyRejector&&) noexcept = default;
  AnyRejector& operator=(AnyRejector&&) noexcept = default;

  /// The held rejector's decisions. Throws std::logic_error on a moved-from AnyRejector.
  std::vector<bool> keep(const std::vector<cv::KeyPoint>& keypoints, const RejectionContext& context) {
    return held().keep(keypoints, context);
  }
  /// The held rejector's extraction mask, or an empty cv::Mat when it has none.
  cv::Mat extraction_mask(const cv::Mat& mask) const { return held().extraction_mask(mask); }

  /// The held rejector if it is an R, else nullptr (as std::function::target).
  template <class R>
  R* target() noexcept {
    auto* model = dynamic_cast<Model<R>*>(model_.get());
    return model ? &model->rejector : nullptr;
  }

 private:
  struct Concept {
    virtual ~Concept() = default;
    virtual std::unique_ptr<Concept> clone() const = 0;
    virtual std::vector<bool> keep(const std::vector<cv::KeyPoint>& keypoints, const RejectionContext& context) = 0;
    virtual cv::Mat extraction_mask(const cv::Mat& mask) const = 0;
  };
  template <class R>
  struct Model final : Concept {
    explicit Model(R r) : rejector(std::move(r)) {}
    std::unique_ptr<Concept> clone() const override { return std::make_unique<Model>(rejector); }
    std::vector<bool> keep(const std::vector<cv::KeyPoint>& keypoints, const RejectionContext& context) override {
      return rejector.keep(keypoints, context);
    }
    cv::Mat extraction_mask(const cv::Mat& mask) const override {
      if constexpr (ProvidesExtractionMask<R>) {
        return rejector.extraction_mask(mask);
      } else {
        return cv::Mat();
      }
    }
    R rejector;
  };

  Concept& held() const {
    if (!model_) throw std::logic_error("AnyRejector: used after it was moved from");
    return *model_;
  }

  std::unique_ptr<Concept> model_;
};

}  // namespace maskslam
