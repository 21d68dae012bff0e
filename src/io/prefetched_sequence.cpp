#include "maskslam/io/prefetched_sequence.hpp"

#include <utility>

#include "maskslam/error.hpp"

namespace maskslam {

struct PrefetchedSequence::Shared {
  /// A frame, the end (neither), or what reading a frame threw.
  struct Item {
    std::optional<SequenceFrame> frame;
    std::exception_ptr error;
    bool end() const { return !frame && !error; }
  };

  Shared(AnySequence s, std::size_t d)
      : source(std::move(s)), depth(d), size(source.size()), ground_truth(source.ground_truth()) {}

  void read(std::stop_token stop) {
    for (;;) {
      {
        std::unique_lock lock(mutex);
        // The wait gives the predicate's value once a stop is requested, so the stop is asked for itself.
        if (!changed.wait(lock, stop, [&] { return queue.size() < depth; }) || stop.stop_requested()) return;
      }
      Item item;
      try {
        item.frame = source.next();
      } catch (...) {
        item.error = std::current_exception();
      }
      const bool end = item.end();
      {
        std::lock_guard lock(mutex);
        queue.push_back(std::move(item));
      }
      changed.notify_all();
      if (end) return;
    }
  }

  AnySequence source;  // read by the reader thread only, once it runs
  const std::size_t depth;
  const std::optional<std::size_t> size;
  const Trajectory ground_truth;
  std::mutex mutex;
  std::condition_variable_any changed;
  std::deque<Item> queue;
};

PrefetchedSequence::PrefetchedSequence(AnySequence source, std::size_t depth) {
  if (depth < 1 || depth > 64) throw InputError("PrefetchedSequence: depth must be in 1..64");
  shared_ = std::make_unique<Shared>(std::move(source), depth);
  reader_ = std::jthread([shared = shared_.get()](std::stop_token stop) { shared->read(stop); });
}

PrefetchedSequence::~PrefetchedSequence() {
  if (!reader_.joinable()) return;  // moved from
  reader_.request_stop();
  reader_.join();
}

PrefetchedSequence::PrefetchedSequence(PrefetchedSequence&&) noexcept = default;

std::optional<SequenceFrame> PrefetchedSequence::next() {
  std::unique_lock lock(shared_->mutex);
  shared_->changed.wait(lock, [&] { return !shared_->queue.empty(); });
  // The end stays queued: every later call sees it too.
  if (shared_->queue.front().end()) return std::nullopt;
  Shared::Item item = std::move(shared_->queue.front());
  shared_->queue.pop_front();
  lock.unlock();
  shared_->changed.notify_all();
  if (item.error) std::rethrow_exception(item.error);
  return std::move(item.frame);
}

std::optional<std::size_t> PrefetchedSequence::size() const { return shared_->size; }

Trajectory PrefetchedSequence::ground_truth() const { return shared_->ground_truth; }

}  // namespace maskslam
