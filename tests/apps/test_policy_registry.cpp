#include <catch2/catch.hpp>
#include <string>

#include "../support/input_error.hpp"
#include "../support/small_worlds.hpp"
#include "maskslam/app/policy_registry.hpp"
#include "maskslam/error.hpp"
#include "maskslam/presets.hpp"
#include "maskslam/segment/onnx_segmenter.hpp"
#include "maskslam/segment/with_fallback.hpp"
#include "maskslam/sim/synthetic_sequence.hpp"
#include "maskslam/testing/rejector_conformance.hpp"
#include "maskslam/testing/segmenter_conformance.hpp"

using namespace maskslam;

namespace {

template <class P>
void check_preset_names_its_types() {
  INFO("preset " << P::name);
  CHECK(make_segmenter(P::segmenter).template target<typename P::Segmenter>() != nullptr);
  CHECK(make_rejector(P::rejector).template target<typename P::Rejector>() != nullptr);
  const PresetChoice& choice = find_preset(P::name);
  CHECK(choice.segmenter == P::segmenter);
  CHECK(choice.rejector == P::rejector);
  CHECK(choice.backend == P::backend);
  CHECK(choice.options().extractor.n_features == P::options().extractor.n_features);
  CHECK(choice.options().mapper.max_parallax_cosine == P::options().mapper.max_parallax_cosine);
}

template <class Slam>
Trajectory run(const World& world, Slam& slam) {
  SyntheticSequence sequence(world);
  while (const auto frame = sequence.next()) slam.track(*frame);
  slam.finish();
  return slam.trajectory();
}

}  // namespace

TEST_CASE("Every segmenter the registry names passes the conformance suite", "[app][registry]") {
  const auto frames = testing::conformance_frames();
  for (std::string_view name : segmenter_names()) {
    const auto report = testing::check_segmenter_conformance([name] { return make_segmenter(name); }, frames);
    INFO(name << ": " << report.summary());
    CHECK(report.passed());
  }
}

TEST_CASE("A registry segmenter gives the masks of the segmenter it holds", "[app][registry]") {
  const auto frames = testing::conformance_frames();
  AnySegmenter any = make_segmenter("motion");
  MotionSegmenter direct;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const SegmentationInput input{frames[i].image, double(i), &frames[i].ground_truth_mask};
    const cv::Mat a = any.segment(input);
    const cv::Mat b = direct.segment(input);
    CHECK(cv::countNonZero(a != b) == 0);
  }
  CHECK(any.target<MotionSegmenter>() != nullptr);
  CHECK(any.target<EndoscopeSegmenter>() == nullptr);
}

TEST_CASE("A registry segmenter with a fallback hands out the fallback's masks; one without hands out none",
          "[app][registry]") {
  const auto frames = testing::conformance_frames();
  AnySegmenter plain = make_segmenter("motion");
  AnySegmenter with = AnySegmenter(WithFallback<AnySegmenter, AnySegmenter>(make_segmenter("motion"), make_segmenter("gt")));
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const SegmentationInput input{frames[i].image, double(i), &frames[i].ground_truth_mask};
    CHECK(plain.segment_fallback(input).empty());
    const cv::Mat fallback = with.segment_fallback(input);
    REQUIRE(fallback.size() == frames[i].ground_truth_mask.size());
    CHECK(cv::countNonZero(fallback != frames[i].ground_truth_mask) == 0);
  }
}

TEST_CASE("Every rejector the registry names passes the conformance suite", "[app][registry]") {
  for (std::string_view name : rejector_names()) {
    INFO(name);
    testing::check_rejector_conformance(make_rejector(name, {.dilation_radius = 3}));
  }
}

TEST_CASE("A registry rejector asks the extractor to avoid what its mask stage drops, and nothing else",
          "[app][registry]") {
  cv::Mat mask(60, 80, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(20, 10, 30, 25)).setTo(255);
  const cv::Mat expected = MaskRejector({.dilation_radius = 3}).extraction_mask(mask);
  for (const char* name : {"mask", "mask+epipolar"}) {
    INFO(name);
    const cv::Mat avoided = make_rejector(name, {.dilation_radius = 3}).extraction_mask(mask);
    REQUIRE(avoided.size() == mask.size());
    CHECK(cv::countNonZero(avoided != expected) == 0);
  }
  // Empty: System then extracts without a mask, as with these rejectors as template arguments.
  CHECK(make_rejector("none").extraction_mask(mask).empty());
  CHECK(make_rejector("epipolar").extraction_mask(mask).empty());
}

TEST_CASE("An unknown name or a misplaced model is refused with the names that exist", "[app][registry]") {
  CHECK(testing::input_error_message([] { make_segmenter("segformer"); }) ==
        "unknown segmenter segformer (expected none, gt, endoscope, motion, underwater, ternausnet, icnet, fcn8s)");
  CHECK(testing::input_error_message([] { make_rejector("depth"); }) ==
        "unknown rejector depth (expected none, mask, epipolar, mask+epipolar)");
  CHECK(testing::input_error_message([] { make_segmenter("endoscope", "net.onnx"); }).find("network segmenters only") !=
        std::string::npos);
  CHECK(testing::input_error_message([] { make_segmenter("icnet", "/no/such/model.onnx"); }).find("/no/such/model.onnx") !=
        std::string::npos);
  CHECK(testing::input_error_message([] { find_preset("lunar"); }) ==
        "unknown preset lunar (the presets are endoscope, driving, underwater, generic)");
  CHECK(testing::input_error_message([] { make_rejector("mask", {.dilation_radius = -1}); }).find("dilation_radius") !=
        std::string::npos);
}

TEST_CASE("A network runs at the input size it is given instead of its manifest's, where it can", "[app][registry]") {
  AnySegmenter shipped = make_segmenter("fcn8s");
  AnySegmenter larger = make_segmenter("fcn8s", {}, cv::Size(640, 512));
  REQUIRE(shipped.target<OnnxSegmenter>() != nullptr);
  REQUIRE(larger.target<OnnxSegmenter>() != nullptr);
  // The manifest's [1, 3, 256, 320] (models/underwater_fcn8s_small.json), and the size asked for.
  CHECK(shipped.target<OnnxSegmenter>()->network_input_size(cv::Size(640, 480)) == cv::Size(320, 256));
  CHECK(larger.target<OnnxSegmenter>()->network_input_size(cv::Size(640, 480)) == cv::Size(640, 512));
  const cv::Mat frame(480, 640, CV_8UC3, cv::Scalar(90, 120, 60));
  const cv::Mat mask = larger.segment(SegmentationInput{frame, 0.0});
  CHECK(mask.size() == frame.size());
  CHECK(mask.type() == CV_8UC1);
  // A weight-free segmenter has no input size; ICNet's cascade adds branches whose sizes differ at 640x480.
  CHECK(testing::input_error_message([] { make_segmenter("motion", {}, cv::Size(640, 480)); })
            .find("network input size applies to the network segmenters only") != std::string::npos);
  CHECK_THROWS_AS(make_segmenter("icnet", {}, cv::Size(640, 480)), InputError);
  CHECK_NOTHROW(make_segmenter("icnet", {}, cv::Size(640, 512)));
}

TEST_CASE("Each preset's names make exactly the policy types it declares", "[app][registry]") {
  check_preset_names_its_types<EndoscopePreset>();
  check_preset_names_its_types<DrivingPreset>();
  check_preset_names_its_types<UnderwaterPreset>();
  check_preset_names_its_types<GenericPreset>();
  CHECK(preset_choices().size() == 4);
}

TEST_CASE("A System of registry policies tracks exactly as the System of the same policies as types",
          "[app][registry]") {
  const World world = make_world("endoscope", test_support::small_world(60, true));
  SystemOptions config = EndoscopePreset::options();
  config.deterministic = true;
  config.fps = world.options().fps;
  config.extractor.n_features = 600;

  RuntimeSlam<CeresBackend> runtime(world.camera(), config, make_segmenter("gt"),
                                    make_rejector("mask+epipolar", {.dilation_radius = 2}));
  System<GroundTruthMasks, ChainedRejector<MaskRejector, EpipolarRejector>, CeresBackend> typed(
      world.camera(), config, GroundTruthMasks{}, {MaskRejector({.dilation_radius = 2}), EpipolarRejector{}});
  const Trajectory a = run(world, runtime);
  const Trajectory b = run(world, typed);
  REQUIRE(a.size() > 30);
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i].timestamp == b[i].timestamp);
    CHECK(a[i].T_world_camera.matrix() == b[i].T_world_camera.matrix());
  }
}
