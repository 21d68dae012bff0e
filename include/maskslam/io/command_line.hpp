#pragma once

// Arguments of the command-line programs: a command line that breaks the usage throws UsageError (the
// programs exit with code 2 and their usage text); the whole value of a number must parse.

#include <cmath>
#include <limits>
#include <opencv2/core/types.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "maskslam/error.hpp"

namespace maskslam {

/// A command line that breaks a program's usage: an unknown flag, a missing or malformed value.
class UsageError : public InputError {
 public:
  using InputError::InputError;
};

inline double parse_number(const std::string& flag, const std::string& value) {
  std::size_t used = 0;
  double number = 0;
  try {
    number = std::stod(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != value.size()) throw UsageError(flag + ": '" + value + "' is not a number");
  return number;
}

inline int parse_integer(const std::string& flag, const std::string& value) {
  const double number = parse_number(flag, value);
  // Range first: converting a double outside int's range is undefined.
  if (!(std::abs(number) <= double(std::numeric_limits<int>::max())) || number != std::trunc(number)) {
    throw UsageError(flag + ": '" + value + "' is not an integer in the int range");
  }
  return static_cast<int>(number);
}

/// The non-empty items of a comma-separated list (PATH[,PATH...]).
inline std::vector<std::string> split_list(const std::string& value) {
  std::vector<std::string> items;
  std::stringstream list(value);
  for (std::string item; std::getline(list, item, ',');) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

/// WIDTHxHEIGHT in pixels, each side an integer in [min_side, max_side].
inline cv::Size parse_size(const std::string& flag, const std::string& value, int min_side, int max_side) {
  const std::string expected = flag + ": '" + value + "' is not WIDTHxHEIGHT with each side " +
                               std::to_string(min_side) + ".." + std::to_string(max_side);
  const auto side = [&](const std::string& digits) {
    if (digits.empty() || digits.size() > 6 || digits.find_first_not_of("0123456789") != std::string::npos) {
      throw UsageError(expected);
    }
    const int n = std::stoi(digits);
    if (n < min_side || n > max_side) throw UsageError(expected);
    return n;
  };
  const std::size_t x = value.find('x');
  if (x == std::string::npos) throw UsageError(expected);
  return {side(value.substr(0, x)), side(value.substr(x + 1))};
}

}  // namespace maskslam
