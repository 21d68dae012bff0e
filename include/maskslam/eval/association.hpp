#pragma once

// Timestamp association as the TUM RGB-D benchmark tools do it (associate.py, evaluate_ate.py): every
// pair (a, b) with |a - (b + offset)| < max_difference is a candidate; candidates are taken greedily in
// order of increasing difference, each timestamp used at most once. Ties in the difference are broken by
// the first timestamp, then the second, as Python's tuple sort does in those tools.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/trajectory.hpp"

namespace maskslam {

/// The TUM tools' default maximum timestamp difference, seconds.
inline constexpr double kDefaultMaxTimeDifference = 0.02;

/// One associated pair: an index into the first sequence and one into the second.
struct TimestampMatch {
  std::size_t first = 0;
  std::size_t second = 0;
};

/// Greedy unique nearest-timestamp pairs, sorted by the first timestamp. `offset` (seconds) is added
/// to the second sequence's timestamps before comparing. Inputs need not be sorted. Throws InputError on
/// a non-finite timestamp or a max_difference that is not positive and finite.
inline std::vector<TimestampMatch> associate_timestamps(const std::vector<double>& first,
                                                        const std::vector<double>& second,
                                                        double max_difference = kDefaultMaxTimeDifference,
                                                        double offset = 0.0) {
  if (!(max_difference > 0.0) || !std::isfinite(max_difference)) {
    std::ostringstream message;
    message << "associate_timestamps: max_difference = " << max_difference << " must be positive and finite";
    throw InputError(message.str());
  }
  if (!std::isfinite(offset)) throw InputError("associate_timestamps: the time offset is not finite");
  const auto check_finite = [](const std::vector<double>& stamps, const char* which) {
    for (std::size_t i = 0; i < stamps.size(); ++i) {
      if (!std::isfinite(stamps[i])) {
        throw InputError("associate_timestamps: " + std::string(which) + " timestamp #" + std::to_string(i) +
                         " is not finite");
      }
    }
  };
  check_finite(first, "first");
  check_finite(second, "second");

  // Sorting the second sequence makes candidate search a window scan instead of all n*m pairs.
  std::vector<std::size_t> second_order(second.size());
  std::iota(second_order.begin(), second_order.end(), std::size_t{0});
  std::sort(second_order.begin(), second_order.end(),
            [&](std::size_t a, std::size_t b) { return std::tie(second[a], a) < std::tie(second[b], b); });

  struct Candidate {
    double difference;
    std::size_t first;
    std::size_t second;
  };
  std::vector<Candidate> candidates;
  for (std::size_t i = 0; i < first.size(); ++i) {
    const auto begin = std::lower_bound(second_order.begin(), second_order.end(), first[i] - max_difference,
                                        [&](std::size_t j, double value) { return second[j] + offset < value; });
    for (auto it = begin; it != second_order.end() && second[*it] + offset < first[i] + max_difference; ++it) {
      const double difference = std::abs(first[i] - (second[*it] + offset));
      if (difference < max_difference) candidates.push_back({difference, i, *it});
    }
  }
  std::sort(candidates.begin(), candidates.end(), [&](const Candidate& a, const Candidate& b) {
    return std::tie(a.difference, first[a.first], second[a.second], a.first, a.second) <
           std::tie(b.difference, first[b.first], second[b.second], b.first, b.second);
  });

  std::vector<bool> first_used(first.size(), false);
  std::vector<bool> second_used(second.size(), false);
  std::vector<TimestampMatch> matches;
  for (const Candidate& candidate : candidates) {
    if (first_used[candidate.first] || second_used[candidate.second]) continue;
    first_used[candidate.first] = true;
    second_used[candidate.second] = true;
    matches.push_back({candidate.first, candidate.second});
  }
  std::sort(matches.begin(), matches.end(), [&](const TimestampMatch& a, const TimestampMatch& b) {
    return std::tie(first[a.first], a.first) < std::tie(first[b.first], b.first);
  });
  return matches;
}

/// associate_timestamps over the poses' timestamps.
inline std::vector<TimestampMatch> associate_trajectories(const Trajectory& first, const Trajectory& second,
                                                          double max_difference = kDefaultMaxTimeDifference,
                                                          double offset = 0.0) {
  const auto stamps = [](const Trajectory& trajectory) {
    std::vector<double> result;
    result.reserve(trajectory.size());
    for (const StampedPose& pose : trajectory) result.push_back(pose.timestamp);
    return result;
  };
  return associate_timestamps(stamps(first), stamps(second), max_difference, offset);
}

/// Poses of two trajectories paired by associate_trajectories, in the first trajectory's order.
struct AssociatedPoses {
  std::vector<SE3d> ground_truth;
  std::vector<SE3d> estimate;
  std::vector<double> timestamps;  ///< the ground truth's
};

/// Pairs the poses of `estimate` with those of `ground_truth`. Throws InputError when fewer than
/// `min_pairs` pairs are found; `what` names the metric in the message.
inline AssociatedPoses associate_poses(const Trajectory& ground_truth, const Trajectory& estimate,
                                       double max_difference, double offset, std::size_t min_pairs,
                                       const std::string& what) {
  const std::vector<TimestampMatch> matches = associate_trajectories(ground_truth, estimate, max_difference, offset);
  if (matches.size() < min_pairs) {
    std::ostringstream message;
    message << what << ": only " << matches.size() << " of " << estimate.size() << " estimated poses match one of "
            << ground_truth.size() << " ground-truth poses within " << max_difference << " s; at least " << min_pairs
            << " are needed";
    throw InputError(message.str());
  }
  AssociatedPoses poses;
  for (const TimestampMatch& match : matches) {
    poses.ground_truth.push_back(ground_truth[match.first].T_world_camera);
    poses.estimate.push_back(estimate[match.second].T_world_camera);
    poses.timestamps.push_back(ground_truth[match.first].timestamp);
  }
  return poses;
}

}  // namespace maskslam
