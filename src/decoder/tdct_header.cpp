#include "tdct_header.h"

#include <cmath>
#include <cstring>

#include "tdct_decoder.h"

namespace tdct {
namespace {

uint16_t read_u16(const uint8_t* p) { return uint16_t(p[0] | (p[1] << 8)); }
uint32_t read_u32(const uint8_t* p) {
  return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24);
}
float read_f32(const uint8_t* p) {
  uint32_t bits = read_u32(p);
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}
// Writes into a caller buffer (no allocation, so the decoder library needs no C++ runtime).
struct ByteWriter {
  uint8_t* p;
  void push_back(uint8_t b) { *p++ = b; }
};
void put_u8(ByteWriter& out, uint32_t v) { out.push_back(uint8_t(v)); }
void put_u16(ByteWriter& out, uint32_t v) {
  out.push_back(uint8_t(v));
  out.push_back(uint8_t(v >> 8));
}
void put_u32(ByteWriter& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
}
void put_f32(ByteWriter& out, float f) {
  uint32_t bits;
  std::memcpy(&bits, &f, 4);
  put_u32(out, bits);
}

}  // namespace

int parse_header(const uint8_t* p, size_t size, format::Header& h) {
  if (!p) return TDCT_ERROR_INVALID_ARGUMENT;
  if (size < 8) return TDCT_ERROR_TRUNCATED;
  if (std::memcmp(p, format::kMagic, 4) != 0) return TDCT_ERROR_UNSUPPORTED;
  h.version_major = p[4];
  h.version_minor = p[5];
  h.stream_type = p[6];
  h.flags = p[7];
  if ((h.version_major != format::kVersionMajor && h.version_major != format::kVersion1Major) ||
      h.stream_type != format::kStreamMeshMotion)
    return TDCT_ERROR_UNSUPPORTED;
  if (h.flags & ~format::kKnownFlags) return TDCT_ERROR_UNSUPPORTED;  // reserved flags
  if (size < format::kHeaderBytes) return TDCT_ERROR_TRUNCATED;
  h.vertex_count = read_u32(p + 8);
  h.frame_count = read_u32(p + 12);
  h.block_length = read_u16(p + 16);
  h.cluster_count = read_u16(p + 18);
  h.affine_step_log2 = p[20];
  h.affine_predictor = p[21];
  h.channel_count = p[22];
  h.layer_count = p[23];
  for (int i = 0; i < 3; ++i) h.center[i] = read_f32(p + 24 + 4 * i);
  h.scale = read_f32(p + 36);

  if (h.vertex_count == 0 || h.frame_count == 0 || h.cluster_count == 0 || h.block_length == 0)
    return TDCT_ERROR_CORRUPT;
  if (h.vertex_count > format::kMaxVertices || h.frame_count > format::kMaxFrames ||
      h.cluster_count > format::kMaxClusters || h.block_length > format::kMaxBlockLength)
    return TDCT_ERROR_LIMITS;
  const uint32_t coded = h.coded_frames();
  if (coded > 0 && h.block_length > coded) return TDCT_ERROR_CORRUPT;
  if (coded == 0 && h.block_length != 1) return TDCT_ERROR_CORRUPT;
  if (h.affine_step_log2 < format::kMinAffineStepLog2 || h.affine_step_log2 > format::kMaxAffineStepLog2 ||
      h.affine_predictor > format::kAffineExtrapolate)
    return TDCT_ERROR_CORRUPT;
  if (h.channel_count == 0 || h.channel_count > format::kMaxChannels || h.layer_count == 0 ||
      h.layer_count > format::kMaxLayers)
    return TDCT_ERROR_CORRUPT;
  if (!std::isfinite(h.center[0]) || !std::isfinite(h.center[1]) || !std::isfinite(h.center[2]) ||
      !std::isfinite(h.scale) || !(h.scale > 0))
    return TDCT_ERROR_CORRUPT;
  h.range_count = 1;
  h.range_first[0] = 0;
  // The record layouts below (and in write_header()) are marked "layout: <spec table>" for tests/spec/check_spec.py.
  if (h.ranged()) {
    // layout: Range table
    if (size < format::kHeaderBytes + format::kRangeTableBytes) return TDCT_ERROR_TRUNCATED;
    const uint8_t* q = p + format::kHeaderBytes;
    h.range_count = read_u16(q);
    if (h.range_count == 0 || h.range_count > format::kMaxRanges || read_u16(q + 2) != 0) return TDCT_ERROR_CORRUPT;
    if (size < h.channel_table_offset()) return TDCT_ERROR_TRUNCATED;
    // layout: Range start
    q += format::kRangeTableBytes;
    for (uint32_t r = 1; r < h.range_count; ++r, q += format::kRangeStartBytes) {
      h.range_first[r] = read_u32(q);
      if (h.range_first[r] <= h.range_first[r - 1] || h.range_first[r] >= h.vertex_count) return TDCT_ERROR_CORRUPT;
    }
  }
  if (size < h.payload_offset()) return TDCT_ERROR_TRUNCATED;

  // layout: Channel record
  const uint8_t* q = p + h.channel_table_offset();
  for (uint32_t c = 0; c < h.channel_count; ++c, q += format::kChannelRecordBytes) {
    h.channels[c].type = q[0];
    h.channels[c].predictor = q[1];
    h.channels[c].coefficient_prediction = q[2];
    h.channels[c].transform = q[3];
    h.channels[c].step = read_f32(q + 4);
    if (q[0] > format::kChannelTangent || q[1] > format::kPredictNone || q[2] > format::kCoefficientsFromPrevious ||
        q[3] > format::kTransformCodedBasis)
      return TDCT_ERROR_CORRUPT;
    // A coded basis needs 2.1 (the byte was reserved before) and blocks of at most kMaxBasisLength frames.
    if (q[3] == format::kTransformCodedBasis &&
        (h.version_major != format::kVersionMajor || h.version_minor < format::kVersionMinorCodedBasis ||
         h.block_length > format::kMaxBasisLength))
      return TDCT_ERROR_CORRUPT;
    if (!std::isfinite(h.channels[c].step) || !(h.channels[c].step > 0)) return TDCT_ERROR_CORRUPT;
  }
  for (uint32_t j = 0; j < h.layer_count; ++j) {
    if (h.ranged()) {
      // layout: Layer record
      h.layers[j].first_band = read_u16(q);
      h.layers[j].entropy_coder = read_u16(q + 2);
      if (h.layers[j].entropy_coder != format::kEntropyAdaptiveBinaryRange) return TDCT_ERROR_UNSUPPORTED;
      q += format::kLayerRecord2Bytes;
      // layout: Substream record
      // The records stay in the stream (substream_record() reads them for the decode, which checks each CRC);
      // the layer's size is the sum of its substreams'.
      h.layers[j].byte_size = 0;
      h.layers[j].crc32 = 0;
      for (uint32_t r = 0; r < h.range_count; ++r, q += format::kSubstreamRecordBytes) {
        const uint32_t byte_size = read_u32(q);
        const uint32_t crc32 = read_u32(q + 4);
        static_cast<void>(crc32);
        h.layers[j].byte_size += byte_size;
      }
    } else {
      // layout: Layer record (1.0)
      h.layers[j].first_band = read_u16(q);
      if (read_u16(q + 2) != 0) return TDCT_ERROR_CORRUPT;
      h.layers[j].byte_size = read_u32(q + 4);
      h.layers[j].crc32 = read_u32(q + 8);
      q += format::kLayerRecordBytes;
    }
    if (j == 0 && h.layers[j].first_band != 0) return TDCT_ERROR_CORRUPT;
    if (j > 0 && (h.layers[j].first_band <= h.layers[j - 1].first_band || h.layers[j].first_band >= h.block_length))
      return TDCT_ERROR_CORRUPT;
  }
  return TDCT_OK;
}

void substream_record(const uint8_t* stream, const format::Header& h, uint32_t j, uint32_t r, uint32_t* byte_size,
                      uint32_t* crc32) {
  const uint8_t* q = stream + h.substream_record_offset(j, r);
  *byte_size = read_u32(q);
  *crc32 = read_u32(q + 4);
}

void write_header(const format::Header& h, uint8_t* buffer, const uint32_t* substream_sizes,
                  const uint32_t* substream_crcs) {
  ByteWriter out{buffer};
  for (uint8_t m : format::kMagic) out.push_back(m);
  put_u8(out, h.version_major);
  put_u8(out, h.version_minor);
  put_u8(out, h.stream_type);
  put_u8(out, h.flags);
  put_u32(out, h.vertex_count);
  put_u32(out, h.frame_count);
  put_u16(out, h.block_length);
  put_u16(out, h.cluster_count);
  put_u8(out, h.affine_step_log2);
  put_u8(out, h.affine_predictor);
  put_u8(out, h.channel_count);
  put_u8(out, h.layer_count);
  for (int i = 0; i < 3; ++i) put_f32(out, h.center[i]);
  put_f32(out, h.scale);
  if (h.ranged()) {
    // layout: Range table
    put_u16(out, h.range_count);
    put_u16(out, 0);
    // layout: Range start
    for (uint32_t r = 1; r < h.range_count; ++r) put_u32(out, h.range_first[r]);
  }
  // layout: Channel record
  for (uint32_t c = 0; c < h.channel_count; ++c) {
    put_u8(out, h.channels[c].type);
    put_u8(out, h.channels[c].predictor);
    put_u8(out, h.channels[c].coefficient_prediction);
    put_u8(out, h.channels[c].transform);
    put_f32(out, h.channels[c].step);
  }
  for (uint32_t j = 0; j < h.layer_count; ++j) {
    if (h.ranged()) {
      // layout: Layer record
      put_u16(out, h.layers[j].first_band);
      put_u16(out, h.layers[j].entropy_coder);
      // layout: Substream record
      for (uint32_t r = 0; r < h.range_count; ++r) {
        const uint32_t byte_size = substream_sizes[size_t(j) * h.range_count + r];
        const uint32_t crc32 = substream_crcs[size_t(j) * h.range_count + r];
        put_u32(out, byte_size);
        put_u32(out, crc32);
      }
    } else {
      // layout: Layer record (1.0)
      const uint32_t byte_size = uint32_t(h.layers[j].byte_size);
      put_u16(out, h.layers[j].first_band);
      put_u16(out, 0);
      put_u32(out, byte_size);
      put_u32(out, h.layers[j].crc32);
    }
  }
}

}  // namespace tdct
