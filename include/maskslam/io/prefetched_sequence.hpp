#pragma once

// Reading ahead: a Sequence that reads the next frames of another on a thread of its own while the caller
// tracks the current one. Decoding a 640x480 PNG and its mask takes about 10 ms, a third of a 30 frames/s
// budget, and tracking leaves a core idle part of the time. Frames and the errors the source throws come
// out in the source's order, so a run over it is a run over the source.
//
//   maskslam::AnySequence sequence(maskslam::PrefetchedSequence(maskslam::open_dataset(spec)));

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <stop_token>
#include <thread>

#include "maskslam/io/dataset.hpp"

namespace maskslam {

class PrefetchedSequence {
 public:
  /// Starts reading `source` at once, keeping up to `depth` frames (1..64; InputError otherwise) ahead.
  explicit PrefetchedSequence(AnySequence source, std::size_t depth = 2);
  /// Stops the reader; a read in progress is finished first.
  ~PrefetchedSequence();
  PrefetchedSequence(PrefetchedSequence&&) noexcept;
  // No assignment: the reader of the sequence assigned over would outlive the state it reads.
  PrefetchedSequence& operator=(PrefetchedSequence&&) = delete;

  /// The source's next frame, or its end (std::nullopt, ever after), or the exception its next() threw
  /// for that frame (the frame after it comes with the following call, as from the source).
  std::optional<SequenceFrame> next();
  /// The source's, read before the first frame.
  std::optional<std::size_t> size() const;
  Trajectory ground_truth() const;

 private:
  struct Shared;
  std::unique_ptr<Shared> shared_;
  // Declared after shared_, so that it is joined before the state it reads goes.
  std::jthread reader_;
};

static_assert(Sequence<PrefetchedSequence>);

}  // namespace maskslam
