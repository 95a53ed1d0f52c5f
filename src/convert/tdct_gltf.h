// The glTF-level operations behind `gltf-tdct`: compress morph-target primitives into
// KHR_draco_mesh_compression + EXT_tdct_compression, decompress back to plain glTF, and describe a file.
// The CLI in converter/ only parses arguments and prints; tests call these functions in-process.
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "compress_tracks.h"
#include "gltf/draco_codec.h"
#include "repeated_frames.h"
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

// Where compress_document is (for a progress line): primitive `done` of `total` is about to be coded.
struct CompressProgress {
  size_t done = 0, total = 0;
  int mesh = 0, primitive = 0;
};

struct CompressOptions {
  EncoderParams codec = default_preset();
  // The whole file's vertex-error target (% of the bbox diagonal, METRICS.md rmse; `--target-error`): when set,
  // resolve_compress_options() makes it the motion codec's target (used in StepMode::TargetRmse, the default
  // preset's mode; the CLI's --target-error also selects that mode) and the keyed tracks' vertex target.
  // Unset: the codec's target_rmse_percent and tracks.target_vertex_rmse_percent as they are.
  std::optional<double> target_error_percent;
  bool use_draco = true;
  bool draco_static = true;  // also Draco-code primitives without morph targets (their base only)
  // Draco quantisation. The counts left at kBitsFromBudget are chosen per primitive from the error budget
  // (draco_bits_from_budget() in compress.cpp): positions by vertex error, normals and tangents by angle, texture
  // coordinates by texel at the size of the textures they sample, skin weights at 8 bits unless the target is fine.
  DracoSettings draco = DracoSettings::from_budget();
  // The share of the vertex-error target the Draco positions of static and skinned meshes get (the keyed tracks
  // get sqrt(1 - share^2)); 0 = from the file's counts of positions and track values (error_split.h).
  double static_position_share = 0;
  // Levels of detail (issue 7): with lod_levels > 1, nested mesh simplification (lod.h), each level keeping about
  // lod_ratio of the next finer level's triangles; EXT_tdct_compression.lod lists the levels, MSFT_lod nodes show
  // them to every loader, and the stream orders vertices coarse to fine (with Draco: the level-order flag).
  uint32_t lod_levels = 1;
  double lod_ratio = 0.25;
  unsigned threads = 0;   // worker threads while compressing (parallel.h); 0 = every core. Same bytes for any N.
  // Called before each primitive is coded (on the calling thread); the CLI draws its progress line from it.
  std::function<void(const CompressProgress&)> progress;
  bool bake_skin = false;  // first turn skinned meshes into morph-target key frames (bake_skin.h)
  // Merge the repeated frames of vertex caches into the first target like them (repeated_frames.h), within
  // kRepeatTolerance of the target error (exactly equal ones without an error target); `--keep-frames` turns it off.
  bool merge_repeated_frames = true;
  static constexpr double kRepeatTolerance = 0.1;
  TrackOptions tracks;    // keyed animations: sampler inputs and outputs (issue 6)
  // The track caps the caller chose (used as given). The others are taken as the defaults for the default target
  // (0.05 %) and scaled by target / 0.05 in StepMode::TargetRmse, so that the target moves the whole quality.
  struct {
    bool rotation = false, translation = false, scale = false, weights = false;
  } track_caps_given;
};

// The options compress_document actually applies, from what a caller (or the command line) asked for: the target
// error shared by the codec and the tracks, and the track caps that follow the target. Idempotent.
// (Per-file shares of the target, e.g. the tracks' part when static meshes take theirs, are decided by
// compress_document from the document's content.)
CompressOptions resolve_compress_options(const CompressOptions& requested);

// Wall time of the stages (seconds); a primitive's own stages in its PrimitiveReport, their sum plus the
// file-level ones in CompressReport.
struct CompressStages {
  double load = 0;      // reading and parsing the input (compress_file, the importers)
  double tracks = 0;    // keyed-track coding with its vertex-error control
  double draco = 0;     // reading the primitive, Draco encode and decode of its base, level-of-detail order,
  double read_primitive = 0, levels = 0;  // of which: reading the primitive; planning and ordering the levels
  double sequence = 0;  // frames in decoded point order
  EncoderStats::StageSeconds encoder;
  double measure = 0;   // the decoded frames' error against the input, and the rewritten JSON
  double write = 0;     // compaction, serialising and measuring the output in memory, writing it
  void add(const CompressStages& o) {
    load += o.load, tracks += o.tracks, draco += o.draco, sequence += o.sequence, measure += o.measure, write += o.write;
    read_primitive += o.read_primitive, levels += o.levels;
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
  bool rate_control_finer = false;  // ... only that the stream is more accurate than the target (EncoderStats)
  bool max_error_met = true; // the --max-error cap (EncoderParams::max_error_percent), when one was asked
  uint32_t vertices = 0, frames = 0, clusters = 0, layers = 0;
  uint64_t stream_bytes = 0, draco_bytes = 0;
  // The motion stream's parts (EncoderStats: header, labels, affine maps, end-of-block counts, coefficients) and
  // the model chosen: the side information's share is what format work on the maps and labels would shrink.
  uint64_t header_bytes = 0, label_bytes = 0, affine_bytes = 0, end_of_block_bytes = 0, coefficient_bytes = 0;
  uint32_t block_length = 0, affine_bits = 0;
  uint64_t basis_bytes = 0;           // the positions' coded temporal basis (format 2.1; 0 with the DCT)
  bool coded_basis = false;          // the positions' residuals are on a coded basis, not the DCT
  double diagonal = 0, rmse = 0, max_error = 0;  // positions over all frames vs the input, model units
  double encode_seconds = 0;
  CompressStages stages;
};

struct CompressReport {
  uint64_t input_bytes = 0, output_bytes = 0;
  CompressStages stages;
  std::vector<PrimitiveReport> primitives;
  TrackReport tracks;
  RepeatedFrames repeated_frames;
  std::vector<std::string> warnings;
};

// Compresses a document in memory: resolve_compress_options(), keyed tracks, every primitive (morph targets:
// Draco base + motion stream; static and skinned: Draco base), levels of detail, then compaction. Each primitive
// and animation whose coded form would not make the file smaller is put back as it was (not with --lod). Sizes
// are measured in memory: input_bytes = the bytes the document was read from (Document::source_bytes),
// output_bytes = the .glb it now makes (to_glb_bytes). The whole-file rule (write the input's content when the
// output would still be larger) needs the input's own bytes and the output's form: compress_file applies it.
// The document should be valid glTF, as load() and parse() check (validate.h); one built in memory is coded like
// its saved .glb. `name` only appears in error messages. Throws ConvertError.
CompressReport compress_document(Document& doc, const CompressOptions& options, const std::string& name = "input");

// Reads `input`, compress_document, writes `output` atomically (never over the input), measured in memory; the
// whole-file rule. Throws ConvertError.
CompressReport compress_file(const std::string& input, const std::string& output, const CompressOptions& options);

// Where a document given to compress_to_file came from, for the whole-file rule.
struct CompressSource {
  std::string path;            // never overwritten; also in messages
  uint64_t bytes = 0;          // the input's size, which the output must not exceed
  // The input's own .glb bytes, written as they are when the output is a .glb; null: re-save the input instead
  // (the input is not a .glb, or names files relative to a folder the output is not in).
  std::function<std::vector<uint8_t>()> glb_bytes;
  std::function<Document()> reload;  // the input document again (uncompressed), for re-saving it
};

// The file edge of compress_file and the importers: compress_document on `doc`, then `output` serialised and
// measured in memory and written atomically, or the input's content when that is smaller (whole-file rule).
CompressReport compress_to_file(Document doc, const CompressSource& source, const std::string& output,
                                const CompressOptions& options);

// What the importers (import-obj, import-pc2) call: a document they built in memory, compressed into `output` as
// if it had been saved as a .glb and compressed from there (that .glb is the whole-file rule's input), with no
// staging file. `source_path` is never overwritten and names the input in messages.
CompressReport compress_built_document(const Document& built, const std::string& source_path,
                                      const std::string& output, const CompressOptions& options);

struct DecompressOptions {
  uint32_t max_layers = 0;  // 0 = every layer
  uint64_t max_stream_bytes = 0;  // 0 = every stream whole; else decode only the layers inside each stream's prefix
  // Levels of detail: write one level as a plain single-level primitive. `level` uses the spec's numbering
  // (EXT_tdct_compression.lod: 0 = coarsest, L - 1 = full detail; clamped to the finest), `coarser_levels` counts
  // from the finest (0 = full detail; clamped to the coarsest). `level` wins when both are set.
  std::optional<uint32_t> level;
  uint32_t coarser_levels = 0;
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
