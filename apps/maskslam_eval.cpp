// maskslam-eval: trajectory and segmentation metrics from the command line, one line of key=value output
// per run so that scripts can grep it. Exit codes: 0 success, 1 unusable input (InputError), 2 bad usage.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/eval/ate.hpp"
#include "maskslam/eval/feature_difference.hpp"
#include "maskslam/eval/jerk.hpp"
#include "maskslam/eval/rpe.hpp"
#include "maskslam/eval/segmentation_metrics.hpp"
#include "maskslam/features/orb_extractor.hpp"
#include "maskslam/io/command_line.hpp"
#include "maskslam/io/dataset.hpp"
#include "maskslam/io/file_sequence.hpp"
#include "maskslam/io/settings_yaml.hpp"
#include "maskslam/io/tum.hpp"
#include "maskslam/io/trajectory_io.hpp"
#include "maskslam/place/keyframe_database.hpp"
#include "maskslam/place/vocabulary.hpp"
#include "maskslam/segment/mask_carrier.hpp"

namespace {

constexpr const char* kUsage = R"(usage:
  maskslam-eval ate GT EST [--align sim3|se3] [--format tum|kitti] [--max-diff S]
                    [--reference-gt GT0 --reference-est EST0]
      prints rmse= mean= median= max= (metres, after alignment) scale= n=
      with a reference pair, EST is aligned by the fit of EST0 onto GT0 instead of its own (a run localised
      in the map that EST0's run made)
  maskslam-eval rpe GT EST [--delta N] [--unit frames|m] [--align sim3|se3] [--format tum|kitti] [--max-diff S]
      prints trans_rmse= trans_mean= trans_median= trans_max= (metres)
             rot_rmse= rot_mean= rot_median= rot_max= (degrees) scale= n=
  maskslam-eval jerk EST [--stencil eq23|interpolating] [--format tum|kitti]
      prints mean= (mean jerk norm, m/s^3) n=
  maskslam-eval length TRAJ [--format tum|kitti]
      prints length= (distance travelled by the camera centre, metres) n=
  maskslam-eval seg GT_MASK_DIR PRED_MASK_DIR
      prints iou= dice= pixel_accuracy= (per-image mean) micro_iou= micro_dice= micro_pixel_accuracy= n=
  maskslam-eval twin TWIN_DIR DYNAMIC_DIR [--every N] [--settings camera.yaml]
      extracts every Nth frame of a dynamic TUM world and of its static twin with the dynamic world's mask,
      with the mask filled (ORBextractor.maskFill 1) and not, and prints per frame the keypoints of the dynamic frame the
      twin lacks and those whose descriptor differs: keypoints= missing= changed= missing_unfilled=
      changed_unfilled= n= (means per frame)
  maskslam-eval carry DIR [--method flow|hold] [--grow PIXELS_PER_FRAME] [--flow-scale S] [--ages A] [--every N]
      carries the mask of every Nth frame of a TUM folder with masks to the A frames after it and prints the
      IoU against those frames' own masks and the share of their masked pixels it covers, per age (summed
      over the folder): iou0= ... iouA= recall0= ... recallA= n=
  maskslam-eval place VOCABULARY DATASET [--keyframe-every K] [--within W]
      indexes every Kth frame of DATASET (tum:DIR, folder:DIR, video:FILE, ...) as a keyframe and queries the
      vocabulary's keyframe database with each frame halfway between two keyframes, as relocalisation does;
      a candidate is right when its frame lies within W frames of the query's (for paths that do not
      revisit a place): top1= (share of queries whose best candidate is right) top10= (a right one among
      the first ten, as many as relocalisation matches in full) candidates= (mean number returned)
      margin= (mean of the best right keyframe's score over the best wrong one's; nan without wrong ones) n=
Trajectories hold T_world_camera; TUM files carry timestamps, KITTI poses get their line index.
Default: --align sim3 --format tum --max-diff 0.02 --delta 1 --unit frames --stencil eq23 --every 10
         --method flow --grow 1 --ages 10 --keyframe-every 10 --within 15.
Masks are 8-bit single-channel images, 255 = positive, 0 = negative, paired by file name stem.
)";

// Positional arguments plus --key value options, each option allowed at most once.
struct Arguments {
  std::vector<std::string> positional;
  std::map<std::string, std::string> options;

  std::string option(const std::string& key, const std::set<std::string>& allowed, const std::string& fallback) const {
    const auto it = options.find(key);
    if (it == options.end()) return fallback;
    if (!allowed.contains(it->second)) throw maskslam::UsageError("--" + key + " does not accept '" + it->second + "'");
    return it->second;
  }

  double number(const std::string& key, double fallback) const {
    const auto it = options.find(key);
    if (it == options.end()) return fallback;
    std::size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(it->second, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != it->second.size() || !std::isfinite(value)) {
      throw maskslam::UsageError("--" + key + " needs a number, got '" + it->second + "'");
    }
    return value;
  }
};

Arguments parse(int argc, char** argv, std::size_t positional_count, const std::set<std::string>& known) {
  Arguments arguments;
  for (int i = 2; i < argc; ++i) {
    const std::string word = argv[i];
    if (word.rfind("--", 0) != 0) {
      arguments.positional.push_back(word);
      continue;
    }
    const std::string key = word.substr(2);
    if (!known.contains(key)) throw maskslam::UsageError("unknown option " + word);
    if (i + 1 >= argc) throw maskslam::UsageError(word + " needs a value");
    if (!arguments.options.emplace(key, argv[++i]).second) throw maskslam::UsageError(word + " given twice");
  }
  if (arguments.positional.size() != positional_count) {
    throw maskslam::UsageError("expected " + std::to_string(positional_count) + " file arguments, got " +
                     std::to_string(arguments.positional.size()));
  }
  return arguments;
}

maskslam::Trajectory read_trajectory(const std::string& path, const std::string& format) {
  return format == "kitti" ? maskslam::read_kitti_trajectory(path) : maskslam::read_tum_trajectory(path);
}

maskslam::AlignmentModel alignment_of(const Arguments& arguments) {
  return arguments.option("align", {"sim3", "se3"}, "sim3") == "se3" ? maskslam::AlignmentModel::kSE3
                                                                     : maskslam::AlignmentModel::kSim3;
}

void print_values(const std::vector<std::pair<std::string, double>>& values) {
  for (std::size_t k = 0; k < values.size(); ++k) {
    std::printf("%s%s=%.9g", k == 0 ? "" : " ", values[k].first.c_str(), values[k].second);
  }
  std::printf("\n");
}

int run_ate(int argc, char** argv) {
  const Arguments arguments = parse(argc, argv, 2, {"align", "format", "max-diff", "reference-gt", "reference-est"});
  const std::string format = arguments.option("format", {"tum", "kitti"}, "tum");
  maskslam::AteOptions options;
  options.alignment = alignment_of(arguments);
  options.max_time_difference = arguments.number("max-diff", maskslam::kDefaultMaxTimeDifference);
  const auto reference_gt = arguments.options.find("reference-gt");
  const auto reference_est = arguments.options.find("reference-est");
  if ((reference_gt == arguments.options.end()) != (reference_est == arguments.options.end())) {
    throw maskslam::UsageError("--reference-gt and --reference-est go together");
  }
  if (reference_gt != arguments.options.end()) {
    maskslam::AteOptions reference = options;
    options.fixed_alignment = maskslam::compute_ate(read_trajectory(reference_gt->second, format),
                                                    read_trajectory(reference_est->second, format), reference)
                                  .T_gt_est;
  }
  const auto ate = maskslam::compute_ate(read_trajectory(arguments.positional[0], format),
                                         read_trajectory(arguments.positional[1], format), options);
  print_values({{"rmse", ate.error.rmse},
                {"mean", ate.error.mean},
                {"median", ate.error.median},
                {"max", ate.error.max},
                {"scale", ate.scale},
                {"n", double(ate.n)}});
  return 0;
}

int run_rpe(int argc, char** argv) {
  const Arguments arguments = parse(argc, argv, 2, {"align", "format", "max-diff", "delta", "unit"});
  const std::string format = arguments.option("format", {"tum", "kitti"}, "tum");
  maskslam::RpeOptions options;
  options.alignment = alignment_of(arguments);
  options.max_time_difference = arguments.number("max-diff", maskslam::kDefaultMaxTimeDifference);
  options.delta = arguments.number("delta", 1.0);
  options.unit = arguments.option("unit", {"frames", "m"}, "frames") == "m" ? maskslam::RpeUnit::kMetres
                                                                            : maskslam::RpeUnit::kFrames;
  const auto rpe = maskslam::compute_rpe(read_trajectory(arguments.positional[0], format),
                                         read_trajectory(arguments.positional[1], format), options);
  const double degrees = 180.0 / std::numbers::pi;
  print_values({{"trans_rmse", rpe.translation.rmse},
                {"trans_mean", rpe.translation.mean},
                {"trans_median", rpe.translation.median},
                {"trans_max", rpe.translation.max},
                {"rot_rmse", rpe.rotation.rmse * degrees},
                {"rot_mean", rpe.rotation.mean * degrees},
                {"rot_median", rpe.rotation.median * degrees},
                {"rot_max", rpe.rotation.max * degrees},
                {"scale", rpe.scale},
                {"n", double(rpe.n)}});
  return 0;
}

int run_jerk(int argc, char** argv) {
  const Arguments arguments = parse(argc, argv, 1, {"format", "stencil"});
  const std::string format = arguments.option("format", {"tum", "kitti"}, "tum");
  const auto stencil = arguments.option("stencil", {"eq23", "interpolating"}, "eq23") == "interpolating"
                           ? maskslam::JerkStencil::kInterpolating
                           : maskslam::JerkStencil::kEquation23;
  const auto jerk = maskslam::compute_jerk(read_trajectory(arguments.positional[0], format), stencil);
  print_values({{"mean", jerk.mean_norm}, {"n", double(jerk.jerk.size())}});
  return 0;
}

int run_length(int argc, char** argv) {
  const Arguments arguments = parse(argc, argv, 1, {"format"});
  const auto trajectory =
      read_trajectory(arguments.positional[0], arguments.option("format", {"tum", "kitti"}, "tum"));
  print_values({{"length", maskslam::path_length(trajectory)}, {"n", double(trajectory.size())}});
  return 0;
}

cv::Mat read_mask(const std::string& path) {
  cv::Mat mask = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (mask.empty()) throw maskslam::InputError("cannot read the image", path);
  return mask;
}

int run_seg(int argc, char** argv) {
  const Arguments arguments = parse(argc, argv, 2, {});
  const auto stem = [](const std::string& path) { return std::filesystem::path(path).stem().string(); };
  std::map<std::string, std::string> predictions;
  for (const std::string& path : maskslam::detail::list_images(arguments.positional[1])) {
    const auto [it, inserted] = predictions.emplace(stem(path), path);
    if (!inserted) throw maskslam::InputError("two predicted masks share the stem of " + it->second, path);
  }
  const std::vector<std::string> truths = maskslam::detail::list_images(arguments.positional[0]);
  if (truths.empty()) throw maskslam::InputError("no mask images in the ground-truth folder", arguments.positional[0]);
  maskslam::SegmentationAccumulator accumulator;
  for (const std::string& truth_path : truths) {
    const auto prediction = predictions.find(stem(truth_path));
    if (prediction == predictions.end()) {
      throw maskslam::InputError("no predicted mask with this name in " + arguments.positional[1], truth_path);
    }
    try {
      accumulator.add(read_mask(truth_path), read_mask(prediction->second));
    } catch (const maskslam::InputError& error) {
      if (!error.file().empty()) throw;
      throw maskslam::InputError(error.what(), truth_path + " vs " + prediction->second);
    }
  }
  const auto mean = accumulator.per_image_mean();
  const auto micro = accumulator.micro();
  print_values({{"iou", mean.iou},
                {"dice", mean.dice},
                {"pixel_accuracy", mean.pixel_accuracy},
                {"micro_iou", micro.iou},
                {"micro_dice", micro.dice},
                {"micro_pixel_accuracy", micro.pixel_accuracy},
                {"n", double(accumulator.images())}});
  return 0;
}

// The extractor settings the SLAM programs would use: the defaults with the settings file's ORBextractor keys.
maskslam::OrbExtractorOptions extractor_options(const Arguments& arguments) {
  const auto settings = arguments.options.find("settings");
  if (settings == arguments.options.end()) return {};
  return maskslam::apply_settings(maskslam::read_settings(settings->second), {}).extractor;
}

int run_twin(int argc, char** argv) {
  const Arguments arguments = parse(argc, argv, 2, {"every", "settings"});
  const double every = arguments.number("every", 10);
  if (every < 1 || every != std::floor(every)) throw maskslam::UsageError("--every needs a positive whole number");
  maskslam::OrbExtractorOptions filled_options = extractor_options(arguments);
  filled_options.mask_fill = true;
  maskslam::OrbExtractorOptions unfilled_options = filled_options;
  unfilled_options.mask_fill = false;
  const maskslam::OrbExtractor filled(filled_options);
  const maskslam::OrbExtractor unfilled(unfilled_options);
  maskslam::TumSequence twin(arguments.positional[0]);
  maskslam::TumSequence dynamic(arguments.positional[1]);
  if (twin.size() != dynamic.size()) {
    throw maskslam::InputError("the twin has " + std::to_string(twin.size()) + " frames, the dynamic world " +
                               std::to_string(dynamic.size()), arguments.positional[1]);
  }
  double keypoints = 0, missing = 0, changed = 0, missing_unfilled = 0, changed_unfilled = 0, frames = 0;
  for (std::size_t index = 0; index < dynamic.size(); ++index) {
    const std::optional<maskslam::SequenceFrame> a = twin.next();
    const std::optional<maskslam::SequenceFrame> b = dynamic.next();
    if (!a || !b) break;
    if (index % static_cast<std::size_t>(every) != 0) continue;
    if (b->mask.empty()) throw maskslam::InputError("the dynamic world has no mask for this frame", b->source);
    const maskslam::FeatureDifference with_fill =
        maskslam::compare_features(filled.extract(a->image, b->mask), filled.extract(b->image, b->mask));
    const maskslam::FeatureDifference without_fill =
        maskslam::compare_features(unfilled.extract(a->image, b->mask), unfilled.extract(b->image, b->mask));
    keypoints += with_fill.compared;
    missing += with_fill.missing;
    changed += with_fill.changed;
    missing_unfilled += without_fill.missing;
    changed_unfilled += without_fill.changed;
    ++frames;
  }
  if (frames == 0) throw maskslam::InputError("no frames to compare", arguments.positional[1]);
  print_values({{"keypoints", keypoints / frames},
                {"missing", missing / frames},
                {"changed", changed / frames},
                {"missing_unfilled", missing_unfilled / frames},
                {"changed_unfilled", changed_unfilled / frames},
                {"n", frames}});
  return 0;
}

}  // namespace

// Micro-averaged IoU (the dataset's summed counts) of masks carried 1..A frames, per age: how well a mask
// computed on an earlier frame stands for the current one.
int run_carry(int argc, char** argv) {
  const Arguments arguments = parse(argc, argv, 1, {"method", "grow", "ages", "every", "flow-scale"});
  const std::string method = arguments.option("method", {"hold", "flow"}, "flow");
  const double ages = arguments.number("ages", 10);
  const double every = arguments.number("every", 10);
  if (ages < 1 || ages > 100 || ages != std::floor(ages)) throw maskslam::UsageError("--ages needs a whole number 1..100");
  if (every < 1 || every != std::floor(every)) throw maskslam::UsageError("--every needs a positive whole number");
  maskslam::MaskCarrierOptions options;
  options.method = method == "hold" ? maskslam::MaskCarry::Hold : maskslam::MaskCarry::Flow;
  options.grow_per_frame = arguments.number("grow", options.grow_per_frame);
  options.flow_scale = arguments.number("flow-scale", options.flow_scale);
  maskslam::MaskCarrier carrier(options);
  maskslam::TumSequence sequence(arguments.positional[0]);
  std::vector<maskslam::SequenceFrame> frames;
  while (auto frame = sequence.next()) {
    if (frame->mask.empty()) throw maskslam::InputError("the dataset has no mask for this frame", frame->source);
    frames.push_back(std::move(*frame));
  }
  const auto max_age = static_cast<std::size_t>(ages);
  std::vector<maskslam::ConfusionCounts> counts(max_age + 1);
  std::size_t sources = 0;
  for (std::size_t s = 0; s + max_age < frames.size(); s += static_cast<std::size_t>(every)) {
    ++sources;
    for (std::size_t age = 0; age <= max_age; ++age) {
      const cv::Mat carried = carrier.carry(frames[s].mask, frames[s].image, frames[s + age].image, int(age));
      counts[age] += maskslam::count_confusion(frames[s + age].mask, carried);
    }
  }
  if (sources == 0) throw maskslam::InputError("fewer frames than --ages + 1", arguments.positional[0]);
  std::vector<std::pair<std::string, double>> values;
  for (std::size_t age = 0; age <= max_age; ++age) {
    values.emplace_back("iou" + std::to_string(age), maskslam::segmentation_scores(counts[age]).iou);
  }
  // What matters most for rejection: the share of the truly moving pixels the carried mask still covers.
  for (std::size_t age = 0; age <= max_age; ++age) {
    const auto& c = counts[age];
    const double moving = double(c.true_positive + c.false_negative);
    values.emplace_back("recall" + std::to_string(age), moving > 0 ? double(c.true_positive) / moving : 1.0);
  }
  values.emplace_back("n", double(sources));
  print_values(values);
  return 0;
}

int run_place(int argc, char** argv) {
  const Arguments arguments = parse(argc, argv, 2, {"keyframe-every", "within"});
  const double every = arguments.number("keyframe-every", 10);
  const double within = arguments.number("within", 15);
  if (every < 2 || every > 1e6 || every != std::floor(every)) {
    throw maskslam::UsageError("--keyframe-every needs a whole number 2..1000000");
  }
  if (within < 0) throw maskslam::UsageError("--within needs a number >= 0");
  const maskslam::Vocabulary vocabulary = maskslam::Vocabulary::load(arguments.positional[0]);
  maskslam::AnySequence sequence = maskslam::open_dataset(arguments.positional[1]);
  const maskslam::OrbExtractor extractor;
  const auto step = static_cast<long>(every);
  maskslam::KeyframeDatabase database;
  std::vector<std::pair<long, maskslam::BowVector>> keyframes, queries;
  for (long index = 0; auto frame = sequence.next(); ++index) {
    if (index % step != 0 && index % step != step / 2) continue;
    maskslam::BowVector bag = vocabulary.transform(extractor.extract(frame->image).descriptors);
    if (index % step == 0) {
      database.add(maskslam::KeyFrameId(index), bag);
      keyframes.emplace_back(index, std::move(bag));
    } else {
      queries.emplace_back(index, std::move(bag));
    }
  }
  if (queries.empty()) throw maskslam::InputError("fewer frames than --keyframe-every / 2 + 1", arguments.positional[1]);
  const auto no_neighbours = [](maskslam::KeyFrameId) { return std::vector<maskslam::KeyFrameId>{}; };
  std::size_t top1 = 0, top10 = 0, candidates = 0, margins = 0;
  double margin_sum = 0.0;
  for (const auto& [index, bag] : queries) {
    // How clearly the place stands out: the best right keyframe's score over the best wrong one's.
    double right = 0.0, wrong = 0.0;
    for (const auto& [keyframe, keyframe_bag] : keyframes) {
      double& best = std::abs(double(keyframe - index)) <= within ? right : wrong;
      best = std::max(best, maskslam::bow_similarity(bag, keyframe_bag));
    }
    if (wrong > 0.0) {
      margin_sum += right / wrong;
      ++margins;
    }
    const auto found = database.relocalisation_candidates(bag, no_neighbours);
    candidates += found.size();
    for (std::size_t k = 0; k < found.size() && k < 10; ++k) {
      if (std::abs(double(found[k].keyframe) - double(index)) > within) continue;
      top1 += k == 0;
      ++top10;
      break;
    }
  }
  const double n = double(queries.size());
  print_values({{"top1", double(top1) / n}, {"top10", double(top10) / n}, {"candidates", double(candidates) / n},
                {"margin", margins > 0 ? margin_sum / double(margins) : std::nan("")},
                {"n", n}});
  return 0;
}

int main(int argc, char** argv) {
  try {
    if (argc < 2) throw maskslam::UsageError("missing command");
    const std::string command = argv[1];
    if (command == "ate") return run_ate(argc, argv);
    if (command == "rpe") return run_rpe(argc, argv);
    if (command == "jerk") return run_jerk(argc, argv);
    if (command == "seg") return run_seg(argc, argv);
    if (command == "length") return run_length(argc, argv);
    if (command == "twin") return run_twin(argc, argv);
    if (command == "carry") return run_carry(argc, argv);
    if (command == "place") return run_place(argc, argv);
    if (command == "-h" || command == "--help" || command == "help") {
      std::cout << kUsage;
      return 0;
    }
    throw maskslam::UsageError("unknown command '" + command + "'");
  } catch (const maskslam::UsageError& error) {
    std::cerr << "maskslam-eval: " << error.what() << "\n" << kUsage;
    return 2;
  } catch (const maskslam::InputError& error) {
    std::cerr << "maskslam-eval: " << error.what() << "\n";
    return 1;
  } catch (const std::exception& error) {
    std::cerr << "maskslam-eval: " << error.what() << "\n";
    return 1;
  }
}
