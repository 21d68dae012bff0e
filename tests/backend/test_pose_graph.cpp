#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/error.hpp"

using maskslam::PoseGraphProblem;
using maskslam::Sim3d;

namespace {

// Eight cameras around a circle of radius 2, looking at its centre, with the scale drifting by 3 % per step as a
// monocular map's does: S_iw of camera i.
std::vector<Sim3d> circle_poses() {
  std::vector<Sim3d> poses;
  for (int i = 0; i < 8; ++i) {
    const double angle = 2.0 * M_PI * i / 8.0;
    const Eigen::Matrix3d R_wc = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Vector3d centre(2.0 * std::sin(angle), 0.1 * i, -2.0 * std::cos(angle));
    const Sim3d S_wc(R_wc, centre, std::pow(1.03, i));
    poses.push_back(S_wc.inverse());
  }
  return poses;
}

double distance(const Sim3d& a, const Sim3d& b) { return (a.inverse() * b).log().norm(); }

// Odometry edges i -> i+1 and the loop edge 7 -> 0, all measured from `truth`; node 0 fixed.
PoseGraphProblem ring(const std::vector<Sim3d>& truth, const std::vector<Sim3d>& start) {
  PoseGraphProblem graph;
  for (std::size_t i = 0; i < start.size(); ++i) graph.nodes.push_back({start[i], i == 0});
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const std::size_t j = (i + 1) % truth.size();
    graph.edges.push_back({i, j, truth[i] * truth[j].inverse(), 1.0});
  }
  return graph;
}

}  // namespace

TEST_CASE("The pose graph recovers consistent similarities exactly from a perturbed start", "[backend][pose_graph]") {
  const std::vector<Sim3d> truth = circle_poses();
  std::vector<Sim3d> start = truth;
  for (std::size_t i = 1; i < start.size(); ++i) {
    Eigen::Matrix<double, 7, 1> nudge;
    nudge << 0.05 * i, -0.03, 0.02, 0.02, -0.01 * i, 0.03, 0.04;
    start[i] = Sim3d::exp(nudge) * truth[i];
  }
  PoseGraphProblem graph = ring(truth, start);
  const maskslam::PoseGraphSummary summary = maskslam::CeresBackend().optimize_pose_graph(graph);
  REQUIRE(summary.usable);
  CHECK(summary.final_cost < 1e-16);
  CHECK(summary.initial_cost > 1e-3);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    INFO("node " << i);
    CHECK(distance(graph.nodes[i].S_camera_world, truth[i]) < 1e-7);
  }
  // The fixed node did not move at all.
  CHECK(graph.nodes[0].S_camera_world.translation() == truth[0].translation());
}

TEST_CASE("A loop edge spreads the drift of the odometry edges around the loop", "[backend][pose_graph]") {
  const std::vector<Sim3d> truth = circle_poses();
  PoseGraphProblem graph = ring(truth, truth);
  // Each odometry edge overstates the step by 2 % in scale and 0.01 rad in heading; the loop edge is exact.
  Eigen::Matrix<double, 7, 1> bias;
  bias << 0.0, 0.0, 0.0, 0.0, 0.01, 0.0, std::log(1.02);
  for (std::size_t k = 0; k + 1 < graph.edges.size(); ++k) graph.edges[k].S_ij = Sim3d::exp(bias) * graph.edges[k].S_ij;
  // The start is the odometry chained from node 0, so the whole drift sits on the loop edge at first.
  for (std::size_t i = 1; i < graph.nodes.size(); ++i) {
    graph.nodes[i].S_camera_world = graph.edges[i - 1].S_ij.inverse() * graph.nodes[i - 1].S_camera_world;
  }
  const double drift_before = distance(graph.nodes[7].S_camera_world, truth[7]);
  const maskslam::PoseGraphSummary summary = maskslam::CeresBackend().optimize_pose_graph(graph);
  REQUIRE(summary.usable);
  CHECK(summary.final_cost < 0.2 * summary.initial_cost);
  const double drift_after = distance(graph.nodes[7].S_camera_world, truth[7]);
  INFO("last node off by " << drift_before << " before, " << drift_after << " after");
  CHECK(drift_after < 0.3 * drift_before);
}

TEST_CASE("Malformed pose graphs give InputError, an empty one is left alone", "[backend][pose_graph]") {
  const std::vector<Sim3d> truth = circle_poses();
  const maskslam::CeresBackend backend;
  PoseGraphProblem graph = ring(truth, truth);
  graph.edges[2].j = 99;
  CHECK_THROWS_AS(backend.optimize_pose_graph(graph), maskslam::InputError);
  graph = ring(truth, truth);
  graph.edges[1].j = graph.edges[1].i;
  CHECK_THROWS_AS(backend.optimize_pose_graph(graph), maskslam::InputError);
  graph = ring(truth, truth);
  graph.nodes[0].fixed = false;
  CHECK_THROWS_WITH(backend.optimize_pose_graph(graph), Catch::Contains("no node is fixed"));
  graph = ring(truth, truth);
  graph.nodes[3].S_camera_world.translation().x() = std::nan("");
  CHECK_THROWS_AS(backend.optimize_pose_graph(graph), maskslam::InputError);
  graph = ring(truth, truth);
  graph.edges[0].weight = 0.0;
  CHECK_THROWS_AS(backend.optimize_pose_graph(graph), maskslam::InputError);

  graph = ring(truth, truth);
  graph.edges.clear();
  CHECK_FALSE(backend.optimize_pose_graph(graph).usable);
  CHECK(graph.nodes[5].S_camera_world.translation() == truth[5].translation());
}
