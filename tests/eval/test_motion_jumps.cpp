#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/eval/motion_jumps.hpp"

using maskslam::find_motion_jumps;
using maskslam::MotionJumpOptions;
using Motion = std::vector<std::optional<double>>;

namespace {

// The static driving world's run (seed 31): the camera moves 1.1 % of the median depth a frame, within
// +-20 %; frame 0 has no predecessor.
Motion smooth_drive(std::size_t frames) {
  Motion motion(frames);
  for (std::size_t i = 1; i < frames; ++i) motion[i] = 0.0111 * (1.0 + 0.2 * std::sin(0.7 * double(i)));
  return motion;
}

}  // namespace

TEST_CASE("find_motion_jumps passes a smooth drive and flags the leaps of a diverging one", "[eval][drift]") {
  const Motion smooth = smooth_drive(300);
  const maskslam::MotionJumps calm = find_motion_jumps(smooth);
  CHECK_FALSE(calm.flagged());
  CHECK(calm.steps == 299);
  CHECK(calm.median == Approx(0.0111).epsilon(0.05));
  CHECK(calm.worst_ratio > 1.1);
  CHECK(calm.worst_ratio < 1.5);

  // The dynamic driving world without rejection (seed 31, frame 78): a step of 0.2745 amid steps of about 0.01.
  Motion diverging = smooth;
  diverging[150] = 0.2745;
  diverging[151] = 0.045;
  diverging[152] = std::nullopt;  // not tracked
  diverging[200] = 0.12;
  const maskslam::MotionJumps leaps = find_motion_jumps(diverging);
  REQUIRE(leaps.flagged());
  CHECK(leaps.indices == std::vector<std::size_t>{150, 200});
  CHECK(leaps.worst_index == 150);
  CHECK(leaps.worst_ratio > 20);
  CHECK(leaps.worst_ratio < 30);
  CHECK(leaps.steps == 298);
  // 0.045 is 4 times the median: a lurch, not a jump, at the default ratio; a stricter ratio names it too.
  CHECK(find_motion_jumps(diverging, {.ratio = 3}).indices == std::vector<std::size_t>{150, 151, 200});

  // The first steps are not judged: a median of a few steps is no reference.
  Motion early = smooth;
  early[5] = 0.2745;
  CHECK_FALSE(find_motion_jumps(early).flagged());
  CHECK(find_motion_jumps(early, {.warm_up = 3}).indices == std::vector<std::size_t>{5});
}

TEST_CASE("find_motion_jumps lets the camera stop, start and speed up", "[eval][drift]") {
  // A car waits at a light (steps of noise, 1e-5) and drives off at 0.011 a frame: 1100 times the median
  // of the wait, 3.7 times the still floor.
  Motion stop_and_go(200);
  for (std::size_t i = 1; i < 200; ++i) stop_and_go[i] = i < 100 ? 1e-5 : 0.011;
  CHECK_FALSE(find_motion_jumps(stop_and_go).flagged());
  CHECK(find_motion_jumps(stop_and_go, {.still = 0}).indices.front() == 100);

  // Speeding up by 3 % a frame for 200 frames (x370 in all): the window's median follows about 50 frames
  // behind (1.03^50 = 4.4), the whole history's falls 100 behind by the end (1.03^100 = 19).
  Motion accelerating(201);
  for (std::size_t i = 1; i <= 200; ++i) accelerating[i] = 0.001 * std::pow(1.03, double(i));
  const maskslam::MotionJumps windowed = find_motion_jumps(accelerating);
  CHECK_FALSE(windowed.flagged());
  CHECK(windowed.worst_ratio == Approx(std::pow(1.03, 50)).epsilon(0.01));
  CHECK(find_motion_jumps(accelerating, {.window = 200}).flagged());
}

TEST_CASE("find_motion_jumps rejects bad motion and options", "[eval][drift]") {
  Motion motion = smooth_drive(50);
  CHECK(find_motion_jumps(Motion{}).steps == 0);
  CHECK_FALSE(find_motion_jumps(Motion{}).flagged());
  motion[20] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(find_motion_jumps(motion), Catch::Contains("frame 20"));
  motion[20] = -0.01;
  CHECK_THROWS_AS(find_motion_jumps(motion), maskslam::InputError);
  motion[20] = 0.01;
  CHECK_THROWS_AS(find_motion_jumps(motion, {.ratio = 1}), maskslam::InputError);
  CHECK_THROWS_AS(find_motion_jumps(motion, {.window = 0}), maskslam::InputError);
  CHECK_THROWS_AS(find_motion_jumps(motion, {.window = 5, .warm_up = 6}), maskslam::InputError);
  CHECK_THROWS_AS(find_motion_jumps(motion, {.still = -1}), maskslam::InputError);
}
