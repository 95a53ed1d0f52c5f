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

struct EncoderParams {
  uint32_t clusters = 20;             // K; clamped to the vertex count
  uint32_t neighbourhood_rings = 3;   // v* of eq. (1): vertices within this many edges
  uint32_t feature_frames = 0;        // frames sampled for the segmentation features; 0 = all (the paper)
  uint32_t kmeans_iterations = 100;   // Lloyd iterations at most (stops earlier when assignments settle)
  uint32_t refine_iterations = 0;     // re-assign vertices to the cluster map that predicts them best
  // Cluster only the vertices whose neighbourhood moves affinely (fit error <= 2x the median), then assign
  // every vertex by prediction error. The paper clusters all vertices.
  bool robust_segmentation = false;
  // With StepMode::TargetRmse: also try K/4, K/2, 2K clusters and 32- and 16-frame DCT blocks, and keep the
  // smallest stream at the target (sequences differ: smooth motion wants long blocks, jittery motion short).
  bool auto_tune = false;
  // Code each DCT coefficient as the difference to the previous vertex's (same band and axis) in channels
  // where that is smaller: neighbours in the Draco traversal order move alike on smooth deformations.
  bool coefficient_prediction = false;
  uint64_t seed = 1;                  // k-means++ seeding
  uint32_t affine_bits = 17;          // affine coefficient precision: step 2^-(bits - 2) (in diagonal units)
  uint32_t block_length = 0;          // temporal DCT length; 0 = the whole sequence (the paper)
  uint32_t max_layers = 16;           // progressive layers (bands 0, 1, 2-3, 4-7, ... merged to fit)
  StepMode step_mode = StepMode::TargetRmse;
  double step_relative = 0.0005;      // StepMode::Fixed
  double target_rmse_percent = 0.05;  // StepMode::TargetRmse
  double target_bpfv = 2.0;           // StepMode::TargetBpfv (motion stream only)
  double rounding = 0.5;              // quantiser rounding offset; < 0.5 is a dead zone
  double normal_step = 1.0 / 128;     // step of normal / tangent residual coefficients (unit vectors;
                                      // about the precision of gltfpack's 8-bit normal deltas)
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

struct EncoderInput {
  // Frame 0 must be exactly the base positions the decoder will have (e.g. the Draco-decoded mesh),
  // so that the prediction loop is closed on what the decoder sees.
  const MeshSequence* positions = nullptr;
  std::vector<const DirectionSequence*> directions;
};

struct EncoderStats {
  uint32_t clusters = 0;
  uint32_t block_length = 0;
  uint32_t affine_predictor = 0;
  double position_step = 0;     // model units
  uint64_t stream_bytes = 0;
  uint64_t header_bytes = 0;    // header + channel and layer tables
  uint64_t label_bytes = 0;     // each part coded alone with fresh contexts (an estimate of its share)
  uint64_t affine_bytes = 0;
  uint64_t end_of_block_bytes = 0;
  uint64_t coefficient_bytes = 0;
  std::vector<uint64_t> layer_bytes;
  // Position error of the decoded stream over all F frames (frame 0 exact), model units and % of diagonal.
  double rmse = 0, rmse_percent = 0, max_error = 0, max_error_percent = 0;
  double diagonal = 0;
  double encode_seconds = 0;
  // Wall time of each stage of encode() (they add up to about encode_seconds).
  struct StageSeconds {
    double features = 0;      // validation, normalisation, adjacency, per-vertex k-ring affine fits
    double segmentation = 0;  // k-means and refinement, for every K tried
    double prediction = 0;    // cluster maps, closed-loop residuals and their DCT, for every candidate
    double search = 0;        // each candidate's step bound and stream size (choice of K and block length)
    double rate_control = 0;  // the final step: bound, coefficient prediction, secant steps, layer merging
    double measure = 0;       // the error: position_errors() of the trials and layer prefixes, and the runtime
                              // decode of the kept stream (within rate control)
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
