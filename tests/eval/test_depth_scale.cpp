#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/eval/depth_scale.hpp"

using maskslam::depth_scale_change;
using maskslam::DepthScaleOptions;
using Depth = std::vector<std::optional<double>>;

TEST_CASE("depth_scale_change: a steady depth stays at 1, a collapsing one by the factor it lost", "[eval][drift]") {
  // A survey at a steady distance: 2 m within +-20 % frame to frame, frame 0 untracked.
  Depth steady(300);
  for (std::size_t i = 1; i < steady.size(); ++i) steady[i] = 2.0 * (1.0 + 0.2 * std::sin(0.7 * double(i)));
  const maskslam::DepthScale calm = depth_scale_change(steady);
  CHECK(calm.frames == 299);
  CHECK(calm.windows == 24);  // starts 10, 20, ..., 240 of the 299 frames with a depth
  CHECK(calm.change >= 1.0);
  CHECK(calm.change < 1.1);  // 50-frame medians of the +-20 % wobble differ by 6 %

  // A map whose scale shrinks by 1 % a frame: each window's median is 0.99^(k + 24.5) times the first
  // depth's (the mean of its 25th and 26th values, 0.99^(k+24) and 0.99^(k+25), for the window starting at k),
  // so the largest (k = 10) over the smallest (k = 250) is (0.99^34 + 0.99^35) / (0.99^274 + 0.99^275).
  Depth collapsing(300);
  for (std::size_t i = 0; i < collapsing.size(); ++i) collapsing[i] = 3.0 * std::pow(0.99, double(i));
  const maskslam::DepthScale collapse = depth_scale_change(collapsing);
  CHECK(collapse.windows == 25);
  CHECK(collapse.change == Approx(std::pow(0.99, -240.0)).epsilon(1e-12));
  CHECK(collapse.largest_frame == 10);
  CHECK(collapse.smallest_frame == 250);

  // Untracked frames are left out, and the frames reported are the sequence's: with every other frame
  // missing, the windows span twice the frames.
  Depth gappy(600);
  for (std::size_t i = 0; i < gappy.size(); i += 2) gappy[i] = 3.0 * std::pow(0.99, double(i / 2));
  const maskslam::DepthScale spread = depth_scale_change(gappy);
  CHECK(spread.change == Approx(collapse.change).epsilon(1e-12));
  CHECK(spread.smallest_frame == 500);
}

TEST_CASE("depth_scale_change: too few frames judge nothing; bad depths and options are InputError", "[eval][drift]") {
  Depth shortrun(59, 1.0);
  shortrun[30] = 5.0;
  const maskslam::DepthScale none = depth_scale_change(shortrun);  // 10 skipped + a window of 50 needs 60
  CHECK(none.windows == 0);
  CHECK(none.change == 1.0);
  CHECK(depth_scale_change({}).frames == 0);

  Depth bad(100, 1.0);
  for (double value : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    bad[42] = value;
    CHECK_THROWS_AS(depth_scale_change(bad), maskslam::InputError);
  }
  CHECK_THROWS_AS(depth_scale_change(shortrun, DepthScaleOptions{.window = 0}), maskslam::InputError);
  CHECK_THROWS_AS(depth_scale_change(shortrun, DepthScaleOptions{.stride = 0}), maskslam::InputError);
}
