#include "maskslam/presets.hpp"

#include <array>
#include <string>

#include "maskslam/error.hpp"

namespace maskslam {

template class System<EndoscopeSegmenter, ChainedRejector<MaskRejector, EpipolarRejector>, CeresBackend>;
template class System<MotionSegmenter, MaskRejector, CeresBackend>;
template class System<UnderwaterSegmenter, MaskRejector, CeresBackend>;
template class System<GroundTruthMasks, MaskRejector, CeresBackend>;
template class System<NoSegmenter, NoRejector, CeresBackend>;
template class System<AnySegmenter, AnyRejector, CeresBackend>;
template class System<AnySegmenter, AnyRejector, NoBackend>;

namespace {

template <class P>
constexpr PresetChoice choice_of() {
  return {P::name, P::segmenter, P::rejector, P::backend, &P::options};
}

constexpr std::array kPresets{choice_of<EndoscopePreset>(), choice_of<DrivingPreset>(), choice_of<UnderwaterPreset>(),
                              choice_of<GenericPreset>()};

}  // namespace

std::span<const PresetChoice> preset_choices() { return kPresets; }

const PresetChoice& find_preset(std::string_view name) {
  std::string known;
  for (const PresetChoice& preset : kPresets) {
    if (preset.name == name) return preset;
    known += (known.empty() ? "" : ", ") + std::string(preset.name);
  }
  throw InputError("unknown preset " + std::string(name) + " (the presets are " + known + ")");
}

}  // namespace maskslam
