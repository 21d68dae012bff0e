#pragma once

// FAST-9 corners of many cells of one image, each cell's exactly as cv::FAST finds them in that cell alone.
//
//   const CellFast fast(level, area, 20);          // one segment test over the area
//   std::vector<cv::KeyPoint> corners = fast.corners(cell);
//
// ORB-SLAM2 runs FAST cell by cell (30-pixel cells with 3 pixels of context, non-maximum suppression inside
// the cell). On rows that short OpenCV's vector loop hardly starts, so the per-cell calls cost about five
// times one call over the whole level. CellFast runs cv::FAST once over the area without suppression, then
// scores and suppresses each cell's candidates within the cell: the same corners, FAST scores and order as
// cv::FAST(image(cell grown by 3 pixels), threshold, true), offset to image coordinates.

#include <opencv2/core.hpp>
#include <vector>

namespace maskslam {

/// FAST's ring radius: a cell is searched with this many pixels of image around it.
inline constexpr int kFastRingRadius = 3;

class CellFast {
 public:
  /// The segment test over `area` of the CV_8UC1 `image` at `threshold` (1..255); `area` must leave at least
  /// 3 pixels of image on every side (InputError otherwise).
  CellFast(const cv::Mat& image, cv::Rect area, int threshold);

  /// The corners of `cell`, a rectangle inside the area (InputError otherwise): pt in image pixels, size 7,
  /// angle -1, response the FAST score, row by row as cv::FAST returns them.
  std::vector<cv::KeyPoint> corners(cv::Rect cell) const;

 private:
  cv::Mat image_;
  cv::Rect area_;
  int threshold_;
  // Pixels that pass the segment test, row by row; row_begin_[y - area_.y] indexes the first of row y.
  std::vector<cv::Point> candidates_;
  std::vector<int> row_begin_;
};

}  // namespace maskslam
