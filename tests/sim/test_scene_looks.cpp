// The scene looks (image circle, smoke, wet glints, water turbidity, caustics, marine snow, cloud shadows),
// each judged against the render without it or against the formula it implements.

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <set>

#include "maskslam/error.hpp"
#include "support.hpp"

using namespace maskslam;

namespace {

using testing::identical;
using testing::same_ground_truth;

// A still camera over a scene without moving objects: frames differ only by what an effect does over time.
WorldOptions still_options(int width, int height) {
  WorldOptions options = testing::small_options(width, height, 60);
  options.moving_objects = false;
  options.overlay_text = false;
  options.camera_speed = 0.0;
  return options;
}

// Frame `frame` of a small endoscope world with its instruments at a fixed reach, without and with the
// change `set` makes to its options.
template <class Set>
std::pair<RenderedFrame, RenderedFrame> endoscope_pair(int frame, Set set) {
  WorldOptions plain = testing::small_options(160, 120, 20);
  plain.dynamic_fraction = -1.0;
  WorldOptions changed = plain;
  set(changed);
  return {make_world("endoscope", plain).render(frame), make_world("endoscope", changed).render(frame)};
}

// A light that moves over a still world (`lit`: still_options with the effect): without it frames 0 and
// `later` are identical; with it the ground truth is the same, static pixels only get brighter (or only
// darker), and the light moves between the two frames.
void check_moving_light(const std::string& name, const WorldOptions& lit, int later, bool brighter) {
  const World plain = make_world(name, still_options(lit.width, lit.height));
  const World world = make_world(name, lit);
  const RenderedFrame a0 = plain.render(0), a1 = plain.render(later);
  const RenderedFrame b0 = world.render(0), b1 = world.render(later);
  REQUIRE(identical(a0.image, a1.image));  // nothing else changes over time here
  CHECK(same_ground_truth(a0, b0));
  const cv::Mat surfaces = a0.instances == kStaticInstance;
  REQUIRE(cv::countNonZero(surfaces) > 5000);
  cv::Mat wrong_way;
  cv::compare(testing::grey(b0.image), testing::grey(a0.image), wrong_way, brighter ? cv::CMP_LT : cv::CMP_GT);
  CHECK(cv::countNonZero(wrong_way & surfaces) == 0);
  cv::Mat moved;
  cv::absdiff(testing::grey(b0.image), testing::grey(b1.image), moved);
  CHECK(cv::mean(moved, surfaces)[0] > 1.0);
}

// 255 where any channel of two BGR images differs.
cv::Mat changed(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat difference;
  cv::absdiff(a, b, difference);
  std::vector<cv::Mat> channels;
  cv::split(difference, channels);
  return (channels[0] | channels[1] | channels[2]) > 0;
}

// Distance along the ray of pixel (x, y) to a surface at z-depth z.
double ray_distance(const PinholeCamera& camera, int x, int y, double z) {
  const double u = (x - camera.cx) / camera.fx;
  const double v = (y - camera.cy) / camera.fy;
  return z * std::sqrt(u * u + v * v + 1.0);
}

}  // namespace

TEST_CASE("image circle: black, untrusted and depthless outside, the render unchanged well inside", "[sim]") {
  const auto [a, b] = endoscope_pair(7, [](WorldOptions& o) { o.image_circle = 0.7; });
  const double radius = 0.7 * 0.5 * std::hypot(160.0, 120.0);
  const double cx = (160 - 1) / 2.0, cy = (120 - 1) / 2.0;
  int outside = 0, inside = 0, inside_same = 0;
  for (int y = 0; y < 120; ++y) {
    for (int x = 0; x < 160; ++x) {
      const double r = std::hypot(x - cx, y - cy);
      if (r >= radius) {
        ++outside;
        CHECK(b.image.at<cv::Vec3b>(y, x) == cv::Vec3b(0, 0, 0));
        CHECK(b.mask.at<uchar>(y, x) == 255);
        CHECK(b.depth.at<float>(y, x) == 0.0f);
        CHECK(b.instances.at<int>(y, x) == kNoSurfaceInstance);
      } else if (r < 0.9 * radius) {
        ++inside;
        inside_same += a.image.at<cv::Vec3b>(y, x) == b.image.at<cv::Vec3b>(y, x) &&
                       a.mask.at<uchar>(y, x) == b.mask.at<uchar>(y, x) &&
                       a.depth.at<float>(y, x) == b.depth.at<float>(y, x);
      }
    }
  }
  REQUIRE(outside > 1000);
  CHECK(inside_same == inside);

  // The instruments' share is met on the frame the circle leaves.
  WorldOptions controlled = testing::small_options(160, 120, 20);
  controlled.image_circle = 0.7;
  CHECK(make_world("endoscope", controlled).render(7).dynamic_fraction == Approx(0.3).margin(0.05));

  // With the whole real look (noise, blur, JPEG), the surround stays dark and no pixel there is trusted.
  const WorldOptions real = with_look(testing::small_options(160, 120, 20), "endoscope", Look::Real);
  REQUIRE(real.image_circle > 0);
  const RenderedFrame c = make_world("endoscope", real).render(7);
  cv::Mat surround(120, 160, CV_8UC1, cv::Scalar(0));
  cv::circle(surround, cv::Point(80, 60), static_cast<int>(std::ceil(real.image_circle * 100.0)) + 1,
             cv::Scalar(255), cv::FILLED);
  surround = ~surround;
  REQUIRE(cv::countNonZero(surround) > 1000);
  CHECK(cv::countNonZero(c.mask & surround) == cv::countNonZero(surround));
  CHECK(cv::mean(testing::grey(c.image), surround)[0] < 4.0);
}

TEST_CASE("smoke: each pixel is veiled as I e^(-s d) + S (1 - e^(-s d)), d its ray's length", "[sim]") {
  const cv::Vec3d smoke(200, 210, 230);
  const auto [a, b] = endoscope_pair(5, [&](WorldOptions& o) {
    o.haze_density = 20.0;
    o.haze_colour = smoke;
  });
  const PinholeCamera camera = make_world("endoscope", testing::small_options(160, 120, 20)).camera();
  CHECK(same_ground_truth(a, b));
  int checked = 0, agreeing = 0;
  double least = 1.0, most = 0.0;
  for (int y = 0; y < 120; ++y) {
    for (int x = 0; x < 160; ++x) {
      const float z = a.depth.at<float>(y, x);
      if (z <= 0) continue;
      const double t = std::exp(-20.0 * ray_distance(camera, x, y, z));
      least = std::min(least, t);
      most = std::max(most, t);
      bool close = true;
      for (int c = 0; c < 3; ++c) {
        const double predicted = a.image.at<cv::Vec3b>(y, x)[c] * t + smoke[c] * (1.0 - t);
        close = close && std::abs(b.image.at<cv::Vec3b>(y, x)[c] - predicted) <= 1.0;
      }
      ++checked;
      agreeing += close;
    }
  }
  INFO("transmission from " << least << " to " << most);
  REQUIRE(checked > 15000);
  CHECK(agreeing == checked);
  CHECK(most - least > 0.2);  // the veil does depend on depth here
}

TEST_CASE("wet tissue: glints only brighten, are sparse, and leave the instruments and ground truth alone", "[sim]") {
  const auto [a, b] = endoscope_pair(9, [](WorldOptions& o) { o.wet_specular = 1.0; });
  CHECK(same_ground_truth(a, b));
  cv::Mat darker, brighter;
  cv::compare(testing::grey(b.image), testing::grey(a.image), darker, cv::CMP_LT);
  cv::Mat difference;
  cv::subtract(testing::grey(b.image), testing::grey(a.image), difference);
  cv::threshold(difference, brighter, 30, 255, cv::THRESH_BINARY);
  cv::Mat instruments;
  cv::erode(a.mask, instruments, cv::Mat(), cv::Point(-1, -1), 2);
  REQUIRE(cv::countNonZero(instruments) > 500);
  INFO("brighter by over 30 levels: " << cv::countNonZero(brighter));
  CHECK(cv::countNonZero(darker) == 0);
  CHECK(cv::countNonZero(brighter) > 20);
  CHECK(cv::countNonZero(brighter) < 0.1 * 160 * 120);
  CHECK(cv::countNonZero(changed(a.image, b.image) & instruments) == 0);
}

TEST_CASE("turbid water attenuates each channel by exp(-beta_c d), red fastest, and backscatters", "[sim]") {
  // Twice the turbidity is a second layer of the same water: I2 = t I1 + A (1 - t) with t = exp(-beta_c d).
  WorldOptions clear = still_options(160, 120);
  clear.antialias = false;
  clear.vignetting = false;
  WorldOptions turbid = clear;
  turbid.water_turbidity = 2.0;
  const World world = make_world("underwater", turbid);
  const RenderedFrame a = make_world("underwater", clear).render(0);
  const RenderedFrame b = world.render(0);
  const double beta[3] = {0.12, 0.15, 0.35};   // B, G, R per metre, docs/worlds.md
  const double water[3] = {0.30 * 255, 0.22 * 255, 0.04 * 255};
  int checked = 0, agreeing = 0;
  double red_ratio = 0.0, blue_ratio = 0.0;
  for (int y = 0; y < 120; ++y) {
    for (int x = 0; x < 160; ++x) {
      if (a.instances.at<int>(y, x) != kStaticInstance || b.instances.at<int>(y, x) != kStaticInstance) continue;
      const double d = ray_distance(world.camera(), x, y, a.depth.at<float>(y, x));
      bool close = true;
      for (int c = 0; c < 3; ++c) {
        const double t = std::exp(-beta[c] * d);
        const double predicted = a.image.at<cv::Vec3b>(y, x)[c] * t + water[c] * (1.0 - t);
        close = close && std::abs(b.image.at<cv::Vec3b>(y, x)[c] - predicted) <= 1.5;
      }
      red_ratio += (b.image.at<cv::Vec3b>(y, x)[2] + 0.5) / (a.image.at<cv::Vec3b>(y, x)[2] + 0.5);
      blue_ratio += (b.image.at<cv::Vec3b>(y, x)[0] + 0.5) / (a.image.at<cv::Vec3b>(y, x)[0] + 0.5);
      ++checked;
      agreeing += close;
    }
  }
  REQUIRE(checked > 5000);
  INFO("mean ratio turbid / clear: red " << red_ratio / checked << ", blue " << blue_ratio / checked);
  CHECK(agreeing >= 0.99 * checked);
  CHECK(red_ratio < blue_ratio);
  // Turbid water hides more of the seabed, and what it hides is masked.
  CHECK(cv::countNonZero(b.mask) > cv::countNonZero(a.mask));
  CHECK(identical(b.mask, (b.instances != kStaticInstance) / 255 * 255));
}

TEST_CASE("caustics shimmer over a still seabed and only add light; ground truth unchanged", "[sim]") {
  WorldOptions sunny = still_options(160, 120);
  sunny.caustics = 0.5;
  check_moving_light("underwater", sunny, 15, true);
}

TEST_CASE("marine snow: small bright flakes, each an instance of its own, all masked", "[sim]") {
  WorldOptions plain = testing::small_options(320, 240, 20);
  plain.overlay_text = false;
  WorldOptions snowy = plain;
  snowy.marine_snow = 3000;
  const RenderedFrame a = make_world("underwater", plain).render(4);
  const RenderedFrame b = make_world("underwater", snowy).render(4);
  const auto ids = [](const RenderedFrame& f) {
    std::set<int> seen;
    for (int y = 0; y < f.instances.rows; ++y) {
      for (int x = 0; x < f.instances.cols; ++x) {
        if (f.instances.at<int>(y, x) > 0) seen.insert(f.instances.at<int>(y, x));
      }
    }
    return seen;
  };
  const std::set<int> before = ids(a);
  const std::set<int> after = ids(b);
  const int last = before.empty() ? 0 : *before.rbegin();
  int flakes = 0;
  for (const int id : after) flakes += id > last;
  INFO("instances: " << before.size() << " without snow, " << after.size() << " with");
  CHECK(flakes > 30);
  CHECK(identical(b.mask, (b.instances != kStaticInstance) / 255 * 255));
  const cv::Mat snow = b.instances > last;
  const cv::Mat seabed = b.instances == kStaticInstance;
  CHECK(cv::mean(testing::grey(b.image), snow)[0] > cv::mean(testing::grey(b.image), seabed)[0]);
  CHECK(cv::countNonZero((b.depth > 0) & snow) == cv::countNonZero(snow));
}

TEST_CASE("cloud shadows drift over the street and only darken; ground truth unchanged", "[sim]") {
  WorldOptions cloudy = still_options(160, 120);
  cloudy.cloud_shadows = 0.6;
  check_moving_light("driving", cloudy, 45, false);
}

TEST_CASE("the real look sets each world's scene effects", "[sim]") {
  const WorldOptions endoscope = with_look({}, "endoscope", Look::Real);
  CHECK(endoscope.image_circle > 0);
  CHECK(endoscope.wet_specular > 0);
  CHECK(endoscope.haze_density > 0);
  const WorldOptions underwater = with_look({}, "underwater", Look::Real);
  CHECK(underwater.water_turbidity > 1);
  CHECK(underwater.caustics > 0);
  CHECK(underwater.marine_snow > 0);
  CHECK(with_look({}, "driving", Look::Real).cloud_shadows > 0);
}

TEST_CASE("bad scene-look options are InputErrors naming the value", "[sim]") {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  using testing::rejects;
  rejects("image_circle", [](WorldOptions& o) { o.image_circle = -0.1; });
  rejects("image_circle", [](WorldOptions& o) { o.image_circle = 1.5; });
  rejects("image_circle", [&](WorldOptions& o) { o.image_circle = kNaN; });
  rejects("haze_density", [](WorldOptions& o) { o.haze_density = -1.0; });
  rejects("haze_density", [&](WorldOptions& o) { o.haze_density = kNaN; });
  rejects("haze_colour", [](WorldOptions& o) { o.haze_colour = cv::Vec3d(0, 300, 0); });
  rejects("wet_specular", [](WorldOptions& o) { o.wet_specular = -1.0; });
  rejects("wet_specular", [](WorldOptions& o) { o.wet_specular = 5.0; });
  rejects("water_turbidity", [](WorldOptions& o) { o.water_turbidity = -0.5; });
  rejects("water_turbidity", [&](WorldOptions& o) { o.water_turbidity = kNaN; });
  rejects("caustics", [](WorldOptions& o) { o.caustics = 1.5; });
  rejects("marine_snow", [](WorldOptions& o) { o.marine_snow = -1; });
  rejects("marine_snow", [](WorldOptions& o) { o.marine_snow = 30000; });
  rejects("cloud_shadows", [](WorldOptions& o) { o.cloud_shadows = -0.2; });
}
