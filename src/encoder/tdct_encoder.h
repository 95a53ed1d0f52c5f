// TDCT encoder: motion segmentation, piecewise affine prediction from frame 0, temporal DCT of the residuals,
// quantisation and context-adaptive range coding (Mamou, Zaharia, Preteux 2006), producing the stream that
// src/decoder decodes. Works on plain arrays; no glTF here.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "common/mesh_sequence.h"

namespace tdct {

// How the residual quantisation step is chosen.
enum class StepMode {
  PaperEightBit,  // step = (max - min) / 255 over all residual DCT coefficients: the paper's "8 bits"
  Fixed,          // step = step_relative * bbox diagonal of frame 0
  TargetRmse,     // the largest step whose position rmse (% of the diagonal) stays within target_rmse_percent
  TargetBpfv,     // the smallest step whose motion stream fits target_bpfv bits per frame and vertex
};

// The temporal transform of the positions' residuals: chosen by the search (the DCT, or a coded basis where the
// stream is smaller), or one of them wherever it is allowed (a coded basis: blocks of at most 256 frames and at
// most 3V frames; elsewhere the DCT).
enum class Transform { Search, Dct, CodedBasis };

struct EncoderParams {
  uint32_t clusters = 20;             // K; clamped to the vertex count
  uint32_t neighbourhood_rings = 3;   // v* of eq. (1): vertices within this many edges
  uint32_t feature_frames = 0;        // frames sampled for the segmentation features; 0 = all (the paper)
  uint32_t kmeans_iterations = 100;   // Lloyd iterations at most (stops earlier when assignments settle)
  uint32_t refine_iterations = 0;     // re-assign vertices to the cluster map that predicts them best
  // Cluster only the vertices whose neighbourhood moves affinely (fit error <= 2x the median), then assign
  // every vertex by prediction error. The paper clusters all vertices.
  bool robust_segmentation = false;
  // With StepMode::TargetRmse: also try K/4, K/2, 2K and 1 clusters, shorter DCT blocks (32 and 16 frames; every
  // power of two down to 1 on sequences of up to 64 coded frames) and no affine prediction at all (K = 1,
  // kPredictNone), and keep the smallest stream at the target (sequences differ: smooth motion wants long blocks,
  // jittery motion short, a few unrelated morph targets no motion model).
  bool auto_tune = false;
  // Code each DCT coefficient as the difference to the previous vertex's (same band and axis) in channels
  // where that is smaller: neighbours in the Draco traversal order move alike on smooth deformations.
  bool coefficient_prediction = false;
  // Without auto_tune and with K = 1: false predicts every channel by frame 0 itself (kPredictNone) instead of
  // the global affine map (auto_tune tries both).
  bool affine_prediction = true;
  uint64_t seed = 1;                  // k-means++ seeding
  uint32_t affine_bits = 17;          // affine coefficient precision: step 2^-(bits - 2) (in diagonal units)
  // With auto_tune: also try the chosen model's maps 1 and 2 bits coarser than affine_bits (an explicit
  // --affine-bits turns it off).
  bool search_affine_bits = false;
  // A vertex that the previous vertex's cluster predicts as well as its own takes that label (shorter label runs,
  // the same residuals); off, the labels are the segmentation's, as in the paper.
  bool labels_in_runs = false;
  uint32_t block_length = 0;          // temporal DCT length; 0 = the whole sequence (the paper)
  Transform transform = Transform::Dct;  // the default preset searches (Transform::Search); the paper's is the DCT
  uint32_t max_layers = 16;           // progressive layers (bands 0, 1, 2-3, 4-7, ... merged to fit)
  StepMode step_mode = StepMode::TargetRmse;
  double step_relative = 0.0005;      // StepMode::Fixed
  double target_rmse_percent = 0.05;  // StepMode::TargetRmse
  double target_bpfv = 2.0;           // StepMode::TargetBpfv (motion stream only)
  // With StepMode::TargetRmse: a hard cap on the largest vertex error (% of the diagonal; 0 = none). Rate control
  // keeps the largest step that meets both, first re-quantising the trajectories of the vertices above the cap
  // (EncoderStats::max_error_met says whether the cap was met).
  double max_error_percent = 0;
  // Without max_error_percent: the cap as a multiple of the target rmse (0 = none); the default preset's keeps the
  // largest error within about 4x the rmse, where a user sees popping vertices.
  double max_error_ratio = 0;
  double rounding = 0.5;              // quantiser rounding offset; < 0.5 is a dead zone
  // > 0: rate-distortion optimised quantisation of the position residuals, minimising the squared error in steps^2
  // plus rdo_lambda x the estimated bits (0: the dead-zone quantiser alone).
  double rdo_lambda = 0;
  double normal_step = 1.0 / 128;     // step of normal / tangent residual coefficients (unit vectors;
                                      // about the precision of gltfpack's 8-bit normal deltas)
  // The header flag kFlagLevelOrder: the caller's vertices are a primitive's base points in level order (levels
  // of detail over a Draco base). Only the flag; the coding does not depend on it.
  bool level_order = false;
  // The vertex ranges of the stream (format 2.0): each range's data is coded in independent substreams, so that
  // ranges entropy-decode in parallel and a decoder of the first vertices reads only their ranges. range_starts:
  // the first vertex of each range after the first (e.g. the level-of-detail vertex counts; 0 and values >= V are
  // ignored; strictly increasing, at most 63 left). Empty: V / min_range_vertices ranges (at least 1, at most
  // max_ranges) of equal size.
  std::vector<uint32_t> range_starts;
  uint32_t min_range_vertices = 1024;
  uint32_t max_ranges = 4;
};

// The paper's settings: K = 20, 3-ring fits, 17-bit affine maps, 8-bit residuals, one DCT over the sequence.
EncoderParams paper_preset();
// Our default: better segmentation and quantisation at a fixed quality target (see the README).
EncoderParams default_preset();
bool preset_by_name(const std::string& name, EncoderParams* params);

// An extra per-vertex direction attribute animated with the positions (NORMAL or TANGENT xyz).
struct DirectionSequence {
  uint8_t channel_type = 1;    // format::kChannelNormal or kChannelTangent
  std::vector<float> values;   // frame-major, F x V x 3; frame 0 is the base the decoder has
};

// How a loader shows the coded frames when that is not one frame at a time: morph targets blended by animated
// weights. Shown frame s is frame 0 + sum_t weights[s * (F - 1) + t] * (frame t + 1 - frame 0), for the original
// and for the decoded sequence; the original's frame 0 is `original_base` (the input's base before Draco), the
// decoded one's the base the decoder has. Rate control (target error, --max-error) and the reported error then
// use these frames, as `gltf-tdct compare` measures the animation.
struct ShownFrames {
  std::vector<float> weights;             // S x (F - 1), S >= 1
  const float* original_base = nullptr;   // V x 3; nullptr: frame 0 of the positions (no base error)
};

struct EncoderInput {
  // Frame 0 must be exactly the base positions the decoder will have (e.g. the Draco-decoded mesh),
  // so that the prediction loop is closed on what the decoder sees.
  const MeshSequence* positions = nullptr;
  std::vector<const DirectionSequence*> directions;
  const ShownFrames* shown = nullptr;     // nullptr: the coded frames are what is shown
};

struct EncoderStats {
  uint32_t clusters = 0;
  uint32_t block_length = 0;
  uint32_t affine_predictor = 0;
  uint32_t affine_bits = 0;         // the maps' precision chosen (EncoderParams::affine_bits or coarser)
  uint32_t position_predictor = 0;  // format::Predictor of the position channel
  // Every model the search sized (empty without auto_tune), in the order tried: its stream bytes at the step that
  // bounds its error by the target (on meshes above 1024 vertices an estimate from a vertex sample: the exact
  // label and affine bytes plus the sample's coefficient bytes scaled up); the chosen one is the first smallest.
  struct CandidateSize {
    uint32_t clusters = 0;
    uint32_t block_length = 0;
    bool affine = true;                    // false: kPredictNone on every channel
    uint32_t affine_bits = 0;              // the maps' precision (EncoderParams::affine_bits or coarser)
    uint64_t bytes = 0;
    bool coefficient_prediction = false;   // whether the size includes the per-channel coefficient-prediction choice
    bool coded_basis = false;              // the positions on a coded temporal basis (format 2.1), not the DCT
  };
  std::vector<CandidateSize> candidates;
  double position_step = 0;     // model units
  uint64_t stream_bytes = 0;
  uint64_t header_bytes = 0;    // header + channel and layer tables
  uint64_t label_bytes = 0;     // each part coded alone with fresh contexts (an estimate of its share)
  uint64_t affine_bytes = 0;
  uint64_t end_of_block_bytes = 0;
  uint64_t basis_bytes = 0;          // 2.1's coded temporal basis, coded alone (0 with the DCT)
  uint32_t position_transform = 0;   // format::Transform of the positions
  uint64_t coefficient_bytes = 0;
  std::vector<uint64_t> layer_bytes;
  // Position error of the decoded stream over all F frames (frame 0 exact), or over the shown frames when
  // EncoderInput::shown is given, model units and % of diagonal.
  double rmse = 0, rmse_percent = 0, max_error = 0, max_error_percent = 0;
  // Rate control's outcome. With a target error: whether the target (and the --max-error cap) was met, and the
  // error floor, the rmse (% of the diagonal) that the base alone leaves in the shown frames (0 without shown
  // frames); a target below it cannot be met. With a target bpfv: whether the stream fits it (the smallest
  // stream, at the coarsest step, may not).
  bool target_met = true;
  bool max_error_met = true;
  double error_floor_percent = 0;
  uint32_t refined_vertices = 0;  // vertices whose trajectories were re-quantised for the max-error cap
  std::string rate_control_note;  // empty when the request was met; else what was asked and what was reached
  // The note says the stream is more accurate than the target asked (the smallest stream is below it, or the target
  // falls between two steps), not that the target was missed.
  bool rate_control_finer = false;
  double diagonal = 0;
  double encode_seconds = 0;
  // Wall time of each stage of encode() (they add up to about encode_seconds).
  struct StageSeconds {
    double features = 0;      // validation, normalisation, adjacency, per-vertex k-ring affine fits
    double segmentation = 0;  // k-means and refinement, for every K tried
    double prediction = 0;    // cluster maps, closed-loop residuals and their DCT, for every candidate
    double search = 0;        // each candidate's step bound and stream size (choice of K and block length)
    double rate_control = 0;  // the final step: bound, coefficient prediction, trials (bracket, bisect), layer merging
    double measure = 0;       // the error: reconstructed from the quantised values for the trials and layer
                              // prefixes, and the runtime decode of the kept stream (within rate control)
  } stage_seconds;
};

struct EncodeResult {
  std::vector<uint8_t> stream;
  std::vector<uint32_t> labels;           // cluster of each vertex
  std::vector<std::vector<float>> decoded;  // per channel, F x V x 3, exactly what the decoder produces
  EncoderStats stats;
};

// Throws std::invalid_argument on bad input (sizes, NaN/Inf, bad indices, bad parameters).
EncodeResult encode(const EncoderInput& input, const EncoderParams& params);

}  // namespace tdct
