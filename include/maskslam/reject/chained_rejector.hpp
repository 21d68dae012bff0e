#pragma once

#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "maskslam/concepts/rejector.hpp"

namespace maskslam {

/// Applies First, then Second to the keypoints First kept; a keypoint survives when both keep it. Second
/// sees only the survivors (with their descriptors), so e.g. MaskRejector before EpipolarRejector keeps the
/// masked movers out of the fundamental-matrix estimate.
template <FeatureRejector First, FeatureRejector Second>
class ChainedRejector {
 public:
  ChainedRejector() = default;
  ChainedRejector(First first, Second second) : first_(std::move(first)), second_(std::move(second)) {}

  /// Throws std::logic_error when a stage returns the wrong number of decisions (a broken rejector).
  std::vector<bool> keep(const std::vector<cv::KeyPoint>& keypoints, const RejectionContext& context) {
    std::vector<bool> kept = first_.keep(keypoints, context);
    require_size(kept, keypoints.size(), "first");
    std::vector<std::size_t> survivors;
    for (std::size_t i = 0; i < kept.size(); ++i) {
      if (kept[i]) survivors.push_back(i);
    }
    std::vector<cv::KeyPoint> subset;
    subset.reserve(survivors.size());
    RejectionContext subset_context = context;
    subset_context.descriptors = cv::Mat();
    if (!context.descriptors.empty() && !survivors.empty()) {
      subset_context.descriptors.create(static_cast<int>(survivors.size()), context.descriptors.cols,
                                        context.descriptors.type());
    }
    for (std::size_t j = 0; j < survivors.size(); ++j) {
      subset.push_back(keypoints[survivors[j]]);
      if (!subset_context.descriptors.empty()) {
        context.descriptors.row(static_cast<int>(survivors[j]))
            .copyTo(subset_context.descriptors.row(static_cast<int>(j)));
      }
    }
    const std::vector<bool> kept_by_second = second_.keep(subset, subset_context);
    require_size(kept_by_second, subset.size(), "second");
    for (std::size_t j = 0; j < survivors.size(); ++j) kept[survivors[j]] = kept_by_second[j];
    return kept;
  }

  /// The union of what either stage wants the extractor to avoid; present when at least one stage has it.
  cv::Mat extraction_mask(const cv::Mat& mask) const
    requires(ProvidesExtractionMask<First> || ProvidesExtractionMask<Second>)
  {
    const auto of = [&mask](const auto& stage) {
      if constexpr (ProvidesExtractionMask<std::remove_cvref_t<decltype(stage)>>) {
        return stage.extraction_mask(mask);
      } else {
        return cv::Mat();
      }
    };
    const cv::Mat a = of(first_);
    const cv::Mat b = of(second_);
    if (a.empty()) return b;
    if (b.empty()) return a;
    return a | b;
  }

  First& first() noexcept { return first_; }
  const First& first() const noexcept { return first_; }
  Second& second() noexcept { return second_; }
  const Second& second() const noexcept { return second_; }

 private:
  static void require_size(const std::vector<bool>& decisions, std::size_t expected, const char* stage) {
    if (decisions.size() != expected) {
      throw std::logic_error(std::string("ChainedRejector: the ") + stage + " rejector returned " +
                             std::to_string(decisions.size()) + " decisions for " + std::to_string(expected) +
                             " keypoints");
    }
  }

  First first_;
  Second second_;
};

}  // namespace maskslam
