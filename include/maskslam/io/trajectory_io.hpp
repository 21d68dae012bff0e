#pragma once

// Trajectory files in the two formats evaluation tools (evo, the TUM benchmark scripts, the KITTI devkit)
// read. Both store T_world_camera.
// - TUM: one pose per line, `timestamp tx ty tz qx qy qz qw`, '#' starts a comment line.
// - KITTI: one pose per line, the 12 numbers of the row-major 3x4 matrix [R | t]; timestamps live in a
//   separate times.txt with one number per line.
// Writers print the shortest decimal form that reads back to the same double, so a round trip is exact.
// Readers throw InputError with the file and line for a wrong column count, a non-finite number, a
// timestamp that does not strictly increase, a quaternion whose norm is not within kUnitTolerance of 1, or
// a rotation block that is not orthonormal within kUnitTolerance.

#include <istream>
#include <ostream>
#include <string>
#include <vector>

#include "maskslam/trajectory.hpp"

namespace maskslam {

/// Accepted deviation of a stored quaternion's norm from 1, and of a stored R^T R from I (max entry):
/// files written with few decimals are normalised, anything further off is a corrupt line.
inline constexpr double kUnitTolerance = 1e-2;

/// Reads a TUM trajectory file.
Trajectory read_tum_trajectory(const std::string& path);
/// Reads TUM trajectory text; `source` names it in error messages.
Trajectory read_tum_trajectory(std::istream& in, const std::string& source);
/// Writes a TUM trajectory file with a '#' header line.
void write_tum_trajectory(const std::string& path, const Trajectory& trajectory);
void write_tum_trajectory(std::ostream& out, const Trajectory& trajectory);
/// Writes one TUM line (no header), for a trajectory streamed pose by pose.
void write_tum_pose(std::ostream& out, const StampedPose& pose);

/// Reads a KITTI pose file. `timestamps` (seconds, e.g. from read_timestamps on times.txt) must have one
/// entry per pose; when empty, pose i gets timestamp i.
Trajectory read_kitti_trajectory(const std::string& path, const std::vector<double>& timestamps = {});
Trajectory read_kitti_trajectory(std::istream& in, const std::string& source,
                                 const std::vector<double>& timestamps = {});
/// Writes a KITTI pose file (timestamps are not part of the format).
void write_kitti_trajectory(const std::string& path, const Trajectory& trajectory);
void write_kitti_trajectory(std::ostream& out, const Trajectory& trajectory);

/// Reads a file of one timestamp per line (KITTI times.txt), strictly increasing, in seconds.
std::vector<double> read_timestamps(const std::string& path);
std::vector<double> read_timestamps(std::istream& in, const std::string& source);
/// Writes one timestamp per line, exactly.
void write_timestamps(const std::string& path, const std::vector<double>& timestamps);

}  // namespace maskslam
