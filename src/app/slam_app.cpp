#include "maskslam/app/slam_app.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <span>
#include <sstream>
#include <string_view>
#include <vector>

#include "maskslam/app/policy_registry.hpp"
#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/backend/no_backend.hpp"
#include "maskslam/error.hpp"
#include "maskslam/eval/ate.hpp"
#include "maskslam/eval/motion_jumps.hpp"
#include "maskslam/eval/rpe.hpp"
#include "maskslam/io/dataset.hpp"
#include "maskslam/io/settings_yaml.hpp"
#include "maskslam/io/text_records.hpp"
#include "maskslam/io/trajectory_io.hpp"
#include "maskslam/presets.hpp"
#include "maskslam/reject/mask_rejector.hpp"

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
  bool deterministic = false;
  bool loop_closing = true;
  bool quiet = false;
  long max_frames = -1;
  int mask_dilation = MaskRejector::Options{}.dilation_radius;
};

// A run that tracks fewer than this share of its frames failed (exit code kExitRunFailed), and an ATE
// over fewer than this share of the frames with ground truth is flagged as too partial to judge the run.
constexpr double kMinTrackedPercent = 10.0;
constexpr double kMinAteCoveragePercent = 90.0;
constexpr int kExitRunFailed = 3;

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::vector<std::string_view> preset_names() {
  std::vector<std::string_view> names;
  for (const PresetChoice& preset : preset_choices()) names.push_back(preset.name);
  return names;
}

void print_usage(const std::string& program, std::ostream& out) {
  out << "usage: " << program
      << " --dataset tum:DIR|kitti:DIR|euroc:DIR|folder:DIR|video:FILE [--settings camera.yaml]\n"
         "       [--preset " << joined(preset_names(), "|") << "]\n"
         "       [--segmenter " << joined(segmenter_names(), "|") << "] [--model FILE]\n"
         "       [--rejector " << joined(rejector_names(), "|") << "] [--mask-dilation PIXELS]\n"
         "       [--backend " << joined(backend_names(), "|") << "] [--vocabulary FILE] [--no-loop-closing] [--deterministic]\n"
         "       [--max-frames N] [--quiet] --out OUTDIR\n"
         "--preset picks a domain's segmenter, rejector, backend and settings (default " << program << "'s own);\n"
         "--segmenter, --rejector and --backend then override its choices.\n"
         "exit code: 0 done, 1 bad input (dataset, settings, model), 2 bad arguments, 3 fewer than "
      << kMinTrackedPercent << " % of the frames tracked\n"
         "           (the run failed; its outputs are written all the same)\n";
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
    else if (arg == "--deterministic") a.deterministic = true;
    else if (arg == "--no-loop-closing") a.loop_closing = false;
    else if (arg == "--quiet") a.quiet = true;
    else if (arg == "--max-frames") a.max_frames = count(arg, value(i));
    else if (arg == "--mask-dilation") a.mask_dilation = static_cast<int>(count(arg, value(i)));
    else {
      throw UsageError("unknown argument " + arg);
    }
  }
  if (a.dataset.empty()) throw UsageError("--dataset is required");
  if (a.out.empty()) throw UsageError("--out is required");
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
  return a;
}

// Where settings come from when --settings is absent: a TUM-layout folder carries camera.yaml.
std::string settings_path(const Arguments& a) {
  if (!a.settings.empty()) return a.settings;
  const auto colon = a.dataset.find(':');
  if (colon != std::string::npos && a.dataset.substr(0, colon) == "tum") {
    const std::filesystem::path candidate = std::filesystem::path(a.dataset.substr(colon + 1)) / "camera.yaml";
    if (std::filesystem::exists(candidate)) return candidate.string();
  }
  throw UsageError("--settings is required for " + a.dataset);
}

struct FrameStats {
  double timestamp = 0.0;
  TrackResult result;
  /// The camera's move since the previous frame over this frame's median depth (measure_motion); empty
  /// unless both are tracked in the same corrected map.
  std::optional<double> motion_over_depth;
};

// One row per input frame, so that a user can see where and why tracking failed. Timestamps are written
// exactly, as trajectory.txt's (EuRoC's times in seconds have 16 digits), the other figures to 9 digits.
void write_frame_log(const std::filesystem::path& path, const std::vector<FrameStats>& stats) {
  std::ofstream out(path);
  if (!out) throw InputError("cannot write", path.string());
  out << "timestamp,state,tracked_points,keypoints_extracted,keypoints_rejected,new_keyframe,keyframe_deferred,"
         "segmentation_ms,extraction_ms,tracking_ms,mapping_ms,total_ms,local_keyframes,local_points_in_view,"
         "corners_detected,corners_masked,median_depth,motion_over_depth,reason\n";
  out << std::setprecision(9);
  for (const FrameStats& s : stats) {
    const TrackResult& r = s.result;
    std::string reason = r.reason;
    std::replace(reason.begin(), reason.end(), '"', '\'');
    out << detail::exact_decimal(s.timestamp) << ',' << to_string(r.state) << ',' << r.tracked_points << ','
        << r.keypoints_extracted << ',' << r.keypoints_rejected << ',' << int(r.new_keyframe) << ','
        << int(r.keyframe_deferred) << ',' << r.segmentation_ms << ',' << r.extraction_ms << ',' << r.tracking_ms
        << ',' << r.mapping_ms << ',' << r.total_ms << ',' << r.local_keyframes << ',' << r.local_points_in_view
        << ',' << r.corners_detected << ',' << r.corners_masked << ',' << r.median_depth << ',';
    if (s.motion_over_depth) out << *s.motion_over_depth;
    out << ",\"" << reason << "\"\n";
  }
}

// The camera's move between consecutive tracked frames against the depth of what it sees: a scale-free
// per-frame motion that a diverging track inflates (or, locked onto a thing moving with it, deflates).
// A loop correction counted at frame i - 1 or i may have landed between the two poses (its thread runs
// beside tracking; inline it runs after the frame), so those steps are left out.
void measure_motion(std::vector<FrameStats>& stats) {
  for (std::size_t i = 1; i < stats.size(); ++i) {
    const TrackResult& previous = stats[i - 1].result;
    const TrackResult& current = stats[i].result;
    if (!previous.T_world_camera || !current.T_world_camera || !(current.median_depth > 0)) continue;
    if (current.map_corrections != previous.map_corrections) continue;
    if (i >= 2 && previous.map_corrections != stats[i - 2].result.map_corrections) continue;
    const double step = (current.T_world_camera->translation() - previous.T_world_camera->translation()).norm();
    stats[i].motion_over_depth = step / current.median_depth;
  }
}

// A JSON string literal of `text`.
std::string json_string(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\u%04x", c);
      out += escaped;
    } else {
      out += c;
    }
  }
  return out + '"';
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

void write_ply(const std::filesystem::path& path, const Map& map) {
  std::ofstream out(path);
  if (!out) throw InputError("cannot write", path.string());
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

// Top view (x right, z up the picture) of the ground truth and of the estimate mapped into its frame.
void write_plot(const std::filesystem::path& path, const Trajectory& ground_truth, const Trajectory& estimate,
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
  if (!cv::imwrite(path.string(), image)) throw InputError("cannot write", path.string());
}

void progress(std::size_t done, std::optional<std::size_t> total, const TrackResult& r) {
  std::fprintf(stderr, "\r%zu", done);
  if (total) std::fprintf(stderr, "/%zu", *total);
  std::fprintf(stderr, " frames  %-12s %4d points  %6.1f ms", to_string(r.state), r.tracked_points, r.total_ms);
  std::fflush(stderr);
}

template <class B>
int run(const Arguments& a, const SlamAppDefaults& defaults, AnySequence& sequence, const CameraSettings& settings,
        std::optional<SequenceFrame> first) {
  SystemConfig config = apply_settings(settings, find_preset(a.preset).config());
  config.deterministic = a.deterministic;
  config.loop.enabled = config.loop.enabled && a.loop_closing;
  config.vocabulary_path = a.vocabulary;
  RuntimeSlam<B> slam(settings.camera, config, make_segmenter(a.segmenter, a.model),
                      make_rejector(a.rejector, {.dilation_radius = a.mask_dilation}));

  // Warned before the run, so that a user waiting on a long sequence sees a suspect calibration at once.
  std::vector<std::string> warnings = intrinsics_warnings(settings.camera);
  for (const std::string& w : warnings) std::cerr << defaults.program << ": warning: " << w << "\n";
  const std::size_t calibration_warnings = warnings.size();

  const bool show_progress = !a.quiet && isatty(STDERR_FILENO);
  std::vector<FrameStats> stats;
  Trajectory ground_truth;
  std::optional<SequenceFrame> frame = std::move(first);
  while (frame && (a.max_frames < 0 || long(stats.size()) < a.max_frames)) {
    if (frame->T_world_camera) ground_truth.push_back({frame->timestamp, *frame->T_world_camera});
    const TrackResult r = slam.track(*frame);
    stats.push_back({frame->timestamp, r, std::nullopt});
    if (show_progress) progress(stats.size(), sequence.size(), r);
    frame = sequence.next();
  }
  if (show_progress) std::fprintf(stderr, "\n");
  slam.finish();
  measure_motion(stats);

  const std::filesystem::path out(a.out);
  std::filesystem::create_directories(out);
  const Trajectory trajectory = slam.trajectory();
  write_tum_trajectory((out / "trajectory.txt").string(), trajectory);
  write_tum_trajectory((out / "keyframes.txt").string(), slam.keyframe_trajectory());
  write_ply(out / "map.ply", slam.map());
  write_frame_log(out / "frames.csv", stats);

  std::optional<AteResult> ate;
  std::optional<RpeResult> rpe;
  if (ground_truth.size() >= 3 && trajectory.size() >= 3) {
    try {
      ate = compute_ate(ground_truth, trajectory);
      rpe = compute_rpe(ground_truth, trajectory);
    } catch (const InputError& e) {
      std::cerr << defaults.program << ": no trajectory error: " << e.what() << "\n";
    }
  }
  write_plot(out / "trajectory.png", ground_truth, trajectory,
             ate ? std::optional<Sim3d>(ate->T_gt_est) : std::optional<Sim3d>());

  std::size_t tracked = 0;
  std::size_t deferred = 0;
  std::vector<double> tracking_ms;
  for (const FrameStats& s : stats) {
    tracked += s.result.state == TrackingState::Ok;
    deferred += s.result.keyframe_deferred;
    tracking_ms.push_back(s.result.tracking_ms);
  }
  double mean_ms = 0.0;
  for (double ms : tracking_ms) mean_ms += ms;
  if (!tracking_ms.empty()) mean_ms /= double(tracking_ms.size());
  const double tracked_percent = stats.empty() ? 0.0 : 100.0 * double(tracked) / double(stats.size());
  const bool run_failed = tracked_percent < kMinTrackedPercent;

  // An ATE over a few frames says nothing about the run: it is judged against the frames that have ground truth.
  std::optional<double> ate_coverage;
  std::string ate_summary;
  if (ate) {
    ate_coverage = 100.0 * double(ate->n) / double(ground_truth.size());
    std::ostringstream text;
    text << "ATE rmse " << ate->error.rmse << " m (Sim3) over " << ate->n << " of " << ground_truth.size()
         << " frames with ground truth (" << percent_text(*ate_coverage) << ")";
    ate_summary = text.str();
    if (*ate_coverage < kMinAteCoveragePercent) {
      ate_summary += ": covers too little of the run to judge it";
      warnings.push_back("the " + ate_summary);
    }
  }
  std::vector<std::optional<double>> motion;
  for (const FrameStats& s : stats) motion.push_back(s.motion_over_depth);
  const MotionJumps jumps = find_motion_jumps(motion);
  if (jumps.flagged()) {
    std::ostringstream text;
    text << "the camera's motion per frame (over the median depth it sees) jumped above "
         << MotionJumpOptions{}.ratio << " times its recent median at " << jumps.indices.size() << " frames, first at frame "
         << jumps.indices.front() << ", at most " << std::setprecision(3) << jumps.worst_ratio << " times (frame "
         << jumps.worst_index << "): tracking may be diverging (moving things taken for the static world?)";
    warnings.push_back(text.str());
  }
  if (run_failed) {
    std::ostringstream text;
    text << "only " << tracked << " of " << stats.size() << " frames tracked (" << percent_text(tracked_percent)
         << ", fewer than " << kMinTrackedPercent << " %): the run failed, exit code " << kExitRunFailed;
    warnings.push_back(text.str());
  }

  std::ofstream json(out / "report.json");
  json << std::setprecision(10) << "{\n"
       << "  \"program\": \"" << defaults.program << "\",\n"
       << "  \"dataset\": " << json_string(a.dataset) << ",\n"
       << "  \"preset\": \"" << a.preset << "\",\n"
       << "  \"segmenter\": \"" << a.segmenter << "\", \"rejector\": \"" << a.rejector << "\", \"backend\": \""
       << a.backend << "\", \"mask_dilation\": " << a.mask_dilation
       << ", \"deterministic\": " << (a.deterministic ? "true" : "false") << ",\n"
       << "  \"orb_features\": " << config.extractor.n_features << ", \"mask_support_radius\": "
       << config.extractor.mask_support_radius << ",\n"
       << "  \"frames\": " << stats.size() << ",\n"
       << "  \"tracked_frames\": " << tracked << ",\n"
       << "  \"tracked_percent\": " << tracked_percent << ",\n"
       << "  \"run_failed\": " << (run_failed ? "true" : "false") << ",\n"
       << "  \"keyframes\": " << slam.map().keyframe_count() << ",\n"
       << "  \"keyframes_deferred\": " << deferred << ",\n"
       << "  \"map_points\": " << slam.map().point_count() << ",\n"
       << "  \"loops_closed\": [";
  const std::vector<LoopClosure>& loops = slam.loop_closer().closures();
  for (std::size_t i = 0; i < loops.size(); ++i) {
    json << (i ? ", " : "") << "{\"keyframe\": " << loops[i].current << ", \"loop_keyframe\": " << loops[i].loop
         << ", \"scale\": " << loops[i].S_current_loop.scale() << ", \"sim3_inliers\": " << loops[i].sim3_inliers
         << ", \"loop_matches\": " << loops[i].loop_matches << "}";
  }
  json << "],\n"
       << "  \"initialization_frame\": ";
  if (slam.initialization_frame()) json << *slam.initialization_frame(); else json << "null";
  json << ",\n  \"tracking_ms_mean\": " << mean_ms << ",\n  \"tracking_ms_median\": " << median_of(tracking_ms) << ",\n";
  const auto array = [&](const char* name, auto get) {
    json << "  \"" << name << "\": [";
    for (std::size_t i = 0; i < stats.size(); ++i) json << (i ? "," : "") << get(stats[i]);
    json << "],\n";
  };
  array("keypoints_extracted", [](const FrameStats& s) { return s.result.keypoints_extracted; });
  array("keypoints_rejected", [](const FrameStats& s) { return s.result.keypoints_rejected; });
  array("corners_detected", [](const FrameStats& s) { return s.result.corners_detected; });
  array("corners_masked", [](const FrameStats& s) { return s.result.corners_masked; });
  json << "  \"ground_truth_frames\": " << ground_truth.size() << ",\n";
  if (ate) {
    json << "  \"ate\": {\"rmse\": " << ate->error.rmse << ", \"mean\": " << ate->error.mean << ", \"median\": "
         << ate->error.median << ", \"max\": " << ate->error.max << ", \"scale\": " << ate->scale << ", \"n\": " << ate->n
         << ", \"alignment\": \"sim3\"},\n"
         << "  \"ate_coverage_percent\": " << *ate_coverage << ",\n";
  } else {
    json << "  \"ate\": null,\n  \"ate_coverage_percent\": null,\n";
  }
  json << "  \"drift\": {\"flagged\": " << (jumps.flagged() ? "true" : "false") << ", \"steps\": " << jumps.steps
       << ", \"median_motion_over_depth\": " << jumps.median << ", \"worst_ratio\": " << jumps.worst_ratio
       << ", \"worst_frame\": " << jumps.worst_index << ", \"jump_frames\": [";
  for (std::size_t i = 0; i < jumps.indices.size(); ++i) json << (i ? "," : "") << jumps.indices[i];
  json << "]},\n";
  json << "  \"warnings\": [";
  for (std::size_t i = 0; i < warnings.size(); ++i) json << (i ? ", " : "") << json_string(warnings[i]);
  json << "],\n";
  if (rpe) {
    json << "  \"rpe\": {\"translation_rmse\": " << rpe->translation.rmse << ", \"rotation_rmse_rad\": "
         << rpe->rotation.rmse << "}\n";
  } else {
    json << "  \"rpe\": null\n";
  }
  json << "}\n";

  std::cout << defaults.program << ": " << stats.size() << " frames, " << tracked << " tracked ("
            << percent_text(tracked_percent) << "), " << slam.map().keyframe_count() << " keyframes, "
            << slam.map().point_count() << " map points, " << loops.size() << " loops closed, mean tracking "
            << std::fixed << std::setprecision(1) << mean_ms << " ms\n"
            << std::defaultfloat << std::setprecision(6);
  if (ate) std::cout << defaults.program << ": " << ate_summary << "\n";
  std::cout << defaults.program << ": outputs in " << out.string() << "\n";
  // The intrinsics' warnings were printed before the run.
  for (std::size_t i = calibration_warnings; i < warnings.size(); ++i) {
    std::cerr << defaults.program << ": warning: " << warnings[i] << "\n";
  }
  return run_failed ? kExitRunFailed : 0;
}

}  // namespace

int run_slam_app(const SlamAppDefaults& defaults, int argc, char** argv) {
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
    // A folder of images has no clock of its own: the settings file's Camera.fps spaces its timestamps.
    DatasetOptions dataset_options;
    if (arguments.dataset.starts_with("folder:")) dataset_options.fps = settings.fps;
    AnySequence sequence = open_dataset(arguments.dataset, dataset_options);
    std::optional<SequenceFrame> first = sequence.next();
    if (!first) throw InputError("the dataset has no frames", arguments.dataset);
    if (settings.camera.width == 0 || settings.camera.height == 0) {
      settings.camera.width = first->image.cols;
      settings.camera.height = first->image.rows;
    }
    if (arguments.backend == "none") return run<NoBackend>(arguments, defaults, sequence, settings, std::move(first));
    return run<CeresBackend>(arguments, defaults, sequence, settings, std::move(first));
  } catch (const InputError& e) {
    std::cerr << defaults.program << ": " << e.what() << "\n";
    return 1;
  }
}

}  // namespace maskslam
