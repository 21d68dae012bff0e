#pragma once

// The message of the InputError `call` throws, or "" when it throws none: for tests that pin an error's text.

#include <string>

#include "maskslam/error.hpp"

namespace maskslam::testing {

template <class F>
std::string input_error_message(F call) {
  try {
    call();
  } catch (const InputError& error) {
    return error.what();
  }
  return "";
}

}  // namespace maskslam::testing
