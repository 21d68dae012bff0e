#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "../support/small_worlds.hpp"
#include "maskslam/error.hpp"
#include "maskslam/eval/segmentation_metrics.hpp"
#include "maskslam/segment/mask_carrier.hpp"
#include "maskslam/sim/world.hpp"

using namespace maskslam;

namespace {

// IoU of frame 0's ground-truth mask carried to frame `age`, against that frame's own, summed over the
// sources 0, 10, 20, ... of a 320x240 world; the flow on the images scaled by `flow_scale`.
double carried_iou(const World& world, MaskCarry method, int age, double flow_scale = 1.0) {
  MaskCarrierOptions options;
  options.method = method;
  options.grow_per_frame = 0.0;
  options.flow_scale = flow_scale;
  MaskCarrier carrier(options);
  ConfusionCounts counts;
  for (int source = 0; source + age < world.options().frames; source += 10) {
    const RenderedFrame from = world.render(source);
    const RenderedFrame to = world.render(source + age);
    counts += count_confusion(to.mask, carrier.carry(from.mask, from.image, to.image, age));
  }
  return segmentation_scores(counts).iou;
}

}  // namespace

TEST_CASE("A mask carried by the image's flow follows the moving objects better than the mask held still",
          "[segment][carrier]") {
  for (const std::string kind : {"endoscope", "driving", "underwater"}) {
    const World world = make_world(kind, test_support::small_world(25, true, 3));
    const double held = carried_iou(world, MaskCarry::Hold, 5);
    const double flowed = carried_iou(world, MaskCarry::Flow, 5);
    // The default: the flow of the half-size images, read back at full size.
    const double half = carried_iou(world, MaskCarry::Flow, 5, 0.5);
    INFO(kind << ": IoU five frames on, held " << held << ", carried by flow " << flowed << ", by the half-size flow "
              << half);
    CHECK(flowed > held);
    CHECK(flowed > 0.8);
    CHECK(half > held);
    CHECK(half > flowed - 0.03);
    CHECK(carried_iou(world, MaskCarry::Flow, 1) > flowed);
  }
}

TEST_CASE("A carried mask grows with its age, keeps its type, and bad input is an InputError", "[segment][carrier]") {
  cv::Mat image(120, 160, CV_8UC3);
  cv::randu(image, 0, 255);
  cv::Mat mask = cv::Mat::zeros(120, 160, CV_8UC1);
  mask(cv::Rect(60, 40, 20, 20)).setTo(255);
  MaskCarrierOptions options;
  options.method = MaskCarry::Hold;
  options.grow_per_frame = 2.0;
  options.max_grow = 5;
  MaskCarrier carrier(options);
  CHECK(cv::countNonZero(carrier.carry(mask, image, image, 0) != mask) == 0);
  const cv::Mat one = carrier.carry(mask, image, image, 1);
  const cv::Mat old = carrier.carry(mask, image, image, 10);
  CHECK(one.type() == CV_8UC1);
  // A 20-pixel square grown by 2 and by at most 5 pixels (elliptical element: the corners stay cut).
  CHECK(cv::countNonZero(one) > 20 * 20);
  CHECK(cv::countNonZero(one) < 24 * 24);
  CHECK(cv::countNonZero(old) > cv::countNonZero(one));
  CHECK(cv::countNonZero(old) <= 30 * 30);
  // The same image: the flow is zero and the carried mask is the mask.
  MaskCarrier flow({MaskCarry::Flow, 0.0, 0});
  CHECK(cv::countNonZero(flow.carry(mask, image, image, 3) != mask) < 20);

  using Catch::Matchers::Contains;
  CHECK_THROWS_WITH(carrier.carry(mask, image(cv::Rect(0, 0, 80, 60)).clone(), image, 1),
                    Contains("the mask's image must be CV_8UC1 or CV_8UC3 of the mask's size"));
  CHECK_THROWS_WITH(carrier.carry(cv::Mat(), image, image, 1), Contains("the mask must be CV_8UC1"));
  cv::Mat floats;
  image.convertTo(floats, CV_32FC3);
  CHECK_THROWS_WITH(carrier.carry(mask, image, floats, 1), Contains("the image must be CV_8UC1 or CV_8UC3"));
  CHECK_THROWS_AS(MaskCarrier({MaskCarry::Flow, -1.0, 4}), InputError);
  CHECK_THROWS_AS(MaskCarrier({MaskCarry::Flow, 1.0, 65}), InputError);
  for (double scale : {0.05, 1.5, std::nan("")}) CHECK_THROWS_AS(MaskCarrier({MaskCarry::Flow, 1.0, 4, scale}), InputError);
}
