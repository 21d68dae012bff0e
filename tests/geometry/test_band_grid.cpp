#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <vector>

#include <Eigen/Geometry>
#include <catch2/catch.hpp>

#include "maskslam/error.hpp"
#include "maskslam/geometry/band_grid.hpp"

using namespace maskslam;

namespace {

double distance_to_line(const Eigen::Vector3d& line, const Eigen::Vector2d& p) {
  return std::abs(line.dot(p.homogeneous())) / line.head<2>().norm();
}

}  // namespace

TEST_CASE("BandGrid finds every point within a line's band, and few others", "[geometry]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> x(0, 640), y(0, 480), angle(0, M_PI), offset(-100, 740);
  std::vector<Eigen::Vector2d> points;
  for (int i = 0; i < 2000; ++i) points.emplace_back(x(rng), y(rng));
  const BandGrid grid(points, 16.0);
  std::size_t read = 0, within = 0;
  for (int trial = 0; trial < 500; ++trial) {
    // Lines at every angle, some missing the points' box; half widths from a pixel to an octave-7 band.
    const double theta = angle(rng), half_width = 1.0 + 8.0 * (trial % 5);
    const Eigen::Vector3d line(std::cos(theta), std::sin(theta), -offset(rng));
    std::vector<std::size_t> near;
    grid.collect(3.0 * line, half_width, near);
    const std::set<std::size_t> found(near.begin(), near.end());
    REQUIRE(found.size() == near.size());  // each point once
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (distance_to_line(line, points[i]) > half_width) continue;
      ++within;
      INFO("trial " << trial << ", point " << i);
      REQUIRE(found.count(i) == 1);
    }
    read += near.size();
  }
  WARN("read " << read << " points for " << within << " within the bands, of " << 500 * points.size());
  // The grid reads a band about a cell wider than asked: a few times the points within, far fewer than all.
  CHECK(read < 3 * within);
  CHECK(read < 500 * points.size() / 10);
}

TEST_CASE("BandGrid: degenerate lines, points and cells", "[geometry]") {
  const std::vector<Eigen::Vector2d> points{{0, 0}, {1e9, 1e9}, {NAN, 1}, {5, 5}};
  const BandGrid grid(points, 1.0);  // spread far apart: the cells grow instead of 1e18 of them
  std::vector<std::size_t> near;
  grid.collect({1, -1, 0}, 0.5, near);  // the diagonal through all three finite points
  std::sort(near.begin(), near.end());
  CHECK(near == std::vector<std::size_t>{0, 1, 3});
  near.clear();
  grid.collect({0, 0, 1}, 10, near);
  grid.collect({NAN, 1, 0}, 10, near);
  CHECK(near.empty());
  CHECK_THROWS_AS(BandGrid(points, 0.0), InputError);
  std::vector<std::size_t> none;
  BandGrid({}, 4.0).collect({1, 0, 0}, 1, none);
  CHECK(none.empty());
}
