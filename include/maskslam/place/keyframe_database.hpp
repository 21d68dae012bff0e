#pragma once

// An inverted file from visual words to the keyframes that contain them, the index ORB-SLAM queries to
// relocalise: only keyframes that share words with the frame are ever scored, so a query costs in
// proportion to the frame's words and their lists, not to the number of keyframes in the map.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <vector>

#include "maskslam/place/vocabulary.hpp"
#include "maskslam/slam/ids.hpp"

namespace maskslam {

/// How many of its most covisible keyframes a candidate speaks for in the group score (ORB-SLAM: 10).
inline constexpr std::size_t kPlaceGroupSize = 10;

struct PlaceCandidate {
  KeyFrameId keyframe = 0;
  /// bow_similarity of the keyframe to the query, and that summed over its covisible group.
  double score = 0.0;
  double group_score = 0.0;
};

class KeyframeDatabase {
 public:
  /// A keyframe's group for the group score, e.g. its ten most covisible keyframes.
  using Neighbours = std::function<std::vector<KeyFrameId>(KeyFrameId)>;

  /// Indexes (or re-indexes) the keyframe under every word of its bag.
  void add(KeyFrameId keyframe, const BowVector& bow);
  void erase(KeyFrameId keyframe);
  void clear();
  std::size_t size() const { return bags_.size(); }

  /// ORB-SLAM's relocalisation query. Keyframes sharing more than 80 % of the largest number of words any
  /// keyframe shares with `query` are scored; each then speaks for its group, itself and its `neighbours`
  /// (e.g. the ten most covisible keyframes) that were scored too, by the group's summed score, and is
  /// replaced by the group's best keyframe. Groups scoring above 75 % of the best group are returned, best
  /// first (ties by keyframe id), each keyframe once.
  std::vector<PlaceCandidate> relocalisation_candidates(const BowVector& query, const Neighbours& neighbours) const;
  /// ORB-SLAM's loop query: the same selection among the keyframes not in `excluded` (the querying keyframe
  /// and its covisible neighbours, which trivially look alike), keeping only those whose own score reaches
  /// `min_score` (the querying keyframe's lowest score against its neighbours: a loop must look at least as
  /// alike as what is seen together now).
  std::vector<PlaceCandidate> loop_candidates(const BowVector& query, double min_score,
                                              const std::set<KeyFrameId>& excluded, const Neighbours& neighbours) const;

 private:
  std::vector<PlaceCandidate> candidates(const BowVector& query, double min_score, const std::set<KeyFrameId>& excluded,
                                         const Neighbours& neighbours) const;

  // Each indexed keyframe holds a slot, reused once it is erased, so that a query counts shared words in an
  // array as long as the most keyframes indexed at once, not as the highest id ever issued.
  struct Entry {
    BowVector bow;
    std::uint32_t slot = 0;
  };
  struct Posting {
    KeyFrameId keyframe = 0;
    std::uint32_t slot = 0;
    bool operator<(const Posting& other) const { return keyframe < other.keyframe; }
  };
  /// Per word, its keyframes in id order.
  std::map<WordId, std::vector<Posting>> inverted_;
  std::map<KeyFrameId, Entry> bags_;
  std::vector<std::uint32_t> free_slots_;
  std::uint32_t slot_count_ = 0;
};

}  // namespace maskslam
