#pragma once

// The output folder of a SLAM program's run (not installed: the programs' own support). Nothing a run has
// computed is lost to a crash, a kill or a full disk: frames.csv and the live trajectory are streamed as the
// run goes, every other file is written under a temporary name and renamed into place once complete, and
// every write is checked (InputError naming the file).

#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "maskslam/geometry/sim3.hpp"
#include "maskslam/slam/map.hpp"
#include "maskslam/slam/track_result.hpp"
#include "maskslam/trajectory.hpp"

namespace maskslam::app {

struct FrameStats {
  double timestamp = 0.0;
  TrackResult result;
  /// The camera's move since the previous frame over this frame's median depth (motion_over_depth); empty
  /// unless both are tracked in the same corrected map.
  std::optional<double> motion_over_depth;
};

/// The camera's move between frames i - 1 and i against the depth of what it sees: a scale-free per-frame
/// motion that a diverging track inflates (or, locked onto a thing moving with it, deflates). Empty when a
/// loop correction may have landed between the two poses.
std::optional<double> motion_over_depth(const std::vector<FrameStats>& stats, std::size_t i);

class RunOutputs {
 public:
  /// Every file a run writes; an earlier run's are removed when a new one starts in the same folder, so
  /// that a run that dies early is not read together with another run's report.
  static const std::vector<std::string>& file_names();

  /// Creates `directory` if needed and checks that files can be written there, before the first frame.
  /// InputError when it names a file, cannot be created or is not writable.
  explicit RunOutputs(std::filesystem::path directory);
  RunOutputs(const RunOutputs&) = delete;
  RunOutputs& operator=(const RunOutputs&) = delete;

  const std::filesystem::path& directory() const { return directory_; }

  /// Appends the frame's row to frames.csv and, when it was tracked, its pose as tracked to trajectory.txt;
  /// both are flushed at every keyframe (and by flush()).
  void append(const FrameStats& stats);
  void flush();
  /// Ends frames.csv: checked, closed.
  void close_frame_log();

  /// Writes `name` with `write` into a temporary file beside it, checks it and renames it into place.
  void commit(const std::string& name, const std::function<void(std::ostream&)>& write);
  /// The same for writers that take a path (cv::imwrite, write_tum_trajectory); the temporary path keeps
  /// the name's extension.
  void commit_file(const std::string& name, const std::function<void(const std::string& path)>& write);

 private:
  /// Renames a checked temporary file to `name`.
  void install(const std::filesystem::path& temporary, const std::string& name);

  std::filesystem::path directory_;
  std::ofstream frame_log_;
  std::ofstream live_trajectory_;
};

/// The map's points as an ASCII PLY with their colours.
void write_ply(std::ostream& out, const Map& map);
/// Top view (x right, z up the picture) of the ground truth and of the estimate mapped into its frame.
void write_plot(const std::string& path, const Trajectory& ground_truth, const Trajectory& estimate,
                const std::optional<Sim3d>& T_gt_est);

}  // namespace maskslam::app
