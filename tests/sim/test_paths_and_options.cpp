#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>

#include "maskslam/error.hpp"
#include "support.hpp"

using namespace maskslam;

TEST_CASE("the requested dynamic fraction is met within 5 points in every frame", "[sim][accuracy]") {
  for (const std::string& name : testing::world_names()) {
    for (const double target : {0.15, 0.3}) {
      WorldOptions options = testing::small_options(320, 240, 300);
      options.dynamic_fraction = target;
      const World world = make_world(name, options);
      for (const int frame : {0, 75, 150, 225, 299}) {
        const double fraction = world.render(frame).dynamic_fraction;
        INFO(name << " target " << target << " frame " << frame << ": " << fraction);
        CHECK(std::abs(fraction - target) <= 0.05);
      }
    }
  }
}

// Fish swim in schools that keep some of them in view, so the underwater target holds over a whole
// 600-frame sequence, for any seed (seed 1 once fell to 19 % around frame 500).
TEST_CASE("underwater: 30 % moving content in every frame of a long sequence, for several seeds", "[sim][accuracy]") {
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    WorldOptions options = testing::small_options(160, 120, 600);
    options.seed = seed;
    const World world = make_world("underwater", options);
    for (int frame = 0; frame < 600; frame += 46) {
      const double fraction = world.render(frame).dynamic_fraction;
      INFO("seed " << seed << " frame " << frame << ": " << fraction);
      CHECK(std::abs(fraction - 0.3) <= 0.05);
    }
  }
}

TEST_CASE("camera paths translate smoothly, and a loop returns to its start", "[sim][accuracy]") {
  for (const std::string& name : testing::world_names()) {
    for (const CameraPath path : {CameraPath::Open, CameraPath::Loop}) {
      WorldOptions options = testing::small_options(64, 48, 600);
      options.path = path;
      const Trajectory trajectory = make_world(name, options).trajectory();
      REQUIRE(trajectory.size() == 600);
      double length = 0.0;
      double min_step = 1e9;
      double max_step = 0.0;
      double max_turn = 0.0;
      double max_step_change = 0.0;
      double previous_step = -1.0;
      for (std::size_t i = 1; i < trajectory.size(); ++i) {
        const SE3d delta = trajectory[i - 1].T_world_camera.inverse() * trajectory[i].T_world_camera;
        const double step = delta.translation().norm();
        length += step;
        min_step = std::min(min_step, step);
        max_step = std::max(max_step, step);
        max_turn = std::max(max_turn, delta.angle());
        if (previous_step >= 0) max_step_change = std::max(max_step_change, std::abs(step - previous_step));
        previous_step = step;
      }
      const double mean_step = length / 599.0;
      INFO(name << (path == CameraPath::Loop ? " loop" : " open") << ": steps " << min_step << " .. " << max_step
                << " m, max turn " << max_turn << " rad/frame");
      CHECK(min_step > 0.3 * mean_step);  // never a pure rotation
      CHECK(max_step < 2.0 * mean_step);
      CHECK(max_step_change < 0.1 * mean_step);
      CHECK(max_turn < 0.035);  // 2 degrees per frame
      if (path == CameraPath::Loop) {
        const SE3d closing = trajectory.back().T_world_camera.inverse() * trajectory.front().T_world_camera;
        CHECK(closing.translation().norm() < 3.0 * mean_step);
        CHECK(closing.angle() < 0.05);
        CHECK(length > 50.0 * closing.translation().norm());
      }
    }
  }
}

// A crossing car once drove along the camera's own lane where the loop turns, and the camera passed
// through it (seed 11, frames 102-109 of the loop: eight frames inside the car). The van ahead keeps 3 m.
TEST_CASE("driving: no moving object comes within 2 m of the camera, on either path, for several seeds", "[sim][accuracy]") {
  for (const CameraPath path : {CameraPath::Open, CameraPath::Loop}) {
    for (const std::uint64_t seed : {1u, 5u, 11u}) {
      WorldOptions options = testing::small_options(160, 120, 600);
      options.path = path;
      options.seed = seed;
      const World world = make_world("driving", options);
      for (int frame = 0; frame < 600; frame += 3) {
        const RenderedFrame rendered = world.render(frame);
        cv::Mat on_objects = rendered.instances > 0;
        double nearest = 0.0;
        cv::minMaxLoc(rendered.depth, &nearest, nullptr, nullptr, nullptr, on_objects & (rendered.depth > 0));
        INFO((path == CameraPath::Loop ? "loop" : "open") << " seed " << seed << " frame " << frame
                                                          << ": nearest moving surface " << nearest << " m");
        if (cv::countNonZero(on_objects) > 0) CHECK(nearest > 2.0);
      }
    }
  }
}

TEST_CASE("bad options and frame indices are InputErrors", "[sim]") {
  WorldOptions options;
  options.width = 0;
  CHECK_THROWS_AS(make_world("driving", options), InputError);
  options = {};
  options.fps = 0;
  CHECK_THROWS_AS(make_world("endoscope", options), InputError);
  options = {};
  options.dynamic_fraction = 1.5;
  CHECK_THROWS_AS(make_world("underwater", options), InputError);
  options = {};
  options.camera_speed = 1.5;
  CHECK_THROWS_AS(make_world("endoscope", options), InputError);
  options = {};
  options.exposure = 0.0;
  CHECK_THROWS_AS(make_world("driving", options), InputError);
  options = {};
  options.object_reach = 2;
  CHECK_THROWS_AS(options.validate(), InputError);
  options = {};
  options.camera_offset.y() = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(options.validate(), InputError);
  options.camera_offset.y() = -10.5;
  CHECK_THROWS_AS(options.validate(), InputError);
  options = {};
  options.camera_pitch = 91;
  CHECK_THROWS_AS(options.validate(), InputError);
  CHECK_THROWS_AS(make_world("moon", {}), InputError);
  const World world = make_world("driving", testing::small_options(64, 48, 5));
  CHECK_THROWS_AS(world.render(5), InputError);
  CHECK_THROWS_AS(world.T_world_camera(-1), InputError);
  CHECK_NOTHROW(world.render(4));
}

TEST_CASE("camera_offset moves and camera_pitch tilts the camera in its own axes, noise_seed changes only the noise",
          "[sim]") {
  WorldOptions options = testing::small_options(96, 72, 3);
  options.noise_sigma = 3.0;
  const World base = make_world("endoscope", options);
  WorldOptions shifted_options = options;
  shifted_options.camera_offset = Eigen::Vector3d(0.002, -0.001, 0.0005);
  shifted_options.camera_pitch = 20.0;
  shifted_options.noise_seed = 99;
  const World shifted = make_world("endoscope", shifted_options);
  for (int i = 0; i < 3; ++i) {
    const SE3d T = base.T_world_camera(i);
    const SE3d T_shifted = shifted.T_world_camera(i);
    CHECK((T_shifted.translation() - (T.translation() + T.rotation() * shifted_options.camera_offset)).norm() < 1e-12);
    // Tilted down: the optical axis turns towards the path camera's image down (+y) by 20 degrees.
    const Eigen::Vector3d axis = T.rotation().transpose() * T_shifted.rotation() * Eigen::Vector3d::UnitZ();
    CHECK(axis.isApprox(Eigen::Vector3d(0.0, std::sin(20.0 * M_PI / 180.0), std::cos(20.0 * M_PI / 180.0)), 1e-12));
    CHECK(std::abs((T.rotation().transpose() * T_shifted.rotation()).col(0).x() - 1.0) < 1e-12);  // about x only
  }
  // Without the shift, another noise seed leaves the mean image and the masks as they were.
  shifted_options.camera_offset.setZero();
  shifted_options.camera_pitch = 0.0;
  const RenderedFrame a = base.render(1);
  const RenderedFrame b = make_world("endoscope", shifted_options).render(1);
  CHECK(cv::countNonZero(a.mask != b.mask) == 0);
  cv::Mat difference;
  cv::absdiff(a.image, b.image, difference);
  CHECK(cv::mean(difference)[0] > 1.0);
  CHECK(std::abs(cv::mean(a.image)[0] - cv::mean(b.image)[0]) < 0.5);
}
