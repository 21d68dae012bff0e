#include "maskslam/io/trajectory_io.hpp"

#include <cmath>

#include "maskslam/error.hpp"
#include "maskslam/io/text_records.hpp"

namespace maskslam {
namespace {

using detail::exact_decimal;
using detail::FieldSeparator;

void write_line(std::ostream& out, const double* values, std::size_t count) {
  for (std::size_t i = 0; i < count; ++i) {
    if (i > 0) out << ' ';
    out << exact_decimal(values[i]);
  }
  out << '\n';
}

template <class Write>
void write_file(const std::string& path, Write write) {
  auto out = detail::open_output(path);
  write(out);
  detail::finish_output(out, path);
}

}  // namespace

Trajectory read_tum_trajectory(std::istream& in, const std::string& source) {
  Trajectory trajectory;
  for (const auto& record : detail::read_records(in, source, FieldSeparator::kWhitespace)) {
    detail::require_field_count(record, 8, source, "TUM pose 'timestamp tx ty tz qx qy qz qw'");
    double v[8];
    static const char* const kNames[8] = {"timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
    for (int i = 0; i < 8; ++i) v[i] = detail::parse_double(record.fields[i], source, record.line, kNames[i]);
    if (!trajectory.empty()) detail::require_increasing(trajectory.back().timestamp, v[0], source, record.line);
    const Eigen::Quaterniond q = detail::checked_unit_quaternion(v[7], v[4], v[5], v[6], source, record.line);
    trajectory.push_back({v[0], SE3d(q, Eigen::Vector3d(v[1], v[2], v[3]))});
  }
  return trajectory;
}

Trajectory read_tum_trajectory(const std::string& path) {
  auto in = detail::open_input(path);
  return read_tum_trajectory(in, path);
}

void write_tum_pose(std::ostream& out, const StampedPose& pose) {
  const auto& t = pose.T_world_camera.translation();
  const auto& q = pose.T_world_camera.quaternion();
  const double v[8] = {pose.timestamp, t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
  write_line(out, v, 8);
}

void write_tum_trajectory(std::ostream& out, const Trajectory& trajectory) {
  out << "# timestamp tx ty tz qx qy qz qw\n";
  for (const auto& pose : trajectory) write_tum_pose(out, pose);
}

void write_tum_trajectory(const std::string& path, const Trajectory& trajectory) {
  write_file(path, [&](std::ostream& out) { write_tum_trajectory(out, trajectory); });
}

Trajectory read_kitti_trajectory(std::istream& in, const std::string& source, const std::vector<double>& timestamps) {
  const auto records = detail::read_records(in, source, FieldSeparator::kWhitespace);
  if (!timestamps.empty() && timestamps.size() != records.size()) {
    throw InputError(std::to_string(records.size()) + " poses but " + std::to_string(timestamps.size()) +
                         " timestamps",
                     source);
  }
  for (std::size_t i = 1; i < timestamps.size(); ++i) {
    if (!(timestamps[i] > timestamps[i - 1])) {
      throw InputError("timestamps given for the poses do not strictly increase at index " + std::to_string(i),
                       source);
    }
  }
  Trajectory trajectory;
  trajectory.reserve(records.size());
  for (const auto& record : records) {
    detail::require_field_count(record, 12, source, "KITTI pose (row-major 3x4 matrix)");
    Eigen::Matrix<double, 3, 4> m;
    for (int i = 0; i < 12; ++i) m(i / 4, i % 4) = detail::parse_double(record.fields[i], source, record.line, "pose entry");
    const Eigen::Matrix3d R = detail::checked_rotation(m.leftCols<3>(), source, record.line);
    const std::size_t index = trajectory.size();
    const double timestamp = timestamps.empty() ? static_cast<double>(index) : timestamps[index];
    trajectory.push_back({timestamp, SE3d(R, Eigen::Vector3d(m.col(3)))});
  }
  return trajectory;
}

Trajectory read_kitti_trajectory(const std::string& path, const std::vector<double>& timestamps) {
  auto in = detail::open_input(path);
  return read_kitti_trajectory(in, path, timestamps);
}

void write_kitti_trajectory(std::ostream& out, const Trajectory& trajectory) {
  for (const auto& pose : trajectory) {
    const Eigen::Matrix<double, 3, 4, Eigen::RowMajor> m = pose.T_world_camera.matrix3x4();
    write_line(out, m.data(), 12);
  }
}

void write_kitti_trajectory(const std::string& path, const Trajectory& trajectory) {
  write_file(path, [&](std::ostream& out) { write_kitti_trajectory(out, trajectory); });
}

std::vector<double> read_timestamps(std::istream& in, const std::string& source) {
  std::vector<double> timestamps;
  for (const auto& record : detail::read_records(in, source, FieldSeparator::kWhitespace)) {
    detail::require_field_count(record, 1, source, "timestamp line");
    const double t = detail::parse_double(record.fields[0], source, record.line, "timestamp");
    if (!timestamps.empty()) detail::require_increasing(timestamps.back(), t, source, record.line);
    timestamps.push_back(t);
  }
  return timestamps;
}

std::vector<double> read_timestamps(const std::string& path) {
  auto in = detail::open_input(path);
  return read_timestamps(in, path);
}

void write_timestamps(const std::string& path, const std::vector<double>& timestamps) {
  write_file(path, [&](std::ostream& out) {
    for (double t : timestamps) out << exact_decimal(t) << '\n';
  });
}

}  // namespace maskslam
