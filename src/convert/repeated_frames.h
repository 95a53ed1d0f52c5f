// Vertex caches whose frames repeat: a looping clip baked for two cycles (Horse gallop: frame f + 24 equals frame f
// within 0.004 % of the diagonal), a pose held for a while, frames that return to the rest pose. Each repeated frame
// is a morph target of its own, which the motion stream codes again: its affine maps and residuals cost as much as
// the first time. Merging the repeats into the first target like them, and showing that target where the animation
// showed a repeat, draws the same frames from fewer targets.
//
// Only meshes that are vertex caches are touched, so that no target an application may drive by index or name goes
// away: at least kMinFrameTargets targets, every weights key of every animation that drives them one-hot or zero
// (one frame shown at a time), no CUBICSPLINE sampler. The weights keep the same meaning by linearity: a key that
// showed target t shows its representative, a key that showed a target equal to the base (within the tolerance)
// shows the base. mesh.weights, node.weights and mesh.extras.targetNames follow the kept targets.
#pragma once
#include <cstdint>

#include "gltf/document.h"

namespace tdct::gltf {

constexpr uint32_t kMinFrameTargets = 16;

struct RepeatedFrames {
  uint32_t meshes = 0;   // meshes whose targets were merged
  uint32_t merged = 0;   // targets merged into an earlier one like them
  uint32_t dropped = 0;  // targets equal to the base (zero displacement) taken out
  uint32_t removed_accessors = 0;  // the accessors those targets and the replaced weights outputs leave unused
  bool skipped_unknown_extension = false;  // an extension that could name accessors: nothing touched
};

// Merges, in every vertex-cache mesh, each morph target that repeats an earlier one: every attribute of every
// primitive within the tolerance (POSITION: `position_tolerance_percent` of the primitive's base bbox diagonal, as
// the largest component difference; other attributes, NORMAL and TANGENT deltas: kUnitTolerance). A tolerance of 0
// merges exact repeats only. Targets are compared in order, each against the targets kept before it.
RepeatedFrames merge_repeated_frames(Document& doc, double position_tolerance_percent);

}  // namespace tdct::gltf
