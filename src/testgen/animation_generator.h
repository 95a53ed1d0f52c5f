// Seeded, deterministic synthetic dynamic meshes for testing and benchmarking the codec.
//
// Every kind is a fixed animation sampled at 30 frames per second: frame f shows time f / 30 s,
// frame 0 is the rest pose. The same options give bit-identical output on every run because the
// generator uses its own PRNG and only +, -, *, /, sqrt, sin and cos (build with
// -ffp-contract=off, as the project does).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "common/mesh_sequence.h"

namespace tdct::testgen {

enum class Kind {
  ArticulatedLimbs,   // skinned body: torso, head, two-segment arms and legs (like "Dance")
  ClothWave,          // open grid, a flag fixed at one edge, travelling waves plus a slow drift
  RigidParts,         // separate closed spheres and boxes, each moving rigidly
  TwistingBar,        // subdivided box bar, twisted and bent progressively along its axis
  FacialBlendShapes,  // deformed-sphere head with 6-12 localized blend shapes
  PiecewiseAffine,    // closed surface split into vertex groups, each moved by its own affine map
};

struct GeneratorOptions {
  Kind kind = Kind::ArticulatedLimbs;
  uint32_t target_vertices = 1000;  // approximate: the result is within 10% of it
  uint32_t frames = 30;
  uint64_t seed = 1;
};

constexpr uint32_t kMinTargetVertices = 100;
constexpr uint32_t kMaxTargetVertices = 110000;
constexpr uint32_t kMaxFrames = 1000;
constexpr double kFramesPerSecond = 30.0;

// Generates the sequence. Throws std::invalid_argument for target_vertices outside
// [kMinTargetVertices, kMaxTargetVertices] or frames outside [1, kMaxFrames].
//
// out_labels, when given, receives the ground-truth motion group of every vertex for the kinds
// whose motion is exactly piecewise affine: the affine group for PiecewiseAffine, the part index
// for RigidParts (each part is rigid). For the other kinds it is cleared.
MeshSequence generate(const GeneratorOptions& options, std::vector<uint32_t>* out_labels = nullptr);

// Stable lower-case names ("articulated-limbs", "cloth-wave", ...) for command lines and logs.
const char* kind_name(Kind kind);
bool parse_kind(const std::string& name, Kind* kind);
const std::vector<Kind>& all_kinds();

}  // namespace tdct::testgen
