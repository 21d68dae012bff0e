#include "maskslam/error.hpp"

namespace maskslam {
namespace {

std::string located(const std::string& message, const std::string& file, int line) {
  if (file.empty()) return message;
  if (line <= 0) return file + ": " + message;
  return file + ":" + std::to_string(line) + ": " + message;
}

}  // namespace

InputError::InputError(const std::string& message) : std::runtime_error(message) {}

InputError::InputError(const std::string& message, const std::string& file, int line)
    : std::runtime_error(located(message, file, line)), file_(file), line_(line) {}

}  // namespace maskslam
