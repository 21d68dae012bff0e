#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "maskslam/io/settings_yaml.hpp"
#include "maskslam/io/trajectory_io.hpp"
#include "maskslam/sim/synthetic_sequence.hpp"
#include "maskslam/sim/tum_writer.hpp"
#include "support.hpp"

using namespace maskslam;

namespace {

using testing::identical;

bool identical(const RenderedFrame& a, const RenderedFrame& b) {
  return identical(a.image, b.image) && testing::same_ground_truth(a, b);
}

std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST_CASE("the same options render identical frames, in any order and with any thread count", "[sim]") {
  const int threads = cv::getNumThreads();
  for (const std::string& name : testing::world_names()) {
    WorldOptions options = testing::small_options(240, 180, 40);
    options.noise_sigma = 2.0;
    const World first = make_world(name, options);
    const World second = make_world(name, options);
    const RenderedFrame late = second.render(31);
    const RenderedFrame early = second.render(7);
    cv::setNumThreads(1);
    const RenderedFrame serial = first.render(7);
    cv::setNumThreads(2);
    const RenderedFrame parallel = first.render(7);
    cv::setNumThreads(threads);
    INFO(name);
    CHECK(identical(serial, parallel));
    CHECK(identical(serial, early));
    CHECK(identical(first.render(31), late));
    options.seed = 2;
    CHECK_FALSE(identical(make_world(name, options).render(7).image, serial.image));
  }
}

TEST_CASE("the TUM layout on disk is complete, readable and byte-identical between runs", "[sim]") {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(MASKSLAM_BINARY_DIR) / "sim_test_output";
  fs::remove_all(root);
  WorldOptions options = testing::small_options(160, 120, 3);
  const World world = make_world("underwater", options);
  write_tum_sequence(world, (root / "a").string());
  write_tum_sequence(make_world("underwater", options), (root / "b").string());
  std::size_t files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(root / "a")) {
    if (!entry.is_regular_file()) continue;
    ++files;
    const fs::path other = root / "b" / fs::relative(entry.path(), root / "a");
    INFO(entry.path());
    CHECK(read_bytes(entry.path()) == read_bytes(other));
  }
  CHECK(files == 3 * 3 + 5);

  const Trajectory written = read_tum_trajectory((root / "a" / "groundtruth.txt").string());
  REQUIRE(written.size() == 3);
  const CameraSettings settings = read_settings((root / "a" / "camera.yaml").string());
  CHECK(settings.camera.fx == world.camera().fx);
  CHECK(settings.camera.cy == world.camera().cy);
  CHECK(settings.camera.width == 160);
  std::ifstream rgb_list(root / "a" / "rgb.txt");
  std::string line;
  std::vector<std::string> entries;
  while (std::getline(rgb_list, line)) {
    if (!line.empty() && line[0] != '#') entries.push_back(line);
  }
  REQUIRE(entries.size() == 3);
  CHECK(entries[1] == "0.033333 rgb/0.033333.png");
  for (int i = 0; i < 3; ++i) {
    const RenderedFrame frame = world.render(i);
    CHECK((written[static_cast<std::size_t>(i)].T_world_camera.matrix() - frame.T_world_camera.matrix()).norm() < 1e-12);
    const std::string name = entries[static_cast<std::size_t>(i)].substr(entries[static_cast<std::size_t>(i)].find("rgb/") + 4);
    CHECK(identical(cv::imread((root / "a" / "rgb" / name).string(), cv::IMREAD_UNCHANGED), frame.image));
    CHECK(identical(cv::imread((root / "a" / "mask" / name).string(), cv::IMREAD_UNCHANGED), frame.mask));
    const cv::Mat depth = cv::imread((root / "a" / "depth" / name).string(), cv::IMREAD_UNCHANGED);
    REQUIRE(depth.type() == CV_16UC1);
    cv::Mat metres;
    depth.convertTo(metres, CV_32F, 1.0 / kTumDepthScale);
    cv::Mat error;
    cv::absdiff(metres, frame.depth, error);
    CHECK(cv::norm(error, cv::NORM_INF, frame.depth < 13.0f) <= 0.5 / kTumDepthScale + 1e-6);
  }
  fs::remove_all(root);
}

TEST_CASE("SyntheticSequence yields every frame once, then nothing", "[sim]") {
  const World world = make_world("driving", testing::small_options(96, 72, 3));
  SyntheticSequence sequence(world);
  double last = -1.0;
  for (int i = 0; i < 3; ++i) {
    const std::optional<SequenceFrame> frame = sequence.next();
    REQUIRE(frame.has_value());
    CHECK(frame->timestamp > last);
    last = frame->timestamp;
    REQUIRE(frame->T_world_camera.has_value());
    CHECK(frame->T_world_camera->matrix() == world.T_world_camera(i).matrix());
    CHECK(frame->mask.size() == frame->image.size());
    CHECK(frame->depth.type() == CV_32FC1);
    CHECK(frame->source == "synthetic:driving#" + std::to_string(i));
  }
  CHECK_FALSE(sequence.next().has_value());
  CHECK_FALSE(sequence.next().has_value());
}
