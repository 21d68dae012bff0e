#pragma once

#include <optional>

#include "maskslam/concepts/sequence.hpp"
#include "maskslam/sim/world.hpp"

namespace maskslam {

/// A World as a Sequence: frames 0 .. frame_count() - 1 in order, each with its pose, mask and depth.
class SyntheticSequence {
 public:
  explicit SyntheticSequence(World world);

  /// The next frame, or std::nullopt after the last.
  std::optional<SequenceFrame> next();
  /// The next frame with everything the renderer knows (instances, dynamic fraction).
  std::optional<RenderedFrame> next_rendered();

  const World& world() const { return world_; }
  /// Every frame's ground-truth T_world_camera, as the dataset readers offer theirs.
  Trajectory ground_truth() const { return world_.trajectory(); }

 private:
  World world_;
  int next_ = 0;
};

static_assert(Sequence<SyntheticSequence>);

}  // namespace maskslam
