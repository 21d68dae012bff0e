#include "maskslam/model_files.hpp"

#include <cstdlib>
#include <system_error>

#include "maskslam/error.hpp"

namespace maskslam {
namespace {

// Without a MASKSLAM_MODEL_DIR definition from the build, the models are those of the source tree this
// file was compiled from: <source>/src/model_files.cpp -> <source>/models.
std::filesystem::path built_in_model_directory() {
#ifdef MASKSLAM_MODEL_DIR
  return std::filesystem::path(MASKSLAM_MODEL_DIR);
#else
  return std::filesystem::path(__FILE__).parent_path().parent_path() / "models";
#endif
}

}  // namespace

std::filesystem::path resolve_model_directory(std::string_view override_directory,
                                              const std::filesystem::path& built_in,
                                              const std::filesystem::path& installed) {
  if (!override_directory.empty()) return std::filesystem::path(override_directory);
  // The source tree first, so that a developer's build reads the models it is changing.
  std::error_code error;
  if (installed.empty() || std::filesystem::is_directory(built_in, error)) return built_in;
  return installed;
}

std::filesystem::path model_directory() {
  const char* override_directory = std::getenv("MASKSLAM_MODEL_DIR");
#ifdef MASKSLAM_INSTALLED_MODEL_DIR
  const std::filesystem::path installed(MASKSLAM_INSTALLED_MODEL_DIR);
#else
  const std::filesystem::path installed;
#endif
  return resolve_model_directory(override_directory == nullptr ? "" : override_directory,
                                 built_in_model_directory(), installed);
}

std::string default_model_path(const std::string& file_name) {
  const std::filesystem::path path = model_directory() / file_name;
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    throw InputError("default model file not found; set MASKSLAM_MODEL_DIR to the folder holding " + file_name +
                         ", or give the file explicitly (--model FILE, Options::model_path, "
                         "SystemOptions::vocabulary_path)",
                     path.string());
  }
  return path.string();
}

}  // namespace maskslam
