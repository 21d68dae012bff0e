#include "run_outputs.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iomanip>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <system_error>

#include "maskslam/error.hpp"
#include "maskslam/io/text_records.hpp"
#include "maskslam/io/trajectory_io.hpp"

namespace maskslam::app {
namespace fs = std::filesystem;

namespace {

constexpr const char* kFrameLogHeader =
    "timestamp,state,tracked_points,keypoints_extracted,keypoints_rejected,new_keyframe,keyframe_deferred,"
    "segmentation_ms,extraction_ms,tracking_ms,mapping_ms,total_ms,local_keyframes,local_points_in_view,"
    "corners_detected,corners_masked,median_depth,motion_over_depth,mask_age_frames,mask_age_s,mask_source,mapper_wait_ms,reason\n";

std::ofstream open_stream(const fs::path& path) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError("cannot open for writing", path.string());
  return out;
}

void check_stream(std::ostream& out, const fs::path& path) {
  out.flush();
  if (!out) throw InputError("write failed (disk full?)", path.string());
}

// A temporary name beside `name` that keeps its extension, for writers that choose the format by it.
fs::path temporary_path(const fs::path& directory, const std::string& name) {
  const fs::path final_name(name);
  return directory / (final_name.stem().string() + ".partial" + final_name.extension().string());
}

}  // namespace

std::optional<double> motion_over_depth(const std::vector<FrameStats>& stats, std::size_t i) {
  if (i == 0 || i >= stats.size()) return std::nullopt;
  const TrackResult& previous = stats[i - 1].result;
  const TrackResult& current = stats[i].result;
  if (!previous.T_world_camera || !current.T_world_camera || !(current.median_depth > 0)) return std::nullopt;
  // A loop correction counted at frame i - 1 or i may have landed between the two poses (its thread runs
  // beside tracking; inline it runs after the frame).
  if (current.map_corrections != previous.map_corrections) return std::nullopt;
  if (i >= 2 && previous.map_corrections != stats[i - 2].result.map_corrections) return std::nullopt;
  const double step = (current.T_world_camera->translation() - previous.T_world_camera->translation()).norm();
  return step / current.median_depth;
}

const std::vector<std::string>& RunOutputs::file_names() {
  static const std::vector<std::string> names{"trajectory.txt", "keyframes.txt", "map.ply",
                                              "report.json",    "frames.csv",    "trajectory.png"};
  return names;
}

RunOutputs::RunOutputs(fs::path directory) : directory_(std::move(directory)) {
  std::error_code error;
  if (fs::exists(directory_, error) && !fs::is_directory(directory_, error)) {
    throw InputError("the output directory names a file", directory_.string());
  }
  fs::create_directories(directory_, error);
  if (error) throw InputError("cannot create the output directory: " + error.message(), directory_.string());
  if (::access(directory_.c_str(), W_OK | X_OK) != 0) {
    throw InputError("the output directory is not writable", directory_.string());
  }
  for (const std::string& name : file_names()) {
    fs::remove(directory_ / name, error);
    fs::remove(temporary_path(directory_, name), error);
  }
  // The per-map trajectories of a run that set maps aside (trajectory_map0.txt, keyframes_map1.txt, ...).
  const auto per_map = [](const std::string& name) {
    for (const std::string prefix : {"trajectory_map", "keyframes_map"}) {
      if (!name.starts_with(prefix) || !name.ends_with(".txt")) continue;
      const std::string number = name.substr(prefix.size(), name.size() - prefix.size() - 4);
      if (!number.empty() && std::all_of(number.begin(), number.end(), [](char c) { return c >= '0' && c <= '9'; })) {
        return true;
      }
    }
    return false;
  };
  for (const fs::directory_entry& entry : fs::directory_iterator(directory_, error)) {
    if (entry.is_regular_file(error) && per_map(entry.path().filename().string())) fs::remove(entry.path(), error);
  }
  frame_log_ = open_stream(directory_ / "frames.csv");
  frame_log_ << kFrameLogHeader << std::setprecision(9);
  live_trajectory_ = open_stream(directory_ / "trajectory.txt");
  live_trajectory_ << "# timestamp tx ty tz qx qy qz qw (as tracked; replaced by the final poses at the end of the run)\n";
  flush();
}

// One row per input frame, so that a user can see where and why tracking failed. Timestamps are written
// exactly, as trajectory.txt's (EuRoC's times in seconds have 16 digits), the other figures to 9 digits.
void RunOutputs::append(const FrameStats& s) {
  const TrackResult& r = s.result;
  std::string reason = r.reason;
  std::replace(reason.begin(), reason.end(), '"', '\'');
  frame_log_ << detail::exact_decimal(s.timestamp) << ',' << to_string(r.state) << ',' << r.tracked_points << ','
             << r.keypoints_extracted << ',' << r.keypoints_rejected << ',' << int(r.new_keyframe) << ','
             << int(r.keyframe_deferred) << ',' << r.segmentation_ms << ',' << r.extraction_ms << ','
             << r.tracking_ms << ',' << r.mapping_ms << ',' << r.total_ms << ',' << r.local_keyframes << ','
             << r.local_points_in_view << ',' << r.corners_detected << ',' << r.corners_masked << ','
             << r.median_depth << ',';
  if (s.motion_over_depth) frame_log_ << *s.motion_over_depth;
  frame_log_ << ',' << r.mask_age_frames << ',' << r.mask_age_s << ',' << to_string(r.mask_source) << ','
             << r.mapper_wait_ms << ",\"" << reason << "\"\n";
  if (r.state == TrackingState::Ok && r.T_world_camera) write_tum_pose(live_trajectory_, {s.timestamp, *r.T_world_camera});
  if (r.new_keyframe) flush();
}

void RunOutputs::flush() {
  check_stream(frame_log_, directory_ / "frames.csv");
  if (live_trajectory_.is_open()) check_stream(live_trajectory_, directory_ / "trajectory.txt");
}

void RunOutputs::close_frame_log() {
  flush();
  frame_log_.close();
  if (!frame_log_) throw InputError("write failed (disk full?)", (directory_ / "frames.csv").string());
}

void RunOutputs::commit(const std::string& name, const std::function<void(std::ostream&)>& write) {
  const fs::path temporary = temporary_path(directory_, name);
  {
    std::ofstream out = open_stream(temporary);
    write(out);
    check_stream(out, temporary);
    out.close();
    if (!out) throw InputError("write failed (disk full?)", temporary.string());
  }
  install(temporary, name);
}

void RunOutputs::commit_file(const std::string& name, const std::function<void(const std::string& path)>& write) {
  const fs::path temporary = temporary_path(directory_, name);
  write(temporary.string());
  install(temporary, name);
}

void RunOutputs::install(const fs::path& temporary, const std::string& name) {
  // The final trajectory takes the place of the one streamed as tracked.
  if (name == "trajectory.txt") live_trajectory_.close();
  std::error_code error;
  fs::rename(temporary, directory_ / name, error);
  if (error) {
    throw InputError("cannot rename " + temporary.string() + " into place: " + error.message(), (directory_ / name).string());
  }
}

void write_ply(std::ostream& out, const Map& map) {
  out << "ply\nformat ascii 1.0\nelement vertex " << map.point_count()
      << "\nproperty float x\nproperty float y\nproperty float z\n"
         "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  out << std::setprecision(9);
  for (const auto& [id, point] : map.points()) {
    const Eigen::Vector3d& p = point.position_world;
    out << p.x() << ' ' << p.y() << ' ' << p.z() << ' ' << int(point.colour_bgr[2]) << ' ' << int(point.colour_bgr[1])
        << ' ' << int(point.colour_bgr[0]) << '\n';
  }
}

void write_plot(const std::string& path, const Trajectory& ground_truth, const Trajectory& estimate,
                const std::optional<Sim3d>& T_gt_est) {
  std::vector<Eigen::Vector2d> gt, est;
  for (const StampedPose& p : ground_truth) gt.emplace_back(p.T_world_camera.translation().x(), p.T_world_camera.translation().z());
  for (const StampedPose& p : estimate) {
    Eigen::Vector3d c = p.T_world_camera.translation();
    if (T_gt_est) c = *T_gt_est * c;
    est.emplace_back(c.x(), c.z());
  }
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const auto* points : {&gt, &est}) {
    for (const Eigen::Vector2d& p : *points) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  constexpr int kSize = 800;
  constexpr int kMargin = 40;
  cv::Mat image(kSize, kSize, CV_8UC3, cv::Scalar(255, 255, 255));
  const double extent = std::max({hi.x() - lo.x(), hi.y() - lo.y(), 1e-9});
  const auto to_pixel = [&](const Eigen::Vector2d& p) {
    const double s = (kSize - 2 * kMargin) / extent;
    return cv::Point(int(kMargin + (p.x() - lo.x()) * s), int(kSize - kMargin - (p.y() - lo.y()) * s));
  };
  const auto draw = [&](const std::vector<Eigen::Vector2d>& points, const cv::Scalar& colour) {
    std::vector<cv::Point> pixels;
    for (const Eigen::Vector2d& p : points) pixels.push_back(to_pixel(p));
    if (pixels.size() >= 2) cv::polylines(image, pixels, false, colour, 2, cv::LINE_AA);
  };
  draw(gt, cv::Scalar(60, 160, 60));
  draw(est, cv::Scalar(40, 40, 220));
  cv::putText(image, "ground truth", {kMargin, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(60, 160, 60), 2);
  cv::putText(image, T_gt_est ? "estimate (Sim3-aligned)" : "estimate", {kMargin + 170, 25}, cv::FONT_HERSHEY_SIMPLEX,
              0.6, cv::Scalar(40, 40, 220), 2);
  if (!cv::imwrite(path, image)) throw InputError("cannot write", path);
}

}  // namespace maskslam::app
