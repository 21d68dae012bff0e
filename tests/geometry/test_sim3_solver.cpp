#include <catch2/catch.hpp>

#include <algorithm>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "../support/gaussian_noise.hpp"
#include "maskslam/geometry/sim3_solver.hpp"

namespace {

using maskslam::Sim3d;
using maskslam::Sim3Match;

const maskslam::Sim3Intrinsics kCamera{500.0, 500.0, 320.0, 240.0};

Eigen::Vector2d pixel_of(const Eigen::Vector3d& x) {
  return {kCamera.fx * x.x() / x.z() + kCamera.cx, kCamera.fy * x.y() / x.z() + kCamera.cy};
}

// Points 2-6 m in front of camera 2 and seen by camera 1 through S_12 (a loop seen again after scale drift
// of 1.3 and a turn of about 0.2 rad), with `noise` pixels on the keypoints and the last `outliers` matches
// paired with a wrong point of keyframe 1.
std::vector<Sim3Match> make_matches(const Sim3d& S_12, int count, double noise, int outliers, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> lateral(-1.5, 1.5);
  std::uniform_real_distribution<double> depth(2.0, 6.0);
  maskslam::test_support::GaussianNoise pixel_noise(noise);
  std::vector<Sim3Match> matches;
  while (int(matches.size()) < count) {
    const double z = depth(rng);
    const Eigen::Vector3d x2(lateral(rng) * z / 3.0, lateral(rng) * z / 4.0, z);
    const Eigen::Vector3d x1 = S_12 * x2;
    if (x1.z() <= 0.5) continue;
    Sim3Match m;
    m.x1 = x1;
    m.x2 = x2;
    m.pixel1 = pixel_of(x1) + Eigen::Vector2d(pixel_noise(rng), pixel_noise(rng));
    m.pixel2 = pixel_of(x2) + Eigen::Vector2d(pixel_noise(rng), pixel_noise(rng));
    matches.push_back(m);
  }
  for (int k = 0; k < outliers; ++k) {
    Sim3Match& m = matches[std::size_t(count - 1 - k)];
    const Sim3Match& other = matches[std::size_t(k * 7 % (count - outliers))];
    m.x1 = other.x1;
    m.pixel1 = other.pixel1;
  }
  return matches;
}

Sim3d loop_similarity() {
  Eigen::Matrix<double, 7, 1> xi;
  xi << 0.4, -0.2, 0.3, 0.05, 0.2, -0.03, std::log(1.3);
  return Sim3d::exp(xi);
}

double rotation_error(const Sim3d& a, const Sim3d& b) { return a.quaternion().angularDistance(b.quaternion()); }

// `truth` moved by about 0.017 in translation and 0.2 degrees in rotation, and by `log_scale` in scale.
Sim3d perturbed(const Sim3d& truth, double log_scale) {
  Eigen::Matrix<double, 7, 1> nudge;
  nudge << 0.01, 0.01, -0.01, 0.002, -0.002, 0.002, log_scale;
  return Sim3d::exp(nudge) * truth;
}

}  // namespace

TEST_CASE("estimate_sim3 recovers the similarity exactly from noise-free matches", "[sim3_solver]") {
  const Sim3d truth = loop_similarity();
  const std::vector<Sim3Match> matches = make_matches(truth, 60, 0.0, 0, 1);
  const maskslam::Sim3Estimate estimate = maskslam::estimate_sim3(matches, kCamera, 20);
  REQUIRE(estimate.success);
  CHECK(estimate.num_inliers == 60);
  CHECK(estimate.S_12.scale() == Approx(1.3).epsilon(1e-9));
  CHECK(rotation_error(estimate.S_12, truth) < 1e-9);
  CHECK((estimate.S_12.translation() - truth.translation()).norm() < 1e-8);
}

TEST_CASE("estimate_sim3 with noisy keypoints and a third of the matches wrong", "[sim3_solver]") {
  const Sim3d truth = loop_similarity();
  const std::vector<Sim3Match> matches = make_matches(truth, 90, 1.0, 30, 2);
  const maskslam::Sim3Estimate estimate = maskslam::estimate_sim3(matches, kCamera, 20);
  REQUIRE(estimate.success);
  // The 60 true matches and none of the wrong ones.
  int true_inliers = 0;
  for (int i = 0; i < 60; ++i) true_inliers += estimate.inliers[std::size_t(i)];
  int false_inliers = 0;
  for (int i = 60; i < 90; ++i) false_inliers += estimate.inliers[std::size_t(i)];
  CHECK(true_inliers >= 57);
  CHECK(false_inliers == 0);
  CHECK(estimate.S_12.scale() == Approx(1.3).epsilon(0.01));
  CHECK(rotation_error(estimate.S_12, truth) < 0.005);
  CHECK((estimate.S_12.translation() - truth.translation()).norm() < 0.02);
}

TEST_CASE("refine_sim3 reduces the error of a perturbed start by reprojection", "[sim3_solver]") {
  const Sim3d truth = loop_similarity();
  const std::vector<Sim3Match> matches = make_matches(truth, 80, 0.5, 0, 3);
  const Sim3d start = perturbed(truth, 0.005);
  const maskslam::Sim3Estimate refined = maskslam::refine_sim3(start, matches, kCamera, {});
  REQUIRE(refined.success);
  CHECK(refined.num_inliers == 80);
  // The start is off by 0.5 % in scale and 0.2 degrees; half a pixel of noise leaves about 0.2 % of scale.
  CHECK(std::abs(refined.S_12.scale() - 1.3) < 0.5 * std::abs(start.scale() - 1.3));
  CHECK(rotation_error(refined.S_12, truth) < 0.2 * rotation_error(start, truth));
  CHECK((refined.S_12.translation() - truth.translation()).norm() <
        0.5 * (start.translation() - truth.translation()).norm());
}

TEST_CASE("refine_sim3 with a fixed scale moves only rotation and translation", "[sim3_solver]") {
  const Sim3d truth = loop_similarity();
  const std::vector<Sim3Match> matches = make_matches(truth, 80, 0.0, 0, 3);
  const Sim3d start = perturbed(truth, 0.0);
  const maskslam::Sim3Estimate refined =
      maskslam::refine_sim3(start, matches, kCamera, {}, {}, maskslam::Sim3Scale::Fixed);
  REQUIRE(refined.success);
  CHECK(refined.S_12.scale() == start.scale());
  CHECK(refined.num_inliers == 80);
  // The start has the true scale, so rotation and translation recover the rest without noise.
  CHECK(rotation_error(refined.S_12, truth) < 1e-6);
  CHECK((refined.S_12.translation() - truth.translation()).norm() < 1e-6);
}

TEST_CASE("estimate_sim3 fails cleanly on too few or inconsistent matches", "[sim3_solver]") {
  const Sim3d truth = loop_similarity();
  std::vector<Sim3Match> matches = make_matches(truth, 2, 0.0, 0, 4);
  CHECK_FALSE(maskslam::estimate_sim3(matches, kCamera, 20).success);
  CHECK(maskslam::estimate_sim3(matches, kCamera, 20).inliers.size() == 2);
  // Every keyframe-1 point shuffled: no similarity explains 20 of them.
  matches = make_matches(truth, 60, 0.0, 0, 5);
  for (std::size_t i = 0; i < matches.size(); ++i) {
    const std::size_t j = (i * 17 + 5) % matches.size();
    std::swap(matches[i].x1, matches[j].x1);
    std::swap(matches[i].pixel1, matches[j].pixel1);
  }
  CHECK_FALSE(maskslam::estimate_sim3(matches, kCamera, 20).success);
  // Collinear points fix no rotation about their line.
  std::vector<Sim3Match> line;
  for (int i = 0; i < 10; ++i) {
    Sim3Match m;
    m.x2 = Eigen::Vector3d(0.1 * i, 0.0, 3.0);
    m.x1 = truth * m.x2;
    m.pixel1 = pixel_of(m.x1);
    m.pixel2 = pixel_of(m.x2);
    line.push_back(m);
  }
  CHECK_FALSE(maskslam::estimate_sim3(line, kCamera, 5).success);
}

// A loop candidate recorded on the masked driving circuit, where the second lap's keyframe saw the very
// image of the first lap's: the pixels fix the rotation and a zero translation but not the scale, which only
// the 3D alignment measures (0.974). Free, the refinement slid it to about 77; the estimate keeps the
// alignment's scale instead.
TEST_CASE("estimate_sim3 keeps the 3D alignment's scale when the refinement would slide it", "[sim3_solver]") {
  std::ifstream file(MASKSLAM_SOURCE_DIR "/tests/data/sim3/driving_loop_same_view.txt");
  REQUIRE(file);
  std::string line;
  maskslam::Sim3Intrinsics camera;
  std::vector<Sim3Match> matches;
  while (std::getline(file, line)) {
    std::istringstream in(line);
    if (line.rfind("# camera", 0) == 0) {
      std::string hash, word;
      in >> hash >> word >> camera.fx >> camera.fy >> camera.cx >> camera.cy;
      continue;
    }
    if (line.empty() || line[0] == '#') continue;
    Sim3Match m;
    in >> m.x1.x() >> m.x1.y() >> m.x1.z() >> m.x2.x() >> m.x2.y() >> m.x2.z() >> m.pixel1.x() >> m.pixel1.y() >>
        m.pixel2.x() >> m.pixel2.y() >> m.sigma1 >> m.sigma2;
    REQUIRE(in);
    matches.push_back(m);
  }
  REQUIRE(matches.size() == 128);
  maskslam::Sim3SolverOptions options;
  options.ransac.seed = 7;  // the loop closer's
  maskslam::Sim3SolverOptions unguarded = options;
  unguarded.max_refined_scale_change = 1e12;
  const maskslam::Sim3Estimate slid = maskslam::estimate_sim3(matches, camera, 20, unguarded);
  INFO("refined scale without the guard " << slid.S_12.scale());
  REQUIRE(slid.success);
  CHECK(slid.S_12.scale() > 10);
  const maskslam::Sim3Estimate kept = maskslam::estimate_sim3(matches, camera, 20, options);
  REQUIRE(kept.success);
  INFO("scale " << kept.S_12.scale() << ", translation " << kept.S_12.translation().transpose() << ", inliers "
                << kept.num_inliers);
  CHECK(kept.num_inliers >= 20);
  CHECK(kept.S_12.scale() == Approx(0.974).epsilon(0.03));
  // The same image: no rotation, and a translation small against the points' depths.
  CHECK(Eigen::AngleAxisd(kept.S_12.rotation()).angle() < 0.01);
  std::vector<double> depths;
  for (const Sim3Match& m : matches) depths.push_back(m.x1.z());
  std::nth_element(depths.begin(), depths.begin() + long(depths.size() / 2), depths.end());
  CHECK(kept.S_12.translation().norm() < 0.02 * depths[depths.size() / 2]);
}
