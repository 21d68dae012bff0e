#include "maskslam/features/fast_cells.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/features2d.hpp>
#include <string>
#include <utility>

#include "maskslam/error.hpp"

namespace maskslam {
namespace {

// The segment test's ring: the 16 pixels of the radius-3 Bresenham circle, in order around it.
constexpr std::array<int, 16> kRingX = {0, 1, 2, 3, 3, 3, 2, 1, 0, -1, -2, -3, -3, -3, -2, -1};
constexpr std::array<int, 16> kRingY = {3, 3, 2, 1, 0, -1, -2, -3, -3, -3, -2, -1, 0, 1, 2, 3};

// The 16 lanes (lo, hi) turned by R: lane k holds lane k + R (mod 16).
template <int R>
std::pair<cv::v_int16x8, cv::v_int16x8> turn(const cv::v_int16x8& lo, const cv::v_int16x8& hi) {
  return {cv::v_extract<R>(lo, hi), cv::v_extract<R>(hi, lo)};
}

// cv::FAST's score: over every 9 contiguous ring pixels all darker or all brighter than the centre, the
// largest smallest |centre - ring|, less one; a corner found at `threshold` scores at least `threshold`.
int fast_score(const std::uint8_t* centre, int step, int threshold) {
  alignas(16) std::array<std::int16_t, 16> d{};
  for (std::size_t k = 0; k < d.size(); ++k) {
    d[k] = static_cast<std::int16_t>(centre[0] - centre[kRingY[k] * step + kRingX[k]]);
  }
  // Lane k ends as the smallest (largest) d over the arc k..k+8: windows of 2, 4, 8 by turning, then one more.
  const cv::v_int16x8 d_lo = cv::v_load_aligned(d.data());
  const cv::v_int16x8 d_hi = cv::v_load_aligned(d.data() + 8);
  cv::v_int16x8 low_lo = d_lo, low_hi = d_hi, high_lo = d_lo, high_hi = d_hi;
  const auto widen = [&](auto turned_low, auto turned_high) {
    low_lo = cv::v_min(low_lo, turned_low.first);
    low_hi = cv::v_min(low_hi, turned_low.second);
    high_lo = cv::v_max(high_lo, turned_high.first);
    high_hi = cv::v_max(high_hi, turned_high.second);
  };
  widen(turn<1>(low_lo, low_hi), turn<1>(high_lo, high_hi));
  widen(turn<2>(low_lo, low_hi), turn<2>(high_lo, high_hi));
  widen(turn<4>(low_lo, low_hi), turn<4>(high_lo, high_hi));
  widen(std::pair(d_hi, d_lo), std::pair(d_hi, d_lo));
  const int darker = cv::v_reduce_max(cv::v_max(low_lo, low_hi));      // centre brighter than the arc
  const int brighter = -cv::v_reduce_min(cv::v_min(high_lo, high_hi));  // centre darker than the arc
  return std::max({threshold, darker, brighter}) - 1;
}

}  // namespace

CellFast::CellFast(const cv::Mat& image, cv::Rect area, int threshold)
    : image_(image), area_(area), threshold_(threshold) {
  if (image.type() != CV_8UC1) {
    throw InputError("CellFast: image must be CV_8UC1, got type " + std::to_string(image.type()));
  }
  if (threshold < 1 || threshold > 255) {
    throw InputError("CellFast: threshold must be in 1..255, got " + std::to_string(threshold));
  }
  const int ring = kFastRingRadius;
  const cv::Rect inner(ring, ring, image.cols - 2 * ring, image.rows - 2 * ring);
  if (area.empty() || (area & inner) != area) {
    throw InputError("CellFast: the area must lie " + std::to_string(ring) + " pixels inside the " +
                     std::to_string(image.cols) + "x" + std::to_string(image.rows) + " image");
  }
  const cv::Rect view(area.x - ring, area.y - ring, area.width + 2 * ring, area.height + 2 * ring);
  // Reused per thread: a level's candidates run to tens of thousands, and fresh buffers that size cost page
  // faults on every frame.
  thread_local std::vector<cv::KeyPoint> found;
  found.clear();
  cv::FAST(image(view), found, threshold, false);
  candidates_.reserve(found.size());
  for (const cv::KeyPoint& k : found) {
    candidates_.emplace_back(cvRound(k.pt.x) + view.x, cvRound(k.pt.y) + view.y);
  }
  // cv::FAST reports row by row; sorting, if it ever does not, keeps the row index right.
  const auto row_major = [](cv::Point a, cv::Point b) { return a.y != b.y ? a.y < b.y : a.x < b.x; };
  if (!std::is_sorted(candidates_.begin(), candidates_.end(), row_major)) {
    std::sort(candidates_.begin(), candidates_.end(), row_major);
  }
  row_begin_.assign(static_cast<std::size_t>(area.height) + 1, 0);
  std::size_t next = 0;
  for (int row = 0; row <= area.height; ++row) {
    while (next < candidates_.size() && candidates_[next].y < area.y + row) ++next;
    row_begin_[static_cast<std::size_t>(row)] = static_cast<int>(next);
  }
}

std::vector<cv::KeyPoint> CellFast::corners(cv::Rect cell) const {
  if (cell.empty() || (cell & area_) != cell) {
    throw InputError("CellFast::corners: the cell lies outside the area");
  }
  // The cell's scores, 0 where no candidate is; suppression sees only the cell, as a per-cell cv::FAST does.
  thread_local std::vector<int> score;
  score.assign(static_cast<std::size_t>(cell.area()), 0);
  const auto at = [&](int x, int y) -> int& {
    return score[static_cast<std::size_t>((y - cell.y) * cell.width + (x - cell.x))];
  };
  thread_local std::vector<cv::Point> in_cell;
  in_cell.clear();
  const auto by_x = [](cv::Point a, cv::Point b) { return a.x < b.x; };
  const int step = static_cast<int>(image_.step[0]);
  for (int y = cell.y; y < cell.br().y; ++y) {
    const auto row_first = candidates_.begin() + row_begin_[static_cast<std::size_t>(y - area_.y)];
    const auto row_last = candidates_.begin() + row_begin_[static_cast<std::size_t>(y - area_.y) + 1];
    const auto first = std::lower_bound(row_first, row_last, cv::Point(cell.x, y), by_x);
    const auto last = std::lower_bound(first, row_last, cv::Point(cell.br().x, y), by_x);
    for (auto it = first; it != last; ++it) {
      at(it->x, it->y) = fast_score(image_.ptr<std::uint8_t>(it->y) + it->x, step, threshold_);
      in_cell.push_back(*it);
    }
  }
  std::vector<cv::KeyPoint> corners;
  for (const cv::Point p : in_cell) {
    const int s = at(p.x, p.y);
    bool maximum = true;
    for (int dy = -1; dy <= 1 && maximum; ++dy) {
      for (int dx = -1; dx <= 1 && maximum; ++dx) {
        const cv::Point q(p.x + dx, p.y + dy);
        if ((dx != 0 || dy != 0) && cell.contains(q) && at(q.x, q.y) >= s) maximum = false;
      }
    }
    if (maximum) corners.emplace_back(cv::Point2f(static_cast<float>(p.x), static_cast<float>(p.y)), 7.f, -1.f,
                                      static_cast<float>(s));
  }
  return corners;
}

}  // namespace maskslam
