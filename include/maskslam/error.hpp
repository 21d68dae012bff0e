#pragma once

#include <stdexcept>
#include <string>

namespace maskslam {

/// Thrown for input the library cannot use: a missing or malformed file, an image of the wrong size or
/// type, a model whose output does not fit. The message names the file and line, or the offending value.
/// Tracking failure is never an InputError: it is a state of the tracker.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message);
  /// `line` is 1-based; 0 means the error concerns the file as a whole.
  InputError(const std::string& message, const std::string& file, int line = 0);

  const std::string& file() const noexcept { return file_; }
  int line() const noexcept { return line_; }

 private:
  std::string file_;
  int line_ = 0;
};

}  // namespace maskslam
