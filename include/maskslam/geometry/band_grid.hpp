#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace maskslam {

/// 2-D points bucketed on a square grid for queries by a line's band: an epipolar search then reads the cells
/// the band around its line crosses instead of every keypoint.
class BandGrid {
 public:
  /// `cell`: the side of a cell, in the points' units (finite, > 0, else InputError). A point that is not
  /// finite is left out: no line is near it. Cells grow (doubling) while there would be more than
  /// max(1024, 4 x points) of them.
  BandGrid(const std::vector<Eigen::Vector2d>& points, double cell);

  /// Appends the indices of the points of every cell that holds a point within `half_width` of the line
  /// line.x() u + line.y() v + line.z() = 0: a superset of the points within the band, in no particular
  /// order. Nothing for a degenerate line (both direction terms 0, or not finite).
  void collect(const Eigen::Vector3d& line, double half_width, std::vector<std::size_t>& out) const;

 private:
  double cell_;
  Eigen::Vector2d min_ = Eigen::Vector2d::Zero();
  int cols_ = 0;
  int rows_ = 0;
  std::vector<std::vector<std::size_t>> cells_;
};

}  // namespace maskslam
