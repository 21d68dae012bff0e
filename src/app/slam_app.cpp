#include "maskslam/app/slam_app.hpp"

#include <unistd.h>

#include <csignal>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <numeric>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <span>
#include <sstream>
#include <string_view>
#include <thread>
#include <vector>

#include "maskslam/app/policy_registry.hpp"
#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/backend/no_backend.hpp"
#include "maskslam/error.hpp"
#include "maskslam/eval/ate.hpp"
#include "maskslam/eval/depth_scale.hpp"
#include "maskslam/eval/motion_jumps.hpp"
#include "maskslam/eval/rpe.hpp"
#include "maskslam/io/command_line.hpp"
#include "maskslam/io/dataset.hpp"
#include "maskslam/io/prefetched_sequence.hpp"
#include "maskslam/io/settings_yaml.hpp"
#include "maskslam/io/trajectory_io.hpp"
#include "maskslam/presets.hpp"
#include "maskslam/reject/mask_rejector.hpp"
#include "maskslam/segment/delayed_segmenter.hpp"
#include "maskslam/segment/with_fallback.hpp"
#include "run_outputs.hpp"

namespace maskslam {
namespace {

struct Arguments {
  std::string preset;
  std::string dataset;
  std::string settings;
  std::string segmenter;
  std::string model;
  std::string rejector;
  std::string backend;
  std::string out;
  std::string vocabulary;
  std::string load_map;
  std::string save_map;
  bool localize = false;
  bool deterministic = false;
  bool loop_closing = true;
  bool quiet = false;
  bool strict = false;
  bool realtime = false;
  bool prefetch = true;
  long max_frames = -1;
  int segment_every = 1;
  std::string mask_carry = "flow";
  bool asynchronous_segmentation = false;
  long segmenter_delay_ms = 0;
  cv::Size segmentation_size{};
  std::string fallback_segmenter;
  std::optional<double> max_mask_age_s;
  int mask_dilation = MaskRejector::Options{}.dilation_radius;
};

// A run that tracks fewer than this share of its frames failed (exit code kExitRunFailed), and an ATE
// over fewer than this share of the frames with ground truth is flagged as too partial to judge the run.
constexpr double kMinTrackedPercent = 10.0;
constexpr double kMinAteCoveragePercent = 90.0;
constexpr int kExitRunFailed = 3;

std::vector<std::string_view> preset_names() {
  std::vector<std::string_view> names;
  for (const PresetChoice& preset : preset_choices()) names.push_back(preset.name);
  return names;
}

void print_usage(const std::string& program, std::ostream& out) {
  out << "usage: " << program
      << " --dataset tum:DIR|kitti:DIR|euroc:DIR|folder:DIR|video:FILE [--settings camera.yaml]\n"
         "       [--preset " << joined(preset_names(), "|") << "]\n"
         "       [--segmenter " << joined(segmenter_names(), "|") << "] [--model FILE] [--segmentation-size WxH]\n"
         "       [--rejector " << joined(rejector_names(), "|") << "] [--mask-dilation PIXELS]\n"
         "       [--backend " << joined(backend_names(), "|") << "] [--vocabulary FILE] [--no-loop-closing] [--deterministic]\n"
         "       [--segmentation sync|async] [--segmenter-delay MS] [--segment-every K [--mask-carry flow|hold]]\n"
         "       [--max-mask-age S] [--fallback-segmenter NAME]\n"
         "       [--load-map FILE [--localize]] [--save-map FILE] [--max-frames N] [--strict] [--realtime] [--no-prefetch]\n"
         "       [--quiet] --out OUTDIR\n"
         "--preset picks a domain's segmenter, rejector, backend and settings (default " << program << "'s own);\n"
         "--segmenter, --rejector and --backend then override its choices.\n"
         "An unreadable frame is skipped with a warning; --strict makes it an error.\n"
         "--realtime hands each frame over when its timestamp comes due, as a live camera would (frames read as\n"
         "fast as the system takes them otherwise); report.json's timing counts the frames it fell behind on.\n"
         "Frames are read ahead on a thread of their own; --no-prefetch reads each when it is tracked (per-frame\n"
         "times without the reader beside them).\n"
         "--segment-every K runs the segmenter on every K-th frame and carries its mask to the frames between;\n"
         "--segmentation async runs it on its own thread, each frame taking the newest mask carried to it.\n"
         "--segmenter-delay MS makes the segmenter take MS milliseconds a frame (to try a slow network's cost).\n"
         "--segmentation-size WxH runs a network at that input size instead of its manifest's.\n"
         "A frame whose carried mask is older than --max-mask-age S (default 0.5, 0 no bound) takes the mask of\n"
         "--fallback-segmenter (a weight-free one), or without it the carried mask grown further.\n"
         "--load-map starts from a map saved by --save-map and maps on from it; with --localize it only tracks\n"
         "against that map (no keyframes added, the file unchanged). --save-map writes the final map.\n"
         "exit code: 0 done, 1 bad input (dataset, settings, model, output directory) or an error during the run\n"
         "           (the outputs then hold what was tracked before it), 2 bad arguments, 3 fewer than "
      << kMinTrackedPercent << " % of the frames tracked\n"
         "           (the run failed; its outputs are written all the same), 128 + N stopped by signal N\n"
         "           (SIGINT, SIGTERM: tracking stops, the outputs are written; a second signal ends it at once)\n";
}

long count(const std::string& option, const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const long n = std::strtol(text.c_str(), &end, 10);
  if (end == text.c_str() || *end != '\0' || n < 0 || errno == ERANGE || n > std::numeric_limits<int>::max()) {
    throw UsageError(option + " takes a count, got " + text);
  }
  return n;
}

Arguments parse(const SlamAppDefaults& defaults, int argc, char** argv) {
  Arguments a;
  a.preset = defaults.preset;
  std::optional<std::string> segmenter, rejector, backend;
  const auto value = [&](int& i) -> std::string {
    if (i + 1 >= argc) throw UsageError(std::string(argv[i]) + " needs a value");
    return argv[++i];
  };
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--dataset") a.dataset = value(i);
    else if (arg == "--settings") a.settings = value(i);
    else if (arg == "--preset") a.preset = value(i);
    else if (arg == "--segmenter") segmenter = value(i);
    else if (arg == "--model") a.model = value(i);
    else if (arg == "--rejector") rejector = value(i);
    else if (arg == "--backend") backend = value(i);
    else if (arg == "--out") a.out = value(i);
    else if (arg == "--vocabulary") a.vocabulary = value(i);
    else if (arg == "--load-map") a.load_map = value(i);
    else if (arg == "--save-map") a.save_map = value(i);
    else if (arg == "--localize") a.localize = true;
    else if (arg == "--deterministic") a.deterministic = true;
    else if (arg == "--no-loop-closing") a.loop_closing = false;
    else if (arg == "--quiet") a.quiet = true;
    else if (arg == "--strict") a.strict = true;
    else if (arg == "--realtime") a.realtime = true;
    else if (arg == "--no-prefetch") a.prefetch = false;
    else if (arg == "--max-frames") a.max_frames = count(arg, value(i));
    else if (arg == "--segment-every") a.segment_every = static_cast<int>(count(arg, value(i)));
    else if (arg == "--mask-carry") a.mask_carry = value(i);
    else if (arg == "--segmentation") {
      const std::string mode = value(i);
      if (mode != "sync" && mode != "async") throw UsageError("--segmentation is sync or async, got " + mode);
      a.asynchronous_segmentation = mode == "async";
    } else if (arg == "--segmenter-delay") a.segmenter_delay_ms = count(arg, value(i));
    else if (arg == "--segmentation-size") a.segmentation_size = parse_size(arg, value(i), 16, 4096);
    else if (arg == "--fallback-segmenter") a.fallback_segmenter = value(i);
    else if (arg == "--max-mask-age") {
      a.max_mask_age_s = parse_number(arg, value(i));
      if (!(*a.max_mask_age_s >= 0) || !std::isfinite(*a.max_mask_age_s)) {
        throw UsageError("--max-mask-age takes seconds, finite and >= 0, got " + std::string(argv[i]));
      }
    }
    else if (arg == "--mask-dilation") a.mask_dilation = static_cast<int>(count(arg, value(i)));
    else {
      throw UsageError("unknown argument " + arg);
    }
  }
  if (a.dataset.empty()) throw UsageError("--dataset is required");
  if (a.out.empty()) throw UsageError("--out is required");
  if (a.localize && a.load_map.empty()) throw UsageError("--localize needs --load-map FILE");
  if (a.mask_carry != "flow" && a.mask_carry != "hold") throw UsageError("--mask-carry is flow or hold, got " + a.mask_carry);
  const auto known = [](std::span<const std::string_view> names, std::string_view what) {
    return [names, what](const std::string& v) {
      if (std::find(names.begin(), names.end(), v) == names.end()) {
        throw UsageError("unknown " + std::string(what) + " " + v + " (expected " + joined(names, ", ") + ")");
      }
      return v;
    };
  };
  const std::vector<std::string_view> presets = preset_names();
  known(presets, "preset")(a.preset);
  const PresetChoice& preset = find_preset(a.preset);
  a.segmenter = known(segmenter_names(), "segmenter")(segmenter.value_or(std::string(preset.segmenter)));
  a.rejector = known(rejector_names(), "rejector")(rejector.value_or(std::string(preset.rejector)));
  a.backend = known(backend_names(), "backend")(backend.value_or(std::string(preset.backend)));
  if (!a.model.empty() && !is_network_segmenter(a.segmenter)) {
    throw UsageError("--model needs --segmenter ternausnet, icnet or fcn8s");
  }
  if (a.segmentation_size != cv::Size() && !is_network_segmenter(a.segmenter)) {
    throw UsageError("--segmentation-size needs --segmenter ternausnet, icnet or fcn8s");
  }
  if (!a.fallback_segmenter.empty()) {
    known(segmenter_names(), "segmenter")(a.fallback_segmenter);
    // --model names the primary's weights; a fallback is the cheap rule for when that one falls behind.
    if (is_network_segmenter(a.fallback_segmenter)) {
      throw UsageError("--fallback-segmenter takes a weight-free segmenter, got " + a.fallback_segmenter);
    }
  }
  return a;
}

// Where settings come from when --settings is absent: a TUM-layout folder carries camera.yaml.
std::string settings_path(const Arguments& a) {
  if (!a.settings.empty()) return a.settings;
  const auto colon = a.dataset.find(':');
  if (colon != std::string::npos && a.dataset.substr(0, colon) == "tum") {
    const std::filesystem::path folder(a.dataset.substr(colon + 1));
    if (!std::filesystem::is_directory(folder)) throw InputError("no such dataset folder", folder.string());
    const std::filesystem::path candidate = folder / "camera.yaml";
    if (std::filesystem::exists(candidate)) return candidate.string();
  }
  throw UsageError("--settings is required for " + a.dataset);
}

std::string percent_text(double percent) {
  std::ostringstream text;
  text << std::fixed << std::setprecision(1) << percent << " %";
  return text.str();
}

double median_of(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(values.size() / 2), values.end());
  return values[values.size() / 2];
}

void progress(std::size_t done, std::optional<std::size_t> total, const TrackResult& r) {
  std::fprintf(stderr, "\r%zu", done);
  if (total) std::fprintf(stderr, "/%zu", *total);
  std::fprintf(stderr, " frames  %-12s %4d points  %6.1f ms", to_string(r.state), r.tracked_points, r.total_ms);
  std::fflush(stderr);
}

// Set by SIGINT or SIGTERM: the run stops after the frame at hand, writes what it has, finishes (global BA)
// and writes again. The handler resets itself (SA_RESETHAND), so a second signal ends the process at once
// with the outputs of the first already in place.
volatile std::sig_atomic_t g_stop_signal = 0;

extern "C" void on_stop_signal(int signal) { g_stop_signal = signal; }

void install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

// An input frame the dataset could not give (unreadable or truncated image, a size unlike the first's).
struct SkippedFrame {
  std::size_t index = 0;
  std::string error;
};

// What a run did, kept apart from the System so that the outputs can be written at any point.
struct RunRecord {
  std::vector<app::FrameStats> stats;
  Trajectory ground_truth;
  std::vector<SkippedFrame> skipped;
  std::size_t frames_read = 0;
  /// What ended the run early: an error (exit code 1) or a signal (128 + signal).
  std::optional<std::string> error;
  int signal = 0;
  bool finished = false;
  /// The keyframes and points of the map --load-map read, before the run.
  std::size_t loaded_keyframes = 0;
  std::size_t loaded_points = 0;
  bool map_saved = false;
  /// Wall clock: the program's start, the first frame handed to the System, the loop's end and how long
  /// finish() (the global bundle adjustment) took; report.json's timing.
  std::chrono::steady_clock::time_point program_start;
  std::chrono::steady_clock::time_point frames_start;
  std::chrono::steady_clock::time_point frames_end;
  std::optional<double> finish_s;
  /// With --realtime, each frame's lag: how long after its timestamp came due it was handed over.
  std::vector<double> lag_s;
};

double seconds_between(std::chrono::steady_clock::time_point from, std::chrono::steady_clock::time_point to) {
  return std::chrono::duration<double>(to - from).count();
}

// --realtime: waits until the frame's timestamp, counted from the first frame's, comes due (in slices, so
// that a stop signal during a long gap is seen) and records how late it is handed over.
void wait_until_due(RunRecord& record, double since_first_s) {
  const auto due = record.frames_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                             std::chrono::duration<double>(since_first_s));
  while (!g_stop_signal && std::chrono::steady_clock::now() < due) {
    std::this_thread::sleep_until(std::min(due, std::chrono::steady_clock::now() + std::chrono::milliseconds(100)));
  }
  if (!g_stop_signal) record.lag_s.push_back(std::max(0.0, seconds_between(due, std::chrono::steady_clock::now())));
}

// The next frame the dataset can give. Without --strict an unreadable frame is skipped with a warning (the
// Sequence contract moves past it); --strict makes it the run's error.
std::optional<SequenceFrame> next_frame(AnySequence& sequence, const Arguments& a, const std::string& program,
                                        RunRecord& record) {
  // A reader that failed this often in a row is broken rather than meeting a few bad files.
  constexpr int kMaxFailuresInARow = 1000;
  for (int failures = 0;; ++failures) {
    try {
      std::optional<SequenceFrame> frame = sequence.next();
      if (frame) ++record.frames_read;
      return frame;
    } catch (const InputError& e) {
      if (a.strict || failures >= kMaxFailuresInARow) throw;
      record.skipped.push_back({record.frames_read++, e.what()});
      std::cerr << program << ": warning: frame " << record.skipped.back().index << " skipped: " << e.what() << "\n";
    }
  }
}

// Every map of the run, the set-aside ones first and the current one last; the main one is the one that
// tracked the most frames (the latest of equals): trajectory.txt is its trajectory.
struct RunMaps {
  std::vector<SetAsideMap> maps;
  std::size_t main = 0;
};

template <class B>
RunMaps collect_maps(const RuntimeSlam<B>& slam) {
  RunMaps run{slam.set_aside_maps(), 0};
  SetAsideMap current;
  current.trajectory = slam.trajectory();
  current.keyframe_trajectory = slam.keyframe_trajectory();
  {
    std::lock_guard lock(slam.map().mutex());
    current.keyframes = slam.map().keyframe_count();
    current.points = slam.map().point_count();
  }
  run.maps.push_back(std::move(current));
  for (std::size_t k = 0; k < run.maps.size(); ++k) {
    if (run.maps[k].trajectory.size() >= run.maps[run.main].trajectory.size()) run.main = k;
  }
  return run;
}

// trajectory.txt and keyframes.txt of the main map, and each map's own files when there are several.
void commit_trajectories(app::RunOutputs& outputs, const RunMaps& run) {
  const SetAsideMap& main = run.maps[run.main];
  outputs.commit_file("trajectory.txt", [&](const std::string& path) { write_tum_trajectory(path, main.trajectory); });
  outputs.commit_file("keyframes.txt",
                      [&](const std::string& path) { write_tum_trajectory(path, main.keyframe_trajectory); });
  for (std::size_t k = 0; run.maps.size() > 1 && k < run.maps.size(); ++k) {
    const std::string id = std::to_string(k);
    outputs.commit_file("trajectory_map" + id + ".txt",
                        [&](const std::string& path) { write_tum_trajectory(path, run.maps[k].trajectory); });
    outputs.commit_file("keyframes_map" + id + ".txt",
                        [&](const std::string& path) { write_tum_trajectory(path, run.maps[k].keyframe_trajectory); });
  }
}

struct TrackingSummary {
  std::size_t tracked = 0;
  std::size_t deferred = 0;
  std::vector<double> tracking_ms;
  double mean_ms = 0.0;
  double tracked_percent = 0.0;
  bool run_failed = false;
  /// Frames per MaskSource, in the enum's order.
  std::array<std::size_t, 4> mask_sources{};
};

TrackingSummary summarise_tracking(const std::vector<app::FrameStats>& stats) {
  TrackingSummary summary;
  for (const app::FrameStats& s : stats) {
    summary.tracked += s.result.state == TrackingState::Ok;
    summary.deferred += s.result.keyframe_deferred;
    summary.tracking_ms.push_back(s.result.tracking_ms);
    ++summary.mask_sources[std::size_t(s.result.mask_source)];
  }
  for (double ms : summary.tracking_ms) summary.mean_ms += ms;
  if (!summary.tracking_ms.empty()) summary.mean_ms /= double(summary.tracking_ms.size());
  summary.tracked_percent = stats.empty() ? 0.0 : 100.0 * double(summary.tracked) / double(stats.size());
  summary.run_failed = summary.tracked_percent < kMinTrackedPercent;
  return summary;
}

struct TrajectoryError {
  std::optional<AteResult> ate;
  std::optional<RpeResult> rpe;
  /// Share of the frames with ground truth that the ATE covers, and the line that reports it.
  std::optional<double> coverage;
  std::string summary;
};

TrajectoryError trajectory_error(const Trajectory& ground_truth, const Trajectory& trajectory, const std::string& program) {
  TrajectoryError error;
  if (ground_truth.size() < 3 || trajectory.size() < 3) return error;
  try {
    error.ate = compute_ate(ground_truth, trajectory);
    error.rpe = compute_rpe(ground_truth, trajectory);
  } catch (const InputError& e) {
    std::cerr << program << ": no trajectory error: " << e.what() << "\n";
    return error;
  }
  error.coverage = 100.0 * double(error.ate->n) / double(ground_truth.size());
  std::ostringstream text;
  text << "ATE rmse " << error.ate->error.rmse << " m (Sim3) over " << error.ate->n << " of " << ground_truth.size()
       << " frames with ground truth (" << percent_text(*error.coverage) << ")";
  error.summary = text.str();
  // An ATE over a few frames says nothing about the run: it is judged against the frames that have ground truth.
  if (*error.coverage < kMinAteCoveragePercent) error.summary += ": covers too little of the run to judge it";
  return error;
}

// How far the scale of each map the run built wandered (eval/depth_scale.hpp), the map where it wandered most:
// a map set aside, or one initialised again after a reset, starts a scale of its own.
DepthScale run_depth_scale(const std::vector<app::FrameStats>& stats) {
  DepthScale widest;
  std::vector<std::optional<double>> depth(stats.size());
  bool any = false;
  const auto close_map = [&] {
    if (!any) return;
    const DepthScale scale = depth_scale_change(depth);
    if (scale.windows > 0 && (widest.windows == 0 || scale.change > widest.change)) widest = scale;
    std::fill(depth.begin(), depth.end(), std::nullopt);
    any = false;
  };
  for (std::size_t i = 0; i < stats.size(); ++i) {
    const TrackResult& r = stats[i].result;
    if (r.new_map || r.state == TrackingState::Initializing) close_map();
    if (r.state == TrackingState::Ok && r.median_depth > 0) {
      depth[i] = r.median_depth;
      any = true;
    }
  }
  close_map();
  return widest;
}

// What the user should know about how the run went, after the warnings given before it.
void add_run_warnings(std::vector<std::string>& warnings, const SystemOptions& config, const RunRecord& record,
                      const RunMaps& run, const TrackingSummary& tracking, const TrajectoryError& error,
                      const MotionJumps& jumps, const DepthScale& depth_scale) {
  if (error.coverage && *error.coverage < kMinAteCoveragePercent) warnings.push_back("the " + error.summary);
  const std::size_t grown = tracking.mask_sources[std::size_t(MaskSource::StaleGrown)];
  const std::size_t fallback = tracking.mask_sources[std::size_t(MaskSource::Fallback)];
  if (grown + fallback > 0) {
    std::ostringstream text;
    text << grown + fallback << " frames had no mask newer than " << config.max_mask_age_s
         << " s (max_mask_age_s): " << grown << " took the carried mask grown by " << config.stale_mask_grow
         << " pixels, " << fallback << " the fallback segmenter's (frames.csv's mask_source)";
    warnings.push_back(text.str());
  }
  if (jumps.flagged()) {
    std::ostringstream text;
    text << "the camera's motion per frame (over the median depth it sees) jumped above "
         << MotionJumpOptions{}.ratio << " times its recent median at " << jumps.indices.size() << " frames, first at frame "
         << jumps.indices.front() << ", at most " << std::setprecision(3) << jumps.worst_ratio << " times (frame "
         << jumps.worst_index << "): tracking may be diverging (moving things taken for the static world?)";
    warnings.push_back(text.str());
  }
  if (depth_scale.change > kDepthScaleWarnAbove) {
    std::ostringstream text;
    text << "the median depth of the tracked points changed " << std::setprecision(3) << depth_scale.change
         << " times over the run (50-frame medians, frames " << depth_scale.largest_frame << " and "
         << depth_scale.smallest_frame << "): unless the camera went that much nearer to or farther from the scene, "
            "the map's scale collapsed or swelled";
    warnings.push_back(text.str());
  }
  if (run.maps.size() > 1) {
    warnings.push_back("relocalisation failed for good " + std::to_string(run.maps.size() - 1) + " time(s): " +
                       std::to_string(run.maps.size()) + " maps; trajectory.txt holds map " + std::to_string(run.main) +
                       " (" + std::to_string(run.maps[run.main].trajectory.size()) +
                       " frames), trajectory_mapK.txt each map, map.ply the last");
  }
  const std::size_t frames = record.stats.size();
  if (!record.skipped.empty()) {
    warnings.push_back(std::to_string(record.skipped.size()) + " of " + std::to_string(record.frames_read) +
                       " input frames could not be read and were skipped (report.json's skipped_frames)");
  }
  if (record.signal) {
    warnings.push_back("stopped by signal " + std::to_string(record.signal) + " after " + std::to_string(frames) +
                       " frames" + (record.finished ? "" : ", before the final global bundle adjustment"));
  }
  if (record.error) warnings.push_back("the run ended early: " + *record.error);
  if (tracking.run_failed) {
    std::ostringstream text;
    text << "only " << tracking.tracked << " of " << frames << " frames tracked (" << percent_text(tracking.tracked_percent)
         << ", fewer than " << kMinTrackedPercent << " %): the run failed, exit code " << kExitRunFailed;
    warnings.push_back(text.str());
  }
}

using Json = nlohmann::ordered_json;

// --realtime's account: a frame is late when it is handed over after the next one came due, so that a
// live camera would have delivered a newer frame meanwhile.
Json realtime_report(const RunRecord& record) {
  if (record.lag_s.empty()) return nullptr;
  std::size_t late = 0;
  for (std::size_t i = 0; i + 1 < record.lag_s.size() && i + 1 < record.stats.size(); ++i) {
    late += record.lag_s[i] > record.stats[i + 1].timestamp - record.stats[i].timestamp;
  }
  const double sum = std::accumulate(record.lag_s.begin(), record.lag_s.end(), 0.0);
  return {{"late_frames", late},
          {"mean_lag_s", sum / double(record.lag_s.size())},
          {"max_lag_s", *std::max_element(record.lag_s.begin(), record.lag_s.end())}};
}

Json optional_number(const auto& value) { return value ? Json(*value) : Json(nullptr); }

// report.json: the run's choices, what it tracked and mapped, its loops, timings and trajectory error.
template <class B>
Json make_report(const Arguments& a, const SlamAppDefaults& defaults, const SystemOptions& config,
                 const RuntimeSlam<B>& slam, const RunRecord& record, const RunMaps& run,
                 const TrackingSummary& tracking, const TrajectoryError& error, const MotionJumps& jumps,
                 const DepthScale& depth_scale, const std::vector<LoopClosure>& loops,
                 const std::vector<std::string>& warnings) {
  const std::vector<app::FrameStats>& stats = record.stats;
  Json report;
  report["program"] = defaults.program;
  report["dataset"] = a.dataset;
  report["preset"] = a.preset;
  report["segmenter"] = a.segmenter;
  report["rejector"] = a.rejector;
  report["backend"] = a.backend;
  report["mask_dilation"] = a.mask_dilation;
  report["deterministic"] = a.deterministic;
  report["prefetch"] = a.prefetch;
  report["realtime"] = a.realtime;
  report["orb_features"] = config.extractor.n_features;
  report["mask_support_radius"] = config.extractor.mask_support_radius;
  report["mask_fill"] = config.extractor.mask_fill;
  report["mask_fill_margin"] = config.extractor.mask_fill_margin;
  report["segment_every"] = config.segment_every;
  report["mask_carry"] = a.mask_carry;
  report["segmentation"] = a.asynchronous_segmentation ? "async" : "sync";
  report["segmenter_delay_ms"] = a.segmenter_delay_ms;
  report["segmentation_size"] =
      a.segmentation_size == cv::Size() ? Json(nullptr) : Json({a.segmentation_size.width, a.segmentation_size.height});
  report["max_mask_age_s"] = config.max_mask_age_s;
  report["fallback_segmenter"] = a.fallback_segmenter.empty() ? Json(nullptr) : Json(a.fallback_segmenter);
  report["frames"] = stats.size();
  report["tracked_frames"] = tracking.tracked;
  report["tracked_percent"] = tracking.tracked_percent;
  report["run_failed"] = tracking.run_failed;
  report["finished"] = record.finished;
  report["stopped_by_signal"] = record.signal ? Json(record.signal) : Json(nullptr);
  report["error"] = record.error ? Json(*record.error) : Json(nullptr);
  report["skipped_frames"] = Json::array();
  for (const SkippedFrame& skipped : record.skipped) {
    report["skipped_frames"].push_back({{"input_frame", skipped.index}, {"error", skipped.error}});
  }
  report["keyframes"] = run.maps.back().keyframes;
  report["keyframes_deferred"] = tracking.deferred;
  report["map_points"] = run.maps.back().points;
  report["maps"] = Json::array();
  for (std::size_t k = 0; k < run.maps.size(); ++k) {
    const Trajectory& t = run.maps[k].trajectory;
    Json entry = {{"map", k},
                  {"tracked_frames", t.size()},
                  {"keyframes", run.maps[k].keyframes},
                  {"points", run.maps[k].points}};
    if (!t.empty()) {
      entry["first_timestamp"] = t.front().timestamp;
      entry["last_timestamp"] = t.back().timestamp;
    }
    report["maps"].push_back(std::move(entry));
  }
  report["main_map"] = run.main;
  report["loops_closed"] = Json::array();
  for (const LoopClosure& loop : loops) {
    report["loops_closed"].push_back({{"keyframe", loop.current},
                                      {"loop_keyframe", loop.loop},
                                      {"timestamp", loop.current_timestamp},
                                      {"loop_timestamp", loop.loop_timestamp},
                                      {"scale", loop.S_current_loop.scale()},
                                      {"sim3_inliers", loop.sim3_inliers},
                                      {"loop_matches", loop.loop_matches},
                                      {"global_ba", loop.global_ba},
                                      {"map_locked_ms", loop.locked_ms},
                                      {"graph_solve_ms", loop.graph_ms}});
  }
  report["initialization_frame"] = optional_number(slam.initialization_frame());
  report["loaded_map"] = nullptr;
  if (!a.load_map.empty()) {
    report["loaded_map"] = {{"file", a.load_map},
                            {"use", a.localize ? "localisation" : "continuation"},
                            {"keyframes", record.loaded_keyframes},
                            {"points", record.loaded_points},
                            {"localised_frames", tracking.tracked},
                            {"first_localised_frame", optional_number(slam.initialization_frame())}};
  }
  report["saved_map"] = record.map_saved ? Json(a.save_map) : Json(nullptr);
  const double frames_s = seconds_between(record.frames_start, record.frames_end);
  report["timing"] = {{"startup_s", seconds_between(record.program_start, record.frames_start)},
                      {"frames_s", frames_s},
                      {"frames_per_second", frames_s > 0 ? Json(double(stats.size()) / frames_s) : Json(nullptr)},
                      {"finish_s", optional_number(record.finish_s)},
                      {"realtime", realtime_report(record)}};
  report["tracking_ms_mean"] = tracking.mean_ms;
  report["tracking_ms_median"] = median_of(tracking.tracking_ms);
  const auto per_frame = [&](auto get) {
    Json values = Json::array();
    for (const app::FrameStats& s : stats) values.push_back(get(s.result));
    return values;
  };
  report["keypoints_extracted"] = per_frame([](const TrackResult& r) { return r.keypoints_extracted; });
  report["keypoints_rejected"] = per_frame([](const TrackResult& r) { return r.keypoints_rejected; });
  report["corners_detected"] = per_frame([](const TrackResult& r) { return r.corners_detected; });
  report["corners_masked"] = per_frame([](const TrackResult& r) { return r.corners_masked; });
  report["mask_sources"] = Json::object();
  for (MaskSource source : {MaskSource::Segmented, MaskSource::Carried, MaskSource::StaleGrown, MaskSource::Fallback}) {
    report["mask_sources"][to_string(source)] = tracking.mask_sources[std::size_t(source)];
  }
  report["ground_truth_frames"] = record.ground_truth.size();
  report["ate"] = nullptr;
  if (const auto& ate = error.ate) {
    report["ate"] = {{"rmse", ate->error.rmse}, {"mean", ate->error.mean},  {"median", ate->error.median},
                     {"max", ate->error.max},   {"scale", ate->scale},      {"n", ate->n},
                     {"alignment", "sim3"}};
  }
  report["ate_coverage_percent"] = optional_number(error.coverage);
  report["drift"] = {{"flagged", jumps.flagged() || depth_scale.change > kDepthScaleWarnAbove},
                     {"steps", jumps.steps},
                     {"median_motion_over_depth", jumps.median},
                     {"worst_ratio", jumps.worst_ratio},
                     {"worst_frame", jumps.worst_index},
                     {"jump_frames", jumps.indices},
                     {"depth_scale_change", depth_scale.change},
                     {"depth_scale_windows", depth_scale.windows},
                     {"depth_scale_largest_frame", depth_scale.largest_frame},
                     {"depth_scale_smallest_frame", depth_scale.smallest_frame}};
  report["warnings"] = warnings;
  report["rpe"] = nullptr;
  if (const auto& rpe = error.rpe) {
    report["rpe"] = {{"translation_rmse", rpe->translation.rmse}, {"rotation_rmse_rad", rpe->rotation.rmse}};
  }
  return report;
}

// Writes every output; returns whether the run failed (too little tracked).
template <class B>
bool write_results(const Arguments& a, const SlamAppDefaults& defaults, const SystemOptions& config,
                   const RuntimeSlam<B>& slam, const RunRecord& record, std::vector<std::string> warnings,
                   std::size_t printed_warnings, app::RunOutputs& outputs, bool final) {
  const RunMaps run = collect_maps(slam);
  const Trajectory& trajectory = run.maps[run.main].trajectory;
  outputs.flush();
  commit_trajectories(outputs, run);
  // Written early on a signal, the mapper thread still runs: the map is read under its lock.
  std::vector<LoopClosure> loops;
  {
    std::lock_guard lock(slam.map().mutex());
    loops = slam.loop_closer().closures();
    outputs.commit("map.ply", [&](std::ostream& out) { app::write_ply(out, slam.map()); });
  }
  const TrajectoryError error = trajectory_error(record.ground_truth, trajectory, defaults.program);
  outputs.commit_file("trajectory.png", [&](const std::string& path) {
    app::write_plot(path, record.ground_truth, trajectory,
                    error.ate ? std::optional<Sim3d>(error.ate->T_gt_est) : std::optional<Sim3d>());
  });
  const TrackingSummary tracking = summarise_tracking(record.stats);
  std::vector<std::optional<double>> motion;
  for (const app::FrameStats& s : record.stats) motion.push_back(s.motion_over_depth);
  const MotionJumps jumps = find_motion_jumps(motion);
  const DepthScale depth_scale = run_depth_scale(record.stats);
  add_run_warnings(warnings, config, record, run, tracking, error, jumps, depth_scale);

  const Json report =
      make_report(a, defaults, config, slam, record, run, tracking, error, jumps, depth_scale, loops, warnings);
  // NaN and infinities come out as null; bytes that are not UTF-8 (a path, say) as U+FFFD.
  outputs.commit("report.json", [&](std::ostream& json) {
    json << report.dump(2, ' ', false, Json::error_handler_t::replace) << "\n";
  });
  if (!final) return tracking.run_failed;
  outputs.close_frame_log();

  std::cout << defaults.program << ": " << record.stats.size() << " frames, " << tracking.tracked << " tracked ("
            << percent_text(tracking.tracked_percent) << "), " << run.maps.back().keyframes << " keyframes, "
            << run.maps.back().points << " map points, " << loops.size() << " loops closed, mean tracking " << std::fixed
            << std::setprecision(1) << tracking.mean_ms << " ms, "
            << double(record.stats.size()) / seconds_between(record.frames_start, record.frames_end) << " frames/s\n"
            << std::defaultfloat << std::setprecision(6);
  if (error.ate) std::cout << defaults.program << ": " << error.summary << "\n";
  std::cout << defaults.program << ": outputs in " << outputs.directory().string() << "\n";
  if (record.map_saved) std::cout << defaults.program << ": map saved to " << a.save_map << "\n";
  for (std::size_t i = printed_warnings; i < warnings.size(); ++i) {
    std::cerr << defaults.program << ": warning: " << warnings[i] << "\n";
  }
  return tracking.run_failed;
}

// The exit code of a run whose outputs are written.
int exit_code(const RunRecord& record, bool run_failed, const SlamAppDefaults& defaults) {
  if (record.error) {
    std::cerr << defaults.program << ": " << *record.error << " (the outputs hold what was tracked before)\n";
    return 1;
  }
  if (record.signal) return 128 + record.signal;
  return run_failed ? kExitRunFailed : 0;
}

template <class B>
int run(const Arguments& a, const SlamAppDefaults& defaults, AnySequence& sequence, const CameraSettings& settings,
        std::optional<SequenceFrame> first, RunRecord record, app::RunOutputs& outputs, AnySegmenter segmenter,
        AnyRejector rejector) {
  SystemOptions config = apply_settings(settings, find_preset(a.preset).options());
  config.deterministic = a.deterministic;
  config.loop.enabled = config.loop.enabled && a.loop_closing;
  config.vocabulary_path = a.vocabulary;
  config.segment_every = a.segment_every;
  config.asynchronous_segmentation = a.asynchronous_segmentation;
  config.mask_carrier.method = a.mask_carry == "hold" ? MaskCarry::Hold : MaskCarry::Flow;
  if (a.max_mask_age_s) config.max_mask_age_s = *a.max_mask_age_s;
  RuntimeSlam<B> slam(settings.camera, config, std::move(segmenter), std::move(rejector));
  if (!a.load_map.empty()) {
    slam.load_map(a.load_map, a.localize ? LoadedMapUse::Localisation : LoadedMapUse::Continuation);
    record.loaded_keyframes = slam.map().keyframe_count();
    record.loaded_points = slam.map().point_count();
  }

  // Warned before the run, so that a user waiting on a long sequence sees a suspect calibration at once.
  const std::vector<std::string> warnings = intrinsics_warnings(settings.camera);
  for (const std::string& w : warnings) std::cerr << defaults.program << ": warning: " << w << "\n";

  const bool show_progress = !a.quiet && isatty(STDERR_FILENO);
  std::optional<SequenceFrame> frame = std::move(first);
  record.frames_start = std::chrono::steady_clock::now();
  const double first_timestamp = frame ? frame->timestamp : 0.0;
  try {
    while (frame && (a.max_frames < 0 || long(record.stats.size()) < a.max_frames)) {
      if (a.realtime) {
        wait_until_due(record, frame->timestamp - first_timestamp);
        if (g_stop_signal) break;
      }
      const TrackResult r = slam.track(*frame);
      if (frame->T_world_camera) record.ground_truth.push_back({frame->timestamp, *frame->T_world_camera});
      record.stats.push_back({frame->timestamp, r, std::nullopt});
      record.stats.back().motion_over_depth = app::motion_over_depth(record.stats, record.stats.size() - 1);
      outputs.append(record.stats.back());
      if (show_progress) progress(record.stats.size(), sequence.size(), r);
      if (g_stop_signal) break;
      frame = next_frame(sequence, a, defaults.program, record);
    }
  } catch (const std::exception& e) {
    record.error = e.what();
  }
  record.frames_end = std::chrono::steady_clock::now();
  if (show_progress) std::fprintf(stderr, "\n");
  record.signal = g_stop_signal;
  // Stopped by a signal, the outputs are written before the global bundle adjustment too, so that a second
  // signal during it loses nothing.
  if (record.signal) write_results(a, defaults, config, slam, record, warnings, warnings.size(), outputs, false);
  try {
    const auto finish_start = std::chrono::steady_clock::now();
    slam.finish();
    record.finish_s = seconds_between(finish_start, std::chrono::steady_clock::now());
    record.finished = true;
  } catch (const std::exception& e) {
    if (!record.error) record.error = e.what();
  }
  // A map the mapper left half done (its error) is not saved; one stopped by a signal or an input error is.
  if (!a.save_map.empty() && record.finished) {
    try {
      slam.save_map(a.save_map);
      record.map_saved = true;
    } catch (const std::exception& e) {
      if (!record.error) record.error = e.what();
    }
  }
  const bool run_failed = write_results(a, defaults, config, slam, record, warnings, warnings.size(), outputs, true);
  return exit_code(record, run_failed, defaults);
}

}  // namespace

int run_slam_app(const SlamAppDefaults& defaults, int argc, char** argv) {
  const auto program_start = std::chrono::steady_clock::now();
  for (int i = 1; i < argc; ++i) {
    if (std::string_view(argv[i]) == "--help" || std::string_view(argv[i]) == "-h") {
      print_usage(defaults.program, std::cout);
      return 0;
    }
  }
  Arguments arguments;
  CameraSettings settings;
  try {
    arguments = parse(defaults, argc, argv);
    settings = read_settings(settings_path(arguments));
  } catch (const UsageError& e) {
    std::cerr << defaults.program << ": " << e.what() << "\n";
    print_usage(defaults.program, std::cerr);
    return 2;
  } catch (const InputError& e) {
    std::cerr << defaults.program << ": " << e.what() << "\n";
    return 1;
  }
  // One thread in all, reading included: OpenCV's pool would otherwise start with the first image read.
  if (arguments.deterministic) cv::setNumThreads(1);
  try {
    // The policies first: a model that does not load or a dilation out of range leaves no outputs behind.
    AnySegmenter segmenter = make_segmenter(arguments.segmenter, arguments.model, arguments.segmentation_size);
    if (arguments.segmenter_delay_ms > 0) {
      segmenter = AnySegmenter(
          DelayedSegmenter<AnySegmenter>(std::move(segmenter), std::chrono::milliseconds(arguments.segmenter_delay_ms)));
    }
    if (!arguments.fallback_segmenter.empty()) {
      segmenter = AnySegmenter(
          WithFallback<AnySegmenter, AnySegmenter>(std::move(segmenter), make_segmenter(arguments.fallback_segmenter)));
    }
    AnyRejector rejector = make_rejector(arguments.rejector, {.dilation_radius = arguments.mask_dilation});
    // Checked before the first frame, and cleared of an earlier run's files.
    app::RunOutputs outputs(arguments.out);
    // Checked before the first frame too: a map that cannot be written would be found out only at the end.
    if (!arguments.save_map.empty()) {
      const std::filesystem::path target(arguments.save_map);
      const std::filesystem::path folder = target.has_parent_path() ? target.parent_path() : ".";
      if (std::filesystem::is_directory(target) || !std::filesystem::is_directory(folder)) {
        throw InputError("--save-map: no folder to write the map in, or a folder of that name", arguments.save_map);
      }
    }
    // A folder of images has no clock of its own: the settings file's Camera.fps spaces its timestamps.
    DatasetOptions dataset_options;
    if (arguments.dataset.starts_with("folder:")) dataset_options.fps = settings.fps;
    // Read ahead on a thread of its own (the frames and their order are the dataset's, so deterministic
    // runs repeat all the same).
    AnySequence sequence = open_dataset(arguments.dataset, dataset_options);
    if (arguments.prefetch) sequence = AnySequence(PrefetchedSequence(std::move(sequence)));
    RunRecord record;
    record.program_start = program_start;
    std::optional<SequenceFrame> first = next_frame(sequence, arguments, defaults.program, record);
    if (!first) throw InputError("the dataset has no frames it can read", arguments.dataset);
    if (settings.camera.width == 0 || settings.camera.height == 0) {
      settings.camera.width = first->image.cols;
      settings.camera.height = first->image.rows;
    }
    install_stop_handlers();
    if (arguments.backend == "none") {
      return run<NoBackend>(arguments, defaults, sequence, settings, std::move(first), std::move(record), outputs,
                            std::move(segmenter), std::move(rejector));
    }
    return run<CeresBackend>(arguments, defaults, sequence, settings, std::move(first), std::move(record), outputs,
                             std::move(segmenter), std::move(rejector));
  } catch (const std::exception& e) {
    // InputError, and whatever else escapes before the run has anything to write (cv::Exception, bad_alloc).
    std::cerr << defaults.program << ": " << e.what() << "\n";
    return 1;
  }
}

}  // namespace maskslam
