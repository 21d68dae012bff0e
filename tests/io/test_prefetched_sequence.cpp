#include <catch2/catch.hpp>

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/io/prefetched_sequence.hpp"

using namespace maskslam;
using namespace std::chrono_literals;

namespace {

// How often a source was asked for a frame, shared with the test while the reader thread asks.
class CallCount {
 public:
  void bump() {
    {
      std::lock_guard lock(mutex_);
      ++calls_;
    }
    changed_.notify_all();
  }
  // Whether the count reached `target` within `limit` (a generous bound: a guard against a hang, not a timing).
  bool reaches(int target, std::chrono::milliseconds limit = 30s) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, limit, [&] { return calls_ >= target; });
  }
  int calls() {
    std::lock_guard lock(mutex_);
    return calls_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  int calls_ = 0;
};

// Frames 0..count-1 (timestamp i, every pixel i), an InputError for the indices in `bad`, each read taking
// `delay`.
struct ScriptedSequence {
  int count = 0;
  std::set<int> bad;
  std::shared_ptr<CallCount> calls = std::make_shared<CallCount>();
  std::chrono::milliseconds delay{0};
  int index = 0;

  std::optional<SequenceFrame> next() {
    calls->bump();
    std::this_thread::sleep_for(delay);
    if (index >= count) return std::nullopt;
    const int i = index++;
    if (bad.contains(i)) throw InputError("frame " + std::to_string(i) + " is unreadable");
    SequenceFrame frame;
    frame.image = cv::Mat(4, 6, CV_8UC1, cv::Scalar(i));
    frame.timestamp = double(i);
    return frame;
  }
  std::size_t size() const { return std::size_t(count); }
  Trajectory ground_truth() const { return {{0.5, SE3d()}}; }
};

ScriptedSequence scripted(int count, std::set<int> bad = {}, std::chrono::milliseconds delay = 0ms) {
  ScriptedSequence sequence;
  sequence.count = count;
  sequence.bad = std::move(bad);
  sequence.delay = delay;
  return sequence;
}

// What each next() gave until the end: a frame's timestamp and first pixel, or the error's message.
using Outcome = std::variant<std::pair<double, int>, std::string>;

template <class S>
std::vector<Outcome> read_all(S& sequence) {
  std::vector<Outcome> outcomes;
  for (;;) {
    try {
      const std::optional<SequenceFrame> frame = sequence.next();
      if (!frame) return outcomes;
      outcomes.emplace_back(std::pair(frame->timestamp, int(frame->image.at<std::uint8_t>(0, 0))));
    } catch (const InputError& e) {
      outcomes.emplace_back(std::string(e.what()));
    }
  }
}

}  // namespace

TEST_CASE("A prefetched sequence gives the source's frames and errors in the source's order, then its end ever after",
          "[io][prefetch][threaded]") {
  const ScriptedSequence script = scripted(12, {0, 4, 5, 11});
  ScriptedSequence direct = script;
  const std::vector<Outcome> expected = read_all(direct);
  REQUIRE(expected.size() == 12);
  REQUIRE(std::holds_alternative<std::string>(expected[4]));

  for (std::size_t depth : {std::size_t(1), std::size_t(2), std::size_t(5), std::size_t(64)}) {
    PrefetchedSequence prefetched(AnySequence(ScriptedSequence(script)), depth);
    CHECK(prefetched.size() == std::optional<std::size_t>(12));
    REQUIRE(prefetched.ground_truth().size() == 1);
    CHECK(prefetched.ground_truth().front().timestamp == 0.5);
    CHECK(read_all(prefetched) == expected);
    for (int i = 0; i < 3; ++i) CHECK_FALSE(prefetched.next());
  }
  // Wrapped again as an AnySequence, as the programs use it.
  AnySequence any{PrefetchedSequence(AnySequence(ScriptedSequence(script)))};
  CHECK(read_all(any) == expected);
}

TEST_CASE("A prefetched sequence reads ahead while the caller holds a frame, no further than its depth",
          "[io][prefetch][threaded]") {
  ScriptedSequence script = scripted(100);
  const std::shared_ptr<CallCount> calls = script.calls;
  PrefetchedSequence prefetched(AnySequence(std::move(script)), 3);
  REQUIRE(calls->reaches(3));  // nobody asked for a frame yet
  std::this_thread::sleep_for(100ms);
  CHECK(calls->calls() == 3);
  REQUIRE(prefetched.next()->timestamp == 0.0);
  CHECK(calls->reaches(4));
  std::this_thread::sleep_for(100ms);
  CHECK(calls->calls() == 4);
}

TEST_CASE("A prefetched sequence stops its reader when it goes, with frames unread or a read in progress",
          "[io][prefetch][threaded]") {
  SECTION("an endless source, the queue full") {
    ScriptedSequence script = scripted(1 << 30);
    const std::shared_ptr<CallCount> calls = script.calls;
    {
      PrefetchedSequence prefetched(AnySequence(std::move(script)), 2);
      REQUIRE(calls->reaches(2));
    }
    CHECK(calls->calls() == 2);
  }
  SECTION("a slow source, mid-read") {
    ScriptedSequence script = scripted(1 << 30, {}, 200ms);
    const std::shared_ptr<CallCount> calls = script.calls;
    {
      PrefetchedSequence prefetched(AnySequence(std::move(script)), 4);
      REQUIRE(prefetched.next()->timestamp == 0.0);
    }
    // The read in progress ends and no other starts.
    const int at_end = calls->calls();
    std::this_thread::sleep_for(300ms);
    CHECK(calls->calls() == at_end);
  }
  SECTION("moved from, the moved-to one reads on") {
    PrefetchedSequence first(AnySequence(scripted(5)), 2);
    PrefetchedSequence second(std::move(first));
    CHECK(read_all(second).size() == 5);
  }
}

TEST_CASE("A prefetched sequence's depth is 1..64", "[io][prefetch]") {
  CHECK_THROWS_AS(PrefetchedSequence(AnySequence(scripted(1)), 0), InputError);
  CHECK_THROWS_AS(PrefetchedSequence(AnySequence(scripted(1)), 65), InputError);
}
