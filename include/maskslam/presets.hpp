#pragma once

/// The shipped domains: each preset names its policies (as types for System<...> and as the names the
/// programs take, app/policy_registry.hpp) and its SystemOptions. Programs, examples, the worlds'
/// camera.yaml writer and docs/slam.md take a domain's choices from here and nowhere else. Each System of a
/// preset is explicitly instantiated once in src/presets.cpp, so a program that uses one compiles none of
/// System's members itself.

#include <string_view>

#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/backend/no_backend.hpp"
#include "maskslam/preset_choices.hpp"
#include "maskslam/reject/any_rejector.hpp"
#include "maskslam/reject/chained_rejector.hpp"
#include "maskslam/reject/epipolar_rejector.hpp"
#include "maskslam/reject/mask_rejector.hpp"
#include "maskslam/reject/no_rejector.hpp"
#include "maskslam/segment/any_segmenter.hpp"
#include "maskslam/segment/endoscope.hpp"
#include "maskslam/segment/ground_truth.hpp"
#include "maskslam/segment/motion.hpp"
#include "maskslam/segment/no_segmenter.hpp"
#include "maskslam/segment/underwater.hpp"
#include "maskslam/slam/system.hpp"

namespace maskslam {

/// A preset's policy types; each preset below adds the registry names of its policies and its options().
template <class S, class R, class B>
struct PresetPolicies {
  using Segmenter = S;
  using Rejector = R;
  using Backend = B;
};

/// Endoscope seed (SS-SLAM): instrument masks, then the epipolar check on what the mask kept, which took
/// the ATE down on the endoscope worlds and not on the others (docs/slam.md, "Presets").
struct EndoscopePreset
    : PresetPolicies<EndoscopeSegmenter, ChainedRejector<MaskRejector, EpipolarRejector>, CeresBackend> {
  static constexpr std::string_view name = "endoscope", segmenter = "endoscope", rejector = "mask+epipolar",
                                    backend = "ceres";
  static SystemOptions options() { return endoscope_options(); }
};

/// Driving seed: moving cars and pedestrians found by motion, the weight-free path; ICNet is
/// `--segmenter icnet` (the shipped network is weaker than the motion rule on the worlds, docs/segmenters.md).
struct DrivingPreset : PresetPolicies<MotionSegmenter, MaskRejector, CeresBackend> {
  static constexpr std::string_view name = "driving", segmenter = "motion", rejector = "mask", backend = "ceres";
  static SystemOptions options() { return driving_options(); }
};

/// Underwater seed: water, particles and fish rejected, textured structure kept.
struct UnderwaterPreset : PresetPolicies<UnderwaterSegmenter, MaskRejector, CeresBackend> {
  static constexpr std::string_view name = "underwater", segmenter = "underwater", rejector = "mask",
                                    backend = "ceres";
  static SystemOptions options() { return SystemOptions{}; }
};

/// Footage from any other domain: plain ORB-SLAM-style monocular SLAM, the baseline of every comparison.
struct GenericPreset : PresetPolicies<NoSegmenter, NoRejector, CeresBackend> {
  static constexpr std::string_view name = "generic", segmenter = "none", rejector = "none", backend = "ceres";
  static SystemOptions options() { return SystemOptions{}; }
};

/// A preset's System type.
template <class P>
using PresetSlam = System<typename P::Segmenter, typename P::Rejector, typename P::Backend>;

using EndoscopeSlam = PresetSlam<EndoscopePreset>;
using DrivingSlam = PresetSlam<DrivingPreset>;
using UnderwaterSlam = PresetSlam<UnderwaterPreset>;
using BaselineSlam = PresetSlam<GenericPreset>;
/// The dataset's own masks: isolates rejector and core from segmentation quality.
using GroundTruthMaskSlam = System<GroundTruthMasks, MaskRejector, CeresBackend>;
/// Policies chosen at run time (app/policy_registry.hpp makes them from names): the programs' System.
template <class B>
using RuntimeSlam = System<AnySegmenter, AnyRejector, B>;

extern template class System<EndoscopeSegmenter, ChainedRejector<MaskRejector, EpipolarRejector>, CeresBackend>;
extern template class System<MotionSegmenter, MaskRejector, CeresBackend>;
extern template class System<UnderwaterSegmenter, MaskRejector, CeresBackend>;
extern template class System<GroundTruthMasks, MaskRejector, CeresBackend>;
extern template class System<NoSegmenter, NoRejector, CeresBackend>;
extern template class System<AnySegmenter, AnyRejector, CeresBackend>;
extern template class System<AnySegmenter, AnyRejector, NoBackend>;

}  // namespace maskslam
