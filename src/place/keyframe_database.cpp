#include "maskslam/place/keyframe_database.hpp"

#include <algorithm>
#include <cstdint>
#include <map>

namespace maskslam {

void KeyframeDatabase::add(KeyFrameId keyframe, const BowVector& bow) {
  erase(keyframe);
  std::uint32_t slot = slot_count_;
  if (free_slots_.empty()) {
    ++slot_count_;
  } else {
    slot = free_slots_.back();
    free_slots_.pop_back();
  }
  for (const auto& [word, weight] : bow.words) {
    std::vector<Posting>& list = inverted_[word];
    const Posting posting{keyframe, slot};
    list.insert(std::upper_bound(list.begin(), list.end(), posting), posting);
  }
  bags_.emplace(keyframe, Entry{bow, slot});
}

void KeyframeDatabase::erase(KeyFrameId keyframe) {
  const auto bag = bags_.find(keyframe);
  if (bag == bags_.end()) return;
  for (const auto& [word, weight] : bag->second.bow.words) {
    const auto list = inverted_.find(word);
    if (list == inverted_.end()) continue;
    const auto [first, last] = std::equal_range(list->second.begin(), list->second.end(), Posting{keyframe, 0});
    list->second.erase(first, last);
    if (list->second.empty()) inverted_.erase(list);
  }
  free_slots_.push_back(bag->second.slot);
  bags_.erase(bag);
}

void KeyframeDatabase::clear() {
  inverted_.clear();
  bags_.clear();
  free_slots_.clear();
  slot_count_ = 0;
}

std::vector<PlaceCandidate> KeyframeDatabase::relocalisation_candidates(const BowVector& query,
                                                                       const Neighbours& neighbours) const {
  return candidates(query, 0.0, {}, neighbours);
}

std::vector<PlaceCandidate> KeyframeDatabase::loop_candidates(const BowVector& query, double min_score,
                                                              const std::set<KeyFrameId>& excluded,
                                                              const Neighbours& neighbours) const {
  return candidates(query, min_score, excluded, neighbours);
}

std::vector<PlaceCandidate> KeyframeDatabase::candidates(const BowVector& query, double min_score,
                                                         const std::set<KeyFrameId>& excluded,
                                                         const Neighbours& neighbours) const {
  if (bags_.empty()) return {};
  // Counted in a dense array over the ids: the lists of common words hold a good share of all keyframes, and
  // a std::map here made a query against 3,000 keyframes cost 31 ms (bench_place).
  std::vector<std::uint32_t> shared_words(slot_count_, 0);
  for (const auto& [word, weight] : query.words) {
    const auto list = inverted_.find(word);
    if (list == inverted_.end()) continue;
    for (const Posting& posting : list->second) ++shared_words[posting.slot];
  }
  for (KeyFrameId keyframe : excluded) {
    const auto bag = bags_.find(keyframe);
    if (bag != bags_.end()) shared_words[bag->second.slot] = 0;
  }
  const std::uint32_t most_shared = *std::max_element(shared_words.begin(), shared_words.end());
  if (most_shared == 0) return {};
  const double min_shared = 0.8 * most_shared;

  std::map<KeyFrameId, double> scores;
  for (const auto& [keyframe, entry] : bags_) {
    const std::uint32_t shared = shared_words[entry.slot];
    if (shared == 0 || (shared <= min_shared && shared != most_shared)) continue;
    const double score = bow_similarity(query, entry.bow);
    if (score >= min_score) scores[keyframe] = score;
  }
  if (scores.empty()) return {};

  std::vector<PlaceCandidate> groups;
  double best_group = 0.0;
  for (const auto& [keyframe, score] : scores) {
    PlaceCandidate group{keyframe, score, score};
    for (KeyFrameId neighbour : neighbours(keyframe)) {
      const auto scored = scores.find(neighbour);
      if (scored == scores.end()) continue;
      group.group_score += scored->second;
      if (scored->second > group.score) {
        group.keyframe = neighbour;
        group.score = scored->second;
      }
    }
    best_group = std::max(best_group, group.group_score);
    groups.push_back(group);
  }

  std::sort(groups.begin(), groups.end(), [](const PlaceCandidate& a, const PlaceCandidate& b) {
    return a.group_score != b.group_score ? a.group_score > b.group_score : a.keyframe < b.keyframe;
  });
  std::vector<PlaceCandidate> candidates;
  for (const PlaceCandidate& group : groups) {
    if (group.group_score <= 0.75 * best_group && group.group_score != best_group) break;
    const bool seen = std::any_of(candidates.begin(), candidates.end(),
                                  [&](const PlaceCandidate& c) { return c.keyframe == group.keyframe; });
    if (!seen) candidates.push_back(group);
  }
  return candidates;
}

}  // namespace maskslam
