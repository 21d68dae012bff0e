#pragma once

// Number arguments of the command-line programs: the whole value must parse, or InputError names the flag.

#include <string>

#include "maskslam/error.hpp"

namespace maskslam {

inline double parse_number(const std::string& flag, const std::string& value) {
  std::size_t used = 0;
  double number = 0;
  try {
    number = std::stod(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != value.size()) throw InputError(flag + ": '" + value + "' is not a number");
  return number;
}

inline int parse_integer(const std::string& flag, const std::string& value) {
  const double number = parse_number(flag, value);
  if (number != static_cast<int>(number)) throw InputError(flag + ": '" + value + "' is not an integer");
  return static_cast<int>(number);
}

}  // namespace maskslam
