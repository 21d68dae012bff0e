#include <benchmark/benchmark.h>

#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/backend/synthetic_bundle.hpp"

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

}  // namespace
