#include "maskslam/sim/synthetic_sequence.hpp"

#include <utility>

namespace maskslam {

SyntheticSequence::SyntheticSequence(World world) : world_(std::move(world)) {}

std::optional<RenderedFrame> SyntheticSequence::next_rendered() {
  if (next_ >= world_.frame_count()) return std::nullopt;
  return world_.render(next_++);
}

std::optional<SequenceFrame> SyntheticSequence::next() {
  std::optional<RenderedFrame> rendered = next_rendered();
  if (!rendered) return std::nullopt;
  SequenceFrame frame;
  frame.image = rendered->image;
  frame.timestamp = rendered->timestamp;
  frame.T_world_camera = rendered->T_world_camera;
  frame.mask = rendered->mask;
  frame.depth = rendered->depth;
  frame.source = "synthetic:" + world_.name() + "#" + std::to_string(rendered->index);
  return frame;
}

}  // namespace maskslam
