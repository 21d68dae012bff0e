#include "maskslam/features/orb_extractor.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <queue>
#include <string>

#include "maskslam/error.hpp"
#include "maskslam/features/fast_cells.hpp"
#include "../parallel_for.hpp"

namespace maskslam {
namespace {

// The 256 point pairs (x1, y1, x2, y2) of rBRIEF learned by Rublee et al. (ORB, ICCV 2011), as published
// with OpenCV and ORB-SLAM: bit i is set when the smoothed intensity at the first point is below the second.
// clang-format off
constexpr std::array<int, 256 * 4> kBriefPattern = {
    8, -3, 9, 5, 4, 2, 7, -12, -11, 9, -8, 2, 7, -12, 12, -13,
    2, -13, 2, 12, 1, -7, 1, 6, -2, -10, -2, -4, -13, -13, -11, -8,
    -13, -3, -12, -9, 10, 4, 11, 9, -13, -8, -8, -9, -11, 7, -9, 12,
    7, 7, 12, 6, -4, -5, -3, 0, -13, 2, -12, -3, -9, 0, -7, 5,
    12, -6, 12, -1, -3, 6, -2, 12, -6, -13, -4, -8, 11, -13, 12, -8,
    4, 7, 5, 1, 5, -3, 10, -3, 3, -7, 6, 12, -8, -7, -6, -2,
    -2, 11, -1, -10, -13, 12, -8, 10, -7, 3, -5, -3, -4, 2, -3, 7,
    -10, -12, -6, 11, 5, -12, 6, -7, 5, -6, 7, -1, 1, 0, 4, -5,
    9, 11, 11, -13, 4, 7, 4, 12, 2, -1, 4, 4, -4, -12, -2, 7,
    -8, -5, -7, -10, 4, 11, 9, 12, 0, -8, 1, -13, -13, -2, -8, 2,
    -3, -2, -2, 3, -6, 9, -4, -9, 8, 12, 10, 7, 0, 9, 1, 3,
    7, -5, 11, -10, -13, -6, -11, 0, 10, 7, 12, 1, -6, -3, -6, 12,
    10, -9, 12, -4, -13, 8, -8, -12, -13, 0, -8, -4, 3, 3, 7, 8,
    5, 7, 10, -7, -1, 7, 1, -12, 3, -10, 5, 6, 2, -4, 3, -10,
    -13, 0, -13, 5, -13, -7, -12, 12, -13, 3, -11, 8, -7, 12, -4, 7,
    6, -10, 12, 8, -9, -1, -7, -6, -2, -5, 0, 12, -12, 5, -7, 5,
    3, -10, 8, -13, -7, -7, -4, 5, -3, -2, -1, -7, 2, 9, 5, -11,
    -11, -13, -5, -13, -1, 6, 0, -1, 5, -3, 5, 2, -4, -13, -4, 12,
    -9, -6, -9, 6, -12, -10, -8, -4, 10, 2, 12, -3, 7, 12, 12, 12,
    -7, -13, -6, 5, -4, 9, -3, 4, 7, -1, 12, 2, -7, 6, -5, 1,
    -13, 11, -12, 5, -3, 7, -2, -6, 7, -8, 12, -7, -13, -7, -11, -12,
    1, -3, 12, 12, 2, -6, 3, 0, -4, 3, -2, -13, -1, -13, 1, 9,
    7, 1, 8, -6, 1, -1, 3, 12, 9, 1, 12, 6, -1, -9, -1, 3,
    -13, -13, -10, 5, 7, 7, 10, 12, 12, -5, 12, 9, 6, 3, 7, 11,
    5, -13, 6, 10, 2, -12, 2, 3, 3, 8, 4, -6, 2, 6, 12, -13,
    9, -12, 10, 3, -8, 4, -7, 9, -11, 12, -4, -6, 1, 12, 2, -8,
    6, -9, 7, -4, 2, 3, 3, -2, 6, 3, 11, 0, 3, -3, 8, -8,
    7, 8, 9, 3, -11, -5, -6, -4, -10, 11, -5, 10, -5, -8, -3, 12,
    -10, 5, -9, 0, 8, -1, 12, -6, 4, -6, 6, -11, -10, 12, -8, 7,
    4, -2, 6, 7, -2, 0, -2, 12, -5, -8, -5, 2, 7, -6, 10, 12,
    -9, -13, -8, -8, -5, -13, -5, -2, 8, -8, 9, -13, -9, -11, -9, 0,
    1, -8, 1, -2, 7, -4, 9, 1, -2, 1, -1, -4, 11, -6, 12, -11,
    -12, -9, -6, 4, 3, 7, 7, 12, 5, 5, 10, 8, 0, -4, 2, 8,
    -9, 12, -5, -13, 0, 7, 2, 12, -1, 2, 1, 7, 5, 11, 7, -9,
    3, 5, 6, -8, -13, -4, -8, 9, -5, 9, -3, -3, -4, -7, -3, -12,
    6, 5, 8, 0, -7, 6, -6, 12, -13, 6, -5, -2, 1, -10, 3, 10,
    4, 1, 8, -4, -2, -2, 2, -13, 2, -12, 12, 12, -2, -13, 0, -6,
    4, 1, 9, 3, -6, -10, -3, -5, -3, -13, -1, 1, 7, 5, 12, -11,
    4, -2, 5, -7, -13, 9, -9, -5, 7, 1, 8, 6, 7, -8, 7, 6,
    -7, -4, -7, 1, -8, 11, -7, -8, -13, 6, -12, -8, 2, 4, 3, 9,
    10, -5, 12, 3, -6, -5, -6, 7, 8, -3, 9, -8, 2, -12, 2, 8,
    -11, -2, -10, 3, -12, -13, -7, -9, -11, 0, -10, -5, 5, -3, 11, 8,
    -2, -13, -1, 12, -1, -8, 0, 9, -13, -11, -12, -5, -10, -2, -10, 11,
    -3, 9, -2, -13, 2, -3, 3, 2, -9, -13, -4, 0, -4, 6, -3, -10,
    -4, 12, -2, -7, -6, -11, -4, 9, 6, -3, 6, 11, -13, 11, -5, 5,
    11, 11, 12, 6, 7, -5, 12, -2, -1, 12, 0, 7, -4, -8, -3, -2,
    -7, 1, -6, 7, -13, -12, -8, -13, -7, -2, -6, -8, -8, 5, -6, -9,
    -5, -1, -4, 5, -13, 7, -8, 10, 1, 5, 5, -13, 1, 0, 10, -13,
    9, 12, 10, -1, 5, -8, 10, -9, -1, 11, 1, -13, -9, -3, -6, 2,
    -1, -10, 1, 12, -13, 1, -8, -10, 8, -11, 10, -6, 2, -13, 3, -6,
    7, -13, 12, -9, -10, -10, -5, -7, -10, -8, -8, -13, 4, -6, 8, 5,
    3, 12, 8, -13, -4, 2, -3, -3, 5, -13, 10, -12, 4, -13, 5, -1,
    -9, 9, -4, 3, 0, 3, 3, -9, -12, 1, -6, 1, 3, 2, 4, -8,
    -10, -10, -10, 9, 8, -13, 12, 12, -8, -12, -6, -5, 2, 2, 3, 7,
    10, 6, 11, -8, 6, 8, 8, -12, -7, 10, -6, 5, -3, -9, -3, 9,
    -1, -13, -1, 5, -3, -7, -3, 4, -8, -2, -8, 3, 4, 2, 12, 12,
    2, -5, 3, 11, 6, -9, 11, -13, 3, -1, 7, 12, 11, -1, 12, 4,
    -3, 0, -3, 6, 4, -11, 4, 12, 2, -4, 2, 1, -10, -6, -8, 1,
    -13, 7, -11, 1, -13, 12, -11, -13, 6, 0, 11, -13, 0, -1, 1, 4,
    -13, 3, -9, -2, -9, 8, -6, -3, -13, -6, -8, -2, 5, -9, 8, 10,
    2, 7, 3, -9, -1, -6, -1, -1, 9, 5, 11, -2, 11, -3, 12, -8,
    3, 0, 3, 5, -1, 4, 0, 10, 3, -6, 4, 5, -13, 0, -10, 5,
    5, 8, 12, 11, 8, 9, 9, -6, 7, -4, 8, -12, -10, 4, -10, 9,
    7, 3, 12, 4, 9, -7, 10, -2, 7, 0, 12, -2, -1, -6, 0, -11,
};
// clang-format on

constexpr int kHalfPatch = kOrbPatchSize / 2;

// Half-widths of the orientation disc: the integer points with u^2 + v^2 <= r(r + 1), i.e. inside radius
// r + 1/2. The set is symmetric under swapping u and v, so under a 90-degree image rotation the centroid
// turns exactly with the image.
constexpr std::array<int, kHalfPatch + 1> kDiscHalfWidth = [] {
  std::array<int, kHalfPatch + 1> half_width{};
  for (int v = 0; v <= kHalfPatch; ++v) {
    int u = kHalfPatch;
    while (u * u + v * v > kHalfPatch * (kHalfPatch + 1)) --u;
    half_width[static_cast<std::size_t>(v)] = u;
  }
  return half_width;
}();

void require_inside(const cv::Mat& image, cv::Point2f point, int margin, const char* function) {
  if (image.type() != CV_8UC1) {
    throw InputError(std::string(function) + ": image must be CV_8UC1, got type " + std::to_string(image.type()));
  }
  const int x = cvRound(point.x);
  const int y = cvRound(point.y);
  if (!std::isfinite(point.x) || !std::isfinite(point.y) || x < margin || y < margin || x >= image.cols - margin ||
      y >= image.rows - margin) {
    throw InputError(std::string(function) + ": point (" + std::to_string(point.x) + ", " + std::to_string(point.y) +
                     ") is not " + std::to_string(margin) + " pixels inside a " + std::to_string(image.cols) + "x" +
                     std::to_string(image.rows) + " image");
  }
}

// Answers "is a masked pixel near this corner" and "is this whole level-0 rectangle masked" in O(1).
class MaskIndex {
 public:
  explicit MaskIndex(const cv::Mat& mask) : mask_(mask) {
    if (mask_.empty()) return;
    cv::Mat ones;
    cv::compare(mask_, 0, ones, cv::CMP_NE);
    ones /= 255;
    cv::integral(ones, integral_, CV_32S);
  }

  // Whether any masked level-0 pixel lies in the box of half-side `radius` level pixels around a corner at
  // `level_point` of a level `scale` times coarser; radius 0 asks about the one pixel the corner rounds to.
  bool masked_near(cv::Point2f level_point, double scale, int radius) const {
    if (mask_.empty()) return false;
    const auto to_level0 = [&](float level_coordinate, int offset) {
      return cvRound((level_coordinate + static_cast<float>(offset)) * static_cast<float>(scale));
    };
    return masked_in(to_level0(level_point.x, -radius), to_level0(level_point.y, -radius),
                     to_level0(level_point.x, radius) + 1, to_level0(level_point.y, radius) + 1) > 0;
  }

  // [x0, x1) x [y0, y1) in level-0 pixels, clipped to the image.
  bool fully_masked(int x0, int y0, int x1, int y1) const {
    if (mask_.empty()) return false;
    clip(x0, y0, x1, y1);
    return masked_in(x0, y0, x1, y1) == static_cast<long>(x1 - x0) * (y1 - y0);
  }

 private:
  void clip(int& x0, int& y0, int& x1, int& y1) const {
    x0 = std::clamp(x0, 0, mask_.cols);
    x1 = std::clamp(x1, 0, mask_.cols);
    y0 = std::clamp(y0, 0, mask_.rows);
    y1 = std::clamp(y1, 0, mask_.rows);
  }

  // Masked pixels in [x0, x1) x [y0, y1), clipped to the image.
  long masked_in(int x0, int y0, int x1, int y1) const {
    clip(x0, y0, x1, y1);
    return static_cast<long>(integral_.at<int>(y1, x1)) - integral_.at<int>(y0, x1) - integral_.at<int>(y1, x0) +
           integral_.at<int>(y0, x0);
  }

  cv::Mat mask_;
  cv::Mat integral_;
};

// The level area where keypoints may lie, [x0, x1) x [y0, y1) in level pixels.
struct DetectionArea {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
};

DetectionArea detection_area(const cv::Mat& level) {
  return {kOrbEdge, kOrbEdge, level.cols - kOrbEdge, level.rows - kOrbEdge};
}

// Whether the mask covers every level-0 pixel the cell's keypoints round to once scaled.
bool covered(const MaskIndex& mask, const OrbDetection::Cell& cell, double scale) {
  return mask.fully_masked(static_cast<int>(std::floor(cell.x0 * scale)), static_cast<int>(std::floor(cell.y0 * scale)),
                           static_cast<int>(std::ceil((cell.x1 - 1) * scale)) + 1,
                           static_cast<int>(std::ceil((cell.y1 - 1) * scale)) + 1);
}

cv::Rect to_rect(const OrbDetection::Cell& cell) { return {cell.x0, cell.y0, cell.x1 - cell.x0, cell.y1 - cell.y0}; }

// FAST corners of `cell` alone at `threshold`, in level coordinates: cv::FAST on the cell and its ring.
std::vector<cv::KeyPoint> fast_in_cell(const cv::Mat& level, const OrbDetection::Cell& cell, int threshold) {
  constexpr int ring = kFastRingRadius;
  std::vector<cv::KeyPoint> corners;
  cv::FAST(level(cv::Range(cell.y0 - ring, cell.y1 + ring), cv::Range(cell.x0 - ring, cell.x1 + ring)), corners,
           threshold, true);
  const cv::Point2f offset(static_cast<float>(cell.x0 - ring), static_cast<float>(cell.y0 - ring));
  for (cv::KeyPoint& corner : corners) corner.pt += offset;
  return corners;
}

// The level's cells, each with its FAST corners at ini_th_fast.
std::vector<OrbDetection::Cell> detect_cells(const cv::Mat& level, const OrbExtractorOptions& options) {
  std::vector<OrbDetection::Cell> cells;
  const DetectionArea area = detection_area(level);
  if (area.empty()) return cells;
  const int width = area.x1 - area.x0;
  const int height = area.y1 - area.y0;
  const int n_cols = std::max(1, cvRound(static_cast<double>(width) / options.cell_size));
  const int n_rows = std::max(1, cvRound(static_cast<double>(height) / options.cell_size));
  const CellFast fast(level, cv::Rect(area.x0, area.y0, width, height), options.ini_th_fast);
  for (int row = 0; row < n_rows; ++row) {
    for (int col = 0; col < n_cols; ++col) {
      OrbDetection::Cell cell;
      cell.x0 = area.x0 + width * col / n_cols;
      cell.x1 = area.x0 + width * (col + 1) / n_cols;
      cell.y0 = area.y0 + height * row / n_rows;
      cell.y1 = area.y0 + height * (row + 1) / n_rows;
      cell.corners = fast.corners(to_rect(cell));
      cells.push_back(std::move(cell));
    }
  }
  return cells;
}

// A level's corners left for the quadtree, and the count of its ini_th_fast corners with and without the mask.
struct LevelCorners {
  std::vector<cv::KeyPoint> unmasked;
  int detected = 0;
  int masked = 0;
};

// The level's unmasked corners, cell by cell: those found at ini_th_fast, or, in a cell where the mask leaves
// none of them, those found at min_th_fast.
LevelCorners unmasked_corners(const cv::Mat& level, const std::vector<OrbDetection::Cell>& cells, double scale,
                              const MaskIndex& mask, const OrbExtractorOptions& options) {
  LevelCorners out;
  const auto append_unmasked = [&](const std::vector<cv::KeyPoint>& corners) {
    const std::size_t before = out.unmasked.size();
    for (const cv::KeyPoint& corner : corners) {
      if (!mask.masked_near(corner.pt, scale, options.mask_support_radius)) out.unmasked.push_back(corner);
    }
    return out.unmasked.size() - before;
  };
  for (const OrbDetection::Cell& cell : cells) {
    out.detected += static_cast<int>(cell.corners.size());
    if (covered(mask, cell, scale)) {
      out.masked += static_cast<int>(cell.corners.size());
      continue;
    }
    const std::size_t appended = append_unmasked(cell.corners);
    out.masked += static_cast<int>(cell.corners.size() - appended);
    // Searched again alone, by cv::FAST on the cell itself (what CellFast reproduces): one pass over the level
    // at min_th_fast costs more than the few cells it serves, and for one cell CellFast's index only adds.
    if (appended == 0) append_unmasked(fast_in_cell(level, cell, options.min_th_fast));
  }
  return out;
}

// Runs body(level) for every level, on OpenCV's worker pool when `parallel`.
template <class Body>
void for_each_level(bool parallel, std::size_t n_levels, const Body& body) {
  if (parallel) {
    detail::parallel_for(cv::Range(0, static_cast<int>(n_levels)), [&](const cv::Range& range) {
      for (int level = range.start; level < range.end; ++level) body(static_cast<std::size_t>(level));
    });
  } else {
    for (std::size_t level = 0; level < n_levels; ++level) body(level);
  }
}

// The smoothing rBRIEF samples (smooth_for_orb), into `out` so that a buffer of the right size is reused.
void smooth_into(const cv::Mat& image, cv::Mat& out) {
  cv::GaussianBlur(image, out, cv::Size(7, 7), 2.0, 2.0, cv::BORDER_REFLECT_101);
}

// The pyramid of a grey level-0 image: each level resized from the one before (ORB-SLAM2's chain). Levels
// already of the right size are overwritten in place.
void build_pyramid(const cv::Mat& level0, const std::vector<double>& scales, std::vector<cv::Mat>& pyramid) {
  pyramid.resize(scales.size());
  pyramid[0] = level0;
  for (std::size_t level = 1; level < scales.size(); ++level) {
    const cv::Size size(cvRound(level0.cols / scales[level]), cvRound(level0.rows / scales[level]));
    if (size.width < 1 || size.height < 1) {
      pyramid[level].release();
      continue;
    }
    cv::resize(pyramid[level - 1], pyramid[level], size, 0.0, 0.0, cv::INTER_LINEAR_EXACT);
  }
}

// What orientation and descriptors read when the mask is filled (OrbExtractorOptions::mask_fill), with the
// fill's scratch images. Kept per thread and overwritten frame after frame: fresh megabyte buffers every
// frame cost more in page faults than the arithmetic does.
struct FilledLevels {
  cv::Mat hole, level0;
  std::vector<cv::Mat> pyramid, smoothed;
  std::vector<cv::Mat> values, weights;
  cv::Mat value, filled, coarser, share, filled8;
};

// Push-pull interpolation (Gortler et al., "The Lumigraph", 1996) of the pixels of `out` under ws.hole:
// weighted values and their weights are halved level by level until every pixel has support, then each
// finer level takes the coarser one's value where its own weight falls short. A hole pixel gets a smooth
// blend of the pixels around it and nothing of its own, so what lay under the mask cannot reach a descriptor.
void fill_holes(FilledLevels& ws, cv::Mat& out) {
  ws.values.resize(1);
  ws.weights.resize(1);
  // Weights exactly 0 and 1: 1 - 255 / 255 in float is not quite 0, and a hole pixel's own value would then
  // decide the fill where no valid pixel is near.
  cv::compare(ws.hole, 0, ws.filled8, cv::CMP_EQ);
  ws.filled8.convertTo(ws.weights[0], CV_32F, 1.0 / 255.0);
  if (cv::countNonZero(ws.weights[0]) == 0) return;
  out.convertTo(ws.value, CV_32F);
  cv::multiply(ws.value, ws.weights[0], ws.values[0]);
  std::size_t top = 0;
  for (;;) {
    double least = 0.0;
    cv::minMaxLoc(ws.weights[top], &least);
    if (least > 0.0 || ws.weights[top].rows < 2 || ws.weights[top].cols < 2) break;
    if (ws.values.size() == top + 1) {
      ws.values.emplace_back();
      ws.weights.emplace_back();
    }
    cv::pyrDown(ws.values[top], ws.values[top + 1]);
    cv::pyrDown(ws.weights[top], ws.weights[top + 1]);
    ++top;
  }
  cv::max(ws.weights[top], 1e-12, ws.share);
  cv::divide(ws.values[top], ws.share, ws.filled);
  for (std::size_t level = top; level-- > 0;) {
    cv::pyrUp(ws.filled, ws.coarser, ws.values[level].size());
    cv::subtract(cv::Scalar(1.0), ws.weights[level], ws.share);
    cv::multiply(ws.share, ws.coarser, ws.share);
    cv::add(ws.values[level], ws.share, ws.filled);
  }
  ws.filled.convertTo(ws.filled8, CV_8U);
  ws.filled8.copyTo(out, ws.hole);
}

// The per-thread workspace of the fill.
FilledLevels& filled_workspace() {
  thread_local FilledLevels ws;
  return ws;
}

// ws.hole = the mask grown by `margin` pixels (a square).
const cv::Mat& grow_hole(FilledLevels& ws, const cv::Mat& mask, int margin) {
  cv::compare(mask, 0, ws.hole, cv::CMP_NE);
  if (margin > 0) {
    const int side = 2 * margin + 1;
    cv::dilate(ws.hole, ws.hole, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(side, side)));
  }
  return ws.hole;
}

// The pyramid and smoothed levels of `level0` with ws.hole filled in; only the levels with a budget are
// smoothed.
void fill_levels(FilledLevels& ws, const cv::Mat& level0, const std::vector<double>& scales,
                 const std::vector<int>& budget, bool parallel) {
  level0.copyTo(ws.level0);
  fill_holes(ws, ws.level0);
  build_pyramid(ws.level0, scales, ws.pyramid);
  ws.smoothed.resize(scales.size());
  for_each_level(parallel, scales.size(), [&](std::size_t level) {
    if (budget[level] > 0) smooth_into(ws.pyramid[level], ws.smoothed[level]);
  });
}

void check_image(const cv::Mat& image) {
  if (image.empty()) throw InputError("OrbExtractor: empty image");
  if (image.type() != CV_8UC1 && image.type() != CV_8UC3) {
    throw InputError("OrbExtractor: image must be CV_8UC1 or CV_8UC3, got type " +
                     std::to_string(image.type()));
  }
}

void check_mask(const cv::Mat& mask, cv::Size image_size) {
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != image_size)) {
    throw InputError("OrbExtractor: mask must be CV_8UC1 of the image size " + std::to_string(image_size.width) +
                     "x" + std::to_string(image_size.height) + ", got type " + std::to_string(mask.type()) +
                     " and size " + std::to_string(mask.cols) + "x" + std::to_string(mask.rows));
  }
}

// Splits the budget over the levels in proportion to 1/scale_factor^level, the share of image a level
// holds. A level with fewer corners than its share keeps them all and the rest is split again over the
// others, so the total is min(n_features, corners found).
std::vector<int> level_budgets(int n_features, double scale_factor, const std::vector<int>& capacity) {
  const std::size_t n_levels = capacity.size();
  std::vector<double> weight(n_levels);
  for (std::size_t level = 0; level < n_levels; ++level)
    weight[level] = std::pow(scale_factor, -static_cast<double>(level));
  std::vector<int> budget(n_levels, 0);
  std::vector<bool> settled(n_levels, false);
  int remaining = n_features;
  for (;;) {
    double total_weight = 0.0;
    for (std::size_t level = 0; level < n_levels; ++level) {
      if (!settled[level]) total_weight += weight[level];
    }
    if (total_weight == 0.0) break;
    std::vector<int> share(n_levels, 0);
    double cumulative = 0.0;
    int given = 0;
    for (std::size_t level = 0; level < n_levels; ++level) {
      if (settled[level]) continue;
      cumulative += weight[level];
      const int up_to = static_cast<int>(std::lround(remaining * cumulative / total_weight));
      share[level] = up_to - given;
      given = up_to;
    }
    bool capped = false;
    for (std::size_t level = 0; level < n_levels; ++level) {
      if (!settled[level] && share[level] >= capacity[level]) {
        budget[level] = capacity[level];
        remaining -= capacity[level];
        settled[level] = true;
        capped = true;
      }
    }
    if (!capped) {
      for (std::size_t level = 0; level < n_levels; ++level) {
        if (!settled[level]) budget[level] = share[level];
      }
      break;
    }
  }
  return budget;
}

struct QuadNode {
  float x0, y0, x1, y1;
  std::vector<int> members;
};

// Indices (ascending) of at most `budget` corners spread over `area`: the node holding most corners is
// split into quadrants until there are `budget` non-empty nodes, then each node keeps its strongest corner.
std::vector<int> distribute_quadtree(const std::vector<cv::KeyPoint>& corners, int budget, const DetectionArea& area) {
  std::vector<int> kept;
  if (budget <= 0) return kept;
  if (corners.size() <= static_cast<std::size_t>(budget)) {
    kept.resize(corners.size());
    std::iota(kept.begin(), kept.end(), 0);
    return kept;
  }
  std::vector<QuadNode> nodes;
  std::vector<int> leaves;
  // Most members first; among equals the older node, so the order of splits is fixed.
  std::priority_queue<std::pair<std::size_t, int>> splittable;
  const auto add_node = [&](QuadNode node) {
    if (node.members.empty()) return;
    const int id = static_cast<int>(nodes.size());
    // Corners sit on integer pixels, so a node under one pixel wide and tall holds one unless two corners
    // share a pixel; such a node cannot be split further.
    const bool single = node.members.size() == 1 || (node.x1 - node.x0 <= 1.0f && node.y1 - node.y0 <= 1.0f);
    nodes.push_back(std::move(node));
    if (single) {
      leaves.push_back(id);
    } else {
      splittable.emplace(nodes.back().members.size(), -id);
    }
  };

  const float width = static_cast<float>(area.x1 - area.x0);
  const float height = static_cast<float>(area.y1 - area.y0);
  const int n_initial = std::max(1, static_cast<int>(std::lround(width / height)));
  std::vector<QuadNode> initial(static_cast<std::size_t>(n_initial));
  for (int i = 0; i < n_initial; ++i) {
    initial[static_cast<std::size_t>(i)] = {area.x0 + width * static_cast<float>(i) / static_cast<float>(n_initial),
                                            static_cast<float>(area.y0),
                                            area.x0 + width * static_cast<float>(i + 1) / static_cast<float>(n_initial),
                                            static_cast<float>(area.y1),
                                            {}};
  }
  for (int index = 0; index < static_cast<int>(corners.size()); ++index) {
    const float x = corners[static_cast<std::size_t>(index)].pt.x;
    const int column = std::clamp(
        static_cast<int>((x - static_cast<float>(area.x0)) * static_cast<float>(n_initial) / width), 0, n_initial - 1);
    initial[static_cast<std::size_t>(column)].members.push_back(index);
  }
  for (QuadNode& node : initial) add_node(std::move(node));

  while (!splittable.empty() && leaves.size() + splittable.size() < static_cast<std::size_t>(budget)) {
    const int id = -splittable.top().second;
    splittable.pop();
    QuadNode parent = std::move(nodes[static_cast<std::size_t>(id)]);
    const float mid_x = 0.5f * (parent.x0 + parent.x1);
    const float mid_y = 0.5f * (parent.y0 + parent.y1);
    std::array<QuadNode, 4> children = {
        QuadNode{parent.x0, parent.y0, mid_x, mid_y, {}}, QuadNode{mid_x, parent.y0, parent.x1, mid_y, {}},
        QuadNode{parent.x0, mid_y, mid_x, parent.y1, {}}, QuadNode{mid_x, mid_y, parent.x1, parent.y1, {}}};
    for (const int member : parent.members) {
      const cv::Point2f& pt = corners[static_cast<std::size_t>(member)].pt;
      children[static_cast<std::size_t>((pt.x < mid_x ? 0 : 1) + (pt.y < mid_y ? 0 : 2))].members.push_back(member);
    }
    for (QuadNode& child : children) add_node(std::move(child));
  }
  while (!splittable.empty()) {
    leaves.push_back(-splittable.top().second);
    splittable.pop();
  }

  const auto stronger = [&](int a, int b) {
    const float ra = corners[static_cast<std::size_t>(a)].response;
    const float rb = corners[static_cast<std::size_t>(b)].response;
    return ra != rb ? ra > rb : a < b;
  };
  for (const int id : leaves) {
    const std::vector<int>& members = nodes[static_cast<std::size_t>(id)].members;
    kept.push_back(*std::min_element(members.begin(), members.end(), stronger));
  }
  if (kept.size() > static_cast<std::size_t>(budget)) {
    std::sort(kept.begin(), kept.end(), stronger);
    kept.resize(static_cast<std::size_t>(budget));
  }
  std::sort(kept.begin(), kept.end());
  return kept;
}

}  // namespace

float intensity_centroid_angle(const cv::Mat& image, cv::Point2f level_point) {
  require_inside(image, level_point, kHalfPatch, "intensity_centroid_angle");
  const int cx = cvRound(level_point.x);
  const int cy = cvRound(level_point.y);
  long m10 = 0;
  long m01 = 0;
  for (int v = -kHalfPatch; v <= kHalfPatch; ++v) {
    const std::uint8_t* row = image.ptr<std::uint8_t>(cy + v);
    const int half_width = kDiscHalfWidth[static_cast<std::size_t>(std::abs(v))];
    for (int u = -half_width; u <= half_width; ++u) {
      const int value = row[cx + u];
      m10 += u * value;
      m01 += v * value;
    }
  }
  double degrees = std::atan2(static_cast<double>(m01), static_cast<double>(m10)) * 180.0 / CV_PI;
  if (degrees < 0.0) degrees += 360.0;
  const float angle = static_cast<float>(degrees);
  return angle >= 360.0f ? 0.0f : angle;
}

void compute_orb_descriptor(const cv::Mat& smoothed, cv::Point2f level_point, float angle_degrees,
                            std::uint8_t* descriptor) {
  require_inside(smoothed, level_point, kOrbEdge - 1, "compute_orb_descriptor");
  // Same float arithmetic and rounding as OpenCV's ORB, so the bits agree with cv::ORB on the same image.
  const float angle = angle_degrees * static_cast<float>(CV_PI / 180.0);
  const float a = std::cos(angle);
  const float b = std::sin(angle);
  const std::uint8_t* center = &smoothed.at<std::uint8_t>(cvRound(level_point.y), cvRound(level_point.x));
  const int step = static_cast<int>(smoothed.step);
  const auto sample = [&](std::size_t point) {
    const int x = kBriefPattern[2 * point];
    const int y = kBriefPattern[2 * point + 1];
    return center[cvRound(static_cast<float>(x) * b + static_cast<float>(y) * a) * step +
                  cvRound(static_cast<float>(x) * a - static_cast<float>(y) * b)];
  };
  for (std::size_t byte = 0; byte < static_cast<std::size_t>(kOrbDescriptorBytes); ++byte) {
    int value = 0;
    for (std::size_t bit = 0; bit < 8; ++bit) {
      const std::size_t pair = 8 * byte + bit;
      value |= static_cast<int>(sample(2 * pair) < sample(2 * pair + 1)) << bit;
    }
    descriptor[byte] = static_cast<std::uint8_t>(value);
  }
}

cv::Mat smooth_for_orb(const cv::Mat& image) {
  cv::Mat smoothed;
  smooth_into(image, smoothed);
  return smoothed;
}

OrbExtractor::OrbExtractor() : OrbExtractor(Options{}) {}

OrbExtractor::OrbExtractor(const Options& options) : options_(options) {
  const auto reject = [](const std::string& what) { throw InputError("OrbExtractor: " + what); };
  if (options.n_features <= 0 || options.n_features > kMaxOrbFeatures) {
    reject("n_features must be in 1.." + std::to_string(kMaxOrbFeatures) + ", got " + std::to_string(options.n_features));
  }
  if (!(options.scale_factor > 1.0) || !std::isfinite(options.scale_factor)) {
    reject("scale_factor must be a finite number above 1, got " + std::to_string(options.scale_factor));
  }
  if (options.n_levels < 1 || options.n_levels > kMaxOrbLevels) {
    reject("n_levels must be in 1.." + std::to_string(kMaxOrbLevels) + ", got " + std::to_string(options.n_levels));
  }
  if (options.ini_th_fast < 1 || options.ini_th_fast > 255) {
    reject("ini_th_fast must be in 1..255, got " + std::to_string(options.ini_th_fast));
  }
  if (options.min_th_fast < 1 || options.min_th_fast > options.ini_th_fast) {
    reject("min_th_fast must be in 1..ini_th_fast, got " + std::to_string(options.min_th_fast));
  }
  if (options.cell_size < 8) reject("cell_size must be at least 8 pixels, got " + std::to_string(options.cell_size));
  if (options.mask_support_radius < 0 || options.mask_support_radius > kOrbEdge) {
    reject("mask_support_radius must be in 0.." + std::to_string(kOrbEdge) + ", got " +
           std::to_string(options.mask_support_radius));
  }
  if (options.mask_fill_margin < 0 || options.mask_fill_margin > kOrbEdge) {
    reject("mask_fill_margin must be in 0.." + std::to_string(kOrbEdge) + ", got " +
           std::to_string(options.mask_fill_margin));
  }
  scales_.resize(static_cast<std::size_t>(options.n_levels));
  scales_[0] = 1.0;
  for (std::size_t level = 1; level < scales_.size(); ++level)
    scales_[level] = scales_[level - 1] * options.scale_factor;
}

OrbFeatures OrbExtractor::extract(const cv::Mat& image, const cv::Mat& mask) const {
  check_image(image);
  check_mask(mask, image.size());
  return extract(detect(image), mask);
}

OrbDetection OrbExtractor::detect(const cv::Mat& image) const {
  check_image(image);
  OrbDetection detection;
  detection.image_size = image.size();
  const std::size_t n_levels = scales_.size();
  cv::Mat gray = image;
  if (image.type() == CV_8UC3) cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  build_pyramid(gray, scales_, detection.pyramid);
  const std::vector<cv::Mat>& pyramid = detection.pyramid;
  detection.smoothed.resize(n_levels);
  detection.cells.resize(n_levels);
  for_each_level(options_.parallel_levels, n_levels, [&](std::size_t level) {
    if (pyramid[level].empty()) return;
    detection.smoothed[level] = smooth_for_orb(pyramid[level]);
    detection.cells[level] = detect_cells(pyramid[level], options_);
  });
  return detection;
}

OrbFeatures OrbExtractor::extract(const OrbDetection& detection, const cv::Mat& mask) const {
  const std::size_t n_levels = scales_.size();
  if (detection.pyramid.size() != n_levels || detection.smoothed.size() != n_levels ||
      detection.cells.size() != n_levels) {
    throw InputError("OrbExtractor::extract: the detection has " + std::to_string(detection.pyramid.size()) +
                     " levels, this extractor " + std::to_string(n_levels));
  }
  check_mask(mask, detection.image_size);
  OrbFeatures features;
  // With mask_fill, the mask grown by mask_fill_margin is both what corners are tested against and what the
  // fill replaces, so a rim the mask leaves out neither makes corners nor reaches descriptors.
  const bool fill = options_.mask_fill && !mask.empty() && cv::countNonZero(mask) > 0;
  FilledLevels& filled = filled_workspace();
  const MaskIndex mask_index(fill ? grow_hole(filled, mask, options_.mask_fill_margin) : mask);
  const std::vector<cv::Mat>& pyramid = detection.pyramid;

  std::vector<LevelCorners> level_corners(n_levels);
  for_each_level(options_.parallel_levels, n_levels, [&](std::size_t level) {
    if (!pyramid[level].empty()) {
      level_corners[level] =
          unmasked_corners(pyramid[level], detection.cells[level], scales_[level], mask_index, options_);
    }
  });
  std::vector<std::vector<cv::KeyPoint>> corners(n_levels);
  std::vector<int> capacity(n_levels);
  for (std::size_t level = 0; level < n_levels; ++level) {
    corners[level] = std::move(level_corners[level].unmasked);
    capacity[level] = static_cast<int>(corners[level].size());
    features.corners_detected += level_corners[level].detected;
    features.corners_masked += level_corners[level].masked;
  }
  const std::vector<int> budget = level_budgets(options_.n_features, options_.scale_factor, capacity);

  // Orientation and descriptors read the images with the mask filled in from around it.
  const std::vector<cv::Mat>* described = &pyramid;
  const std::vector<cv::Mat>* described_smoothed = &detection.smoothed;
  if (fill) {
    fill_levels(filled, pyramid[0], scales_, budget, options_.parallel_levels);
    described = &filled.pyramid;
    described_smoothed = &filled.smoothed;
  }

  std::vector<std::vector<cv::KeyPoint>> level_keypoints(n_levels);
  std::vector<cv::Mat> level_descriptors(n_levels);
  for_each_level(options_.parallel_levels, n_levels, [&](std::size_t level) {
    if (budget[level] == 0) return;
    const std::vector<int> kept = distribute_quadtree(corners[level], budget[level], detection_area(pyramid[level]));
    const cv::Mat& smoothed = (*described_smoothed)[level];
    const float scale = static_cast<float>(scales_[level]);
    std::vector<cv::KeyPoint>& keypoints = level_keypoints[level];
    cv::Mat& descriptors = level_descriptors[level];
    keypoints.reserve(kept.size());
    descriptors.create(static_cast<int>(kept.size()), kOrbDescriptorBytes, CV_8UC1);
    for (std::size_t i = 0; i < kept.size(); ++i) {
      const cv::KeyPoint& corner = corners[level][static_cast<std::size_t>(kept[i])];
      const float angle = intensity_centroid_angle((*described)[level], corner.pt);
      compute_orb_descriptor(smoothed, corner.pt, angle, descriptors.ptr<std::uint8_t>(static_cast<int>(i)));
      keypoints.emplace_back(corner.pt * scale, static_cast<float>(kOrbPatchSize) * scale, angle, corner.response,
                             static_cast<int>(level));
    }
  });

  int total = 0;
  for (const std::vector<cv::KeyPoint>& keypoints : level_keypoints) total += static_cast<int>(keypoints.size());
  if (total == 0) return features;
  features.keypoints.reserve(static_cast<std::size_t>(total));
  features.descriptors.create(total, kOrbDescriptorBytes, CV_8UC1);
  for (std::size_t level = 0; level < n_levels; ++level) {
    const int first = static_cast<int>(features.keypoints.size());
    features.keypoints.insert(features.keypoints.end(), level_keypoints[level].begin(), level_keypoints[level].end());
    if (!level_descriptors[level].empty()) {
      level_descriptors[level].copyTo(
          features.descriptors.rowRange(first, static_cast<int>(features.keypoints.size())));
    }
  }
  return features;
}

}  // namespace maskslam
