// The keyed-track stream (stream_type 1): animation sampler inputs (key times) and outputs (translation,
// rotation, scale, weights values) coded with a blockwise temporal DCT. The layout and the coding syntax are
// defined once here for the encoder and the decoder; the normative description is the spec's "Appendix:
// Keyed-track stream".
#pragma once
#include <cmath>
#include <cstdint>
#include <cstring>

#include "tdct_format.h"
#include "tdct_syntax.h"

namespace tdct {
namespace format {

enum TrackKind : uint8_t {
  kTrackTimes = 0,       // a sampler input: strictly increasing key times, SCALAR
  kTrackValues = 1,      // a sampler output: translation, scale, weights (any component count)
  kTrackQuaternions = 2  // a sampler output: rotations, unit quaternions renormalised after decoding
};

enum TrackCoding : uint8_t {
  // Key times.
  kTimesUniform = 0,   // t_i = start + float(i) * interval, corrected by a coded residual in order-key units
                       // (lossless: exporters' times are that up to an ulp or two)
  kTimesDelta = 1,     // lossless: differences of the times' order-preserving integer keys
  kTimesRaw = 2,       // lossless: the float32 bit patterns
  // Values.
  kValuesConstant = 0,  // one value per (group, component), repeated at every key
  kValuesDct = 1,       // per (group, component): blockwise DCT-II of the keys, quantised with `step`
};

constexpr uint32_t kTrackHeaderBytes = 24;
constexpr uint32_t kMaxTracks = 1u << 14;
constexpr uint32_t kMaxTrackComponents = 1024;  // weights of up to 1024 morph targets
constexpr uint32_t kMaxTrackKeys = 1u << 20;
constexpr uint32_t kMaxTrackBlockLength = 256;
constexpr uint64_t kMaxTrackValues = uint64_t(1) << 28;  // sum over tracks of keys * groups * components
// Quantisation steps lie on a grid: step code s = 4 e + m gives step = (1 + m / 4) * 2^e, exact in float32.
constexpr int32_t kMinStepCode = -4 * 100;
constexpr int32_t kMaxStepCode = 4 * 40 - 1;

// Stream header (little-endian), then one range-coded payload:
//   0  magic "TDCT", u8 version_major, u8 version_minor, u8 stream_type = 1, u8 flags = 0
//   8  u32 track_count T
//  12  u32 payload_size
//  16  u32 crc32 of the payload
//  20  u32 reserved (0)
//  24  payload: the T track descriptors (kind, coding, groups, components, keys, block length, step), then the
//      T tracks' data, all in one range-coded bitstream.
struct TrackHeader {
  uint8_t version_major = kTrackVersionMajor;
  uint8_t version_minor = kTrackVersionMinor;
  uint32_t track_count = 0;
  uint32_t payload_size = 0;
  uint32_t payload_crc32 = 0;
  struct Track {
    uint8_t kind = kTrackValues;
    uint8_t coding = kValuesDct;
    uint8_t groups = 1;
    uint32_t component_count = 1;
    uint32_t block_length = 0;
    uint32_t key_count = 0;
    int32_t step_code = 0;  // DCT values only
    // Floats this track decodes to: key_count * groups * component_count (element-major, as glTF stores them).
    uint64_t value_count() const { return uint64_t(key_count) * groups * component_count; }
  };
  uint64_t payload_offset() const { return kTrackHeaderBytes; }
};

// The step a step code stands for, computed exactly (multiplications by 2 and 0.5 of a 2-bit mantissa).
inline float step_of_code(int32_t code) {
  const int32_t e = code >= 0 ? code / 4 : -((-code + 3) / 4);  // floor(code / 4)
  const int32_t m = code - 4 * e;
  float step = 1.0f + 0.25f * float(m);
  for (int32_t i = 0; i < e; ++i) step *= 2.0f;
  for (int32_t i = 0; i > e; --i) step *= 0.5f;
  return step;
}

}  // namespace format

// Parses and validates the fixed header. Returns a tdct_result code.
int parse_track_header(const uint8_t* stream, size_t size, format::TrackHeader& header);
// Writes the fixed header into `out` (kTrackHeaderBytes bytes).
void write_track_header(const format::TrackHeader& header, uint8_t* out);

// ---- Coding syntax shared by the encoder and the decoder ----------------------------------------------------

// Order-preserving map between float32 bit patterns and uint32 keys: a < b as floats <=> key(a) < key(b).
inline uint32_t float_order_key(uint32_t bits) { return (bits & 0x80000000u) ? ~bits : bits | 0x80000000u; }
inline uint32_t float_from_order_key(uint32_t key) { return (key & 0x80000000u) ? key ^ 0x80000000u : ~key; }

struct TrackModels {
  // Descriptors: each field is usually that of the previous track, which costs a fraction of a bit.
  BitModel is_times, is_quaternion, cubic, dct, times_not_uniform, times_raw;
  BitModel same_components, same_keys, same_block;
  UIntModel components, keys, block;
  SignedModel step_change;
  BitModel same_uniform_times;  // kTimesUniform: start and interval as the previous uniform times track
  SignedModel uniform_residual; // kTimesUniform: key(t_i) - key(start + float(i) * interval)
  UIntModel first_delta;   // kTimesDelta: key_1 - key_0 - 1
  SignedModel delta_step;  // kTimesDelta: change of the key difference
  // kValuesDct, one set per value kind (values, quaternions).
  struct Coefficients {
    SignedModel dc;                 // DC change from the previous block of the same sequence
    UIntModel ac_count[8];          // index of the last nonzero AC band, by the previous block's count class
    BitModel significant[8][3];     // by band class and the previous band's magnitude class
    BitModel sign[8];
    BitModel greater_than_1[8][3];
    UIntModel remainder[8];         // magnitude - 2
  } coefficients[2];
};

// What a descriptor is predicted from: the last key count, and the last value track's components, block length
// and step code (zero before the first).
struct DescriptorContext {
  uint32_t component_count = 0, key_count = 0, block_length = 0;
  int32_t step_code = 0;
};

// The descriptor of one track. The decoder checks every field against the format's limits.
template <class IO>
inline void code_track_descriptor(IO& io, TrackModels& m, DescriptorContext& ctx, format::TrackHeader::Track& t) {
  using namespace format;
  if (io.bit(m.is_times, t.kind == kTrackTimes)) {
    t.kind = kTrackTimes;
    t.groups = 1;
    t.component_count = 1;
    t.block_length = 0;
    t.step_code = 0;
    if (!io.bit(m.times_not_uniform, t.coding != kTimesUniform))
      t.coding = kTimesUniform;
    else
      t.coding = io.bit(m.times_raw, t.coding == kTimesRaw) ? kTimesRaw : kTimesDelta;
  } else {
    t.kind = io.bit(m.is_quaternion, t.kind == kTrackQuaternions) ? kTrackQuaternions : kTrackValues;
    t.groups = io.bit(m.cubic, t.groups == 3) ? 3 : 1;
    if (t.kind == kTrackQuaternions) {
      t.component_count = 4;
    } else if (io.bit(m.same_components, t.component_count == ctx.component_count)) {
      t.component_count = ctx.component_count;
    } else {
      uint32_t c = IO::kDecoding ? 0u : t.component_count - 1;
      code_uint(io, m.components, c);
      if (IO::kDecoding && c >= kMaxTrackComponents) io.failed = true;
      t.component_count = c + 1;
    }
    t.coding = io.bit(m.dct, t.coding == kValuesDct) ? kValuesDct : kValuesConstant;
  }
  if (io.bit(m.same_keys, t.key_count == ctx.key_count)) {
    t.key_count = ctx.key_count;
  } else {
    uint32_t k = IO::kDecoding ? 0u : t.key_count - 1;
    code_uint(io, m.keys, k);
    if (IO::kDecoding && k >= kMaxTrackKeys) io.failed = true;
    t.key_count = k + 1;
  }
  if (t.kind != kTrackTimes && t.coding == kValuesDct) {
    if (io.bit(m.same_block, t.block_length == ctx.block_length)) {
      t.block_length = ctx.block_length;
    } else {
      uint32_t b = IO::kDecoding ? 0u : t.block_length - 1;
      code_uint(io, m.block, b);
      if (IO::kDecoding && b >= kMaxTrackBlockLength) io.failed = true;
      t.block_length = b + 1;
    }
    int32_t change = IO::kDecoding ? 0 : t.step_code - ctx.step_code;
    code_signed(io, m.step_change, change);
    if (IO::kDecoding) {
      const int64_t code = int64_t(ctx.step_code) + change;
      if (code < kMinStepCode || code > kMaxStepCode) io.failed = true;
      t.step_code = io.failed ? 0 : int32_t(code);
    }
    ctx.block_length = t.block_length;
    ctx.step_code = t.step_code;
  } else if (t.kind != kTrackTimes) {
    t.block_length = 0;
    t.step_code = 0;
  }
  if (IO::kDecoding && (t.key_count == 0 || t.component_count == 0 || (t.coding == kValuesDct && t.kind != kTrackTimes && t.block_length == 0)))
    io.failed = true;  // a "same as before" flag with nothing before
  if (t.kind != kTrackTimes) ctx.component_count = t.component_count;
  ctx.key_count = t.key_count;
}

// Codes the quantised DCT coefficients of one sequence (one group and component of a track) of `keys` keys in
// blocks of `block_length`: per block the DC change, the count m of AC bands up to the last nonzero one, and
// bands 1..m (band m is nonzero by construction). q holds the coefficients block after block (keys values);
// the decoder writes them, with the bands past m set to 0, and records each block's m in `ac_counts`.
template <class IO>
inline void code_track_sequence(IO& io, TrackModels::Coefficients& m, uint32_t keys, uint32_t block_length,
                                int32_t* q, uint16_t* ac_counts) {
  int32_t previous_dc = 0;
  uint32_t previous_count = 0;
  for (uint32_t start = 0, block = 0; start < keys; start += block_length, ++block) {
    const uint32_t n = keys - start < block_length ? keys - start : block_length;
    int32_t* c = q + start;
    int32_t dc_change = IO::kDecoding ? 0 : int32_t(int64_t(c[0]) - previous_dc);
    code_signed(io, m.dc, dc_change);
    if (IO::kDecoding) {
      int64_t dc = int64_t(previous_dc) + dc_change;
      if (io.failed || dc > format::kMaxQuantized || dc < -format::kMaxQuantized) {
        io.failed = true;
        return;
      }
      c[0] = int32_t(dc);
    }
    previous_dc = c[0];
    uint32_t count = 0;
    if (!IO::kDecoding)
      for (uint32_t band = 1; band < n; ++band)
        if (c[band] != 0) count = band;
    code_uint(io, m.ac_count[magnitude_class(previous_count)], count);
    if (IO::kDecoding && count >= n) {
      io.failed = true;
      return;
    }
    ac_counts[block] = uint16_t(count);
    previous_count = count;
    for (uint32_t band = 1; band <= count; ++band) {
      const int bc = band_class(band);
      const uint32_t context = band > 1 ? small_magnitude_of(c[band - 1]) : 0u;
      const int32_t value = IO::kDecoding ? 0 : c[band];
      int nonzero = band == count ? 1 : io.bit(m.significant[bc][context], value != 0);
      if (!nonzero) {
        if (IO::kDecoding) c[band] = 0;
        continue;
      }
      int negative = io.bit(m.sign[bc], value < 0);
      uint32_t magnitude = IO::kDecoding ? 0u : uint32_t(value < 0 ? -int64_t(value) : value);
      uint32_t decoded = 1;
      if (io.bit(m.greater_than_1[bc][context], magnitude > 1)) {
        uint32_t rest = IO::kDecoding ? 0u : magnitude - 2;
        code_uint(io, m.remainder[bc], rest);
        if (IO::kDecoding && rest > uint32_t(format::kMaxQuantized) - 2u) {
          io.failed = true;
          return;
        }
        decoded = 2 + rest;
      }
      if (IO::kDecoding) c[band] = negative ? -int32_t(decoded) : int32_t(decoded);
    }
    if (IO::kDecoding)
      for (uint32_t band = count + 1; band < n; ++band) c[band] = 0;
  }
}

// The decoder's arithmetic, also run by the encoder to measure its error (float32, in this order).
// Reconstructs one block of n keys from its coefficients: v[f] = sum over bands 0..ac_count of
// basis[f][band] * (float(q[band]) * step), accumulated from +0 in band order. basis is n x n (dct_basis).
inline void reconstruct_track_block(const int32_t* q, uint32_t n, uint32_t ac_count, float step, const float* basis,
                                    float* out, size_t out_stride) {
  float coefficient[format::kMaxTrackBlockLength];
  for (uint32_t band = 0; band <= ac_count; ++band) coefficient[band] = float(q[band]) * step;
  for (uint32_t f = 0; f < n; ++f) {
    float acc = 0.0f;
    const float* w = basis + size_t(f) * n;
    for (uint32_t band = 0; band <= ac_count; ++band) acc = acc + w[band] * coefficient[band];
    out[size_t(f) * out_stride] = acc;
  }
}

// Renormalises a decoded rotation: s = ((x*x + y*y) + z*z) + w*w; q / sqrt(s), or the identity when s is 0
// or not finite.
inline void renormalise_quaternion(float* q) {
  const float s = ((q[0] * q[0] + q[1] * q[1]) + q[2] * q[2]) + q[3] * q[3];
  if (!(s > 0.0f) || !(s < INFINITY)) {
    q[0] = q[1] = q[2] = 0.0f;
    q[3] = 1.0f;
    return;
  }
  const float r = std::sqrt(s);
  for (int i = 0; i < 4; ++i) q[i] = q[i] / r;
}

}  // namespace tdct
