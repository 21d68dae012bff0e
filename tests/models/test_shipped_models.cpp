// The networks shipped in models/ (trained by tools/train/train_all.sh) must still do what their manifests
// claim: the C++ preprocessing and decision reproduce the trainer's own mask on its parity image, and on the
// first held-out sequence of the manifest, re-rendered here, the mean IoU is at most 0.05 below the
// manifest's figure for the same frames.

#include <catch2/catch.hpp>
#include <filesystem>
#include <numeric>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "maskslam/eval/segmentation_metrics.hpp"
#include "maskslam/segment/network_presets.hpp"
#include "maskslam/segment/onnx_segmenter.hpp"
#include "maskslam/sim/world.hpp"

using namespace maskslam;

namespace {

struct ShippedModel {
  const char* name;
  const char* world;
  // The first held-out sequence of train_all.sh: seed and dynamic fraction, 40 frames at 320 x 256.
  std::uint64_t held_out_seed;
  OnnxSegmenter::Options (*preset)(const std::string&);
};

const ShippedModel kShipped[] = {
    {"endoscope_ternausnet16_small", "endoscope", 151, ternausnet16_options},
    {"driving_icnet_small", "driving", 251, icnet_options},
    {"underwater_fcn8s_small", "underwater", 351, fcn8s_options},
};

constexpr int kHeldOutFrames = 40;
constexpr int kFrameStep = 4;

std::filesystem::path stem_of(const ShippedModel& model) {
  return std::filesystem::path(MASKSLAM_SOURCE_DIR) / "models" / model.name;
}

std::vector<double> manifest_per_image_iou(const ShippedModel& model) {
  const cv::FileStorage manifest(stem_of(model).string() + ".json", cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
  REQUIRE(manifest.isOpened());
  std::vector<double> iou;
  manifest["evaluation"]["test"]["per_image_iou"] >> iou;
  return iou;
}

}  // namespace

TEST_CASE("Shipped models reproduce their trainer's parity masks", "[models]") {
  for (const ShippedModel& model : kShipped) {
    INFO(model.name);
    const std::string stem = stem_of(model).string();
    OnnxSegmenter segmenter(model.preset(stem + ".onnx"));
    const cv::Mat image = cv::imread(stem + ".parity.png", cv::IMREAD_COLOR);
    const cv::Mat expected = cv::imread(stem + ".parity_mask.png", cv::IMREAD_GRAYSCALE);
    REQUIRE(!image.empty());
    REQUIRE(!expected.empty());
    const cv::Mat mask = segmenter.segment({image});
    REQUIRE(mask.size() == expected.size());
    // Scores within float noise of the decision boundary may flip; one pixel in a thousand at most.
    CHECK(cv::countNonZero(mask != expected) <= static_cast<int>(mask.total() / 1000));
  }
}

TEST_CASE("Shipped models reach their manifest's held-out IoU within 0.05", "[models][accuracy]") {
  for (const ShippedModel& model : kShipped) {
    INFO(model.name);
    const std::vector<double> claimed = manifest_per_image_iou(model);
    REQUIRE(claimed.size() >= static_cast<std::size_t>(kHeldOutFrames));
    WorldOptions options;
    options.width = 320;
    options.height = 256;
    options.frames = kHeldOutFrames;
    options.seed = model.held_out_seed;
    options.dynamic_fraction = 0.30;
    const World world = make_world(model.world, options);
    OnnxSegmenter segmenter(model.preset(stem_of(model).string() + ".onnx"));
    double measured = 0.0, expected = 0.0;
    int images = 0;
    for (int frame = 0; frame < kHeldOutFrames; frame += kFrameStep) {
      const RenderedFrame rendered = world.render(frame);
      measured += segmentation_scores(rendered.mask, segmenter.segment({rendered.image})).iou;
      expected += claimed[static_cast<std::size_t>(frame)];
      ++images;
    }
    measured /= images;
    expected /= images;
    INFO("measured IoU " << measured << ", manifest " << expected);
    CHECK(measured >= expected - 0.05);
  }
}
