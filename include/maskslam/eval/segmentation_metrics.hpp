#pragma once

// Segmentation quality of binary masks (CV_8UC1, 255 = positive, e.g. "instrument" or "moving"; 0 =
// negative), as the endoscope seed reports it (its eq. 5-6):
//   IoU = TP / (TP + FP + FN),  Dice = 2 TP / (2 TP + FP + FN),  pixel accuracy = (TP + TN) / all.
// An image where neither mask has a positive pixel scores IoU = Dice = 1: the prediction is perfect.
// Over a dataset two averages are common and both are given: micro (ratios of the summed counts, so large
// objects weigh more) and per-image mean (the seed's "predictions were made for each image and the final
// results were averaged"). Label images (CV_8UC1, value = class index) get a confusion matrix and mean IoU.

#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "maskslam/error.hpp"

namespace maskslam {

/// Pixel counts of a binary prediction against ground truth.
struct ConfusionCounts {
  std::uint64_t true_positive = 0;
  std::uint64_t false_positive = 0;
  std::uint64_t false_negative = 0;
  std::uint64_t true_negative = 0;

  ConfusionCounts& operator+=(const ConfusionCounts& other) {
    true_positive += other.true_positive;
    false_positive += other.false_positive;
    false_negative += other.false_negative;
    true_negative += other.true_negative;
    return *this;
  }
};

/// IoU, Dice and pixel accuracy, each in [0, 1].
struct SegmentationScores {
  double iou = 0.0;
  double dice = 0.0;
  double pixel_accuracy = 0.0;
};

namespace detail {

// Both images must be non-empty CV_8UC1 of one size; `what` names the caller in the message.
inline void check_label_pair(const cv::Mat& ground_truth, const cv::Mat& prediction, const std::string& what) {
  const auto check = [&](const cv::Mat& image, const char* which) {
    if (image.empty()) throw InputError(what + ": the " + which + " image is empty");
    if (image.type() != CV_8UC1) {
      throw InputError(what + ": the " + which + " image has OpenCV type " + std::to_string(image.type()) +
                       ", expected CV_8UC1 (" + std::to_string(CV_8UC1) + ")");
    }
  };
  check(ground_truth, "ground-truth");
  check(prediction, "predicted");
  if (ground_truth.size() != prediction.size()) {
    std::ostringstream message;
    message << what << ": ground truth is " << ground_truth.cols << "x" << ground_truth.rows
            << " but the prediction is " << prediction.cols << "x" << prediction.rows;
    throw InputError(message.str());
  }
}

inline double ratio_or_one(std::uint64_t numerator, std::uint64_t denominator) {
  return denominator == 0 ? 1.0 : static_cast<double>(numerator) / static_cast<double>(denominator);
}

}  // namespace detail

/// Counts of a binary prediction against ground truth. Throws InputError unless both are non-empty
/// CV_8UC1 of one size holding only 0 and 255 (the message names the first other value and its pixel).
inline ConfusionCounts count_confusion(const cv::Mat& ground_truth, const cv::Mat& prediction) {
  detail::check_label_pair(ground_truth, prediction, "segmentation metrics");
  ConfusionCounts counts;
  for (int row = 0; row < ground_truth.rows; ++row) {
    const std::uint8_t* truth = ground_truth.ptr<std::uint8_t>(row);
    const std::uint8_t* predicted = prediction.ptr<std::uint8_t>(row);
    for (int col = 0; col < ground_truth.cols; ++col) {
      const auto check_binary = [&](std::uint8_t value, const char* which) {
        if (value == 0 || value == 255) return;
        std::ostringstream message;
        message << "segmentation metrics: pixel (x=" << col << ", y=" << row << ") of the " << which << " mask is "
                << int(value) << "; binary masks hold only 0 and 255";
        throw InputError(message.str());
      };
      check_binary(truth[col], "ground-truth");
      check_binary(predicted[col], "predicted");
      const bool truth_positive = truth[col] == 255;
      const bool predicted_positive = predicted[col] == 255;
      if (truth_positive && predicted_positive) {
        ++counts.true_positive;
      } else if (predicted_positive) {
        ++counts.false_positive;
      } else if (truth_positive) {
        ++counts.false_negative;
      } else {
        ++counts.true_negative;
      }
    }
  }
  return counts;
}

/// Scores of a set of counts (an image, or a dataset's sum).
inline SegmentationScores segmentation_scores(const ConfusionCounts& counts) {
  const std::uint64_t errors = counts.false_positive + counts.false_negative;
  const std::uint64_t all = counts.true_positive + counts.true_negative + errors;
  SegmentationScores scores;
  scores.iou = detail::ratio_or_one(counts.true_positive, counts.true_positive + errors);
  scores.dice = detail::ratio_or_one(2 * counts.true_positive, 2 * counts.true_positive + errors);
  scores.pixel_accuracy = detail::ratio_or_one(counts.true_positive + counts.true_negative, all);
  return scores;
}

/// Scores of one binary prediction against ground truth; see count_confusion for what is accepted.
inline SegmentationScores segmentation_scores(const cv::Mat& ground_truth, const cv::Mat& prediction) {
  return segmentation_scores(count_confusion(ground_truth, prediction));
}

/// Binary segmentation scores accumulated over a dataset, image by image.
class SegmentationAccumulator {
 public:
  /// Adds one image pair; throws as count_confusion does, leaving the accumulator unchanged.
  void add(const cv::Mat& ground_truth, const cv::Mat& prediction) {
    const ConfusionCounts counts = count_confusion(ground_truth, prediction);
    const SegmentationScores scores = segmentation_scores(counts);
    total_ += counts;
    per_image_.push_back(scores);
  }

  std::size_t images() const { return per_image_.size(); }
  const ConfusionCounts& total_counts() const { return total_; }
  const std::vector<SegmentationScores>& per_image() const { return per_image_; }

  /// Scores of the summed counts. Throws InputError when no image was added.
  SegmentationScores micro() const {
    require_images();
    return segmentation_scores(total_);
  }

  /// Mean of the per-image scores. Throws InputError when no image was added.
  SegmentationScores per_image_mean() const {
    require_images();
    SegmentationScores mean;
    for (const SegmentationScores& scores : per_image_) {
      mean.iou += scores.iou;
      mean.dice += scores.dice;
      mean.pixel_accuracy += scores.pixel_accuracy;
    }
    const double n = static_cast<double>(per_image_.size());
    mean.iou /= n;
    mean.dice /= n;
    mean.pixel_accuracy /= n;
    return mean;
  }

 private:
  void require_images() const {
    if (per_image_.empty()) throw InputError("segmentation metrics: no image pair was added");
  }

  ConfusionCounts total_;
  std::vector<SegmentationScores> per_image_;
};

/// Confusion matrix of label images with classes 0 .. classes-1, accumulated over any number of images.
class ClassConfusion {
 public:
  /// Throws InputError unless 1 <= classes <= 256 (labels are 8-bit).
  explicit ClassConfusion(int classes) : classes_(classes) {
    if (classes < 1 || classes > 256) {
      throw InputError("ClassConfusion: classes = " + std::to_string(classes) + " must be in 1..256");
    }
    counts_.assign(static_cast<std::size_t>(classes) * static_cast<std::size_t>(classes), 0);
  }

  /// Adds one pair of label images. Throws InputError unless both are non-empty CV_8UC1 of one size with
  /// every label below `classes`; the accumulator is then unchanged.
  void add(const cv::Mat& ground_truth, const cv::Mat& prediction) {
    detail::check_label_pair(ground_truth, prediction, "ClassConfusion");
    std::vector<std::uint64_t> image_counts(counts_.size(), 0);
    for (int row = 0; row < ground_truth.rows; ++row) {
      const std::uint8_t* truth = ground_truth.ptr<std::uint8_t>(row);
      const std::uint8_t* predicted = prediction.ptr<std::uint8_t>(row);
      for (int col = 0; col < ground_truth.cols; ++col) {
        if (truth[col] >= classes_ || predicted[col] >= classes_) {
          std::ostringstream message;
          message << "ClassConfusion: pixel (x=" << col << ", y=" << row << ") has label "
                  << int(truth[col] >= classes_ ? truth[col] : predicted[col]) << " in the "
                  << (truth[col] >= classes_ ? "ground truth" : "prediction") << ", but there are only " << classes_
                  << " classes";
          throw InputError(message.str());
        }
        ++image_counts[index(truth[col], predicted[col])];
      }
    }
    for (std::size_t k = 0; k < counts_.size(); ++k) counts_[k] += image_counts[k];
  }

  int classes() const { return classes_; }

  /// Pixels of true class `truth` predicted as `predicted`.
  std::uint64_t count(int truth, int predicted) const { return counts_[index(truth, predicted)]; }

  /// IoU of one class; 1 when the class appears in neither ground truth nor prediction.
  double iou(int c) const { return detail::ratio_or_one(count(c, c), union_count(c)); }

  /// Mean IoU over the classes that appear in the ground truth or the prediction. Throws InputError
  /// when nothing was added.
  double mean_iou() const {
    double sum = 0.0;
    int present = 0;
    for (int c = 0; c < classes_; ++c) {
      if (union_count(c) == 0) continue;
      sum += iou(c);
      ++present;
    }
    if (present == 0) throw InputError("ClassConfusion: no image pair was added");
    return sum / present;
  }

 private:
  std::size_t index(int truth, int predicted) const {
    return static_cast<std::size_t>(truth) * static_cast<std::size_t>(classes_) + static_cast<std::size_t>(predicted);
  }

  // Pixels labelled c in the ground truth or in the prediction.
  std::uint64_t union_count(int c) const {
    std::uint64_t sum = 0;
    for (int other = 0; other < classes_; ++other) sum += count(c, other) + count(other, c);
    return sum - count(c, c);
  }

  int classes_;
  std::vector<std::uint64_t> counts_;
};

/// Mean IoU over classes of one pair of label images; see ClassConfusion.
inline double mean_iou(const cv::Mat& ground_truth, const cv::Mat& prediction, int classes) {
  ClassConfusion confusion(classes);
  confusion.add(ground_truth, prediction);
  return confusion.mean_iou();
}

}  // namespace maskslam
