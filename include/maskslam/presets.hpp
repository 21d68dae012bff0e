#pragma once

/// The shipped policy combinations. Each is explicitly instantiated once in src/presets.cpp, so a program
/// that uses one compiles none of System's members itself.

#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/backend/no_backend.hpp"
#include "maskslam/reject/mask_rejector.hpp"
#include "maskslam/reject/no_rejector.hpp"
#include "maskslam/segment/endoscope.hpp"
#include "maskslam/segment/ground_truth.hpp"
#include "maskslam/segment/motion.hpp"
#include "maskslam/segment/no_segmenter.hpp"
#include "maskslam/segment/underwater.hpp"
#include "maskslam/slam/system.hpp"

namespace maskslam {

/// SS-SLAM (endoscope seed): instrument masks, features inside them removed.
using EndoscopeSlam = System<EndoscopeSegmenter, MaskRejector, CeresBackend>;
/// Driving: moving cars and pedestrians found by motion (the weight-free path until the ICNet model ships).
/// Construct it with driving_config() (slam/system_config.hpp), as driving_slam does.
using DrivingSlam = System<MotionSegmenter, MaskRejector, CeresBackend>;
/// Underwater seed: water, particles and fish rejected, textured structure kept.
using UnderwaterSlam = System<UnderwaterSegmenter, MaskRejector, CeresBackend>;
/// The dataset's own masks: isolates rejector and core from segmentation quality.
using GroundTruthMaskSlam = System<GroundTruthMasks, MaskRejector, CeresBackend>;
/// Plain ORB-SLAM-style monocular SLAM, the baseline of every comparison.
using BaselineSlam = System<NoSegmenter, NoRejector, CeresBackend>;

extern template class System<EndoscopeSegmenter, MaskRejector, CeresBackend>;
extern template class System<MotionSegmenter, MaskRejector, CeresBackend>;
extern template class System<UnderwaterSegmenter, MaskRejector, CeresBackend>;
extern template class System<GroundTruthMasks, MaskRejector, CeresBackend>;
extern template class System<NoSegmenter, NoRejector, CeresBackend>;

}  // namespace maskslam
