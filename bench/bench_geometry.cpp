#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "maskslam/geometry/pnp.hpp"
#include "maskslam/geometry/sim3_solver.hpp"
#include "maskslam/geometry/two_view.hpp"

namespace {

constexpr double kFocal = 500.0;

maskslam::SE3d pose(double rx, double ry, double rz, double tx, double ty, double tz) {
  maskslam::SE3d::Tangent xi;
  xi << tx, ty, tz, rx, ry, rz;
  return maskslam::SE3d::exp(xi);
}

// n matches of points 3-8 m away (or on a plane) between two 640x480 views at f = 500, 1 px noise, a
// fraction replaced by random points.
struct Matches {
  std::vector<Eigen::Vector2d> x1, x2;
  std::vector<Eigen::Vector3d> points_world;
};

Matches make_matches(int n, bool planar, double outlier_fraction, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.64, 0.64), v(-0.48, 0.48), depth(3.0, 8.0), unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 1.0 / kFocal);
  const maskslam::SE3d T_2_1 = pose(0.03, -0.12, 0.02, -0.6, 0.1, 0.15);
  const Eigen::Vector3d normal = Eigen::Vector3d(-0.3, 0.2, 1.0).normalized();
  Matches m;
  while (static_cast<int>(m.x1.size()) < n) {
    const Eigen::Vector3d ray(u(rng), v(rng), 1.0);
    const Eigen::Vector3d p = ray * (planar ? 5.0 / normal.dot(ray) : depth(rng));
    const Eigen::Vector3d p2 = T_2_1 * p;
    if (p2.z() <= 0.5 || std::abs(p2.x() / p2.z()) > 0.64 || std::abs(p2.y() / p2.z()) > 0.48) continue;
    m.points_world.push_back(p);
    m.x1.push_back(p.hnormalized() + Eigen::Vector2d(noise(rng), noise(rng)));
    m.x2.push_back(unit(rng) < outlier_fraction ? Eigen::Vector2d(u(rng), v(rng))
                                                : Eigen::Vector2d(p2.hnormalized() + Eigen::Vector2d(noise(rng), noise(rng))));
  }
  return m;
}

void BM_PnpRansac500With30PercentOutliers(benchmark::State& state) {
  // Camera 2 of the matches observes the world points of camera 1's frame.
  const Matches m = make_matches(500, false, 0.3, 1);
  maskslam::PnpOptions options;
  options.max_error = 3.0 / kFocal;
  int inliers = 0;
  for (auto _ : state) {
    const auto result = maskslam::solve_pnp_ransac(m.points_world, m.x2, options);
    inliers = result.num_inliers;
    benchmark::DoNotOptimize(result.T_camera_world);
  }
  state.counters["inliers"] = inliers;
}
BENCHMARK(BM_PnpRansac500With30PercentOutliers)->Unit(benchmark::kMicrosecond);

void BM_FundamentalRansac1000(benchmark::State& state) {
  const Matches m = make_matches(1000, false, 0.3, 2);
  const maskslam::RansacOptions options{200, 0, 0.999, 0};
  for (auto _ : state) {
    benchmark::DoNotOptimize(maskslam::fundamental_ransac(m.x1, m.x2, 1.0 / kFocal, options).model);
  }
}
BENCHMARK(BM_FundamentalRansac1000)->Unit(benchmark::kMicrosecond);

void BM_HomographyRansac1000(benchmark::State& state) {
  const Matches m = make_matches(1000, true, 0.3, 3);
  const maskslam::RansacOptions options{200, 0, 0.999, 0};
  for (auto _ : state) {
    benchmark::DoNotOptimize(maskslam::homography_ransac(m.x1, m.x2, 1.0 / kFocal, options).model);
  }
}
BENCHMARK(BM_HomographyRansac1000)->Unit(benchmark::kMicrosecond);

void BM_ReconstructTwoView1000(benchmark::State& state) {
  const Matches m = make_matches(1000, false, 0.3, 4);
  maskslam::TwoViewOptions options;
  options.sigma = 1.0 / kFocal;
  for (auto _ : state) {
    benchmark::DoNotOptimize(maskslam::reconstruct_two_view(m.x1, m.x2, options).T_camera2_camera1);
  }
}
BENCHMARK(BM_ReconstructTwoView1000)->Unit(benchmark::kMillisecond);

// A loop closure's similarity: 100 matched map points of two keyframes (points 3-8 m away, scale drift 1.2,
// 1 px noise), a third of them wrong.
void BM_Sim3Ransac100With30PercentOutliers(benchmark::State& state) {
  const Matches m = make_matches(100, false, 0.0, 5);
  const maskslam::SE3d T_2_1 = pose(0.03, -0.12, 0.02, -0.6, 0.1, 0.15);
  const maskslam::Sim3d S_1_2 = maskslam::Sim3d::from_se3(T_2_1.inverse(), 1.2);
  std::mt19937 rng(6);
  std::uniform_int_distribution<std::size_t> any(0, m.points_world.size() - 1);
  std::vector<maskslam::Sim3Match> matches;
  for (std::size_t i = 0; i < m.points_world.size(); ++i) {
    maskslam::Sim3Match match;
    match.x1 = S_1_2 * (T_2_1 * m.points_world[i]);
    match.x2 = T_2_1 * m.points_world[i];
    if (i % 3 == 0) match.x1 = S_1_2 * (T_2_1 * m.points_world[any(rng)]);
    match.pixel1 = kFocal * match.x1.hnormalized() + Eigen::Vector2d(320.0, 240.0);
    match.pixel2 = kFocal * m.x2[i] + Eigen::Vector2d(320.0, 240.0);
    matches.push_back(match);
  }
  const maskslam::Sim3Intrinsics camera{kFocal, kFocal, 320.0, 240.0};
  int inliers = 0;
  for (auto _ : state) {
    const maskslam::Sim3Estimate estimate = maskslam::estimate_sim3(matches, camera, 20);
    inliers = estimate.num_inliers;
    benchmark::DoNotOptimize(estimate.S_12);
  }
  state.counters["inliers"] = inliers;
}
BENCHMARK(BM_Sim3Ransac100With30PercentOutliers)->Unit(benchmark::kMicrosecond);

}  // namespace
