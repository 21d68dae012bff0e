#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>

#include "support.hpp"

using namespace maskslam;

namespace {

struct Reprojection {
  std::vector<double> static_differences;  // grey-level difference where the depths agree
  std::size_t static_lifted = 0;           // static pixels landing on a static pixel of the other frame
  std::size_t static_agreeing = 0;         // ... whose depth there matches the transferred point
  std::size_t moving_lifted = 0;
  std::size_t moving_agreeing = 0;         // moving pixels that look static: depth and grey level agree
  std::vector<double> flow;                // image displacement of static pixels, pixels
};

float bilinear(const cv::Mat& grey, double u, double v) {
  const int x = static_cast<int>(std::floor(u));
  const int y = static_cast<int>(std::floor(v));
  const auto a = static_cast<float>(u - x);
  const auto b = static_cast<float>(v - y);
  const auto at = [&](int yy, int xx) { return static_cast<float>(grey.at<uchar>(yy, xx)); };
  return (1 - b) * ((1 - a) * at(y, x) + a * at(y, x + 1)) + b * ((1 - a) * at(y + 1, x) + a * at(y + 1, x + 1));
}

// Lifts every pixel of `a` with its depth, moves it to `b` with the ground-truth poses as if it were static,
// and compares with what `b` shows there.
Reprojection reproject(const PinholeCamera& camera, const RenderedFrame& a, const RenderedFrame& b) {
  Reprojection r;
  const SE3d T_b_a = b.T_world_camera.inverse() * a.T_world_camera;
  const cv::Mat grey_a = testing::grey(a.image);
  const cv::Mat grey_b = testing::grey(b.image);
  for (int v = 0; v < a.depth.rows; ++v) {
    for (int u = 0; u < a.depth.cols; ++u) {
      const float z = a.depth.at<float>(v, u);
      const int id = a.instances.at<int>(v, u);
      if (z <= 0 || id < 0) continue;
      const Eigen::Vector3d p_a = z * Eigen::Vector3d((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1.0);
      const Eigen::Vector3d p_b = T_b_a * p_a;
      if (p_b.z() <= 0) continue;
      const Eigen::Vector2d uv = camera.project(p_b);
      if (uv.x() < 0 || uv.y() < 0 || uv.x() >= camera.width - 1 || uv.y() >= camera.height - 1) continue;
      const int ub = static_cast<int>(std::lround(uv.x()));
      const int vb = static_cast<int>(std::lround(uv.y()));
      const double depth_b = b.depth.at<float>(vb, ub);
      const bool depth_agrees = std::abs(depth_b - p_b.z()) < 0.02 * p_b.z();
      const double difference = std::abs(bilinear(grey_a, u, v) - bilinear(grey_b, uv.x(), uv.y()));
      if (id == kStaticInstance) {
        if (b.instances.at<int>(vb, ub) != kStaticInstance) continue;  // hidden by a moving object in b
        ++r.static_lifted;
        r.flow.push_back((uv - Eigen::Vector2d(u, v)).norm());
        if (!depth_agrees) continue;
        ++r.static_agreeing;
        r.static_differences.push_back(difference);
      } else {
        ++r.moving_lifted;
        if (depth_agrees && difference < 8.0) ++r.moving_agreeing;
      }
    }
  }
  return r;
}

double median(std::vector<double> values) {
  REQUIRE(!values.empty());
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2), values.end());
  return values[values.size() / 2];
}

double quantile(std::vector<double> values, double q) {
  REQUIRE(!values.empty());
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(q * static_cast<double>(values.size() - 1))];
}

}  // namespace

TEST_CASE("a static pixel moved with the ground-truth poses lands on the same surface point", "[sim]") {
  for (const std::string& name : testing::world_names()) {
    WorldOptions options = testing::small_options(320, 240, 120);
    options.vignetting = false;
    options.overlay_text = false;
    const World world = make_world(name, options);
    const RenderedFrame a = world.render(40);
    const RenderedFrame near = world.render(42);
    // Far enough for objects to move on their own, near enough that the van ahead stays ahead.
    const RenderedFrame far = world.render(name == "driving" ? 44 : 55);
    const Reprojection r = reproject(world.camera(), a, near);
    INFO(name << ": static lifted " << r.static_lifted << ", depth agrees " << r.static_agreeing);
    REQUIRE(r.static_lifted > 20000);
    CHECK(static_cast<double>(r.static_agreeing) > 0.95 * static_cast<double>(r.static_lifted));
    const double median_difference = median(r.static_differences);
    const double p90_difference = quantile(r.static_differences, 0.9);
    INFO("grey difference median " << median_difference << ", 90 % " << p90_difference);
    CHECK(median_difference < 3.0);
    CHECK(p90_difference < 12.0);
    // The camera really moves: static structure shifts by a fraction of a pixel to a few pixels per frame.
    const double flow = median(r.flow) / 2.0;
    INFO("median static flow per frame " << flow << " px at 320x240");
    CHECK(flow > 0.1);
    CHECK(flow < 8.0);
    // Moving objects do not follow the camera's motion: treated as static, they rarely land on themselves.
    const Reprojection moving = reproject(world.camera(), a, far);
    INFO("moving lifted " << moving.moving_lifted << ", consistent " << moving.moving_agreeing);
    REQUIRE(moving.moving_lifted > 1000);
    CHECK(static_cast<double>(moving.moving_agreeing) < 0.3 * static_cast<double>(moving.moving_lifted));
  }
}

TEST_CASE("the mask is exactly the untrusted instances, and depth exists where structure does", "[sim]") {
  for (const std::string& name : testing::world_names()) {
    const World world = make_world(name, testing::small_options(320, 240, 60));
    const RenderedFrame frame = world.render(30);
    REQUIRE(frame.image.type() == CV_8UC3);
    REQUIRE(frame.depth.type() == CV_32FC1);
    REQUIRE(frame.instances.type() == CV_32SC1);
    REQUIRE(frame.mask.type() == CV_8UC1);
    std::size_t moving = 0;
    std::size_t mismatches = 0;
    for (int y = 0; y < frame.mask.rows; ++y) {
      for (int x = 0; x < frame.mask.cols; ++x) {
        const int id = frame.instances.at<int>(y, x);
        const bool untrusted = name == "underwater" ? id != kStaticInstance : id > 0;
        moving += id > 0 ? 1 : 0;
        mismatches += (frame.mask.at<uchar>(y, x) == 255) != untrusted ? 1 : 0;
        mismatches += (frame.depth.at<float>(y, x) > 0) != (id >= kStaticInstance) ? 1 : 0;
      }
    }
    INFO(name);
    CHECK(mismatches == 0);
    CHECK(frame.dynamic_fraction == Approx(static_cast<double>(moving) / static_cast<double>(frame.mask.total())));
  }
}

// An independent view of the same fact: rendering the frame again without moving objects changes the
// image only on the moving instances (one pixel of anti-aliasing aside), and almost everywhere on them.
TEST_CASE("removing the moving objects changes the image exactly where the mask is", "[sim]") {
  for (const std::string& name : testing::world_names()) {
    WorldOptions options = testing::small_options(320, 240, 60);
    const RenderedFrame dynamic = make_world(name, options).render(20);
    options.moving_objects = false;
    const World static_world = make_world(name, options);
    const RenderedFrame reference = static_world.render(20);
    CHECK(reference.dynamic_fraction == 0.0);
    CHECK(reference.T_world_camera.matrix() == dynamic.T_world_camera.matrix());
    cv::Mat difference;
    cv::absdiff(dynamic.image, reference.image, difference);
    cv::Mat changed = testing::grey(difference) > 0;
    cv::Mat moving = dynamic.instances > 0;
    cv::Mat grown;
    cv::dilate(moving, grown, cv::Mat());
    // Overlay text is blended over whatever lies beneath it; it is masked in its own right.
    const int outside = cv::countNonZero(changed & ~grown & (dynamic.instances != kOverlayInstance));
    const int covered = cv::countNonZero(changed & moving);
    INFO(name << ": changed outside the grown mask " << outside << ", moving pixels " << cv::countNonZero(moving)
              << ", changed among them " << covered);
    CHECK(outside == 0);
    CHECK(covered > 0.95 * cv::countNonZero(moving));
    if (name != "underwater") CHECK(cv::countNonZero(reference.mask) == 0);
  }
}

TEST_CASE("underwater: water without structure, particles and overlay text are masked", "[sim]") {
  WorldOptions options = testing::small_options(320, 240, 60);
  // Small fish leave open water in view.
  options.dynamic_fraction = 0.1;
  const RenderedFrame frame = make_world("underwater", options).render(10);
  const cv::Mat grey = testing::grey(frame.image);
  cv::Mat g, g2;
  grey.convertTo(g, CV_32F);
  cv::boxFilter(g, g2, CV_32F, cv::Size(5, 5), cv::Point(-1, -1), true, cv::BORDER_REFLECT);
  cv::Mat sq;
  cv::boxFilter(g.mul(g), sq, CV_32F, cv::Size(5, 5), cv::Point(-1, -1), true, cv::BORDER_REFLECT);
  cv::Mat local_std;
  cv::sqrt(cv::max(sq - g2.mul(g2), 0.0), local_std);
  cv::Mat water = frame.instances == kNoSurfaceInstance;
  cv::Mat seabed = frame.instances == kStaticInstance;
  cv::erode(water, water, cv::Mat(), cv::Point(-1, -1), 3);
  cv::erode(seabed, seabed, cv::Mat(), cv::Point(-1, -1), 3);
  REQUIRE(cv::countNonZero(water) > 200);
  REQUIRE(cv::countNonZero(seabed) > 5000);
  const double water_texture = cv::mean(local_std, water)[0];
  const double seabed_texture = cv::mean(local_std, seabed)[0];
  INFO("local grey std: water " << water_texture << ", seabed " << seabed_texture);
  CHECK(water_texture < 1.5);
  CHECK(seabed_texture > 4.0 * water_texture);
  CHECK(cv::countNonZero(frame.mask & water) == cv::countNonZero(water));

  // Text sits in the corners and is masked; without it, no pixel has the overlay id.
  const cv::Mat text = frame.instances == kOverlayInstance;
  REQUIRE(cv::countNonZero(text) > 200);
  CHECK(cv::countNonZero(text(cv::Rect(0, 40, 320, 160))) == 0);
  CHECK(cv::countNonZero(frame.mask & text) == cv::countNonZero(text));
  options.overlay_text = false;
  CHECK(cv::countNonZero(make_world("underwater", options).render(10).instances == kOverlayInstance) == 0);

  // Particles carry ids after the 6 fish and 2 dust clouds.
  double max_id = 0;
  cv::minMaxLoc(frame.instances, nullptr, &max_id);
  CHECK(max_id > 8);
}
