#pragma once

#include "maskslam/sim/world.hpp"

namespace maskslam {

/// A survey over seabed terrain (a smooth height field with rock and algae texture, boulders) about 2 m
/// below a camera that looks ahead and down. Water follows the single-scattering model
/// I = J t + A (1 - t), t = exp(-beta distance), with a lamp at the camera (cone and distance falloff), so
/// the image darkens away from the lamp. Moving objects: two schools of banded, spotted fish crossing the
/// view in opposite directions, silt clouds and drifting particles; the reach scales fish and clouds. The mask also covers water without visible structure and, with
/// overlay_text, the telemetry text in the corners.
class UnderwaterWorld : public World {
 public:
  explicit UnderwaterWorld(const WorldOptions& options = {});
};

}  // namespace maskslam
