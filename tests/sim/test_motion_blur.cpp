#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include "support.hpp"

using namespace maskslam;

namespace {

// Mean squared Sobel gradient of the grey image over `where`.
double gradient_energy(const cv::Mat& bgr, const cv::Mat& where) {
  cv::Mat gx, gy;
  const cv::Mat g = testing::grey(bgr);
  cv::Sobel(g, gx, CV_32F, 1, 0);
  cv::Sobel(g, gy, CV_32F, 0, 1);
  const cv::Mat energy = gx.mul(gx) + gy.mul(gy);
  return cv::mean(energy, where)[0];
}

}  // namespace

TEST_CASE("motion blur smears the moving instruments, keeps the mid-exposure ground truth and masks the smear",
          "[sim]") {
  WorldOptions options = testing::small_options(320, 240, 60);
  options.object_speed = 2.0;
  options.exposure = 1.0;
  const World sharp_world = make_world("endoscope", options);
  options.motion_blur = true;
  const World blurred_world = make_world("endoscope", options);
  const RenderedFrame sharp = sharp_world.render(30);
  const RenderedFrame blurred = blurred_world.render(30);
  CHECK(blurred.T_world_camera.matrix() == sharp.T_world_camera.matrix());
  CHECK(blurred.timestamp == sharp.timestamp);
  // Inside the instruments (away from their outline, which the smear moves) texture loses contrast.
  cv::Mat inside;
  cv::erode(sharp.mask, inside, cv::Mat(), cv::Point(-1, -1), 3);
  REQUIRE(cv::countNonZero(inside) > 2000);
  const double sharp_energy = gradient_energy(sharp.image, inside);
  const double blurred_energy = gradient_energy(blurred.image, inside);
  INFO("gradient energy on the instruments: sharp " << sharp_energy << ", blurred " << blurred_energy);
  CHECK(blurred_energy < 0.8 * sharp_energy);
  // Every pixel masked at mid-exposure stays masked; the smear adds some.
  CHECK(cv::countNonZero(sharp.mask & ~blurred.mask) == 0);
  CHECK(cv::countNonZero(blurred.mask) > cv::countNonZero(sharp.mask));
  CHECK(cv::countNonZero(blurred.mask != (blurred.instances > 0) * 255) == 0);
}

TEST_CASE("motion blur leaves a static scene seen by a static camera unchanged", "[sim]") {
  for (const std::string& name : testing::world_names()) {
    WorldOptions options = testing::small_options(160, 120, 20);
    options.moving_objects = false;
    options.camera_speed = 0.0;
    const RenderedFrame sharp = make_world(name, options).render(10);
    options.motion_blur = true;
    const RenderedFrame blurred = make_world(name, options).render(10);
    INFO(name);
    CHECK(cv::norm(sharp.image, blurred.image, cv::NORM_INF) == 0.0);
    CHECK(cv::norm(sharp.mask, blurred.mask, cv::NORM_INF) == 0.0);
  }
}

TEST_CASE("camera_speed 0 holds the camera at its first pose", "[sim]") {
  for (const std::string& name : testing::world_names()) {
    WorldOptions options = testing::small_options(64, 48, 50);
    options.camera_speed = 0.0;
    const World world = make_world(name, options);
    INFO(name);
    CHECK(world.T_world_camera(49).matrix() == world.T_world_camera(0).matrix());
    options.camera_speed = 1.0;
    CHECK(make_world(name, options).T_world_camera(0).matrix() == world.T_world_camera(0).matrix());
  }
}
