#pragma once

/// The shipped presets (presets.hpp) by name, for code that picks one at run time without compiling System:
/// the programs' --preset and the worlds' camera.yaml writer.

#include <span>
#include <string_view>

#include "maskslam/slam/system_options.hpp"

namespace maskslam {

/// A preset as the programs see it: its policies by name and its config.
struct PresetChoice {
  std::string_view name;
  std::string_view segmenter;
  std::string_view rejector;
  std::string_view backend;
  SystemOptions (*options)();
};

/// Every shipped preset: endoscope, driving, underwater, generic.
std::span<const PresetChoice> preset_choices();
/// The preset called `name`; InputError naming the known ones for any other.
const PresetChoice& find_preset(std::string_view name);

}  // namespace maskslam
