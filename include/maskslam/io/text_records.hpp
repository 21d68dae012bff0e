#pragma once

// Line-oriented text tables shared by the dataset and trajectory parsers. Internal: the public readers in
// this folder are the API.

#include <Eigen/Geometry>
#include <cstdint>
#include <fstream>
#include <istream>
#include <string>
#include <string_view>
#include <vector>

namespace maskslam::detail {

// One non-empty, non-comment line split into fields; `line` is 1-based.
struct TextRecord {
  int line = 0;
  std::vector<std::string> fields;
};

enum class FieldSeparator { kWhitespace, kComma };

// Splits a text into records. Lines whose first non-blank character is '#' and blank lines are skipped;
// a trailing '\r' (CRLF files) is dropped. With kComma, fields are separated by commas and trimmed of
// blanks, so an empty field is kept (and then fails to parse).
std::vector<TextRecord> read_records(std::istream& in, const std::string& source, FieldSeparator separator);

// Throws InputError unless the record has exactly `count` fields (or at least `count` with `at_least`).
void require_field_count(const TextRecord& record, std::size_t count, const std::string& source,
                         const char* what, bool at_least = false);

// A finite double, or InputError naming `what`, the field, the source and the line.
double parse_double(std::string_view field, const std::string& source, int line, const char* what);

// A decimal integer that fits std::int64_t, or InputError.
std::int64_t parse_int64(std::string_view field, const std::string& source, int line, const char* what);

// Throws InputError unless `current` > `previous`.
void require_increasing(double previous, double current, const std::string& source, int line);

// The normalised quaternion (w, x, y, z), or InputError when its norm is not within kUnitTolerance
// (trajectory_io.hpp) of 1.
Eigen::Quaterniond checked_unit_quaternion(double w, double x, double y, double z, const std::string& source,
                                           int line);

// `R`, or InputError when it is not a rotation: max |R^T R - I| above kUnitTolerance, or det R <= 0.
Eigen::Matrix3d checked_rotation(const Eigen::Matrix3d& R, const std::string& source, int line);

// Shortest decimal text that reads back to exactly `value` (std::to_chars).
std::string exact_decimal(double value);

// Opens `path` for reading or throws InputError naming it.
std::ifstream open_input(const std::string& path);
// Opens `path` for writing or throws InputError naming it.
std::ofstream open_output(const std::string& path);
// Throws InputError naming `path` if `out` failed after writing.
void finish_output(std::ostream& out, const std::string& path);

}  // namespace maskslam::detail
