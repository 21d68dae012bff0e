// OnnxSegmenter on the networks of tests/data/models (tools/onnx/make_test_models.py), whose weights are
// known: linear_logit computes logit = 1.0 c0 - 2.0 c1 + 0.5 c2 + 0.25 of the normalised channels c, so every
// expected mask below is worked out by hand from that formula.

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "../support/input_error.hpp"
#include "maskslam/error.hpp"
#include "maskslam/segment/driving.hpp"
#include "maskslam/segment/network_presets.hpp"
#include "maskslam/segment/motion.hpp"
#include "maskslam/segment/onnx_segmenter.hpp"
#include "maskslam/segment/union.hpp"
#include "maskslam/testing/segmenter_conformance.hpp"

using namespace maskslam;

namespace {

namespace fs = std::filesystem;

std::string model(const std::string& name) {
  return std::string(MASKSLAM_SOURCE_DIR "/tests/data/models/") + name + ".onnx";
}

OnnxSegmenter::Options logit_options(const std::string& name, InputNormalisation normalisation) {
  OnnxSegmenter::Options options;
  options.model_path = model(name);
  options.processing_width = 0;
  options.size_multiple = 1;
  options.normalisation = normalisation;
  return options;
}

OnnxSegmenter::Options argmax_options(std::vector<int> reject_classes) {
  OnnxSegmenter::Options options = logit_options("argmax4", InputNormalisation::MinusOneToOne);
  options.output = NetworkOutput::ClassScores;
  options.reject_classes = std::move(reject_classes);
  return options;
}

// Whether the one-pixel-colour frame is rejected everywhere (true), nowhere (false); fails if mixed.
bool rejects_colour(OnnxSegmenter& segmenter, const cv::Scalar& bgr) {
  const cv::Mat image(12, 16, CV_8UC3, bgr);
  const cv::Mat mask = segmenter.segment({image});
  const int rejected = cv::countNonZero(mask);
  REQUIRE((rejected == 0 || rejected == static_cast<int>(mask.total())));
  return rejected != 0;
}

std::string load_error_of(const OnnxSegmenter::Options& options) {
  return testing::input_error_message([&] { OnnxSegmenter segmenter(options); });
}

class ScopedModelDirectory {
 public:
  explicit ScopedModelDirectory(const fs::path& directory) {
    if (const char* previous = std::getenv("MASKSLAM_MODEL_DIR")) previous_ = previous;
    ::setenv("MASKSLAM_MODEL_DIR", directory.c_str(), 1);
  }
  ~ScopedModelDirectory() {
    if (previous_.empty()) {
      ::unsetenv("MASKSLAM_MODEL_DIR");
    } else {
      ::setenv("MASKSLAM_MODEL_DIR", previous_.c_str(), 1);
    }
  }
  ScopedModelDirectory(const ScopedModelDirectory&) = delete;
  ScopedModelDirectory& operator=(const ScopedModelDirectory&) = delete;

 private:
  std::string previous_;
};

fs::path fresh_directory(const std::string& name) {
  const fs::path directory = fs::temp_directory_path() / ("maskslam_test_onnx_" + name);
  fs::remove_all(directory);
  fs::create_directories(directory);
  return directory;
}

}  // namespace

TEST_CASE("OnnxSegmenter thresholds a known logit of unit-range channels in RGB and BGR order", "[segment][onnx]") {
  OnnxSegmenter::Options options = logit_options("linear_logit", InputNormalisation::UnitRange);
  options.threshold = 0.75;  // logit ln 3 = 1.0986
  // Pure blue: RGB order gives c = (0, 0, 1), logit 0.5 + 0.25 = 0.75; BGR order c = (1, 0, 0), logit 1.25.
  OnnxSegmenter rgb(options);
  CHECK_FALSE(rejects_colour(rgb, cv::Scalar(255, 0, 0)));
  options.channel_order = ChannelOrder::Bgr;
  OnnxSegmenter bgr(options);
  CHECK(rejects_colour(bgr, cv::Scalar(255, 0, 0)));
  // Pure green: logit -2 + 0.25 in either order.
  CHECK_FALSE(rejects_colour(bgr, cv::Scalar(0, 255, 0)));
}

TEST_CASE("OnnxSegmenter applies ImageNet mean and std per channel", "[segment][onnx]") {
  // Grey 128: c = ((128/255 - 0.485)/0.229, (128/255 - 0.456)/0.224, (128/255 - 0.406)/0.225)
  //             = (0.07406, 0.20518, 0.42649); logit 0.07406 - 0.41036 + 0.21325 + 0.25 = 0.12695, i.e.
  // probability 0.53170: rejected at threshold 0.531 (logit 0.12417), kept at 0.532 (logit 0.12819).
  OnnxSegmenter::Options options = logit_options("linear_logit", InputNormalisation::ImageNet);
  options.threshold = 0.531;
  OnnxSegmenter below(options);
  CHECK(rejects_colour(below, cv::Scalar::all(128)));
  options.threshold = 0.532;
  OnnxSegmenter above(options);
  CHECK_FALSE(rejects_colour(above, cv::Scalar::all(128)));
}

TEST_CASE("OnnxSegmenter maps pixels to [-1, 1] and replicates grey images", "[segment][onnx]") {
  // Black: c = (-1, -1, -1), logit -1 + 2 - 0.5 + 0.25 = 0.75 (p 0.679). Red: c = (1, -1, -1), logit 2.75
  // (p 0.940). White: c = (1, 1, 1), logit -0.25 (p 0.438).
  OnnxSegmenter::Options options = logit_options("linear_logit", InputNormalisation::MinusOneToOne);
  options.threshold = 0.9;
  OnnxSegmenter strict(options);
  CHECK(rejects_colour(strict, cv::Scalar(0, 0, 255)));
  CHECK_FALSE(rejects_colour(strict, cv::Scalar::all(0)));
  options.threshold = 0.6;
  OnnxSegmenter loose(options);
  CHECK(rejects_colour(loose, cv::Scalar::all(0)));
  CHECK_FALSE(rejects_colour(loose, cv::Scalar::all(255)));
  const cv::Mat grey_black(10, 14, CV_8UC1, cv::Scalar(0));
  CHECK(cv::countNonZero(loose.segment({grey_black})) == 140);
}

TEST_CASE("OnnxSegmenter rejects the classes asked for by arg max of class scores", "[segment][onnx]") {
  // argmax4 scores c0, c1, c2 and 0.1 in [-1, 1] RGB: red -> 0, green -> 1, blue -> 2, black -> 3.
  cv::Mat image(40, 60, CV_8UC3);
  image(cv::Rect(0, 0, 30, 20)).setTo(cv::Scalar(0, 0, 255));
  image(cv::Rect(30, 0, 30, 20)).setTo(cv::Scalar(0, 255, 0));
  image(cv::Rect(0, 20, 30, 20)).setTo(cv::Scalar(255, 0, 0));
  image(cv::Rect(30, 20, 30, 20)).setTo(cv::Scalar(0, 0, 0));
  OnnxSegmenter segmenter(argmax_options({1, 3}));
  CHECK(segmenter.output_channels() == 4);
  cv::Mat expected = cv::Mat::zeros(image.size(), CV_8UC1);
  expected(cv::Rect(30, 0, 30, 40)).setTo(255);
  CHECK(cv::norm(segmenter.segment({image}), expected, cv::NORM_INF) == 0.0);

  OnnxSegmenter red_only(argmax_options({0}));
  expected.setTo(0);
  expected(cv::Rect(0, 0, 30, 20)).setTo(255);
  CHECK(cv::norm(red_only.segment({image}), expected, cv::NORM_INF) == 0.0);
}

TEST_CASE("OnnxSegmenter resizes a half-resolution output back and cuts off its padding", "[segment][onnx]") {
  // Red left of column 32, green right: pooled logits 1.25 and -1.75 (unit range) in 2x2 cells, and the
  // bilinear upsampling keeps the edge exactly at column 32.
  cv::Mat image(48, 64, CV_8UC3, cv::Scalar(0, 255, 0));
  image.colRange(0, 32).setTo(cv::Scalar(0, 0, 255));
  OnnxSegmenter::Options options = logit_options("half_res_logit", InputNormalisation::UnitRange);
  options.size_multiple = 2;
  OnnxSegmenter segmenter(options);
  cv::Mat expected = cv::Mat::zeros(image.size(), CV_8UC1);
  expected.colRange(0, 32).setTo(255);
  CHECK(cv::norm(segmenter.segment({image}), expected, cv::NORM_INF) == 0.0);

  // 61x45 padded to 64x48 (multiple of 16), then halved: the 31x23 cells covering the frame map back onto 61x45.
  const cv::Mat odd = image(cv::Rect(0, 0, 61, 45)).clone();
  options.size_multiple = 16;
  OnnxSegmenter padded(options);
  CHECK(padded.network_input_size(odd.size()) == cv::Size(64, 48));
  const cv::Mat mask = padded.segment({odd});
  REQUIRE(mask.size() == odd.size());
  CHECK(cv::countNonZero(mask.colRange(0, 30)) == 30 * 45);
  CHECK(cv::countNonZero(mask.colRange(33, 61)) == 0);
}

TEST_CASE("OnnxSegmenter resizes to a fixed input size or to the processing width", "[segment][onnx]") {
  OnnxSegmenter::Options options = logit_options("linear_logit", InputNormalisation::UnitRange);
  options.processing_width = 320;
  options.size_multiple = 32;
  const OnnxSegmenter padded(options);
  CHECK(padded.network_input_size(cv::Size(640, 480)) == cv::Size(320, 256));
  CHECK(padded.network_input_size(cv::Size(1241, 376)) == cv::Size(320, 128));
  options.input_size = cv::Size(96, 64);
  OnnxSegmenter fixed(options);
  CHECK(fixed.network_input_size(cv::Size(640, 480)) == cv::Size(96, 64));
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar(0, 255, 0));
  image(cv::Rect(0, 0, 320, 480)).setTo(cv::Scalar(0, 0, 255));
  const cv::Mat mask = fixed.segment({image});
  REQUIRE(mask.size() == image.size());
  CHECK(cv::countNonZero(mask.colRange(0, 310)) == 310 * 480);
  CHECK(cv::countNonZero(mask.colRange(330, 640)) == 0);
}

TEST_CASE("OnnxSegmenter passes the segmenter conformance suite", "[segment][onnx][conformance]") {
  const auto frames = testing::conformance_frames();
  const auto logit = testing::check_segmenter_conformance(
      [] { return OnnxSegmenter(logit_options("linear_logit", InputNormalisation::ImageNet)); }, frames);
  INFO(logit.summary());
  CHECK(logit.passed());
  const auto classes = testing::check_segmenter_conformance([] { return OnnxSegmenter(argmax_options({2, 3})); },
                                                            frames);
  INFO(classes.summary());
  CHECK(classes.passed());
  OnnxSegmenter::Options half = logit_options("half_res_logit", InputNormalisation::MinusOneToOne);
  half.size_multiple = 32;
  const auto padded = testing::check_segmenter_conformance([&] { return OnnxSegmenter(half); }, frames);
  INFO(padded.summary());
  CHECK(padded.passed());
  using NetworkOrMotion = UnionSegmenter<OnnxSegmenter, MotionSegmenter>;
  const auto united = testing::check_segmenter_conformance(
      [&] { return NetworkOrMotion(OnnxSegmenter(half), MotionSegmenter(), {.parallel = true}); }, frames);
  INFO(united.summary());
  CHECK(united.passed());
}

TEST_CASE("OnnxSegmenter copies are independent networks and moves keep the network", "[segment][onnx]") {
  cv::Mat image(24, 32, CV_8UC3, cv::Scalar(0, 255, 0));
  image.colRange(0, 10).setTo(cv::Scalar(0, 0, 255));
  auto original = std::make_unique<OnnxSegmenter>(logit_options("linear_logit", InputNormalisation::UnitRange));
  const cv::Mat expected = original->segment({image});
  REQUIRE(cv::countNonZero(expected) == 10 * 24);
  OnnxSegmenter copy(*original);
  original.reset();
  CHECK(cv::norm(copy.segment({image}), expected, cv::NORM_INF) == 0.0);
  OnnxSegmenter moved(std::move(copy));
  CHECK(cv::norm(moved.segment({image}), expected, cv::NORM_INF) == 0.0);
  OnnxSegmenter assigned(argmax_options({0}));
  assigned = moved;
  CHECK(assigned.output_channels() == 1);
  CHECK(cv::norm(assigned.segment({image}), expected, cv::NORM_INF) == 0.0);
}

TEST_CASE("OnnxSegmenter thread count gives the same mask and restores OpenCV's setting", "[segment][onnx]") {
  const auto frames = testing::conformance_frames(cv::Size(96, 64), 1);
  OnnxSegmenter::Options options = logit_options("linear_logit", InputNormalisation::ImageNet);
  const int before = cv::getNumThreads();
  options.threads = 1;
  OnnxSegmenter one(options);
  options.threads = 2;
  OnnxSegmenter two(options);
  const cv::Mat mask = one.segment({frames[0].image});
  CHECK(cv::norm(two.segment({frames[0].image}), mask, cv::NORM_INF) == 0.0);
  CHECK(cv::getNumThreads() == before);
}

TEST_CASE("OnnxSegmenter refuses unusable models at load, saying what was expected and found", "[segment][onnx]") {
  OnnxSegmenter::Options options = logit_options("linear_logit", InputNormalisation::UnitRange);
  SECTION("missing file") {
    options.model_path = model("no_such_model");
    try {
      OnnxSegmenter segmenter(options);
      FAIL("loaded a missing model");
    } catch (const InputError& error) {
      CHECK_THAT(error.what(), Catch::Contains("model file not found"));
      CHECK(error.file() == options.model_path);
    }
  }
  SECTION("a file that is not a model") {
    const fs::path junk = fresh_directory("junk") / "junk.onnx";
    std::ofstream(junk) << "this is not a protobuf";
    options.model_path = junk.string();
    CHECK_THAT(load_error_of(options), Catch::Contains("OpenCV cannot import the model"));
    fs::remove_all(junk.parent_path());
  }
  SECTION("two output channels for a 1-channel logit") {
    options.model_path = model("two_channel");
    CHECK_THAT(load_error_of(options), Catch::Contains("expected 1 logit channel") && Catch::Contains("found 2"));
  }
  SECTION("a 2-D output") {
    options.model_path = model("flat_output");
    CHECK_THAT(load_error_of(options), Catch::Contains("expected 4-D scores"));
  }
  SECTION("class count and reject classes that the output does not have") {
    OnnxSegmenter::Options classes = argmax_options({1});
    classes.class_count = 19;
    CHECK_THAT(load_error_of(classes), Catch::Contains("expected 19 class channels, found 4"));
    CHECK_THAT(load_error_of(argmax_options({5})), Catch::Contains("reject class 5 does not exist: the network has 4"));
  }
  SECTION("inconsistent options") {
    options.threshold = 1.0;
    CHECK_THAT(load_error_of(options), Catch::Contains("threshold"));
    CHECK_THAT(load_error_of(argmax_options({})), Catch::Contains("reject_classes is empty"));
    OnnxSegmenter::Options half_size = logit_options("linear_logit", InputNormalisation::UnitRange);
    half_size.input_size = cv::Size(32, 0);
    CHECK_THAT(load_error_of(half_size), Catch::Contains("input_size 32x0"));
  }
}

TEST_CASE("OpenCV 4.6 importer limits measured on generated models", "[segment][onnx]") {
  // See docs/segmenters.md, "Bringing your own network".
  const auto probe = [](const std::string& name, cv::Size input_size = {}) {
    OnnxSegmenter::Options options = logit_options("importer/" + name, InputNormalisation::UnitRange);
    options.input_size = input_size;
    options.size_multiple = 2;
    return load_error_of(options);
  };
  CHECK(probe("resize_by_scale").empty());
  CHECK(probe("clip_opset6").empty());
  CHECK_THAT(probe("clip_opset11"), Catch::Contains("cannot import") && Catch::Contains("Clip"));
  CHECK_THAT(probe("resize_by_size"), Catch::Contains("cannot import") && Catch::Contains("Shape"));
  CHECK_THAT(probe("shape_reshape"), Catch::Contains("cannot import") && Catch::Contains("Shape"));
  // Exported at a fixed 12x8 input, the shape arithmetic is frozen: fine at that size, wrong at others.
  CHECK(probe("resize_by_size_fixed", cv::Size(12, 8)).empty());
  CHECK(probe("shape_reshape_fixed", cv::Size(12, 8)).empty());
  CHECK_THAT(probe("resize_by_size_fixed"), Catch::Contains("network output 12x8 for a 320x240 input"));
  CHECK_THAT(probe("shape_reshape_fixed"), Catch::Contains("failed on a 320x240 dummy input"));
  CHECK(probe("resize_to_constant_size", cv::Size(12, 8)).empty());
}

TEST_CASE("Network presets match the seeds' networks and find default models", "[segment][onnx]") {
  const OnnxSegmenter::Options ternausnet = ternausnet16_options("mine.onnx");
  CHECK(ternausnet.model_path == "mine.onnx");
  CHECK(ternausnet.normalisation == InputNormalisation::ImageNet);
  CHECK(ternausnet.size_multiple == 32);
  CHECK(ternausnet.output == NetworkOutput::Logit);
  const OnnxSegmenter::Options fcn8s = fcn8s_options("mine.onnx");
  CHECK(fcn8s.normalisation == InputNormalisation::MinusOneToOne);
  CHECK(fcn8s.size_multiple == 16);
  const OnnxSegmenter::Options icnet = icnet_options("mine.onnx");
  CHECK(icnet.output == NetworkOutput::ClassScores);
  CHECK(icnet.class_count == 19);
  CHECK(icnet.reject_classes == std::vector<int>{11, 12, 13, 14, 15, 16, 17, 18});

  const fs::path directory = fresh_directory("models");
  const ScopedModelDirectory scoped(directory);
  CHECK(model_directory() == directory);
  CHECK_THAT(testing::input_error_message([] { ternausnet16_options(); }),
             Catch::Contains("default model file not found") && Catch::Contains("MASKSLAM_MODEL_DIR"));
  CHECK_THAT(testing::input_error_message([] { DrivingSegmenter segmenter; }),
             Catch::Contains("driving_icnet_small.onnx"));

  // Stand-ins under the default names: a 1-logit model fits TernausNet-16, a 4-class one does not fit ICNet.
  fs::copy_file(model("linear_logit"), directory / "endoscope_ternausnet16_small.onnx");
  fs::copy_file(model("argmax4"), directory / "driving_icnet_small.onnx");
  CHECK(OnnxSegmenter(ternausnet16_options()).output_channels() == 1);
  CHECK_THAT(testing::input_error_message([] { DrivingSegmenter segmenter; }),
             Catch::Contains("expected 19 class channels, found 4"));
  fs::remove_all(directory);
}

TEST_CASE("Default models come from the environment, the source tree while it exists, else the install prefix",
          "[segment][onnx]") {
  const fs::path source_models = fresh_directory("source_models");
  const fs::path installed = fs::temp_directory_path() / "maskslam_test_onnx_installed";
  CHECK(resolve_model_directory("/elsewhere", source_models, installed) == "/elsewhere");
  CHECK(resolve_model_directory("", source_models, installed) == source_models);
  CHECK(resolve_model_directory("", source_models, {}) == source_models);
  // An installed library whose source tree is gone reads the installed models.
  fs::remove_all(source_models);
  CHECK(resolve_model_directory("", source_models, installed) == installed);
  // Built without an install location, the error names the source tree's path.
  CHECK(resolve_model_directory("", source_models, {}) == source_models);
}

TEST_CASE("Network presets follow the manifest that ships beside a model", "[segment][onnx]") {
  const fs::path directory = fresh_directory("manifest");
  const fs::path network = directory / "road.onnx";
  fs::copy_file(model("argmax4"), network);
  std::ofstream(directory / "road.json")
      << R"({"name": "road", "input": {"shape": [1, 3, 24, 32], "channel_order": "RGB",
                 "normalisation": {"kind": "signed", "mean": [0.5, 0.5, 0.5], "std": [0.5, 0.5, 0.5]}},
             "output": {"kind": "classes", "shape": [1, 4, 24, 32], "reject_classes": [3]}})";
  const OnnxSegmenter::Options options = icnet_options(network.string());
  CHECK(options.input_size == cv::Size(32, 24));
  CHECK(options.normalisation == InputNormalisation::MinusOneToOne);
  CHECK(options.class_count == 4);
  CHECK(options.reject_classes == std::vector<int>{3});
  // argmax4 in [-1, 1]: black is class 3 (the constant 0.1), red class 0.
  DrivingSegmenter::Options driving;
  driving.model_path = network.string();
  DrivingSegmenter manifest_classes(driving);
  cv::Mat image(48, 64, CV_8UC3, cv::Scalar::all(0));
  image.colRange(0, 32).setTo(cv::Scalar(0, 0, 255));
  cv::Mat expected = cv::Mat::zeros(image.size(), CV_8UC1);
  expected.colRange(32, 64).setTo(255);
  CHECK(cv::norm(manifest_classes.segment({image}), expected, cv::NORM_INF) == 0.0);
  driving.reject_classes = std::vector<int>{0};
  DrivingSegmenter chosen_classes(driving);
  CHECK(cv::norm(chosen_classes.segment({image}), ~expected, cv::NORM_INF) == 0.0);
  const auto report =
      testing::check_segmenter_conformance([&] { return DrivingSegmenter(driving); }, testing::conformance_frames());
  INFO(report.summary());
  CHECK(report.passed());

  std::ofstream(directory / "road.json") << R"({"output": {"kind": "boxes"}})";
  CHECK_THAT(testing::input_error_message([&] { icnet_options(network.string()); }),
             Catch::Contains("output.kind 'boxes', expected logit or classes"));
  fs::remove_all(directory);
}
