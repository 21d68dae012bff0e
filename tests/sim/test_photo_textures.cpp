// Real photographs over the procedural textures (WorldOptions::photo_textures): what they may change (the
// surfaces' look) and what they may not (the ground truth, the colours in detail mode, the repeatability).

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "maskslam/error.hpp"
#include "support.hpp"

using namespace maskslam;

namespace {

using testing::identical;
using testing::same_ground_truth;

const std::filesystem::path& photo_folder() {
  static const std::filesystem::path folder = [] {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "maskslam_test_photo_textures";
    std::filesystem::create_directories(dir / "empty");
    REQUIRE(cv::imwrite((dir / "grey.png").string(), cv::Mat(64, 96, CV_8UC3, cv::Scalar(128, 128, 128))));
    REQUIRE(cv::imwrite((dir / "green.png").string(), cv::Mat(64, 96, CV_8UC3, cv::Scalar(40, 200, 90))));
    std::ofstream(dir / "broken.png") << "not an image";
    return dir;
  }();
  return folder;
}

std::string photo(const char* name) { return (photo_folder() / name).string(); }

// A real frame of the repository (OpenCV's vtest.avi, tests/data/real-seg/street).
std::string real_photo() {
  return (std::filesystem::path(MASKSLAM_SOURCE_DIR) / "tests/data/real-seg/street/images/000040.jpg").string();
}

WorldOptions small() {
  WorldOptions options = testing::small_options(160, 120, 20);
  options.dynamic_fraction = -1.0;
  return options;
}

WorldOptions with_photos(WorldOptions options, std::vector<std::string> photos, double strength, bool replace) {
  options.photo_textures = std::move(photos);
  options.photo_strength = strength;
  options.photo_replace = replace;
  return options;
}

const RenderedFrame& plain_frame(const std::string& world) {
  static std::map<std::string, RenderedFrame> frames;
  auto found = frames.find(world);
  if (found == frames.end()) found = frames.emplace(world, make_world(world, small()).render(7)).first;
  return found->second;
}

// Mean BGR of the static surfaces.
cv::Scalar surface_colour(const RenderedFrame& frame) { return cv::mean(frame.image, frame.instances == kStaticInstance); }

}  // namespace

// Every world passes its textures through the same PhotoTextures::apply, so one world shows it neutral.
TEST_CASE("Photo textures: a flat photograph or strength 0 lends nothing", "[sim][photos]") {
  const RenderedFrame& plain = plain_frame("driving");
  // Its luminance normalised to mean 1 is 1 everywhere: the texture is multiplied by exactly one.
  const RenderedFrame flat = make_world("driving", with_photos(small(), {photo("grey.png")}, 1.0, false)).render(7);
  CHECK(identical(flat.image, plain.image));
  CHECK(same_ground_truth(flat, plain));
  const RenderedFrame none = make_world("driving", with_photos(small(), {photo("green.png")}, 0.0, true)).render(7);
  CHECK(identical(none.image, plain_frame("driving").image));
}

TEST_CASE("Photo textures: a real photograph changes the surfaces and keeps the ground truth", "[sim][photos]") {
  const RenderedFrame& plain = plain_frame("driving");
  const WorldOptions options = with_photos(small(), {real_photo()}, 1.0, false);
  const RenderedFrame detail = make_world("driving", options).render(7);
  CHECK(same_ground_truth(detail, plain));
  const cv::Mat surfaces = plain.instances == kStaticInstance;
  REQUIRE(cv::countNonZero(surfaces) > 5000);
  cv::Mat difference;
  cv::absdiff(testing::grey(detail.image), testing::grey(plain.image), difference);
  CHECK(cv::countNonZero((difference > 8) & surfaces) > cv::countNonZero(surfaces) / 4);
  // Detail, not colour: the photograph's luminance has mean 1 over each texture, so the surfaces' mean
  // colour moves only by how the view samples the modulated texture.
  const cv::Scalar before = surface_colour(plain), after = surface_colour(detail);
  for (int c = 0; c < 3; ++c) CHECK(std::abs(after[c] - before[c]) < 0.15 * before[c] + 3.0);
  CHECK(identical(make_world("driving", options).render(7).image, detail.image));  // same options, same photos
}

TEST_CASE("Photo textures: replacing takes the photograph's colours", "[sim][photos]") {
  for (const std::string& world : testing::world_names()) {
    INFO(world);
    const RenderedFrame& plain = plain_frame(world);
    const RenderedFrame green = make_world(world, with_photos(small(), {photo("green.png")}, 1.0, true)).render(7);
    CHECK(same_ground_truth(green, plain));
    const cv::Scalar before = surface_colour(plain), after = surface_colour(green);
    const auto green_share = [](const cv::Scalar& bgr) { return bgr[1] / (bgr[0] + bgr[1] + bgr[2] + 1e-9); };
    CHECK(green_share(after) > green_share(before) + 0.05);
  }
}

TEST_CASE("Photo textures: bad paths and files are refused by name", "[sim][photos][errors]") {
  testing::rejects("photo_strength", [](WorldOptions& o) { o.photo_strength = 1.5; });
  testing::rejects("photo_strength", [](WorldOptions& o) { o.photo_strength = std::nan(""); });
  testing::rejects("/no/such/photo.jpg", [](WorldOptions& o) { o.photo_textures = {"/no/such/photo.jpg"}; });
  const std::string empty = (photo_folder() / "empty").string();
  testing::rejects("no image files", [&](WorldOptions& o) { o.photo_textures = {empty}; });
  CHECK_THROWS_AS(make_world("driving", with_photos(small(), {photo("broken.png")}, 1.0, false)), InputError);
  CHECK_THROWS_WITH(make_world("driving", with_photos(small(), {photo("broken.png")}, 1.0, false)),
                    Catch::Contains("broken.png"));
}
