// The stages that compress one morph-target primitive (compress_document runs them in this order). Each takes
// what the previous ones returned and returns a value; only the first reads the document and only the last writes
// it, so every stage can be tested on data built in memory (tests/convert/test_stages.cpp).
//
//   read_morph_primitive   the base attributes, triangles and morph-target deltas, as floats
//   code_base              the Draco base (or the input as it is) and the decoded point -> input vertex map
//   order_levels           with --lod: simplified levels and every per-point array in level order
//   build_sequence         the frames (and normal / tangent frames) in the decoded point order
//   encode_motion          the TDCT stream; level order is an encoder parameter (EncoderParams::level_order)
//   measure_motion         the decoded frames' error against the input, as a loader shows them (metrics.h)
//   write_motion_extension the rewritten JSON: Draco base, dataless targets, EXT_tdct_compression
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "gltf/document.h"
#include "gltf/draco_codec.h"
#include "lod.h"
#include "tdct_encoder.h"

namespace tdct::gltf {

struct CompressOptions;

// A primitive's base attributes (all of them, as floats) and its triangle list.
struct BaseMesh {
  uint32_t vertex_count = 0;
  std::vector<uint32_t> indices;  // whole triangles only
  std::map<std::string, std::vector<float>> attributes;
  std::map<std::string, int> components;
};

// Morph-target deltas per target, V x 3 floats (an empty vector where a target lacks the attribute).
struct TargetData {
  std::vector<std::vector<float>> position, normal, tangent;
};

struct MorphPrimitive {
  BaseMesh base;
  TargetData targets;
  bool has_normals = false, has_tangents = false;  // animated, and the base has the attribute to add them to
};

// Reads the base mesh. Throws ConvertError (bad input) naming `where` for NaN/infinite values or bad indices.
BaseMesh read_base_mesh(const Document& doc, const nlohmann::json& prim, const std::string& where);

// Replaces a primitive's base attributes and indices by a KHR_draco_mesh_compression stream: the accessors keep
// their indices but lose their data (count, type and POSITION min/max describe the decoded mesh).
void attach_draco_base(Document& doc, nlohmann::json& prim, const DracoOutput& draco);

// Stage 1: the base and every morph target. Throws ConvertError naming `where`.
MorphPrimitive read_morph_primitive(const Document& doc, const nlohmann::json& prim, const std::string& where);

// The base as the decoder will have it, with decoded point p being input vertex point_to_input[p].
struct CodedBase {
  std::vector<uint32_t> point_to_input;
  std::vector<uint32_t> indices;                          // triangles over decoded points
  std::vector<float> positions;                           // decoded POSITION, points x 3
  std::map<std::string, std::vector<float>> attributes;   // every decoded base attribute
  bool draco = false;
  DracoOutput draco_output;                               // when `draco`
};

// Stage 2: with `settings` (draco_bits_from_budget), the Draco-coded base decoded again; without, the input's
// own base in input order (draco = false).
CodedBase code_base(const MorphPrimitive& primitive, const DracoSettings* settings);

// Stage 3: the levels of detail planned on the animation, and `base` with every per-point array in level order
// (coarsest level's points first). Without Draco the levels' indices are renumbered to that order too (the base
// accessors are rewritten in it); with Draco they keep the Draco point numbering and the stream is flagged as
// being in level order. `levels` has fewer than two entries when nothing coarser was found: `base` is unchanged.
struct LeveledBase {
  CodedBase base;
  LodPlan plan;
  bool has_levels() const { return plan.level_indices.size() >= 2; }
};
LeveledBase order_levels(CodedBase base, const MorphPrimitive& primitive, uint32_t levels, double ratio);

// Stage 4: the frames in decoded point order. Frame 0 is the decoded base (what the decoder has), frame f the
// input's base + target f - 1 (or, for sparse targets on a Draco base, the decoded base + target f - 1);
// normals and tangents likewise when animated.
struct MotionSequence {
  MeshSequence positions;
  std::vector<DirectionSequence> directions;
  std::vector<std::string> channel_names;  // "POSITION", then "NORMAL" / "TANGENT" as in `directions`
  std::vector<uint32_t> frame_targets;     // frame f + 1 is target frame_targets[f]
};
MotionSequence build_sequence(const MorphPrimitive& primitive, const CodedBase& base);

// Stage 5: the motion stream. Throws ConvertError (bad input) naming `where` when the encoder refuses the input.
// With `shown_weights` (S rows of the primitive's T morph weights, as a loader shows it; null: none known), rate
// control measures the frames a loader shows (blends of the targets, with the base's own error against
// `primitive`'s input base, read through `base`'s point map) besides the coded key frames.
EncodeResult encode_motion(const MotionSequence& sequence, const EncoderParams& params, const std::string& where,
                           const MorphPrimitive* primitive = nullptr, const CodedBase* base = nullptr,
                           const std::vector<float>* shown_weights = nullptr);

// Stage 6: every frame's position error against the input (frame 0 carries the base's quantisation error), as a
// loader shows it: the decoded base plus the stored float32 delta. METRICS.md's rmse and max, in model units.
struct MotionError {
  double diagonal = 0, rmse = 0, max_error = 0;
};
MotionError measure_motion(const MorphPrimitive& primitive, const CodedBase& base, const MotionSequence& sequence,
                           const EncodeResult& encoded);

// Stage 7: the primitive's JSON rewritten: the Draco base attached (when coded), the levels' index accessors,
// the targets' accessors without data (count, min/max of the decoded deltas), EXT_tdct_compression with the
// stream, its layer offsets and the measured quality, and EXT_tdct_compression.lod when `coded` has levels.
void write_motion_extension(Document& doc, nlohmann::json& prim, const LeveledBase& coded,
                            const MotionSequence& sequence, const EncodeResult& encoded, const MotionError& error);

}  // namespace tdct::gltf
