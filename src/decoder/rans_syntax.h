// The motion stream's syntax (labels, affine maps, end-of-block counts, coefficients) as multi-symbol tokens for
// the static-table rANS coder (rans_coder.h): the prototype of entropy_coder = 1 (design: rans_coder.md). Written
// once over an IO policy like tdct_syntax.h: the encoder's policy (src/encoder/rans_encoder.h) records tokens and
// writes raw bits, the decoder's (RansDecodeIO below) reads them. The values and their order are exactly today's
// (tdct_syntax.h: code_labels, code_affine_maps, code_end_of_block, code_band); the binarisation, the coder and
// some contexts differ.
#pragma once
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "rans_coder.h"
#include "tdct_format.h"
#include "tdct_syntax.h"

namespace tdct {
namespace rans {

// Contexts of one channel. A coefficient's token: fine band class (16) x neighbour levels of the previous band's
// entry and of entry i - 3 (4 x 4), from the same inputs as today's significance / >1 / >2 contexts; the last coded
// coefficient of a trajectory (band + 1 == eob, known to be non-zero): band class x level of entry i - 3;
// end-of-block counts: magnitude class of eob[i - 3] (8), as today.
constexpr uint32_t kEndOfBlockContexts = 8;
constexpr uint32_t kNeighbourLevels = 4;  // min(|q|, 3) of each neighbour
constexpr uint32_t kBandClasses = 16;
constexpr uint32_t kCoefficientContexts = kBandClasses * kNeighbourLevels * kNeighbourLevels;
constexpr uint32_t kLastContexts = kBandClasses * kNeighbourLevels;
constexpr uint32_t kEndOfBlockContext0 = 0;
constexpr uint32_t kCoefficientContext0 = kEndOfBlockContext0 + kEndOfBlockContexts;
constexpr uint32_t kLastContext0 = kCoefficientContext0 + kCoefficientContexts;
constexpr uint32_t kContextsPerChannel = kLastContext0 + kLastContexts;
// Side information contexts (once per stream, after the channels'): "label = previous vertex's label" (tokens 0 /
// 1), and the affine residuals by coefficient class (tdct_syntax.h affine_class, as today) x capped magnitude class
// of the same coefficient's residual in the previous frame (new: today's models have the class only).
constexpr uint32_t kLabelContext = 0;
constexpr uint32_t kAffineContext0 = 1;
constexpr uint32_t kAffineLevels = 6;  // magnitude class (capped) of the same coefficient's previous residual
constexpr uint32_t kSideContexts = kAffineContext0 + 3 * kAffineLevels;
inline uint32_t stream_contexts(uint32_t channel_count) { return channel_count * kContextsPerChannel + kSideContexts; }

// Token alphabets: literals 0..15, then Exp-Golomb classes (rans_coder.h token_of).
constexpr uint32_t kCoefficientLiterals = 16;
constexpr uint32_t kEndOfBlockLiterals = 16;
constexpr uint32_t kAffineLiterals = 16;
constexpr int kMaxEscapeBits = 30;

// The decoder's IO policy. It holds the coder and the bit reader by value: each syntax function works on a local
// copy (and hands it back), so that the compiler keeps the lane states and the bit buffer in registers.
struct RansDecodeIO {
  static constexpr bool kDecoding = true;
  const DecodeTable* tables;  // the contexts of the block being coded (a channel's, or the side ones)
  Decoder rans;
  BitReader raw_bits;
  bool failed = false;
  template <int kLane>
  uint32_t symbol(uint32_t context, uint32_t) {
    return rans.decode(tables[context], kLane);
  }
  uint32_t raw(uint32_t, int count) { return raw_bits.bits(count); }
  uint32_t raw_bit(uint32_t) { return raw_bits.bit(); }
  uint32_t raw_bit_if(uint32_t enable, uint32_t) { return raw_bits.bit_if(enable); }
};

// A non-negative integer as a token (and its escape suffix bits, raw).
template <int kLane, class IO>
inline uint32_t code_token_value(IO& io, uint32_t context, uint32_t value, uint32_t literals) {
  int extra_bits = 0;
  uint32_t extra = 0;
  uint32_t token = IO::kDecoding ? 0u : token_of(value, literals, &extra_bits, &extra);
  token = io.template symbol<kLane>(context, token);
  if (token < literals) return token;
  extra_bits = int(token - literals);
  if (extra_bits > kMaxEscapeBits) {
    io.failed = true;
    return 0;
  }
  extra = io.raw(extra, extra_bits);
  return ((1u << extra_bits) | extra) + literals - 1u;
}

template <int kLane>
using Lane = std::integral_constant<int, kLane>;

// Bands 0..11 each their own class (the statistics move fastest there), then 12..15 for bands 12-15, 16-31,
// 32-63, 64+ (tdct_syntax.h band_class merges from band 2 on; today's adaptive models follow the drift instead).
inline uint32_t fine_band_class(uint32_t band) {
  if (band < 12) return band;
  const uint32_t c = uint32_t(band_class(band));  // 4 for 8-15, ... 7 for 64+
  return 12 + (c - 4 < 3 ? c - 4 : 3);
}

// min(|q|, 3) of an integer-valued row entry (int32, or the decoder's float: read off the bits, as
// small_magnitude_of; 3.0f is 0x40400000).
inline uint32_t neighbour_level_of(int32_t q) {
  const uint32_t m = uint32_t(q < 0 ? -int64_t(q) : q);
  return m < 3 ? m : 3u;
}
inline uint32_t neighbour_level_of(float q) {
  uint32_t bits;
  std::memcpy(&bits, &q, sizeof(bits));
  bits &= 0x7FFFFFFFu;
  return uint32_t(bits != 0) + uint32_t(bits >= 0x40000000u) + uint32_t(bits >= 0x40400000u);
}

// A signed value: token of its magnitude, then a raw sign bit when non-zero. False on a magnitude beyond
// kMaxQuantized.
template <int kLane, class IO>
inline bool code_signed_token(IO& io, uint32_t context, int32_t& value, uint32_t literals) {
  const uint32_t magnitude_in = IO::kDecoding ? 0u : uint32_t(value < 0 ? -int64_t(value) : value);
  const uint32_t magnitude = code_token_value<kLane>(io, context, magnitude_in, literals);
  // The sign bit is there only for a non-zero value; read without a branch on that (zero or not is the least
  // predictable outcome of the syntax).
  const uint32_t negative = io.raw_bit_if(magnitude != 0, value < 0);
  if (IO::kDecoding) {
    if (magnitude > uint32_t(format::kMaxQuantized)) {
      value = 0;
      return false;
    }
    value = negative ? -int32_t(magnitude) : int32_t(magnitude);
  }
  return true;
}

// ---- Side information (layer 0), as code_labels and code_affine_maps ---------------------------------------

// A vertex's label: token 1 = the previous vertex's label, else token 0 and the label in raw bits (the bits of
// today's label tree).
template <class IO>
inline void code_labels_tokens(IO& io_in, uint32_t cluster_count, uint32_t vertex_count, uint16_t* labels) {
  IO io = io_in;
  const int label_bits = bits_for_clusters(cluster_count);
  for (uint32_t v = 0; v < vertex_count && !io.failed; ++v) {
    if (v > 0 && io.template symbol<0>(kLabelContext, labels[v] == labels[v - 1] ? 1u : 0u)) {
      labels[v] = labels[v - 1];
      continue;
    }
    const uint32_t label = io.raw(IO::kDecoding ? 0u : labels[v], label_bits);
    if (IO::kDecoding) {
      if (label >= cluster_count) io.failed = true;
      labels[v] = uint16_t(label < cluster_count ? label : 0);
    }
  }
  io_in = io;
}

// The affine residuals of every cluster and frame (same predictors and order as code_affine_maps); coefficient j
// of a map on lane j % 3.
template <class IO>
inline void code_affine_tokens(IO& io_in, uint32_t predictor, uint32_t cluster_count, uint32_t coded_frames,
                               const int32_t identity[12], int32_t* q) {
  IO io = io_in;
  for (uint32_t k = 0; k < cluster_count && !io.failed; ++k) {
    int32_t* track = q + size_t(k) * coded_frames * 12;
    uint32_t level[12] = {};  // per coefficient: capped magnitude class of its residual in the previous frame
    for (uint32_t f = 0; f < coded_frames && !io.failed; ++f) {
      auto one = [&](int j, auto lane) {
        const int64_t prev1 = f >= 1 ? track[(f - 1) * 12 + j] : identity[j];
        const int64_t prev2 = f >= 2 ? track[(f - 2) * 12 + j] : identity[j];
        const int64_t prediction = predictor == format::kAffineFromIdentity ? identity[j]
                                   : predictor == format::kAffineDelta      ? prev1
                                                                            : 2 * prev1 - prev2;
        int32_t residual = IO::kDecoding ? 0 : int32_t(track[f * 12 + j] - prediction);
        const uint32_t context = kAffineContext0 + uint32_t(affine_class(j)) * kAffineLevels + level[j];
        if (!code_signed_token<decltype(lane)::value>(io, context, residual, kAffineLiterals)) io.failed = true;
        const uint32_t c = uint32_t(magnitude_class(uint32_t(residual < 0 ? -int64_t(residual) : residual)));
        level[j] = c < kAffineLevels - 1 ? c : kAffineLevels - 1;
        if (IO::kDecoding) {
          const int64_t value = prediction + residual;
          if (value > format::kMaxQuantized || value < -format::kMaxQuantized) io.failed = true;
          track[f * 12 + j] = io.failed ? 0 : int32_t(value);
        }
      };
      for (int j = 0; j < 12; j += 3) {
        one(j, Lane<0>());
        one(j + 1, Lane<1>());
        one(j + 2, Lane<2>());
      }
    }
  }
  io_in = io;
}

// ---- End of block and coefficients ---------------------------------------------------------------------------

// eob: 3V counts of coded bands of one (channel, block); each in [0, block_frames]. As code_end_of_block; axis a
// on lane a.
template <class IO>
inline void code_end_of_block_tokens(IO& io_in, uint32_t vertex_count, uint32_t block_frames, uint16_t* eob) {
  IO io = io_in;
  auto one = [&](uint32_t i, auto lane) {
    const uint32_t context = kEndOfBlockContext0 + (i >= 3 ? uint32_t(magnitude_class(eob[i - 3])) : 0u);
    const uint32_t n = code_token_value<decltype(lane)::value>(io, context, eob[i], kEndOfBlockLiterals);
    if (IO::kDecoding) {
      if (n > block_frames) io.failed = true;
      eob[i] = uint16_t(n > block_frames ? 0 : n);
    }
  };
  for (uint32_t i = 0; i < vertex_count * 3; i += 3) {
    one(i, Lane<0>());
    one(i + 1, Lane<1>());
    one(i + 2, Lane<2>());
  }
  io_in = io;
}

// The vertices of one (channel, block) that still code something at `band` (an axis with eob > band), in
// increasing order. Bands are coded in increasing order, so each band's list is the previous one's, filtered:
// start from every vertex (first_active_vertices) and call keep_active before each band. Encoder and decoder
// derive it from the end-of-block counts alone; it only lets the decoder jump over ended trajectories.
inline uint32_t first_active_vertices(uint32_t vertex_count, uint32_t* active) {
  for (uint32_t v = 0; v < vertex_count; ++v) active[v] = v;
  return vertex_count;
}
inline uint32_t keep_active(const uint16_t* eob, uint32_t band, uint32_t* active, uint32_t count) {
  uint32_t kept = 0;
  for (uint32_t k = 0; k < count; ++k) {  // without a branch on the outcome (which is a coin toss near the end)
    const uint32_t v = active[k];
    const uint16_t* e = eob + size_t(v) * 3;
    active[kept] = v;
    kept += uint32_t(e[0] > band) | uint32_t(e[1] > band) | uint32_t(e[2] > band);
  }
  return kept;
}

inline uint32_t neighbour_level_of(int64_t q) {
  const uint64_t m = uint64_t(q < 0 ? -q : q);
  return m < 3 ? uint32_t(m) : 3u;
}

// Band `band` of one (channel, block), as code_band: the same values (q, or q(v) - q(v-1) with `predict`), the
// same entries skipped (past the end of block), the same context inputs; `active` (count entries) is the band's
// keep_active list. A coded entry is one token of its magnitude (for the last entry of a trajectory, known
// non-zero, from the band's last context), then a raw sign bit when non-zero. Axis a is on lane a: the contexts
// of entry i depend on entry i - 3 only, the same lane. The decoder writes every entry of the row.
//
// q(i - 3), the context input and (with `predict`) the prediction, is carried per axis as an integer rather than
// read back from the row: it is on the decoder's critical path (symbol -> value -> context -> next symbol's
// table), and a float store, reload and compare would lengthen it. Entries of skipped vertices are 0 without
// prediction, and repeat q(i - 3) with it, so the carried value stays exact across the active list's gaps. (The
// decoder stores float(q) of the integer; today's decoder adds floats, equal while |q| < 2^24.)
template <class IO, class Value>
inline void code_band_tokens(IO& io_in, uint32_t band, uint32_t vertex_count, const uint16_t* eob,
                             const uint32_t* active, uint32_t active_count, const Value* previous_row, Value* row,
                             const int32_t* residual, bool predict) {
  IO io = io_in;
  const uint32_t bc = fine_band_class(band);
  int64_t before[3] = {0, 0, 0};  // q(i - 3) of each axis
  auto one = [&](uint32_t i, auto lane) {
    constexpr int a = decltype(lane)::value;
    const int64_t prediction = predict ? before[a] : 0;
    if (eob[i] <= band) {
      if (IO::kDecoding) row[i] = Value(prediction);
      before[a] = prediction;
      return;
    }
    const bool last = band + 1 == eob[i];
    const uint32_t level = neighbour_level_of(before[a]);
    const uint32_t neighbours = (previous_row ? neighbour_level_of(previous_row[i]) * kNeighbourLevels : 0) + level;
    const uint32_t context = last ? kLastContext0 + bc * kNeighbourLevels + level
                                  : kCoefficientContext0 + bc * kNeighbourLevels * kNeighbourLevels + neighbours;
    int32_t q = IO::kDecoding ? 0 : (residual ? residual[i] : int32_t(row[i]));
    const bool in_range = code_signed_token<a>(io, context, q, kCoefficientLiterals);
    const bool out_of_range = !in_range;
    io.failed |= out_of_range | (last & (q == 0));  // (the last coded entry is non-zero by definition of eob)
    before[a] = prediction + q;
    if (IO::kDecoding) row[i] = Value(before[a]);
  };
  uint32_t written = 0;
  for (uint32_t k = 0; k < active_count; ++k) {
    const uint32_t i = active[k] * 3;
    if (i != written) {  // vertices skipped since the last active one
      if (IO::kDecoding) fill_predictions(row, written, i, predict);
      if (!predict) before[0] = before[1] = before[2] = 0;
    }
    one(i, Lane<0>());
    one(i + 1, Lane<1>());
    one(i + 2, Lane<2>());
    written = i + 3;
  }
  if (IO::kDecoding) fill_predictions(row, written, vertex_count * 3, predict);
  io_in = io;
}

}  // namespace rans
}  // namespace tdct
