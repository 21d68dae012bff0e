#pragma once

// Where the files the library ships (networks, the ORB vocabulary) are found when the user names none.

#include <filesystem>
#include <string>
#include <string_view>

namespace maskslam {

/// Where default models are looked up: $MASKSLAM_MODEL_DIR when set and non-empty, else the source tree's
/// models/ the library was built from while it exists, else where `cmake --install` put them
/// (<prefix>/share/maskslam/models, the prefix configured at build time).
std::filesystem::path model_directory();

/// The rule of model_directory() on given paths: `override_directory` when non-empty; else `built_in` while it
/// is a directory, or when there is no `installed` (empty); else `installed`.
std::filesystem::path resolve_model_directory(std::string_view override_directory,
                                              const std::filesystem::path& built_in,
                                              const std::filesystem::path& installed);

/// model_directory() / file_name; InputError naming the path and the two ways to point elsewhere
/// (MASKSLAM_MODEL_DIR, an explicit path) when the file does not exist.
std::string default_model_path(const std::string& file_name);

}  // namespace maskslam
