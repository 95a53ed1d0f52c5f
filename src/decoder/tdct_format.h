// The TDCT motion stream layout: the one definition shared by the encoder and the decoder.
// The normative description is extension_spec/EXT_tdct_compression/README.md, "Appendix: Bitstream".
#pragma once
#include <cstdint>

namespace tdct {
namespace format {

constexpr uint8_t kMagic[4] = {'T', 'D', 'C', 'T'};
// Mesh motion streams: the encoder writes version 2.0 (independent vertex-range substreams); the decoder also
// decodes 1.0 (one substream per layer, contexts continuing across layers). Keyed-track streams stay at 1.0.
constexpr uint8_t kVersionMajor = 2;
constexpr uint8_t kVersionMinor = 0;
// 2.1: a channel may code its own temporal basis (kTransformCodedBasis); the encoder writes 2.1 only then, so
// every other stream stays 2.0, byte for byte.
constexpr uint8_t kVersionMinorCodedBasis = 1;
constexpr uint8_t kVersion1Major = 1;
constexpr uint8_t kTrackVersionMajor = 1;
constexpr uint8_t kTrackVersionMinor = 0;

enum StreamType : uint8_t {
  kStreamMeshMotion = 0,  // vertex attribute sequences over a fixed connectivity
  kStreamKeyedTracks = 1, // animation sampler key times and values (tdct_track_format.h)
};

// Header flags of a mesh motion stream. kFlagLevelOrder: the stream's vertices are the primitive's base vertices
// in level-of-detail order (EXT_tdct_compression.lod, "level order"), which the loader recomputes from the
// levels' index accessors; the decoder itself only accepts the bit. Bit 0 and bits 2-7 are reserved (0).
constexpr uint8_t kFlagLevelOrder = 2;  // bit 1
constexpr uint8_t kKnownFlags = kFlagLevelOrder;

enum ChannelType : uint8_t { kChannelPosition = 0, kChannelNormal = 1, kChannelTangent = 2 };

// How a channel's frame f is predicted from frame 0 before its residual is added.
enum Predictor : uint8_t {
  kPredictAffine = 0,  // p = L (x0 - c) + (c + t): the cluster's full affine map (positions)
  kPredictLinear = 1,  // p = L x0: the cluster's linear part only (normals, tangents)
  kPredictNone = 2,    // p = x0
};

// Prediction of the quantized affine coefficients across frames.
// Prediction of a quantised DCT coefficient before it is coded.
enum CoefficientPrediction : uint8_t {
  kCoefficientsUnpredicted = 0,    // the coefficient itself is coded
  kCoefficientsFromPrevious = 1,   // q(v) - q(v-1), same band and axis: neighbours in the (Draco traversal)
                                   // vertex order have similar residual spectra on smooth deformations
};

enum AffinePredictor : uint8_t {
  kAffineFromIdentity = 0,  // residual = q_f - q_identity
  kAffineDelta = 1,         // residual = q_f - q_{f-1}
  kAffineExtrapolate = 2,   // residual = q_f - (2 q_{f-1} - q_{f-2})
};

// The temporal transform of a channel's residual trajectories (2.1; byte 3 of the channel record, 0 before).
enum Transform : uint8_t {
  kTransformDct = 0,         // the orthonormal DCT-II of each block (dct_basis.h)
  kTransformCodedBasis = 1,  // per block, a basis coded in the stream (range 0's layer 0): for trajectories that
                             // share a few temporal shapes (a cyclic gait), the sequence's principal components
};

// How a 2.0 substream is entropy coded. Every other value is reserved for 2.x and rejected (unsupported).
enum EntropyCoder : uint16_t {
  kEntropyAdaptiveBinaryRange = 0,  // the adaptive binary range coder of range_coder.h
};

constexpr uint32_t kHeaderBytes = 40;
constexpr uint32_t kChannelRecordBytes = 8;
constexpr uint32_t kLayerRecordBytes = 12;     // version 1.0
constexpr uint32_t kRangeTableBytes = 4;       // version 2.0: u16 range_count, u16 reserved
constexpr uint32_t kRangeStartBytes = 4;       // version 2.0: u32 range_first_vertex, ranges 1..R-1
constexpr uint32_t kLayerRecord2Bytes = 4;     // version 2.0: u16 first_band, u16 entropy_coder
constexpr uint32_t kSubstreamRecordBytes = 8;  // version 2.0: u32 byte_size, u32 crc32, R per layer record

// Limits a decoder enforces before it allocates anything.
constexpr uint32_t kMaxChannels = 3;
constexpr uint32_t kMaxClusters = 1024;
constexpr uint32_t kMaxLayers = 64;
constexpr uint32_t kMaxRanges = 64;
constexpr uint32_t kMaxBlockLength = 4096;
constexpr uint32_t kMaxVertices = 1u << 24;
constexpr uint32_t kMaxFrames = 1u << 16;
constexpr uint32_t kMinAffineStepLog2 = 4;
constexpr uint32_t kMaxAffineStepLog2 = 24;
// A coded basis (2.1): blocks of at most kMaxBasisLength frames; per block at most min(n, 3V) components, each
// with a power-of-two step 2^-e (e <= kMaxBasisExponent) and values within +-kMaxBasisQuantized (exact in float32).
constexpr uint32_t kMaxBasisLength = 256;
constexpr uint32_t kMaxBasisExponent = 30;
constexpr int32_t kMaxBasisQuantized = (int32_t(1) << 24) - 1;
// Quantized values (affine coefficients, DCT coefficients) stay within +-kMaxQuantized.
constexpr int64_t kMaxQuantized = (int64_t(1) << 30) - 1;

// Header fields, in stream order (little-endian):
//   0  magic[4]
//   4  u8 version_major, u8 version_minor, u8 stream_type, u8 flags (0 in version 1.0)
//   8  u32 vertex_count V
//  12  u32 frame_count F (frame 0 is the base the decoder already has)
//  16  u16 block_length N, u16 cluster_count K
//  20  u8 affine_step_log2 A, u8 affine_predictor, u8 channel_count C, u8 layer_count L
//  24  f32 center[3], f32 scale
// Version 1.0:
//  40  C channel records: u8 type, u8 predictor, u8 coefficient_prediction, u8 reserved (0; 2.1: transform),
//      f32 coefficient step
//      L layer records:   u16 first_band, u16 reserved (0), u32 byte_size, u32 crc32 of the layer bytes
//      then the L layer payloads, back to back.
// Version 2.0 (the vertices split into R ranges; each (layer, range) substream is coded on its own):
//  40  u16 range_count R (1..kMaxRanges), u16 reserved (0)
//  44  (R - 1) x u32 range_first_vertex of ranges 1..R-1 (range 0 starts at 0; strictly increasing, < V)
//      C channel records (as 1.0)
//      L layer records: u16 first_band, u16 entropy_coder, then R substream records: u32 byte_size, u32 crc32
//      then the L x R substream payloads, layer-major, range-minor, back to back.
struct Header {
  uint8_t version_major = kVersionMajor;
  uint8_t version_minor = kVersionMinor;
  uint8_t stream_type = kStreamMeshMotion;
  uint8_t flags = 0;
  uint32_t vertex_count = 0;
  uint32_t frame_count = 0;
  uint32_t block_length = 0;
  uint32_t cluster_count = 0;
  uint32_t affine_step_log2 = 0;
  uint32_t affine_predictor = kAffineDelta;
  uint32_t channel_count = 0;
  uint32_t layer_count = 0;
  float center[3] = {0, 0, 0};
  float scale = 1;
  struct Channel {
    uint8_t type = kChannelPosition;
    uint8_t predictor = kPredictAffine;
    uint8_t coefficient_prediction = kCoefficientsUnpredicted;
    uint8_t transform = kTransformDct;
    float step = 0;
  } channels[kMaxChannels];
  struct Layer {
    uint32_t first_band = 0;
    uint32_t entropy_coder = kEntropyAdaptiveBinaryRange;  // 2.0
    uint64_t byte_size = 0;  // the layer's bytes (2.0: the sum of its R substreams)
    uint32_t crc32 = 0;      // 1.0; a 2.0 stream has one per substream (read from the layer table)
  } layers[kMaxLayers];
  // 2.0: range r covers vertices [range_first[r], range_first[r + 1]) (range_first[R] taken as V). 1.0: one range.
  uint32_t range_count = 1;
  uint32_t range_first[kMaxRanges] = {0};

  bool ranged() const { return version_major >= 2; }
  bool coded_basis(uint32_t channel) const { return channels[channel].transform == kTransformCodedBasis; }
  // Components a coded basis of an n-frame block may have (its table's columns): min(n, 3V).
  uint32_t basis_columns(uint32_t n) const {
    const uint64_t lanes = uint64_t(vertex_count) * 3;
    return lanes < n ? uint32_t(lanes) : n;
  }
  uint32_t range_begin(uint32_t r) const { return range_first[r]; }
  uint32_t range_end(uint32_t r) const { return r + 1 < range_count ? range_first[r + 1] : vertex_count; }
  // Range r codes the affine maps of clusters [range_cluster_begin(r), range_cluster_begin(r + 1)).
  uint32_t range_cluster_begin(uint32_t r) const { return uint32_t(uint64_t(r) * cluster_count / range_count); }

  uint32_t coded_frames() const { return frame_count ? frame_count - 1 : 0; }
  uint32_t block_count() const {
    return block_length ? (coded_frames() + block_length - 1) / block_length : 0;
  }
  uint32_t block_frames(uint32_t block) const {
    uint32_t left = coded_frames() - block * block_length;
    return left < block_length ? left : block_length;
  }
  uint32_t range_table_bytes() const { return ranged() ? kRangeTableBytes + (range_count - 1) * kRangeStartBytes : 0; }
  uint32_t layer_record_bytes() const {
    return ranged() ? kLayerRecord2Bytes + range_count * kSubstreamRecordBytes : kLayerRecordBytes;
  }
  uint32_t channel_table_offset() const { return kHeaderBytes + range_table_bytes(); }
  uint32_t layer_table_offset() const { return channel_table_offset() + channel_count * kChannelRecordBytes; }
  // 2.0: where substream (layer j, range r)'s byte_size and crc32 are in the stream.
  uint32_t substream_record_offset(uint32_t j, uint32_t r) const {
    return layer_table_offset() + j * layer_record_bytes() + kLayerRecord2Bytes + r * kSubstreamRecordBytes;
  }
  uint32_t payload_offset() const { return layer_table_offset() + layer_count * layer_record_bytes(); }
  // One past the last band of layer j.
  uint32_t layer_end_band(uint32_t j) const {
    return j + 1 < layer_count ? layers[j + 1].first_band : block_length;
  }
};

}  // namespace format
}  // namespace tdct
