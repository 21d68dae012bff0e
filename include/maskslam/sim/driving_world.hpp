#pragma once

#include "maskslam/sim/world.hpp"

namespace maskslam {

/// A Manhattan city: two-lane roads with lane markings and crossings, paved sidewalks, textured building
/// façades of varying height, poles and parked cars. The camera (1.4 m above the road, right lane) drives
/// at 9 m/s through blocks and turns at intersections. Moving objects: a vehicle ahead in the same lane
/// (the reach sets how close it is), oncoming cars, crossing cars and walking pedestrians, with windows,
/// plates, lamps, two-tone paint, wheels and patterned clothing.
class DrivingWorld : public World {
 public:
  explicit DrivingWorld(const WorldOptions& options = {});
};

}  // namespace maskslam
