#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <random>
#include <sstream>

#include "maskslam/error.hpp"
#include "maskslam/io/trajectory_io.hpp"
#include "test_support.hpp"

using namespace maskslam;

namespace {

Trajectory random_trajectory(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> step(1e-3, 0.1);
  Trajectory trajectory;
  double t = 1305031102.175304;
  for (std::size_t i = 0; i < n; ++i) {
    t += step(rng);
    const Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
    trajectory.push_back({t, SE3d(q, Eigen::Vector3d(100 * normal(rng), normal(rng), 1e-7 * normal(rng)))});
  }
  return trajectory;
}

void require_same(const Trajectory& a, const Trajectory& b, double tolerance) {
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    REQUIRE(std::abs(a[i].timestamp - b[i].timestamp) <= tolerance);
    REQUIRE((a[i].T_world_camera.matrix() - b[i].T_world_camera.matrix()).cwiseAbs().maxCoeff() <= tolerance);
  }
}

int error_line(const std::string& text, const std::function<void(std::istream&)>& parse) {
  std::istringstream in(text);
  try {
    parse(in);
  } catch (const InputError& e) {
    CHECK(e.file() == "mem.txt");
    return e.line();
  }
  FAIL("no InputError for:\n" << text);
  return -1;
}

int tum_error_line(const std::string& text) {
  return error_line(text, [](std::istream& in) { read_tum_trajectory(in, "mem.txt"); });
}

int kitti_error_line(const std::string& text, const std::vector<double>& timestamps = {}) {
  return error_line(text, [&](std::istream& in) { read_kitti_trajectory(in, "mem.txt", timestamps); });
}

}  // namespace

TEST_CASE("TUM trajectory: hand-written file gives the stated poses", "[io][trajectory]") {
  const std::string text =
      "# ground truth trajectory\n"
      "# timestamp tx ty tz qx qy qz qw\n"
      "\n"
      "1305031102.175304 1.3405 0.6266 1.6575 0.6574 0.6126 -0.2949 -0.3248\r\n"
      "1305031102.2   0 0 0   0 0 0.7071067811865476 0.7071067811865476\n"
      "1305031102.3\t+1\t2e-1\t-3\t0\t0\t0\t1\n";
  std::istringstream in(text);
  const Trajectory trajectory = read_tum_trajectory(in, "mem.txt");
  REQUIRE(trajectory.size() == 3);
  CHECK(trajectory[0].timestamp == 1305031102.175304);
  CHECK(trajectory[0].T_world_camera.translation().x() == 1.3405);
  // The TUM quaternion has 4 decimals (norm 0.99999...), so it is normalised on reading.
  const Eigen::Quaterniond q0 = trajectory[0].T_world_camera.quaternion();
  CHECK(q0.norm() == Approx(1.0).margin(1e-15));
  const double n0 = std::sqrt(0.6574 * 0.6574 + 0.6126 * 0.6126 + 0.2949 * 0.2949 + 0.3248 * 0.3248);
  CHECK(q0.x() == Approx(0.6574 / n0).margin(1e-15));
  CHECK(q0.w() == Approx(-0.3248 / n0).margin(1e-15));
  // 90 degrees about z maps the x axis onto y.
  const Eigen::Vector3d y = trajectory[1].T_world_camera * Eigen::Vector3d(1, 0, 0);
  CHECK((y - Eigen::Vector3d(0, 1, 0)).norm() < 1e-15);
  CHECK(trajectory[2].T_world_camera.translation() == Eigen::Vector3d(1, 0.2, -3));
}

TEST_CASE("TUM trajectory: file round trip is exact", "[io][trajectory]") {
  const auto dir = test::scratch_dir("tum_round_trip");
  const Trajectory trajectory = random_trajectory(200, 7);
  write_tum_trajectory((dir / "traj.txt").string(), trajectory);
  require_same(read_tum_trajectory((dir / "traj.txt").string()), trajectory, 1e-9);
  // Shortest round-trip decimals: bit-exact, not only within 1e-9.
  const Trajectory again = read_tum_trajectory((dir / "traj.txt").string());
  CHECK(again[17].timestamp == trajectory[17].timestamp);
  CHECK(again[17].T_world_camera.translation() == trajectory[17].T_world_camera.translation());
}

TEST_CASE("KITTI trajectory: round trip with times.txt is exact", "[io][trajectory]") {
  const auto dir = test::scratch_dir("kitti_round_trip");
  const Trajectory trajectory = random_trajectory(150, 11);
  std::vector<double> times;
  for (const auto& pose : trajectory) times.push_back(pose.timestamp);
  write_kitti_trajectory((dir / "00.txt").string(), trajectory);
  write_timestamps((dir / "times.txt").string(), times);
  const auto read_times = read_timestamps((dir / "times.txt").string());
  CHECK(read_times == times);
  require_same(read_kitti_trajectory((dir / "00.txt").string(), read_times), trajectory, 1e-9);
}

TEST_CASE("KITTI trajectory: hand-written lines, frame-index timestamps", "[io][trajectory]") {
  // KITTI devkit style: scientific notation with 6 decimals, rotation of 90 degrees about the y axis.
  const std::string text =
      "1.000000e+00 0.000000e+00 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00 "
      "0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00\n"
      "0 0 1 5.5 0 1 0 -0.25 -1 0 0 12\n";
  std::istringstream in(text);
  const Trajectory trajectory = read_kitti_trajectory(in, "mem.txt");
  REQUIRE(trajectory.size() == 2);
  CHECK(trajectory[0].timestamp == 0.0);
  CHECK(trajectory[1].timestamp == 1.0);
  CHECK(trajectory[0].T_world_camera.angle() == 0.0);
  CHECK(trajectory[1].T_world_camera.translation() == Eigen::Vector3d(5.5, -0.25, 12));
  // Camera z (forward) maps to world x.
  const Eigen::Vector3d forward = trajectory[1].T_world_camera.rotation() * Eigen::Vector3d(0, 0, 1);
  CHECK((forward - Eigen::Vector3d(1, 0, 0)).norm() < 1e-15);
}

TEST_CASE("KITTI times.txt in the devkit's notation", "[io][trajectory]") {
  std::istringstream in("0.000000e+00\n1.036223e-01\r\n2.072448e-01\n");
  const auto times = read_timestamps(in, "times.txt");
  REQUIRE(times.size() == 3);
  CHECK(times[1] == 0.1036223);
  CHECK(times[2] == 0.2072448);
}

TEST_CASE("TUM trajectory: every malformed line is an InputError with its line", "[io][trajectory]") {
  const std::string good = "1 0 0 0 0 0 0 1\n";
  CHECK(tum_error_line(good + "2 0 0 0 0 0 1\n") == 2);                 // 7 columns
  CHECK(tum_error_line(good + "2 0 0 0 0 0 0 1 9\n") == 2);             // 9 columns
  CHECK(tum_error_line("# c\n" + good + "2 nan 0 0 0 0 0 1\n") == 3);   // NaN
  CHECK(tum_error_line(good + "2 0 inf 0 0 0 0 1\n") == 2);             // infinite
  CHECK(tum_error_line(good + "2 0 0 1e999 0 0 0 1\n") == 2);           // overflows a double
  CHECK(tum_error_line(good + "2 0 0 0x10 0 0 0 1\n") == 2);            // not decimal
  CHECK(tum_error_line(good + "2 0 0 1.5.5 0 0 0 1\n") == 2);           // trailing junk
  CHECK(tum_error_line(good + "1 0 0 0 0 0 0 1\n") == 2);               // repeated timestamp
  CHECK(tum_error_line(good + "0.5 0 0 0 0 0 0 1\n") == 2);             // going back
  CHECK(tum_error_line(good + "2 0 0 0 0 0 0 0\n") == 2);               // zero quaternion
  CHECK(tum_error_line(good + "2 0 0 0 0 0 0 2\n") == 2);               // norm 2
  CHECK(tum_error_line(good + "2 0 0 0 1e200 1e200 0 0\n") == 2);       // norm overflows
  std::istringstream in(good);
  CHECK(read_tum_trajectory(in, "x").size() == 1);
}

TEST_CASE("KITTI trajectory and timestamps: malformed input is an InputError", "[io][trajectory]") {
  const std::string identity = "1 0 0 0 0 1 0 0 0 0 1 0\n";
  CHECK(kitti_error_line(identity + "1 0 0 0 0 1 0 0 0 0 1\n") == 2);        // 11 numbers
  CHECK(kitti_error_line(identity + "1 0 0 0 0 1 0 0 0 0 1 0 1\n") == 2);    // 13 numbers
  CHECK(kitti_error_line(identity + "1 0 0 0 0 1 0 0 0 0 1 -nan\n") == 2);
  CHECK(kitti_error_line(identity + "2 0 0 0 0 1 0 0 0 0 1 0\n") == 2);      // scaled, not a rotation
  CHECK(kitti_error_line(identity + "-1 0 0 0 0 1 0 0 0 0 1 0\n") == 2);     // reflection
  CHECK(kitti_error_line(identity + "0 0 0 0 0 0 0 0 0 0 0 0\n") == 2);
  CHECK(kitti_error_line(identity + identity, {0.0}) == 0);                  // count mismatch: whole file
  CHECK(kitti_error_line(identity + identity, {1.0, 1.0}) == 0);             // non-increasing given times
  CHECK(error_line("0\n0.1\n0.1\n", [](std::istream& in) { read_timestamps(in, "mem.txt"); }) == 3);
  CHECK(error_line("0\n0.1 0.2\n", [](std::istream& in) { read_timestamps(in, "mem.txt"); }) == 2);
  CHECK(error_line("0\n\nabc\n", [](std::istream& in) { read_timestamps(in, "mem.txt"); }) == 3);
}

TEST_CASE("Trajectory files: missing file or unwritable path names the path", "[io][trajectory]") {
  const auto dir = test::scratch_dir("traj_missing");
  const std::string missing = (dir / "missing.txt").string();
  try {
    read_tum_trajectory(missing);
    FAIL("expected InputError");
  } catch (const InputError& e) {
    CHECK(e.file() == missing);
  }
  CHECK_THROWS_AS(read_kitti_trajectory(missing), InputError);
  CHECK_THROWS_AS(read_timestamps(dir.string()), InputError);  // a directory
  CHECK_THROWS_AS(write_tum_trajectory((dir / "no" / "such" / "dir.txt").string(), {}), InputError);
  CHECK_THROWS_AS(write_kitti_trajectory((dir / "no" / "x.txt").string(), {}), InputError);
}
