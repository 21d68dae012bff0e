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

// Mean BGR of the static surfaces.
cv::Scalar surface_colour(const RenderedFrame& frame) { return cv::mean(frame.image, frame.instances == kStaticInstance); }

}  // namespace

// Every world passes its textures through the same PhotoTextures::apply, so one world shows what it keeps.
TEST_CASE("Photo textures: a flat photograph lends nothing, a real one changes the surfaces but not the ground truth",
          "[sim][photos]") {
  const RenderedFrame plain = make_world("driving", small()).render(7);
  // Its luminance normalised to mean 1 is 1 everywhere: the texture is multiplied by exactly one.
  const RenderedFrame flat = make_world("driving", with_photos(small(), {photo("grey.png")}, 1.0, false)).render(7);
  CHECK(identical(flat.image, plain.image));
  CHECK(same_ground_truth(flat, plain));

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

// The photograph is BGR (40, 200, 90): green five times blue and twice red. Frame 7 of the procedural worlds
// here has green 0.99-1.07 times blue over the whole image; lamp, sky light and water do not double it.
TEST_CASE("Photo textures: replacing takes the photograph's colours in every world", "[sim][photos]") {
  for (const std::string& world : testing::world_names()) {
    INFO(world);
    const RenderedFrame green = make_world(world, with_photos(small(), {photo("green.png")}, 1.0, true)).render(7);
    const cv::Scalar colour = surface_colour(green);
    CHECK(colour[1] > 2.0 * colour[0]);
    CHECK(colour[1] > 1.3 * colour[2]);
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
