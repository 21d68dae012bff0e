#include <catch2/catch.hpp>
#include <opencv2/core.hpp>
#include <random>

#include "maskslam/error.hpp"
#include "maskslam/eval/segmentation_metrics.hpp"

namespace {

cv::Mat rectangle_mask(cv::Size size, cv::Rect rect) {
  cv::Mat mask = cv::Mat::zeros(size, CV_8UC1);
  mask(rect).setTo(255);
  return mask;
}

}  // namespace

TEST_CASE("IoU, Dice and pixel accuracy of two overlapping rectangles", "[eval][segmentation]") {
  // 20x20 image, 10x10 squares offset by 5 px: TP 50, FP 50, FN 50, TN 250.
  const cv::Mat truth = rectangle_mask({20, 20}, {0, 0, 10, 10});
  const cv::Mat prediction = rectangle_mask({20, 20}, {5, 0, 10, 10});
  const auto counts = maskslam::count_confusion(truth, prediction);
  CHECK(counts.true_positive == 50);
  CHECK(counts.false_positive == 50);
  CHECK(counts.false_negative == 50);
  CHECK(counts.true_negative == 250);
  const auto scores = maskslam::segmentation_scores(truth, prediction);
  CHECK(scores.iou == Approx(1.0 / 3.0));
  CHECK(scores.dice == Approx(0.5));
  CHECK(scores.pixel_accuracy == Approx(0.75));
  // Dice = 2 IoU / (1 + IoU) for any pair.
  CHECK(scores.dice == Approx(2 * scores.iou / (1 + scores.iou)));
}

TEST_CASE("segmentation scores over a dataset: micro and per-image mean", "[eval][segmentation]") {
  maskslam::SegmentationAccumulator accumulator;
  CHECK_THROWS_AS(accumulator.micro(), maskslam::InputError);
  accumulator.add(rectangle_mask({20, 20}, {0, 0, 10, 10}), rectangle_mask({20, 20}, {5, 0, 10, 10}));
  // Nothing to find and nothing found: a perfect image.
  accumulator.add(cv::Mat::zeros(20, 20, CV_8UC1), cv::Mat::zeros(20, 20, CV_8UC1));
  REQUIRE(accumulator.images() == 2);
  CHECK(accumulator.per_image()[1].iou == 1.0);
  CHECK(accumulator.per_image()[1].dice == 1.0);

  const auto micro = accumulator.micro();
  CHECK(micro.iou == Approx(1.0 / 3.0));
  CHECK(micro.dice == Approx(0.5));
  CHECK(micro.pixel_accuracy == Approx(700.0 / 800.0));
  const auto mean = accumulator.per_image_mean();
  CHECK(mean.iou == Approx(2.0 / 3.0));
  CHECK(mean.dice == Approx(0.75));
  CHECK(mean.pixel_accuracy == Approx(0.875));
}

TEST_CASE("segmentation counts agree with OpenCV's bitwise operations on random masks", "[eval][segmentation]") {
  cv::RNG rng(42);
  cv::Mat truth(37, 53, CV_8UC1);
  cv::Mat prediction(37, 53, CV_8UC1);
  rng.fill(truth, cv::RNG::UNIFORM, 0, 2);
  rng.fill(prediction, cv::RNG::UNIFORM, 0, 2);
  truth *= 255;
  prediction *= 255;
  cv::Mat both, either;
  cv::bitwise_and(truth, prediction, both);
  cv::bitwise_or(truth, prediction, either);
  const auto scores = maskslam::segmentation_scores(truth, prediction);
  CHECK(scores.iou == Approx(double(cv::countNonZero(both)) / cv::countNonZero(either)));
  CHECK(scores.dice == Approx(2.0 * cv::countNonZero(both) / (cv::countNonZero(truth) + cv::countNonZero(prediction))));
  CHECK(scores.pixel_accuracy == Approx(1.0 - double(cv::countNonZero(truth != prediction)) / truth.total()));
}

TEST_CASE("segmentation metrics reject wrong types, sizes and values", "[eval][segmentation]") {
  const cv::Mat good = cv::Mat::zeros(10, 10, CV_8UC1);
  CHECK_THROWS_AS(maskslam::count_confusion(good, cv::Mat::zeros(10, 10, CV_8UC3)), maskslam::InputError);
  CHECK_THROWS_AS(maskslam::count_confusion(good, cv::Mat::zeros(10, 10, CV_32FC1)), maskslam::InputError);
  CHECK_THROWS_WITH(maskslam::count_confusion(good, cv::Mat::zeros(10, 11, CV_8UC1)), Catch::Contains("10x10"));
  CHECK_THROWS_AS(maskslam::count_confusion(cv::Mat(), good), maskslam::InputError);
  cv::Mat odd = good.clone();
  odd.at<std::uint8_t>(3, 7) = 128;
  CHECK_THROWS_WITH(maskslam::count_confusion(good, odd), Catch::Contains("(x=7, y=3)") && Catch::Contains("128"));
  maskslam::SegmentationAccumulator accumulator;
  CHECK_THROWS_AS(accumulator.add(good, odd), maskslam::InputError);
  CHECK(accumulator.images() == 0);
}

TEST_CASE("mean IoU over classes of label images", "[eval][segmentation]") {
  // 1x6 labels; truth 0 0 1 1 2 2, prediction 0 1 1 1 2 0.
  // class 0: TP 1, union {0,1,5} = 3 -> 1/3; class 1: TP 2, union {1,2,3} = 3 -> 2/3; class 2: 1/2.
  const cv::Mat truth = (cv::Mat_<std::uint8_t>(1, 6) << 0, 0, 1, 1, 2, 2);
  const cv::Mat prediction = (cv::Mat_<std::uint8_t>(1, 6) << 0, 1, 1, 1, 2, 0);
  maskslam::ClassConfusion confusion(4);
  confusion.add(truth, prediction);
  CHECK(confusion.count(0, 1) == 1);
  CHECK(confusion.count(2, 0) == 1);
  CHECK(confusion.iou(0) == Approx(1.0 / 3.0));
  CHECK(confusion.iou(1) == Approx(2.0 / 3.0));
  CHECK(confusion.iou(2) == Approx(0.5));
  CHECK(confusion.iou(3) == 1.0);
  // Class 3 appears nowhere and is left out of the mean.
  CHECK(confusion.mean_iou() == Approx((1.0 / 3.0 + 2.0 / 3.0 + 0.5) / 3.0));
  CHECK(maskslam::mean_iou(truth, prediction, 3) == Approx(0.5));
  CHECK_THROWS_WITH(maskslam::mean_iou(truth, prediction, 2), Catch::Contains("label 2"));
  CHECK_THROWS_AS(maskslam::ClassConfusion(0), maskslam::InputError);
}
