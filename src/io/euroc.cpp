#include "maskslam/io/euroc.hpp"

#include <cmath>
#include <filesystem>
#include <optional>

#include "maskslam/error.hpp"
#include "maskslam/io/text_records.hpp"
#include "maskslam/io/yaml_text.hpp"

namespace maskslam {
namespace {

namespace fs = std::filesystem;

constexpr double kSecondsPerNanosecond = 1e-9;

// A double holds 1.4e18 ns only to 256 ns, so increase is checked on the seconds that are returned.
double parse_seconds(const detail::TextRecord& record, const std::optional<double>& previous, const std::string& source) {
  const std::int64_t ns = detail::parse_int64(record.fields[0], source, record.line, "timestamp [ns]");
  const double seconds = static_cast<double>(ns) * kSecondsPerNanosecond;
  if (previous) detail::require_increasing(*previous, seconds, source, record.line);
  return seconds;
}

}  // namespace

std::vector<TimedFile> read_euroc_image_list(std::istream& in, const std::string& source) {
  std::vector<TimedFile> files;
  for (const auto& record : detail::read_records(in, source, detail::FieldSeparator::kComma)) {
    detail::require_field_count(record, 2, source, "camera entry 'timestamp [ns],filename'");
    const double t = parse_seconds(record, files.empty() ? std::nullopt : std::optional(files.back().timestamp), source);
    if (record.fields[1].empty()) throw InputError("empty file name", source, record.line);
    files.push_back({t, record.fields[1], record.line});
  }
  return files;
}

Trajectory read_euroc_groundtruth(std::istream& in, const std::string& source) {
  Trajectory trajectory;
  static const char* const kNames[7] = {"p_RS_R_x", "p_RS_R_y", "p_RS_R_z", "q_RS_w", "q_RS_x", "q_RS_y", "q_RS_z"};
  for (const auto& record : detail::read_records(in, source, detail::FieldSeparator::kComma)) {
    detail::require_field_count(record, 8, source, "ground-truth entry 'timestamp, p xyz, q wxyz, ...'", true);
    const double t = parse_seconds(record, trajectory.empty() ? std::nullopt : std::optional(trajectory.back().timestamp), source);
    double v[7];
    for (int i = 0; i < 7; ++i) v[i] = detail::parse_double(record.fields[i + 1], source, record.line, kNames[i]);
    const Eigen::Quaterniond q = detail::checked_unit_quaternion(v[3], v[4], v[5], v[6], source, record.line);
    trajectory.push_back({t, SE3d(q, Eigen::Vector3d(v[0], v[1], v[2]))});
  }
  return trajectory;
}

namespace {

SE3d parse_extrinsic(const std::string& yaml, const std::string& source) {
  const cv::FileStorage storage = detail::open_yaml(yaml, source);
  const cv::FileNode data = storage["T_BS"]["data"];
  if (!data.isSeq() || data.size() != 16) throw InputError("T_BS.data must be a list of 16 numbers", source);
  Eigen::Matrix4d T;
  int i = 0;
  for (auto it = data.begin(); it != data.end(); ++it, ++i) {
    const auto value = detail::yaml_number(*it);
    if (!value) throw InputError("T_BS.data entry " + std::to_string(i) + " is not a number", source);
    T(i / 4, i % 4) = *value;
  }
  if (!T.allFinite()) throw InputError("T_BS.data has a non-finite entry", source);
  if (T.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) throw InputError("T_BS is not a rigid transform: last row", source);
  return SE3d(detail::checked_rotation(T.topLeftCorner<3, 3>(), source, 0), Eigen::Vector3d(T.topRightCorner<3, 1>()));
}

}  // namespace

SE3d read_euroc_extrinsic(const std::string& yaml, const std::string& source) {
  return detail::translate_cv_errors(source, [&] { return parse_extrinsic(yaml, source); });
}

namespace {

std::vector<FrameRecord> euroc_records(const std::string& directory, const EurocOptions& options) {
  detail::require_directory(directory);
  detail::require_max_difference(options.max_difference, "EurocSequence");
  std::error_code ignored;
  const fs::path mav0 = fs::is_directory(fs::path(directory) / "mav0", ignored) ? fs::path(directory) / "mav0" : fs::path(directory);
  const fs::path camera = mav0 / options.camera;
  const std::string list_path = (camera / "data.csv").string();
  auto list_in = detail::open_input(list_path);
  const std::vector<TimedFile> images = read_euroc_image_list(list_in, list_path);
  std::vector<FrameRecord> records(images.size());
  for (std::size_t i = 0; i < images.size(); ++i) {
    records[i].timestamp = images[i].timestamp;
    records[i].image_path = detail::resolve((camera / "data").string(), images[i].path);
  }
  const std::string truth_path = (mav0 / "state_groundtruth_estimate0" / "data.csv").string();
  if (fs::exists(truth_path, ignored)) {
    const std::string sensor_path = (camera / "sensor.yaml").string();
    const SE3d T_body_camera = read_euroc_extrinsic(detail::read_text_file(sensor_path), sensor_path);
    auto truth_in = detail::open_input(truth_path);
    detail::attach_nearest_poses(records, read_euroc_groundtruth(truth_in, truth_path), options.max_difference, T_body_camera);
  }
  return records;
}

}  // namespace

EurocSequence::EurocSequence(const std::string& directory, const EurocOptions& options)
    : FileSequence(euroc_records(directory, options)) {}

}  // namespace maskslam
