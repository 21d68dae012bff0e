#include "maskslam/geometry/band_grid.hpp"

#include <algorithm>
#include <cmath>

#include "maskslam/error.hpp"

namespace maskslam {

BandGrid::BandGrid(const std::vector<Eigen::Vector2d>& points, double cell) : cell_(cell) {
  if (!(cell > 0) || !std::isfinite(cell)) throw InputError("BandGrid: the cell size must be finite and > 0");
  Eigen::Vector2d max = Eigen::Vector2d::Constant(-INFINITY);
  min_ = Eigen::Vector2d::Constant(INFINITY);
  for (const Eigen::Vector2d& p : points) {
    if (!p.allFinite()) continue;
    min_ = min_.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  if (!min_.allFinite()) return;
  // Points spread far apart for the cell get larger cells, so that the grid stays within a few cells a point.
  const double max_cells = std::max(1024.0, 4.0 * double(points.size()));
  while (((max.x() - min_.x()) / cell_ + 1) * ((max.y() - min_.y()) / cell_ + 1) > max_cells) cell_ *= 2;
  cols_ = int((max.x() - min_.x()) / cell_) + 1;
  rows_ = int((max.y() - min_.y()) / cell_) + 1;
  cells_.resize(std::size_t(cols_) * std::size_t(rows_));
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) continue;
    const int col = int((points[i].x() - min_.x()) / cell_), row = int((points[i].y() - min_.y()) / cell_);
    cells_[std::size_t(row) * std::size_t(cols_) + std::size_t(col)].push_back(i);
  }
}

void BandGrid::collect(const Eigen::Vector3d& line, double half_width, std::vector<std::size_t>& out) const {
  if (cells_.empty() || !line.allFinite() || !(line.head<2>().norm() > 0)) return;
  // Walk the axis the line runs along more: its slope against that axis is at most 1, so a step of one
  // cell crosses at most a few cells across.
  const bool along_u = std::abs(line.y()) >= std::abs(line.x());
  const double a = along_u ? line.x() : line.y(), b = along_u ? line.y() : line.x();
  const double reach = half_width * line.head<2>().norm() / std::abs(b);
  const int steps = along_u ? cols_ : rows_, across = along_u ? rows_ : cols_;
  const double start = along_u ? min_.x() : min_.y(), start_across = along_u ? min_.y() : min_.x();
  for (int step = 0; step < steps; ++step) {
    const double t0 = start + step * cell_, t1 = t0 + cell_;
    const double s0 = -(a * t0 + line.z()) / b, s1 = -(a * t1 + line.z()) / b;
    const double lo = (std::min(s0, s1) - reach - start_across) / cell_;
    const double hi = (std::max(s0, s1) + reach - start_across) / cell_;
    if (!(hi >= 0) || !(lo < across)) continue;
    const int first = lo <= 0 ? 0 : int(lo), last = hi >= across - 1 ? across - 1 : int(hi);
    for (int k = first; k <= last; ++k) {
      const std::size_t index = along_u ? std::size_t(k) * std::size_t(cols_) + std::size_t(step)
                                        : std::size_t(step) * std::size_t(cols_) + std::size_t(k);
      out.insert(out.end(), cells_[index].begin(), cells_[index].end());
    }
  }
}

}  // namespace maskslam
