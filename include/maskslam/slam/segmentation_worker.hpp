#pragma once

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <optional>
#include <opencv2/core.hpp>
#include <thread>
#include <utility>

#include "maskslam/concepts/segmenter.hpp"

namespace maskslam::detail {

/// Runs a segmenter on its own thread, always on the newest frame handed to it: a frame it has not begun
/// when a newer one comes is skipped. Tracking takes the newest mask there is and never waits for one,
/// except for the very first.
template <Segmenter S>
class SegmentationWorker {
 public:
  /// The newest mask, with the image and frame it was computed on.
  struct Mask {
    cv::Mat mask;
    cv::Mat image;
    std::uint64_t index = 0;
    double timestamp = 0.0;
  };

  explicit SegmentationWorker(S& segmenter) : segmenter_(segmenter), thread_([this] { run(); }) {}
  SegmentationWorker(const SegmentationWorker&) = delete;
  SegmentationWorker& operator=(const SegmentationWorker&) = delete;
  /// Returns once a segmentation in flight has ended.
  ~SegmentationWorker() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    changed_.notify_all();
    thread_.join();
  }

  /// Hands the frame over (copied) and returns the newest mask. What the segmenter threw on its thread is
  /// rethrown here, and by every later call.
  Mask submit(const SegmentationInput& input, std::uint64_t index) {
    std::unique_lock lock(mutex_);
    if (error_) std::rethrow_exception(error_);
    Job job{input.image.clone(), cv::Mat(), input.ground_truth_mask != nullptr, input.timestamp, index};
    if (input.ground_truth_mask != nullptr) job.ground_truth = input.ground_truth_mask->clone();
    pending_ = std::move(job);
    changed_.notify_all();
    changed_.wait(lock, [this] { return newest_.has_value() || error_; });
    if (error_) std::rethrow_exception(error_);
    return *newest_;
  }

 private:
  struct Job {
    cv::Mat image;
    cv::Mat ground_truth;
    bool has_ground_truth = false;
    double timestamp = 0.0;
    std::uint64_t index = 0;
  };

  void run() {
    for (;;) {
      Job job;
      {
        std::unique_lock lock(mutex_);
        changed_.wait(lock, [this] { return stop_ || pending_.has_value(); });
        if (stop_) return;
        job = std::move(*pending_);
        pending_.reset();
      }
      try {
        const SegmentationInput input{job.image, job.timestamp, job.has_ground_truth ? &job.ground_truth : nullptr};
        cv::Mat mask = segmenter_.segment(input);
        std::lock_guard lock(mutex_);
        newest_ = Mask{std::move(mask), std::move(job.image), job.index, job.timestamp};
      } catch (...) {
        std::lock_guard lock(mutex_);
        error_ = std::current_exception();
      }
      changed_.notify_all();
      std::lock_guard lock(mutex_);
      if (error_) return;
    }
  }

  S& segmenter_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::optional<Job> pending_;
  std::optional<Mask> newest_;
  std::exception_ptr error_;
  bool stop_ = false;
  std::thread thread_;  // last: it starts once everything it uses exists
};

}  // namespace maskslam::detail
