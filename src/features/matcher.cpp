#include "maskslam/features/matcher.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <string>

#include "maskslam/error.hpp"

namespace maskslam {
namespace {

constexpr int kRotationBins = 30;

void require_descriptors(const cv::Mat& descriptors, std::size_t rows, const char* what) {
  if (descriptors.empty() && rows == 0) return;
  if (descriptors.type() != CV_8UC1 || descriptors.cols != kOrbDescriptorBytes ||
      descriptors.rows != static_cast<int>(rows)) {
    throw InputError(std::string(what) + ": descriptors must be CV_8UC1 with " + std::to_string(kOrbDescriptorBytes) +
                     " columns and " + std::to_string(rows) + " rows, got type " + std::to_string(descriptors.type()) +
                     " of " + std::to_string(descriptors.rows) + "x" + std::to_string(descriptors.cols));
  }
}

void require_grid(const KeypointGrid& grid, const FeatureView& train, const char* what) {
  if (grid.size() != train.size()) {
    throw InputError(std::string(what) + ": the grid indexes " + std::to_string(grid.size()) +
                     " keypoints but train has " + std::to_string(train.size()));
  }
}

// Keeps the matches whose rotation lies in one of the three fullest histogram bins, the second and third
// only when they hold at least a tenth of the first (ORB-SLAM's rule). A rotation < 0 means unknown: such
// matches are neither counted nor dropped.
void keep_dominant_rotations(std::vector<cv::DMatch>& matches, const std::vector<float>& rotation) {
  std::array<int, kRotationBins> count{};
  std::vector<int> bin(matches.size(), -1);
  for (std::size_t i = 0; i < matches.size(); ++i) {
    if (rotation[i] < 0.0f) continue;
    bin[i] = static_cast<int>(std::lround(rotation[i] * kRotationBins / 360.0f)) % kRotationBins;
    ++count[static_cast<std::size_t>(bin[i])];
  }
  std::array<int, kRotationBins> order{};
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return count[static_cast<std::size_t>(a)] > count[static_cast<std::size_t>(b)];
  });
  std::array<bool, kRotationBins> kept{};
  const int largest = count[static_cast<std::size_t>(order[0])];
  kept[static_cast<std::size_t>(order[0])] = true;
  for (std::size_t rank = 1; rank < 3; ++rank) {
    const int n = count[static_cast<std::size_t>(order[rank])];
    if (static_cast<float>(n) < 0.1f * static_cast<float>(largest)) break;
    kept[static_cast<std::size_t>(order[rank])] = true;
  }
  std::vector<cv::DMatch> survivors;
  survivors.reserve(matches.size());
  for (std::size_t i = 0; i < matches.size(); ++i) {
    if (bin[i] < 0 || kept[static_cast<std::size_t>(bin[i])]) survivors.push_back(matches[i]);
  }
  matches = std::move(survivors);
}

// The one matching procedure behind every search: best and second-best candidate per query, the distance
// and ratio tests, one query per train keypoint, then the rotation check. `candidates(q)` yields the train
// indices query q may match; `query_angle(q)` its angle in degrees (< 0 unknown).
template <class Candidates, class QueryAngle>
std::vector<cv::DMatch> match_candidates(std::size_t n_query, const cv::Mat& query_descriptors,
                                         const FeatureView& train, const Candidates& candidates,
                                         const QueryAngle& query_angle, const MatcherOptions& options) {
  struct Proposal {
    int train = -1;
    int distance = INT_MAX;
  };
  std::vector<Proposal> proposal(n_query);
  std::vector<int> owner(train.size(), -1);
  for (std::size_t q = 0; q < n_query; ++q) {
    const std::uint8_t* descriptor = query_descriptors.ptr<std::uint8_t>(static_cast<int>(q));
    int best = INT_MAX;
    int second = INT_MAX;
    int best_train = -1;
    for (const int t : candidates(q)) {
      const int distance = hamming_distance(descriptor, train.descriptor(static_cast<std::size_t>(t)));
      if (distance < best) {
        second = best;
        best = distance;
        best_train = t;
      } else if (distance < second) {
        second = distance;
      }
    }
    if (best_train < 0 || best > options.max_distance) continue;
    if (second != INT_MAX && !(static_cast<float>(best) < options.ratio * static_cast<float>(second))) continue;
    proposal[q] = {best_train, best};
    int& holder = owner[static_cast<std::size_t>(best_train)];
    if (holder < 0 || best < proposal[static_cast<std::size_t>(holder)].distance) holder = static_cast<int>(q);
  }

  std::vector<cv::DMatch> matches;
  std::vector<float> rotation;
  for (std::size_t q = 0; q < n_query; ++q) {
    const int t = proposal[q].train;
    if (t < 0 || owner[static_cast<std::size_t>(t)] != static_cast<int>(q)) continue;
    matches.emplace_back(static_cast<int>(q), t, static_cast<float>(proposal[q].distance));
    const float angle = query_angle(q);
    float difference = -1.0f;
    if (angle >= 0.0f) {
      difference = angle - train.keypoints()[static_cast<std::size_t>(t)].angle;
      if (difference < 0.0f) difference += 360.0f;
    }
    rotation.push_back(difference);
  }
  if (options.check_orientation && !matches.empty()) keep_dominant_rotations(matches, rotation);
  return matches;
}

}  // namespace

FeatureView::FeatureView(const OrbFeatures& features) : FeatureView(features.keypoints, features.descriptors) {}

FeatureView::FeatureView(std::span<const cv::KeyPoint> keypoints, const cv::Mat& descriptors)
    : keypoints_(keypoints), descriptors_(descriptors) {
  require_descriptors(descriptors_, keypoints_.size(), "FeatureView");
}

KeypointGrid::KeypointGrid(std::span<const cv::KeyPoint> keypoints, cv::Size image_size, float cell_size)
    : cell_size_(cell_size) {
  if (image_size.width <= 0 || image_size.height <= 0) {
    throw InputError("KeypointGrid: image size must be positive, got " + std::to_string(image_size.width) + "x" +
                     std::to_string(image_size.height));
  }
  if (!(cell_size > 0.0f) || !std::isfinite(cell_size)) {
    throw InputError("KeypointGrid: cell size must be a positive number, got " + std::to_string(cell_size));
  }
  cols_ = std::max(1, static_cast<int>(std::ceil(static_cast<float>(image_size.width) / cell_size)));
  rows_ = std::max(1, static_cast<int>(std::ceil(static_cast<float>(image_size.height) / cell_size)));
  std::vector<int> cell(keypoints.size());
  cell_start_.assign(static_cast<std::size_t>(cols_ * rows_) + 1, 0);
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    cell[i] = cell_of(keypoints[i].pt.y, rows_) * cols_ + cell_of(keypoints[i].pt.x, cols_);
    ++cell_start_[static_cast<std::size_t>(cell[i]) + 1];
  }
  std::partial_sum(cell_start_.begin(), cell_start_.end(), cell_start_.begin());
  entries_.resize(keypoints.size());
  std::vector<int> next(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    const cv::KeyPoint& keypoint = keypoints[i];
    entries_[static_cast<std::size_t>(next[static_cast<std::size_t>(cell[i])]++)] = {
        keypoint.pt.x, keypoint.pt.y, keypoint.octave, static_cast<int>(i)};
  }
}

int KeypointGrid::cell_of(float coordinate, int cells) const {
  const float cell = coordinate / cell_size_;
  if (!(cell >= 0.0f)) return 0;  // also NaN
  // Compared as float first: converting a float beyond int's range is undefined.
  if (cell >= static_cast<float>(cells - 1)) return cells - 1;
  return static_cast<int>(cell);
}

std::vector<int> KeypointGrid::query(cv::Point2f center, float radius, int min_octave, int max_octave) const {
  std::vector<int> found;
  if (entries_.empty() || !(radius >= 0.0f) || !std::isfinite(center.x) || !std::isfinite(center.y)) return found;
  const int col0 = cell_of(center.x - radius, cols_);
  const int col1 = cell_of(center.x + radius, cols_);
  const int row0 = cell_of(center.y - radius, rows_);
  const int row1 = cell_of(center.y + radius, rows_);
  const float radius2 = radius * radius;
  for (int row = row0; row <= row1; ++row) {
    for (int col = col0; col <= col1; ++col) {
      const std::size_t cell = static_cast<std::size_t>(row * cols_ + col);
      for (int e = cell_start_[cell]; e < cell_start_[cell + 1]; ++e) {
        const Entry& entry = entries_[static_cast<std::size_t>(e)];
        const float dx = entry.x - center.x;
        const float dy = entry.y - center.y;
        if (dx * dx + dy * dy <= radius2 && entry.octave >= min_octave && entry.octave <= max_octave) {
          found.push_back(entry.index);
        }
      }
    }
  }
  std::sort(found.begin(), found.end());
  return found;
}

std::vector<cv::DMatch> match_brute_force(const FeatureView& query, const FeatureView& train,
                                          const MatcherOptions& options) {
  std::vector<int> all(train.size());
  std::iota(all.begin(), all.end(), 0);
  return match_candidates(
      query.size(), query.descriptors(), train, [&](std::size_t) -> const std::vector<int>& { return all; },
      [&](std::size_t q) { return query.keypoints()[q].angle; }, options);
}

std::vector<cv::DMatch> match_in_window(const FeatureView& query, std::span<const cv::Point2f> expected,
                                        const FeatureView& train, const KeypointGrid& train_grid, float radius,
                                        const MatcherOptions& options) {
  if (expected.size() != query.size()) {
    throw InputError("match_in_window: " + std::to_string(expected.size()) + " expected positions for " +
                     std::to_string(query.size()) + " query keypoints");
  }
  if (!(radius > 0.0f) || !std::isfinite(radius)) {
    throw InputError("match_in_window: radius must be a positive number, got " + std::to_string(radius));
  }
  require_grid(train_grid, train, "match_in_window");
  return match_candidates(
      query.size(), query.descriptors(), train,
      [&](std::size_t q) {
        const int octave = query.keypoints()[q].octave;
        return train_grid.query(expected[q], radius, octave - options.octave_window, octave + options.octave_window);
      },
      [&](std::size_t q) { return query.keypoints()[q].angle; }, options);
}

std::vector<cv::DMatch> match_by_projection(std::span<const ProjectedPoint> points, const cv::Mat& point_descriptors,
                                            const FeatureView& train, const KeypointGrid& train_grid,
                                            const MatcherOptions& options) {
  require_descriptors(point_descriptors, points.size(), "match_by_projection");
  require_grid(train_grid, train, "match_by_projection");
  for (const ProjectedPoint& point : points) {
    if (!(point.radius >= 0.0f) || !std::isfinite(point.radius)) {
      throw InputError("match_by_projection: search radius must be a non-negative number, got " +
                       std::to_string(point.radius));
    }
  }
  return match_candidates(
      points.size(), point_descriptors, train,
      [&](std::size_t q) {
        const ProjectedPoint& point = points[q];
        return train_grid.query(point.pixel, point.radius, point.octave - options.octave_window,
                                point.octave + options.octave_window);
      },
      [&](std::size_t q) { return points[q].angle; }, options);
}

}  // namespace maskslam
