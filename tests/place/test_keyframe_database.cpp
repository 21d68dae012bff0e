#include <catch2/catch.hpp>
#include <map>

#include "../support/small_worlds.hpp"
#include "maskslam/features/orb_extractor.hpp"
#include "maskslam/place/keyframe_database.hpp"
#include "maskslam/sim/world.hpp"

using namespace maskslam;

namespace {

BowVector uniform_bag(const std::vector<WordId>& words) {
  BowVector bow;
  for (WordId w : words) bow.words.emplace_back(w, 1.0 / double(words.size()));
  return bow;
}

const auto no_neighbours = [](KeyFrameId) { return std::vector<KeyFrameId>{}; };

}  // namespace

TEST_CASE("Only keyframes sharing most of the query's words are scored", "[keyframe_database]") {
  KeyframeDatabase database;
  database.add(1, uniform_bag({1, 2, 3, 4, 5}));
  database.add(2, uniform_bag({1, 2, 3, 4, 9}));
  database.add(3, uniform_bag({1, 2, 3, 10, 11}));
  database.add(4, uniform_bag({20, 21}));
  CHECK(database.size() == 4);
  // Shared words: 5, 4, 3 and 0; only those above 0.8 x 5 = 4 words are scored, i.e. keyframe 1 alone.
  const auto candidates = database.relocalisation_candidates(uniform_bag({1, 2, 3, 4, 5}), no_neighbours);
  REQUIRE(candidates.size() == 1);
  CHECK(candidates[0].keyframe == 1);
  CHECK(candidates[0].score == Approx(1.0));

  database.erase(1);
  CHECK(database.size() == 3);
  // Now keyframe 2 shares the most (4); keyframe 3 shares 3, not above 3.2.
  const auto after = database.relocalisation_candidates(uniform_bag({1, 2, 3, 4, 5}), no_neighbours);
  REQUIRE(after.size() == 1);
  CHECK(after[0].keyframe == 2);
  CHECK(after[0].score == Approx(0.8));
  CHECK(database.relocalisation_candidates(uniform_bag({30, 31}), no_neighbours).empty());
  database.clear();
  CHECK(database.size() == 0);
  CHECK(database.relocalisation_candidates(uniform_bag({1, 2}), no_neighbours).empty());
}

TEST_CASE("Candidates speak for their covisible group and the group's best keyframe is returned",
          "[keyframe_database]") {
  KeyframeDatabase database;
  // Against a query of 20 words: keyframe 1 shares all 20 (score 1.0), 2 shares 19 (0.95), 3 and 4 share
  // 17 (0.85); every one shares more than 0.8 x 20 = 16 words, so all four are scored.
  const auto words = [](WordId first_other, int shared) {
    std::vector<WordId> w;
    for (WordId i = 0; i < 20; ++i) w.push_back(int(i) < shared ? i : first_other + i);
    return uniform_bag(w);
  };
  database.add(1, words(100, 20));
  database.add(2, words(200, 19));
  database.add(3, words(300, 17));
  database.add(4, words(400, 17));
  // Keyframes 2 and 3 see each other; 1 and 4 see nobody.
  const std::map<KeyFrameId, std::vector<KeyFrameId>> covisible{{2, {3}}, {3, {2}}};
  const auto neighbours = [&](KeyFrameId id) {
    const auto it = covisible.find(id);
    return it == covisible.end() ? std::vector<KeyFrameId>{} : it->second;
  };
  const auto candidates = database.relocalisation_candidates(words(0, 20), neighbours);
  // Groups: 2's and 3's both score 0.95 + 0.85 = 1.8 and name keyframe 2 as their best; 1's scores 1.0,
  // 4's 0.85, both below 0.75 x 1.8 = 1.35. So the best single match (keyframe 1) loses to the group.
  REQUIRE(candidates.size() == 1);
  CHECK(candidates[0].keyframe == 2);
  CHECK(candidates[0].group_score == Approx(1.8));
  CHECK(candidates[0].score == Approx(0.95));
}

TEST_CASE("The loop query skips the excluded keyframes and those scoring below the floor", "[keyframe_database]") {
  KeyframeDatabase database;
  database.add(1, uniform_bag({1, 2, 3, 4, 5}));
  database.add(2, uniform_bag({1, 2, 3, 4, 9}));
  database.add(3, uniform_bag({1, 2, 3, 4, 10}));
  database.add(4, uniform_bag({1, 2, 3, 11, 12}));
  const BowVector query = uniform_bag({1, 2, 3, 4, 5});
  // Keyframe 1 is the query's own neighbour: without it, 2 and 3 share the most words (4 > 0.8 x 4 = 3.2),
  // each scoring 0.8; keyframe 4 (3 words) is not scored.
  const auto loops = database.loop_candidates(query, 0.5, {1}, no_neighbours);
  REQUIRE(loops.size() == 2);
  CHECK(loops[0].keyframe == 2);
  CHECK(loops[1].keyframe == 3);
  CHECK(loops[0].score == Approx(0.8));
  // The floor is the query's lowest score against its neighbours: a loop must look at least that alike.
  CHECK(database.loop_candidates(query, 0.81, {1}, no_neighbours).empty());
  // Excluding 2 as well leaves 3, and with everything excluded nothing is proposed.
  const auto without_two = database.loop_candidates(query, 0.5, {1, 2}, no_neighbours);
  REQUIRE(without_two.size() == 1);
  CHECK(without_two[0].keyframe == 3);
  CHECK(database.loop_candidates(query, 0.0, {1, 2, 3, 4}, no_neighbours).empty());
  // The relocalisation query excludes nothing.
  CHECK(database.relocalisation_candidates(query, no_neighbours).at(0).keyframe == 1);
}

TEST_CASE("Re-adding a keyframe replaces its bag", "[keyframe_database]") {
  KeyframeDatabase database;
  database.add(7, uniform_bag({1, 2}));
  database.add(7, uniform_bag({5, 6}));
  CHECK(database.size() == 1);
  CHECK(database.relocalisation_candidates(uniform_bag({1, 2}), no_neighbours).empty());
  const auto candidates = database.relocalisation_candidates(uniform_bag({5, 6}), no_neighbours);
  REQUIRE(candidates.size() == 1);
  CHECK(candidates[0].keyframe == 7);
}

TEST_CASE("Ids near the top of the range, and slots reused after erasing, leave the queries as they were",
          "[keyframe_database]") {
  // A long run issues ids in the billions while culling keeps few keyframes: the query's counts must not
  // grow with the ids (an array over 4e9 ids would be 16 GB).
  KeyframeDatabase database;
  const KeyFrameId far = 4'000'000'000u;
  for (KeyFrameId k = 0; k < 6; ++k) database.add(k, uniform_bag({100 + k, 200 + k}));
  for (KeyFrameId k = 0; k < 6; ++k) database.erase(k);
  database.add(far, uniform_bag({1, 2, 3}));
  database.add(far + 1, uniform_bag({1, 2, 9}));
  database.add(5, uniform_bag({7, 8}));
  CHECK(database.size() == 3);
  const auto candidates = database.relocalisation_candidates(uniform_bag({1, 2, 3}), no_neighbours);
  REQUIRE(candidates.size() == 1);
  CHECK(candidates[0].keyframe == far);
  const auto without = database.loop_candidates(uniform_bag({1, 2, 3}), 0.0, {far}, no_neighbours);
  REQUIRE(without.size() == 1);
  CHECK(without[0].keyframe == far + 1);
  CHECK(database.relocalisation_candidates(uniform_bag({100, 200}), no_neighbours).empty());
  CHECK(database.relocalisation_candidates(uniform_bag({7, 8}), no_neighbours).at(0).keyframe == 5);
}

TEST_CASE("Along a synthetic path the database proposes the keyframes of the place the frame shows",
          "[keyframe_database]") {
  const Vocabulary vocabulary = Vocabulary::load(default_vocabulary_path());
  const OrbExtractor extractor;
  for (const char* kind : {"endoscope", "driving", "underwater"}) {
    const World world = make_world(kind, test_support::small_world(400, true, 5));
    // A keyframe every 10 frames, queried with the frames halfway between: the right place is one of the
    // four keyframes within 15 frames (most misses name the keyframe 15 frames away, which still overlaps).
    KeyframeDatabase database;
    for (int frame = 0; frame < 400; frame += 10) {
      database.add(KeyFrameId(frame), vocabulary.transform(extractor.extract(world.render(frame).image).descriptors));
    }
    int queries = 0;
    int right = 0;
    for (int frame = 5; frame < 395; frame += 20) {
      const BowVector query = vocabulary.transform(extractor.extract(world.render(frame).image).descriptors);
      const auto candidates = database.relocalisation_candidates(query, no_neighbours);
      ++queries;
      right += !candidates.empty() && std::abs(int(candidates[0].keyframe) - frame) <= 15;
    }
    INFO(kind << ": best candidate right for " << right << " of " << queries << " queries");
    CHECK(right >= 0.9 * queries);
  }
}
