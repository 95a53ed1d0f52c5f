// Whole files (issue 16): how the vertex-error target is split between the Draco bases of static and skinned
// meshes and the keyed tracks that move them. The two errors are independent, so their squares add:
// share_g^2 + share_t^2 = 1. Each halving of either error costs about one bit per coded value (a position
// coordinate, a track value), so the bytes N_g log2(1 / e_g) + N_t log2(1 / e_t) are least under the target when
// e_g^2 / e_t^2 = N_g / N_t: share_g = sqrt(N_g / (N_g + N_t)). Fox (290 distinct positions, 10,458 track
// values) gets 0.28, RobotExpressive 0.37, CesiumMan 0.66, where a fixed 0.71 was used before.
#pragma once
#include <cstdint>

#include "gltf/document.h"

namespace tdct::gltf {

struct ErrorSplit {
  uint64_t position_values = 0;  // N_g: 3 x the distinct positions of the primitives without morph targets
  uint64_t track_values = 0;     // N_t: the floats of the sampler outputs (translation, rotation, scale, weights)
  double position_share = 1;     // of the target, for those primitives' Draco positions; 1 without tracks
  double track_share() const;    // sqrt(1 - position_share^2)
};

// The split for `doc` as it is before coding. Without primitives to code, or without tracks, the one that remains
// gets the whole target. The shares are kept within [0.25, 0.97] so neither part is starved on odd counts.
ErrorSplit static_error_split(const Document& doc);

// The same rule between the motion stream of the primitives with morph targets and the morph weights' tracks
// that drive them: N_m = 3 x vertices x targets over those primitives (the positions the motion codec codes),
// N_w = the floats of the weights samplers' outputs; share_w = sqrt(N_w / (N_w + N_m)), within
// [kMinMorphShare, kMaxMorphShare]. A vertex cache's one-hot weights are cheap next to its motion: Cow
// (41,412 weights, 1.77 M motion values) gets 0.15, Horse gallop 0.044, where a fixed 0.25 left the weights'
// error a quarter of the target and the largest errors at 4.5x the rmse.
struct MorphSplit {
  uint64_t motion_values = 0;  // N_m
  uint64_t weight_values = 0;  // N_w
  double weights_share = kMaxMorphShare;
  static constexpr double kMinMorphShare = 0.02, kMaxMorphShare = 0.25;
};
MorphSplit morph_error_split(const Document& doc);

}  // namespace tdct::gltf
