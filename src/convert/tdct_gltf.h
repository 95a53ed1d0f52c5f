// The glTF-level operations behind `gltf-tdct`: compress morph-target primitives into
// KHR_draco_mesh_compression + EXT_tdct_compression, decompress back to plain glTF, and describe a file.
// The CLI in converter/ only parses arguments and prints; tests call these functions in-process.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "compress_tracks.h"
#include "gltf/draco_codec.h"
#include "tdct_encoder.h"

namespace tdct::gltf {

constexpr const char* kExtensionName = "EXT_tdct_compression";
constexpr const char* kDracoExtensionName = "KHR_draco_mesh_compression";

// Exit codes shared by the CLI and the tests.
// kExitCapNotMet: `compress --max-error` could not keep some primitive within the cap; the output is written
// (the closest the encoder got) and a warning names the primitive and what was reached.
enum ExitCode {
  kExitOk = 0, kExitUsage = 1, kExitBadInput = 2, kExitUnsupported = 3, kExitOutputFailed = 4, kExitCapNotMet = 5
};

// An error with the exit code it maps to.
struct ConvertError : std::runtime_error {
  ConvertError(ExitCode c, const std::string& what) : std::runtime_error(what), code(c) {}
  ExitCode code;
};

struct CompressOptions {
  EncoderParams codec = default_preset();
  bool use_draco = true;
  bool draco_static = true;  // also Draco-code primitives without morph targets (their base only)
  // Draco quantisation. The counts left at kBitsFromBudget are chosen per primitive from the error budget
  // (draco_bits_from_budget() in compress.cpp): positions by vertex error, normals and tangents by angle, texture
  // coordinates by texel at the size of the textures they sample, skin weights at 8 bits unless the target is fine.
  DracoSettings draco = DracoSettings::from_budget();
  // Levels of detail (issue 7): with lod_levels > 1, nested mesh simplification (lod.h), each level keeping about
  // lod_ratio of the next finer level's triangles; EXT_tdct_compression.lod lists the levels, MSFT_lod nodes show
  // them to every loader, and the stream orders vertices coarse to fine (with Draco: the level-order flag).
  uint32_t lod_levels = 1;
  double lod_ratio = 0.25;
  unsigned threads = 0;   // worker threads while compressing (parallel.h); 0 = every core. Same bytes for any N.
  bool progress = false;  // print per-primitive progress to stderr
  bool bake_skin = false;  // first turn skinned meshes into morph-target key frames (bake_skin.h)
  TrackOptions tracks;    // keyed animations: sampler inputs and outputs (issue 6)
};

// Wall time of the stages of compress_file (seconds); a primitive's own stages in its PrimitiveReport, their
// sum plus the file-level ones in CompressReport.
struct CompressStages {
  double load = 0;      // reading and parsing the input
  double tracks = 0;    // keyed-track coding with its vertex-error control
  double draco = 0;     // reading the primitive, Draco encode and decode of its base, level-of-detail order
  double sequence = 0;  // frames in decoded point order
  EncoderStats::StageSeconds encoder;
  double measure = 0;   // the decoded frames' error against the input, and the rewritten JSON
  double write = 0;     // compaction, writing the output and measuring its size
  void add(const CompressStages& o) {
    load += o.load, tracks += o.tracks, draco += o.draco, sequence += o.sequence, measure += o.measure, write += o.write;
    encoder.features += o.encoder.features, encoder.segmentation += o.encoder.segmentation;
    encoder.prediction += o.encoder.prediction, encoder.search += o.encoder.search;
    encoder.rate_control += o.encoder.rate_control, encoder.measure += o.encoder.measure;
  }
};

struct PrimitiveReport {
  int mesh = 0, primitive = 0;
  bool compressed = false;
  std::string note;  // why it was passed through, or what was coded
  std::string rate_control;  // what the motion stream's rate control could not meet (EncoderStats::rate_control_note)
  bool max_error_met = true; // the --max-error cap (EncoderParams::max_error_percent), when one was asked
  uint32_t vertices = 0, frames = 0, clusters = 0, layers = 0;
  uint64_t stream_bytes = 0, draco_bytes = 0;
  double diagonal = 0, rmse = 0, max_error = 0;  // positions over all frames vs the input, model units
  double encode_seconds = 0;
  CompressStages stages;
};

struct CompressReport {
  uint64_t input_bytes = 0, output_bytes = 0;
  CompressStages stages;
  std::vector<PrimitiveReport> primitives;
  TrackReport tracks;
  std::vector<std::string> warnings;
};

// Reads `input`, writes `output` atomically (never over the input). Throws ConvertError.
CompressReport compress_file(const std::string& input, const std::string& output, const CompressOptions& options);

struct DecompressOptions {
  uint32_t max_layers = 0;  // 0 = every layer
  uint64_t max_bytes = 0;   // 0 = the whole stream; else decode only the layers inside this prefix
  uint32_t lod = 0;         // 0 = full detail; n = n levels coarser (clamped to the coarsest level)
};

struct DecompressReport {
  uint64_t input_bytes = 0, output_bytes = 0;
  uint32_t primitives_decoded = 0;
  std::vector<std::string> warnings;
};

DecompressReport decompress_file(const std::string& input, const std::string& output, const DecompressOptions& options);

// The loader-side helper: decodes every KHR_draco_mesh_compression and EXT_tdct_compression primitive of a loaded
// document in memory into plain accessors (base attributes, indices, morph targets), removes both extensions,
// and drops the compressed bytes, so the model behaves exactly like an uncompressed one. Returns the number of
// TDCT primitives decoded. Throws ConvertError on invalid or corrupt data.
uint32_t decode_extensions(Document& doc, const DecompressOptions& options = {});

// A human-readable description of a file: sizes, and per compressed primitive V, F, K, layers, bpfv, quality.
std::string describe_file(const std::string& path);

}  // namespace tdct::gltf
