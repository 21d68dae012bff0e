#pragma once

#include "maskslam/sim/world.hpp"

namespace maskslam {

/// The inside of a curved, folded lumen (a chain of overlapping spheres of 16-24 mm radius around a smooth
/// centreline) with vascular tissue texture, lit by a lamp at the lens (inverse-square falloff, wet
/// specular highlights). The endoscope advances at 12 mm/s with a slow sideways drift and wobble.
/// Moving objects: object_count (1-3) metallic instruments (shafts with graduation rings, printed numbers
/// and screws; serrated opening jaws) that leave ports wide of the lens, enter from the image border and
/// sweep across the view on their own; the reach is their insertion depth, then their thickness.
class EndoscopeWorld : public World {
 public:
  explicit EndoscopeWorld(const WorldOptions& options = {});
};

}  // namespace maskslam
