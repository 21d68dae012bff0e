#pragma once

// Internal: cv::FileStorage over YAML text, for the settings reader and EuRoC's sensor.yaml.

#include <opencv2/core.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include "maskslam/error.hpp"

namespace maskslam::detail {

// Parses YAML text with cv::FileStorage. OpenCV only recognises YAML text that starts with a "%YAML"
// directive, which EuRoC's files lack, so one is supplied when missing. Parse failures are InputError.
cv::FileStorage open_yaml(const std::string& yaml, const std::string& source);

// The value of an int or real node; nullopt for any other kind (string, sequence, map, none).
std::optional<double> yaml_number(const cv::FileNode& node);

// Runs `read` (which parses and walks a cv::FileStorage) and turns what OpenCV throws into InputError
// naming `source`: its assertions on unexpected node kinds (indexing a scalar as a map), and the
// std::length_error its 4.6 parser raises for a key with no name (": 1").
template <class Read>
auto translate_cv_errors(const std::string& source, Read&& read) -> decltype(read()) {
  try {
    return read();
  } catch (const InputError&) {
    throw;
  } catch (const cv::Exception& e) {
    throw InputError("unexpected YAML structure: " + e.err, source);
  } catch (const std::length_error& e) {
    throw InputError(std::string("YAML parser failed: ") + e.what(), source);
  }
}

// The whole content of a file, or InputError naming it.
std::string read_text_file(const std::string& path);

}  // namespace maskslam::detail
