#pragma once

// Arguments of the command-line programs: a command line that breaks the usage throws UsageError (the
// programs exit with code 2 and their usage text); the whole value of a number must parse.

#include <cmath>
#include <limits>
#include <string>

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

}  // namespace maskslam
