#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/testing/synthetic_bundle.hpp"

namespace {

// The mapper's local BA: 10 keyframes, 2000 points, 2 keyframes outside the window held fixed, starting
// from a perturbation of the size one frame of tracking drift leaves.
void BM_LocalBundleAdjustment(benchmark::State& state) {
  maskslam::SyntheticBundleOptions options;
  options.keyframes = 10;
  options.points = 2000;
  options.baseline = 3.0;
  options.pixel_noise = 1.0;
  options.outlier_fraction = 0.05;
  maskslam::SyntheticBundle scene = maskslam::make_synthetic_bundle(options);
  scene.problem.keyframes[0].fixed = true;
  scene.problem.keyframes[1].fixed = true;
  maskslam::perturb_bundle(scene.problem, 0.005, 0.02, 0.05, 2);
  const maskslam::CeresBackend backend;
  int iterations = 0;
  for (auto _ : state) {
    maskslam::BundleProblem problem = scene.problem;
    const auto summary = backend.optimize_local(problem);
    iterations = summary.iterations;
    benchmark::DoNotOptimize(summary.final_cost);
  }
  state.counters["observations"] = double(scene.problem.observations.size());
  state.counters["solver_iterations"] = iterations;
}
BENCHMARK(BM_LocalBundleAdjustment)->Unit(benchmark::kMillisecond);

// Motion-only BA of one frame against ~1000 matched map points, a quarter of them outliers.
void BM_PoseOptimization(benchmark::State& state) {
  maskslam::SyntheticBundleOptions options;
  options.keyframes = 3;
  options.points = 1000;
  options.pixel_noise = 1.0;
  options.outlier_fraction = 0.25;
  const maskslam::SyntheticBundle scene = maskslam::make_synthetic_bundle(options);
  maskslam::PoseProblem pose;
  pose.camera = scene.problem.camera;
  for (const auto& observation : scene.problem.observations) {
    if (observation.keyframe != 1) continue;
    pose.observations.push_back({scene.p_world_truth[observation.point], observation.pixel, observation.sigma});
  }
  maskslam::SE3d::Tangent xi;
  xi << 0.03, -0.02, 0.05, 0.01, -0.01, 0.005;
  pose.T_camera_world = maskslam::SE3d::exp(xi) * scene.T_camera_world_truth[1];
  const maskslam::CeresBackend backend;
  for (auto _ : state) {
    maskslam::PoseProblem problem = pose;
    benchmark::DoNotOptimize(backend.optimize_pose(problem).inliers);
  }
  state.counters["observations"] = double(pose.observations.size());
}
BENCHMARK(BM_PoseOptimization)->Unit(benchmark::kMillisecond);

// The essential graph of a loop closure over N keyframes on a circle: odometry edges to the previous keyframe
// and to the one before it (strong covisibility), each 1 % long in scale, and one exact loop edge; the start
// is the odometry chained from the fixed first keyframe, so the whole drift sits on the loop edge.
void BM_PoseGraph(benchmark::State& state) {
  const int n = int(state.range(0));
  std::vector<maskslam::Sim3d> truth;
  for (int i = 0; i < n; ++i) {
    const double angle = 2.0 * M_PI * i / n;
    const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).toRotationMatrix();
    truth.push_back(maskslam::Sim3d(R, Eigen::Vector3d(10.0 * std::sin(angle), 0.0, -10.0 * std::cos(angle)), 1.0)
                        .inverse());
  }
  Eigen::Matrix<double, 7, 1> bias = Eigen::Matrix<double, 7, 1>::Zero();
  bias[6] = std::log(1.01);
  maskslam::PoseGraphProblem graph;
  for (int i = 0; i < n; ++i) graph.nodes.push_back({truth[std::size_t(i)], i == 0});
  for (int i = 1; i < n; ++i) {
    for (int back = 1; back <= std::min(2, i); ++back) {
      const std::size_t a = std::size_t(i);
      const std::size_t b = std::size_t(i - back);
      graph.edges.push_back({a, b, maskslam::Sim3d::exp(bias) * truth[a] * truth[b].inverse(), 1.0});
    }
    graph.nodes[std::size_t(i)].S_camera_world = graph.edges.back().S_ij.inverse() * graph.nodes[std::size_t(i - 1)].S_camera_world;
  }
  graph.edges.push_back({std::size_t(n - 1), 0, truth.back() * truth.front().inverse(), 1.0});
  const maskslam::CeresBackend backend;
  int iterations = 0;
  for (auto _ : state) {
    maskslam::PoseGraphProblem problem = graph;
    iterations = backend.optimize_pose_graph(problem).iterations;
    benchmark::DoNotOptimize(problem.nodes.back().S_camera_world);
  }
  state.counters["edges"] = double(graph.edges.size());
  state.counters["solver_iterations"] = iterations;
}
BENCHMARK(BM_PoseGraph)->Arg(100)->Arg(600)->Unit(benchmark::kMillisecond);

}  // namespace
