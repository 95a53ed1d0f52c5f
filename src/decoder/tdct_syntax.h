// The stream syntax, written once for both directions. Each function is a template over an IO policy:
// EncodeIO writes the value it is given, DecodeIO reads it into the same variable. Encoder and decoder
// therefore cannot disagree on binarisation, context choice or order.
#pragma once
#include <cstdint>
#include <cstring>

#include "range_coder.h"
#include "tdct_format.h"

namespace tdct {

struct EncodeIO {
  static constexpr bool kDecoding = false;
  RangeEncoder& rc;
  bool failed = false;
  int bit(BitModel& m, int b) {
    rc.bit(m, b);
    return b;
  }
  int data_bit(BitModel& m, int b) { return bit(m, b); }
  uint32_t direct(uint32_t value, int count) {
    rc.direct(value, count);
    return value;
  }
};

struct DecodeIO {
  static constexpr bool kDecoding = true;
  RangeDecoder& rc;
  bool failed = false;
  int bit(BitModel& m, int) { return rc.bit(m); }
  // A bit used as data rather than for control flow (same decision, decoded without a branch on it).
  int data_bit(BitModel& m, int) { return rc.data_bit(m); }
  uint32_t direct(uint32_t, int count) { return rc.direct(count); }
};

constexpr int kMaxExpGolombPrefix = 30;

// Adaptive Exp-Golomb code of a non-negative integer: unary prefix (adaptive) + direct suffix bits.
struct UIntModel {
  BitModel prefix[kMaxExpGolombPrefix + 1];
};

template <class IO>
inline void code_uint(IO& io, UIntModel& m, uint32_t& value) {
  uint32_t v1 = value + 1u;  // encoder: value < 2^31 - 1 is guaranteed by kMaxQuantized
  int n = 0;
  if (!IO::kDecoding) {
    while ((v1 >> (n + 1)) != 0) ++n;
  }
  int length = 0;
  while (length < kMaxExpGolombPrefix) {
    int more = io.bit(m.prefix[length], length < n);
    if (!more) break;
    ++length;
  }
  uint32_t suffix = io.direct(v1 & ((1u << length) - 1u), length);
  if (IO::kDecoding) value = ((1u << length) | suffix) - 1u;
}

struct SignedModel {
  BitModel zero;
  BitModel sign;
  UIntModel magnitude;
};

template <class IO>
inline void code_signed(IO& io, SignedModel& m, int32_t& value) {
  int nonzero = io.bit(m.zero, value != 0);
  if (!nonzero) {
    value = 0;
    return;
  }
  int negative = io.data_bit(m.sign, value < 0);
  uint32_t magnitude_minus_one = IO::kDecoding ? 0u : uint32_t(value < 0 ? -int64_t(value) : value) - 1u;
  code_uint(io, m.magnitude, magnitude_minus_one);
  if (IO::kDecoding) {
    if (magnitude_minus_one >= uint32_t(format::kMaxQuantized)) {
      io.failed = true;
      value = 0;
      return;
    }
    int32_t magnitude = int32_t(magnitude_minus_one + 1u);
    value = negative ? -magnitude : magnitude;
  }
}

// ---- Side information (layer 0) --------------------------------------------------------------------------

struct LabelModels {
  BitModel same_as_previous;
  BitModel tree[2 * format::kMaxClusters];
};

inline int bits_for_clusters(uint32_t k) {
  int bits = 0;
  while ((1u << bits) < k) ++bits;
  return bits;
}

template <class IO>
inline void code_labels(IO& io, LabelModels& m, uint32_t cluster_count, uint32_t vertex_count,
                        uint16_t* labels) {
  const int tree_bits = bits_for_clusters(cluster_count);
  for (uint32_t v = 0; v < vertex_count; ++v) {
    if (v > 0 && io.bit(m.same_as_previous, labels[v] == labels[v - 1])) {
      labels[v] = labels[v - 1];
      continue;
    }
    uint32_t node = 1, label = 0;
    for (int b = tree_bits - 1; b >= 0; --b) {
      int bit = io.data_bit(m.tree[node], IO::kDecoding ? 0 : (labels[v] >> b) & 1);
      label = (label << 1) | uint32_t(bit);
      node = 2 * node + uint32_t(bit);
    }
    if (IO::kDecoding) {
      if (label >= cluster_count) {
        io.failed = true;
        return;
      }
      labels[v] = uint16_t(label);
    }
  }
}

// Affine coefficient j of a 3x4 map [L | t] (row-major): its model class.
inline int affine_class(int j) {
  int row = j / 4, col = j % 4;
  return col == 3 ? 2 : (row == col ? 0 : 1);
}

struct AffineModels {
  SignedModel coefficient[3];
};

// q holds K * T * 12 quantized coefficients (cluster-major, then frame, then coefficient).
// identity holds the 12 quantized coefficients of the identity map (the implicit frame 0).
template <class IO>
inline void code_affine_maps(IO& io, AffineModels& m, uint32_t predictor, uint32_t cluster_count,
                             uint32_t coded_frames, const int32_t identity[12], int32_t* q) {
  for (uint32_t k = 0; k < cluster_count; ++k) {
    int32_t* track = q + size_t(k) * coded_frames * 12;
    for (uint32_t f = 0; f < coded_frames; ++f) {
      for (int j = 0; j < 12; ++j) {
        int64_t prev1 = f >= 1 ? track[(f - 1) * 12 + j] : identity[j];
        int64_t prev2 = f >= 2 ? track[(f - 2) * 12 + j] : identity[j];
        int64_t prediction = predictor == format::kAffineFromIdentity ? identity[j]
                             : predictor == format::kAffineDelta      ? prev1
                                                                      : 2 * prev1 - prev2;
        int64_t residual64 = IO::kDecoding ? 0 : track[f * 12 + j] - prediction;
        int32_t residual = int32_t(residual64);
        code_signed(io, m.coefficient[affine_class(j)], residual);
        if (IO::kDecoding) {
          int64_t value = prediction + residual;
          if (io.failed || value > format::kMaxQuantized || value < -format::kMaxQuantized) {
            io.failed = true;
            return;
          }
          track[f * 12 + j] = int32_t(value);
        }
      }
    }
  }
}

// ---- Coded temporal basis (2.1) ------------------------------------------------------------------------------

struct BasisModels {
  UIntModel components;
  UIntModel exponent;
  SignedModel value;
};

// One block's coded basis: `components` (<= max_components) columns of n frames, column k at q[k * n], each with
// its step exponent e (the column's values are float(q) * 2^-e), the values coded as differences along the frames
// (q(-1) = 0).
template <class IO>
inline void code_basis(IO& io, BasisModels& m, uint32_t n, uint32_t max_components, uint32_t& components,
                       uint8_t* exponents, int32_t* q) {
  code_uint(io, m.components, components);
  if (IO::kDecoding && (io.failed || components > max_components)) {
    io.failed = true;
    return;
  }
  for (uint32_t k = 0; k < components && !io.failed; ++k) {
    uint32_t e = exponents[k];
    code_uint(io, m.exponent, e);
    if (IO::kDecoding) {
      if (io.failed || e > format::kMaxBasisExponent) {
        io.failed = true;
        return;
      }
      exponents[k] = uint8_t(e);
    }
    int32_t* column = q + size_t(k) * n;
    int32_t previous = 0;
    for (uint32_t l = 0; l < n; ++l) {
      int32_t difference = IO::kDecoding ? 0 : column[l] - previous;
      code_signed(io, m.value, difference);
      if (IO::kDecoding) {
        const int64_t value = int64_t(previous) + difference;
        if (io.failed || value > format::kMaxBasisQuantized || value < -format::kMaxBasisQuantized) {
          io.failed = true;
          return;
        }
        column[l] = int32_t(value);
      }
      previous = column[l];
    }
  }
}

// float(q) * 2^-e, exactly (|q| < 2^24, e <= 30: no rounding, no subnormal).
inline float basis_value(int32_t q, uint32_t exponent) {
  float scale = 1.0f;
  for (uint32_t i = 0; i < exponent; ++i) scale *= 0.5f;
  return float(q) * scale;
}

// ---- End of block per trajectory --------------------------------------------------------------------------

inline int magnitude_class(uint32_t n) {
  int c = 0;
  while (n && c < 7) {
    n >>= 1;
    ++c;
  }
  return c;
}

struct EndOfBlockModels {
  UIntModel count[8];
};

// eob: 3V counts of coded bands of one (channel, block); each in [0, block_frames].
template <class IO>
inline void code_end_of_block(IO& io, EndOfBlockModels& m, uint32_t vertex_count, uint32_t block_frames,
                              uint16_t* eob) {
  for (uint32_t i = 0; i < vertex_count * 3; ++i) {
    uint32_t context = i >= 3 ? uint32_t(magnitude_class(eob[i - 3])) : 0u;
    uint32_t n = eob[i];
    code_uint(io, m.count[context], n);
    if (IO::kDecoding) {
      if (n > block_frames) {
        io.failed = true;
        return;
      }
      eob[i] = uint16_t(n);
    }
  }
}

// ---- Residual DCT coefficients -----------------------------------------------------------------------------

inline int band_class(uint32_t band) {
  if (band == 0) return 0;
  int c = 1;
  while (band > 1 && c < 7) {
    band >>= 1;
    ++c;
  }
  return c;
}

struct CoefficientModels {
  BitModel significant[8][9];
  BitModel sign[8];
  BitModel greater_than_1[8][9];
  BitModel greater_than_2[8][9];
  UIntModel remainder[8];
};

// Codes band `band` of one (channel, block): 3V coefficients, vertex-major then x, y, z (eq. 5 of the paper).
// `row` is that band's coefficient row; `previous_row` the row of band - 1 (null for band 0). Entries past a
// trajectory's end of block are zero and are not coded. The encoder passes int32 rows; the decoder stores
// float(q) directly (that rounding is part of dequantisation, see the spec), so Value is int32_t or float.
template <class Value>
inline uint32_t small_magnitude_of(Value q) {
  return q >= Value(2) || q <= Value(-2) ? 2u : (q != Value(0) ? 1u : 0u);
}
// The decoder's rows hold integers as floats (never NaN): |q| >= 2 and q != 0 read off the magnitude bits
// (2.0f is 0x40000000, and the order of non-negative floats is that of their bits), without float compares.
inline uint32_t small_magnitude_of(float q) {
  uint32_t bits;
  std::memcpy(&bits, &q, sizeof(bits));
  bits &= 0x7FFFFFFFu;
  return uint32_t(bits != 0) + uint32_t(bits >= 0x40000000u);
}

// Entries [begin, end) of a row code nothing: each is its prediction, 0, or with `predict` the entry 3 before
// (row[k] = row[k - 3], and 0 for k < 3, which q(-1) = 0 gives). The run repeats the 3 entries before it, so it is
// copied in doubling, non-overlapping pieces rather than entry by entry. The decoder's fill of ended trajectories
// in code_band and of skipped vertices in code_band_tokens (rans_syntax.h).
template <class Value>
inline void fill_predictions(Value* row, uint32_t begin, uint32_t end, bool predict) {
  if (predict) {
    uint32_t k = begin;
    for (; k < end && k < 3; ++k) row[k] = Value(0);
    uint32_t period = 3;
    while (k < end) {
      const uint32_t count = end - k < period ? end - k : period;
      std::memcpy(row + k, row + k - period, count * sizeof(Value));
      k += count;
      period += count;
    }
  } else
    for (uint32_t k = begin; k < end; ++k) row[k] = Value(0);
}

// With `predict`, what is coded is q(v) - q(v-1) (same band and axis, q(-1) = 0) and the end of block counts refer
// to those differences. Contexts always come from the rows' q values. The encoder passes the differences in
// `residual` (null when not predicting); the decoder passes null and rebuilds q in `row`.
template <class IO, class Value>
inline void code_band(IO& io, CoefficientModels& m, uint32_t band, uint32_t vertex_count, const uint16_t* eob,
                      const Value* previous_row, Value* row, const int32_t* residual, bool predict) {
  const int bc = band_class(band);
  const uint32_t n = vertex_count * 3;
  for (uint32_t i = 0; i < n; ++i) {
    if (IO::kDecoding && eob[i] <= band) {
      // The decoder handles a whole run of trajectories that end before this band at once: no symbols, each
      // entry is its prediction (the encoder, which writes nothing here either, keeps the plain loop).
      uint32_t end = i + 1;
      while (end < n && eob[end] <= band) ++end;
      fill_predictions(row, i, end, predict);
      i = end - 1;
      continue;
    }
    const Value prediction = predict && i >= 3 ? row[i - 3] : Value(0);
    if (eob[i] <= band) {
      if (IO::kDecoding) row[i] = prediction;
      continue;
    }
    uint32_t context = (previous_row ? small_magnitude_of(previous_row[i]) * 3 : 0) +
                       (i >= 3 ? small_magnitude_of(row[i - 3]) : 0);
    int32_t q = IO::kDecoding ? 0 : (residual ? residual[i] : int32_t(row[i]));
    int nonzero = band + 1 == eob[i] ? 1 : io.bit(m.significant[bc][context], q != 0);
    if (!nonzero) {
      if (IO::kDecoding) row[i] = prediction;
      continue;
    }
    int negative = io.data_bit(m.sign[bc], q < 0);
    uint32_t magnitude = uint32_t(q < 0 ? -int64_t(q) : q);
    uint32_t value = 1;
    if (io.bit(m.greater_than_1[bc][context], magnitude > 1)) {
      value = 2;
      if (io.bit(m.greater_than_2[bc][context], magnitude > 2)) {
        uint32_t rest = IO::kDecoding ? 0u : magnitude - 3;
        code_uint(io, m.remainder[bc], rest);
        if (IO::kDecoding && rest > uint32_t(format::kMaxQuantized) - 3u) {
          io.failed = true;
          return;
        }
        value = 3 + rest;
      }
    }
    if (IO::kDecoding) row[i] = (negative ? -Value(int32_t(value)) : Value(int32_t(value))) + prediction;
  }
}

}  // namespace tdct
