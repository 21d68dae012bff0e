#pragma once

/// The composition users instantiate: a segmenter marks untrusted pixels, a rejector drops keypoints on
/// them, and the monocular core tracks and maps the rest with the backend's bundle adjustment.
///
///   using Slam = maskslam::System<maskslam::GroundTruthMasks, maskslam::MaskRejector, maskslam::CeresBackend>;
///   Slam slam(camera, config);
///   while (auto frame = sequence.next()) {
///     const maskslam::TrackResult r = slam.track(*frame);
///     if (r.state == maskslam::TrackingState::Lost) std::cerr << r.reason << "\n";
///   }
///   slam.finish();
///   maskslam::write_tum_trajectory("trajectory.txt", slam.trajectory());
///
/// With config.deterministic the whole pipeline runs inline on the calling thread and a run is
/// bit-for-bit repeatable; by default local mapping and then loop closing run on their own thread, one
/// keyframe after the other, a closed loop's global bundle adjustment on a third (merged when it is done),
/// and segmentation beside feature extraction.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <exception>
#include <future>
#include <memory>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>
#include <stop_token>
#include <thread>
#include <vector>

#include "maskslam/concepts/backend.hpp"
#include "maskslam/concepts/rejector.hpp"
#include "maskslam/concepts/segmenter.hpp"
#include "maskslam/concepts/sequence.hpp"
#include "maskslam/error.hpp"
#include "maskslam/features/orb_extractor.hpp"
#include "maskslam/geometry/camera.hpp"
#include "maskslam/place/vocabulary.hpp"
#include "maskslam/segment/mask_ops.hpp"
#include "maskslam/slam/elapsed.hpp"
#include "maskslam/slam/backend_ref.hpp"
#include "maskslam/slam/frame.hpp"
#include "maskslam/slam/local_mapper.hpp"
#include "maskslam/slam/loop_closer.hpp"
#include "maskslam/slam/map.hpp"
#include "maskslam/slam/map_file.hpp"
#include "maskslam/slam/segmentation_worker.hpp"
#include "maskslam/slam/system_options.hpp"
#include "maskslam/slam/track_result.hpp"
#include "maskslam/slam/tracker.hpp"
#include "maskslam/trajectory.hpp"

namespace maskslam {

namespace detail {

/// Validates an image handed to System::track; throws InputError naming what is wrong.
void check_track_input(const cv::Mat& image, double timestamp, const PinholeCamera& camera,
                       std::optional<double> previous_timestamp);
/// Keeps the keypoints the rejector kept and fills the frame's undistorted and normalized coordinates,
/// colours and search grid.
Frame build_frame(const cv::Mat& image, const OrbFeatures& features, const std::vector<bool>& keep,
                  const PinholeCamera& camera, std::uint64_t index, double timestamp);

}  // namespace detail

template <class S, class R, class B>
class System {
  static_assert(check_segmenter<S>(), "System<S, R, B>: S must model maskslam::Segmenter (concepts/segmenter.hpp)");
  static_assert(check_feature_rejector<R>(),
                "System<S, R, B>: R must model maskslam::FeatureRejector (concepts/rejector.hpp)");
  static_assert(check_backend<B>(), "System<S, R, B>: B must model maskslam::Backend (concepts/backend.hpp)");

 public:
  using SegmenterType = S;
  using RejectorType = R;
  using BackendType = B;

  /// Throws InputError when the camera fails PinholeCamera::validate() or the configuration
  /// SystemOptions::validate(), the extractor options are invalid, or the vocabulary cannot be loaded.
  System(const PinholeCamera& camera, const SystemOptions& config, S segmenter = {}, R rejector = {}, B backend = {})
      : camera_(validated(camera)),
        options_(validated(config)),
        segmenter_(std::move(segmenter)),
        rejector_(std::move(rejector)),
        backend_(std::move(backend)),
        extractor_(extractor_options(config)),
        init_extractor_(initialisation_extractor(config)),
        vocabulary_(Vocabulary::load(config.vocabulary_path.empty() ? default_vocabulary_path() : config.vocabulary_path)),
        map_(config.extractor.scale_factor, config.extractor.n_levels, &vocabulary_),
        tracker_(map_, camera_, options_, BackendRef(backend_)),
        mapper_(map_, camera_, options_.mapper, BackendRef(backend_)),
        loop_closer_(map_, camera_, options_.loop, BackendRef(backend_), !options_.deterministic),
        carrier_(options_.mask_carrier) {
    mapper_.set_cull_callback([this](const KeyFrame& culled, const Map& map) { tracker_.reanchor(culled, map); });
    loop_closer_.set_correction_callback([this](const Map& map) {
      tracker_.follow_map(map);
      ++map_corrections_;
    });
    if (!options_.deterministic) worker_ = std::thread([this] { run_mapper(); });
    if (options_.asynchronous_segmentation) segmentation_ = std::make_unique<detail::SegmentationWorker<S>>(segmenter_);
  }

  System(const System&) = delete;
  System& operator=(const System&) = delete;
  ~System() {
    stop_mapper();
    segmentation_.reset();
  }

  /// Tracks one image (CV_8UC1 or CV_8UC3 BGR, of the camera's size; timestamps in seconds, increasing).
  /// `ground_truth_mask` is what GroundTruthMasks hands on. Throws InputError for an image or timestamp
  /// that breaks these rules, or once finish() has been called; a frame that cannot be tracked (blank,
  /// every keypoint rejected) is reported as Lost or Initializing with the reason, never thrown. What the
  /// mapper thread threw (a backend's error, say) is rethrown here, and by every later call: the map and
  /// trajectory stay readable, but the run cannot go on.
  TrackResult track(const cv::Mat& image, double timestamp, const cv::Mat* ground_truth_mask = nullptr) {
    const auto start = std::chrono::steady_clock::now();
    rethrow_worker_error();
    // After finish() the mapper thread is gone: keyframes would queue unmapped and the map stop growing.
    if (finished_) throw InputError("System::track: the run is finished (finish() was called); start a new System");
    detail::check_track_input(image, timestamp, camera_, previous_timestamp_);
    previous_timestamp_ = timestamp;

    const SegmentationInput input{image, timestamp, ground_truth_mask};
    cv::Mat mask;
    OrbFeatures features;
    double segmentation_ms = 0.0;
    double extraction_ms = 0.0;
    OrbExtractor& extractor = tracker_.state() == TrackingState::Initializing ? init_extractor_ : extractor_;
    if (options_.deterministic) {
      auto t = std::chrono::steady_clock::now();
      mask = mask_for(input);
      segmentation_ms = detail::milliseconds_since(t);
      t = std::chrono::steady_clock::now();
      features = extractor.extract(image, extraction_mask(mask));
      extraction_ms = detail::milliseconds_since(t);
    } else {
      auto segmentation = std::async(std::launch::async, [&] {
        const auto t = std::chrono::steady_clock::now();
        cv::Mat m = mask_for(input);
        return std::make_pair(m, detail::milliseconds_since(t));
      });
      auto t = std::chrono::steady_clock::now();
      const OrbDetection detection = extractor.detect(image);
      extraction_ms = detail::milliseconds_since(t);
      std::tie(mask, segmentation_ms) = segmentation.get();
      t = std::chrono::steady_clock::now();
      features = extractor.extract(detection, extraction_mask(mask));
      extraction_ms += detail::milliseconds_since(t);
    }

    RejectionContext context;
    context.image_size = image.size();
    context.mask = mask;
    context.descriptors = features.descriptors;
    context.previous_keypoints = previous_features_.keypoints;
    context.previous_descriptors = previous_features_.descriptors;
    const std::vector<bool> keep = rejector_.keep(features.keypoints, context);

    const auto tracking_start = std::chrono::steady_clock::now();
    Frame frame = detail::build_frame(image, features, keep, camera_, frame_index_++, timestamp);
    previous_features_ = std::move(features);
    TrackResult result =
        tracker_.track(frame, mapper_idle(), [this](const Frame& tracked) { return mapper_.insert_keyframe(tracked); });
    result.corners_detected = frame.corners_detected;
    result.corners_masked = frame.corners_masked;
    if (result.keyframe_deferred) {
      std::lock_guard lock(queue_mutex_);
      refinement_stop_.request_stop();
    }
    const std::optional<KeyFrameId> keyframe = result.keyframe;
    result.tracking_ms = detail::milliseconds_since(tracking_start);
    if (keyframe && options_.deterministic) {
      const auto mapping_start = std::chrono::steady_clock::now();
      mapper_.map_keyframe(*keyframe);
      result.loop_closed = loop_closer_.process(*keyframe);
      result.mapping_ms = detail::milliseconds_since(mapping_start);
    } else if (keyframe) {
      std::unique_lock lock(queue_mutex_);
      queue_.push_back(*keyframe);
      ++keyframes_handed_;
      queue_changed_.notify_one();
      // The frames after a keyframe track against its new points; a frame that tracked many loses little
      // going on without them (SystemOptions::new_points_wait_below).
      if (options_.wait_for_new_points && result.tracked_points < options_.new_points_wait_below) {
        const auto wait_start = std::chrono::steady_clock::now();
        points_added_.wait(lock, [this] { return keyframes_with_points_ == keyframes_handed_ || worker_error_; });
        result.mapper_wait_ms = detail::milliseconds_since(wait_start);
      }
      if (worker_error_) std::rethrow_exception(worker_error_);
    }
    result.segmentation_ms = segmentation_ms;
    result.mask_source = mask_kind_;
    if (mask_kind_ != MaskSource::Fallback) {
      result.mask_age_frames = int(frame.index - mask_source_.index);
      result.mask_age_s = timestamp - mask_source_.timestamp;
    }
    result.extraction_ms = extraction_ms;
    result.map_corrections = map_corrections_;
    result.total_ms = detail::milliseconds_since(start);
    return result;
  }

  /// Tracks a Sequence frame, handing its ground-truth mask (if any) to the segmenter.
  TrackResult track(const SequenceFrame& frame) {
    return track(frame.image, frame.timestamp, frame.mask.empty() ? nullptr : &frame.mask);
  }

  /// Waits for the mapper to finish its queue, stops it and runs the final global bundle adjustment.
  /// Call once at the end of a run, before reading the map or the trajectory for evaluation. After the
  /// mapper thread failed it rethrows that error instead (no global adjustment on a map it left half done).
  void finish() {
    stop_mapper();
    const bool first = !finished_;
    finished_ = true;
    rethrow_worker_error();
    loop_closer_.finish();
    if (options_.global_ba_at_finish && first && !tracker_.map_fixed()) mapper_.optimize_global();
  }

  /// Starts from a map written by save_map(), before the first frame. Localisation tracks against the
  /// fixed map: every frame relocalises until one is found, no keyframe or point is added, and finish()
  /// runs no global adjustment. Continuation relocalises the same way, then maps on (loop closing can tie
  /// the new keyframes to the old). InputError naming the file for a missing, corrupt or incompatible map
  /// (another camera, scale pyramid or vocabulary), or when frames were tracked already; nothing changes then.
  void load_map(const std::string& path, LoadedMapUse use) {
    if (frame_index_ != 0 || finished_) throw InputError("System::load_map: a map is loaded before the first frame", path);
    std::lock_guard lock(map_.mutex());
    if (map_.keyframe_count() != 0) throw InputError("System::load_map: the map is not empty", path);
    MapFileExtras extras = maskslam::load_map(path, map_, &camera_);
    loop_closer_.restore_loop_edges(std::move(extras.loop_edges));
    tracker_.start_in_loaded_map(use == LoadedMapUse::Localisation);
  }
  /// Writes the map, atomically, for load_map(); call after finish() for the final map. InputError when
  /// the file cannot be written.
  void save_map(const std::string& path) const {
    std::lock_guard lock(map_.mutex());
    maskslam::save_map(path, map_, {camera_, loop_closer_.loop_edges()});
  }

  /// The map. While the mapper thread runs, hold map().mutex() when reading it.
  const Map& map() const { return map_; }
  /// Every frame tracked in the current map: T_world_camera (map frame, monocular scale), following the
  /// keyframes' latest poses.
  Trajectory trajectory() const { return tracker_.trajectory(); }
  /// The maps set aside after relocalisation kept failing (TrackerOptions::new_map_after_lost_seconds),
  /// oldest first; each in its own frame and scale. The current map is trajectory() and map().
  std::vector<SetAsideMap> set_aside_maps() const { return tracker_.set_aside_maps(); }
  /// The keyframes' T_world_camera in timestamp order.
  Trajectory keyframe_trajectory() const {
    std::lock_guard lock(map_.mutex());
    return map_.keyframe_trajectory();
  }
  TrackingState state() const { return tracker_.state(); }
  std::optional<std::uint64_t> initialization_frame() const { return tracker_.initialization_frame(); }
  const PinholeCamera& camera() const { return camera_; }
  const SystemOptions& options() const { return options_; }
  const LocalMapper& mapper() const { return mapper_; }
  /// The loops closed so far. While the mapper thread runs, hold map().mutex() when reading it.
  const LoopCloser& loop_closer() const { return loop_closer_; }

  S& segmenter() { return segmenter_; }
  R& rejector() { return rejector_; }
  B& backend() { return backend_; }

 private:
  static const PinholeCamera& validated(const PinholeCamera& camera) {
    camera.validate();
    return camera;
  }
  static const SystemOptions& validated(const SystemOptions& config) {
    config.validate();
    return config;
  }
  // Deterministic, extraction stays on the calling thread with everything else (the keypoints are the same).
  static OrbExtractorOptions extractor_options(const SystemOptions& config) {
    OrbExtractorOptions options = config.extractor;
    options.parallel_levels = options.parallel_levels && !config.deterministic;
    return options;
  }
  static OrbExtractorOptions initialisation_extractor(const SystemOptions& config) {
    OrbExtractorOptions options = extractor_options(config);
    // Capped, so that a budget the extractor accepts is not refused once multiplied.
    options.n_features = static_cast<int>(
        std::min<long>(static_cast<long>(options.n_features) * config.init_feature_factor, kMaxOrbFeatures));
    return options;
  }

  // The frame's mask: the segmenter's, or a carried one; past max_mask_age_s the fallback's or a grown one.
  cv::Mat mask_for(const SegmentationInput& input) {
    cv::Mat mask = newest_mask(input);
    mask_kind_ = mask_source_.index == frame_index_ ? MaskSource::Segmented : MaskSource::Carried;
    const bool stale = mask_kind_ == MaskSource::Carried && options_.max_mask_age_s > 0 &&
                       input.timestamp - mask_source_.timestamp > options_.max_mask_age_s;
    if (!stale) return mask;
    if constexpr (ProvidesFallbackSegmentation<S>) {
      if (cv::Mat own = segmenter_.segment_fallback(input); !own.empty()) {
        mask_kind_ = MaskSource::Fallback;
        return own;
      }
    }
    mask_kind_ = MaskSource::StaleGrown;
    cv::Mat grown = mask.clone();  // the carrier may hand back the stored mask itself
    detail::morph(grown, cv::MORPH_DILATE, options_.stale_mask_grow);
    return grown;
  }

  // The segmenter's mask on every segment_every-th frame, and on the frames between the last one carried to
  // them. With segment_every 1 the segmenter's mask is all there is, as it was before carrying existed.
  cv::Mat newest_mask(const SegmentationInput& input) {
    if (segmentation_) {
      typename detail::SegmentationWorker<S>::Mask newest = segmentation_->submit(input, frame_index_);
      mask_source_.index = newest.index;
      mask_source_.timestamp = newest.timestamp;
      const int age = int(frame_index_ - newest.index);
      return age == 0 ? newest.mask : carrier_.carry(newest.mask, newest.image, input.image, age);
    }
    const bool segment_now = options_.segment_every <= 1 || frame_index_ % std::uint64_t(options_.segment_every) == 0 ||
                             mask_source_.mask.empty();
    if (segment_now) {
      cv::Mat mask = segmenter_.segment(input);
      mask_source_ = {options_.segment_every > 1 ? mask : cv::Mat(),
                      options_.segment_every > 1 ? input.image.clone() : cv::Mat(), frame_index_, input.timestamp};
      return mask;
    }
    return carrier_.carry(mask_source_.mask, mask_source_.image, input.image,
                          int(frame_index_ - mask_source_.index));
  }

  cv::Mat extraction_mask(const cv::Mat& mask) const {
    if constexpr (ProvidesExtractionMask<R>) {
      if (options_.extract_with_mask && !mask.empty()) return rejector_.extraction_mask(mask);
    }
    return cv::Mat();
  }

  bool mapper_idle() {
    if (options_.deterministic) return true;
    std::lock_guard lock(queue_mutex_);
    return queue_.empty() && !mapper_busy_;
  }

  void rethrow_worker_error() {
    std::lock_guard lock(queue_mutex_);
    if (worker_error_) std::rethrow_exception(worker_error_);
  }

  // An exception must not leave the thread (std::terminate): it is kept for the caller's next call, and a
  // track() waiting for this keyframe's points is woken.
  void run_mapper() {
    try {
      map_queued_keyframes();
    } catch (...) {
      std::lock_guard lock(queue_mutex_);
      worker_error_ = std::current_exception();
      mapper_busy_ = false;
      points_added_.notify_all();
    }
  }

  void map_queued_keyframes() {
    std::unique_lock lock(queue_mutex_);
    for (;;) {
      queue_changed_.wait(lock, [this] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;
      const KeyFrameId id = queue_.front();
      queue_.pop_front();
      mapper_busy_ = true;
      refinement_stop_ = std::stop_source();
      const std::stop_token stop = refinement_stop_.get_token();
      lock.unlock();
      mapper_.add_new_points(id);
      lock.lock();
      ++keyframes_with_points_;
      points_added_.notify_one();
      lock.unlock();
      mapper_.refine_around(id, stop);
      loop_closer_.process(id);
      lock.lock();
      mapper_busy_ = false;
    }
  }

  void stop_mapper() {
    if (!worker_.joinable()) return;
    {
      std::lock_guard lock(queue_mutex_);
      stop_ = true;
      queue_changed_.notify_one();
    }
    worker_.join();
  }

  PinholeCamera camera_;
  SystemOptions options_;
  S segmenter_;
  R rejector_;
  B backend_;
  OrbExtractor extractor_;
  OrbExtractor init_extractor_;
  Vocabulary vocabulary_;
  Map map_;
  Tracker tracker_;
  LocalMapper mapper_;
  LoopCloser loop_closer_;
  OrbFeatures previous_features_;
  /// The last mask the segmenter made, the image and frame it was made on (segment_every > 1 keeps them).
  struct SegmentedFrame {
    cv::Mat mask;
    cv::Mat image;
    std::uint64_t index = 0;
    double timestamp = 0.0;
  };
  SegmentedFrame mask_source_;
  /// Where the last frame's mask came from (mask_for()).
  MaskSource mask_kind_ = MaskSource::Segmented;
  MaskCarrier carrier_;
  /// The segmenter's own thread, with asynchronous_segmentation; stopped before the segmenter goes.
  std::unique_ptr<detail::SegmentationWorker<S>> segmentation_;
  std::optional<double> previous_timestamp_;
  std::uint64_t frame_index_ = 0;
  bool finished_ = false;
  /// Loop corrections (and merged global BAs) applied so far; the loop closer's thread adds to it.
  std::atomic<int> map_corrections_ = 0;

  std::thread worker_;
  std::mutex queue_mutex_;
  std::condition_variable queue_changed_;
  std::condition_variable points_added_;
  /// Keyframes handed to the mapper thread, and those whose new points it has added.
  std::uint64_t keyframes_handed_ = 0;
  std::uint64_t keyframes_with_points_ = 0;
  std::deque<KeyFrameId> queue_;
  bool mapper_busy_ = false;
  /// Stops the local bundle adjustment of the keyframe being mapped, when a frame needs a keyframe.
  std::stop_source refinement_stop_;
  bool stop_ = false;
  /// What escaped the mapper thread, if anything; it ends the thread.
  std::exception_ptr worker_error_;
};

}  // namespace maskslam
