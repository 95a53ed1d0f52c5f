// The coefficient and end-of-block syntax as multi-symbol tokens for the static-table rANS coder (rans_coder.h):
// the prototype of entropy_coder = 1 (design: rans_coder.md). Written once over an IO policy like tdct_syntax.h:
// the encoder's policy (src/encoder/rans_encoder.h) records tokens and writes raw bits, the decoder's
// (RansDecodeIO below) reads them. The values, their order and the context inputs are exactly today's
// (tdct_syntax.h: code_end_of_block, code_band); only the binarisation and the coder differ.
#pragma once
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "rans_coder.h"
#include "tdct_format.h"
#include "tdct_syntax.h"

namespace tdct {
namespace rans {

// Contexts of one channel. A coefficient's token is coded with (band class, neighbour context) as today's
// significance / >1 / >2 decisions are; the last coded coefficient of a trajectory (band + 1 == eob, known to be
// non-zero) has a context per band class; end-of-block counts one per magnitude class of eob[i - 3].
constexpr uint32_t kEndOfBlockContexts = 8;
constexpr uint32_t kCoefficientContexts = 8 * 9;
constexpr uint32_t kLastContexts = 8;
constexpr uint32_t kEndOfBlockContext0 = 0;
constexpr uint32_t kCoefficientContext0 = kEndOfBlockContext0 + kEndOfBlockContexts;
constexpr uint32_t kLastContext0 = kCoefficientContext0 + kCoefficientContexts;
constexpr uint32_t kContextsPerChannel = kLastContext0 + kLastContexts;  // 88

// Token alphabets: literals 0..15, then Exp-Golomb classes (rans_coder.h token_of).
constexpr uint32_t kCoefficientLiterals = 16;
constexpr uint32_t kEndOfBlockLiterals = 16;
constexpr int kMaxEscapeBits = 30;

struct RansDecodeIO {
  static constexpr bool kDecoding = true;
  const DecodeTable* const* tables;  // the kContextsPerChannel tables of the channel being coded
  Decoder& rans;
  BitReader& raw_bits;
  bool failed = false;
  template <int kLane>
  uint32_t symbol(uint32_t context, uint32_t) {
    return rans.decode(*tables[context], kLane);
  }
  uint32_t raw(uint32_t, int count) { return raw_bits.bits(count); }
  uint32_t raw_bit(uint32_t) { return raw_bits.bit(); }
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

// Calls body(std::integral_constant<int, lane>) for lane = i % 3 of every i in [begin, end): one lane per axis,
// and a constant lane at each call site so that the coder's states stay in registers.
template <class Body>
inline void for_each_axis(uint32_t begin, uint32_t end, Body&& body) {
  uint32_t i = begin;
  for (; i < end && i % 3 != 0; ++i) {
    if (i % 3 == 1)
      body(i, std::integral_constant<int, 1>());
    else
      body(i, std::integral_constant<int, 2>());
  }
  for (; i + 3 <= end; i += 3) {
    body(i, std::integral_constant<int, 0>());
    body(i + 1, std::integral_constant<int, 1>());
    body(i + 2, std::integral_constant<int, 2>());
  }
  if (i < end) body(i, std::integral_constant<int, 0>());
  if (i + 1 < end) body(i + 1, std::integral_constant<int, 1>());
}

// eob: 3V counts of coded bands of one (channel, block); each in [0, block_frames]. As code_end_of_block.
template <class IO>
inline void code_end_of_block_tokens(IO& io, uint32_t vertex_count, uint32_t block_frames, uint16_t* eob) {
  for_each_axis(0, vertex_count * 3, [&](uint32_t i, auto lane) {
    const uint32_t context = kEndOfBlockContext0 + (i >= 3 ? uint32_t(magnitude_class(eob[i - 3])) : 0u);
    const uint32_t n = code_token_value<decltype(lane)::value>(io, context, eob[i], kEndOfBlockLiterals);
    if (IO::kDecoding) {
      if (n > block_frames) io.failed = true;
      eob[i] = uint16_t(n > block_frames ? 0 : n);
    }
  });
}

// Band `band` of one (channel, block), as code_band: the same values (q, or q(v) - q(v-1) with `predict`), the
// same entries skipped (past the end of block), the same context inputs. A coded entry is one token of its
// magnitude (for the last entry of a trajectory, known non-zero, from the band's last context), then a raw sign
// bit when non-zero.
template <class IO, class Value>
inline void code_band_tokens(IO& io, uint32_t band, uint32_t vertex_count, const uint16_t* eob,
                             const Value* previous_row, Value* row, const int32_t* residual, bool predict) {
  const uint32_t bc = uint32_t(band_class(band));
  for_each_axis(0, vertex_count * 3, [&](uint32_t i, auto lane) {
    const Value prediction = predict && i >= 3 ? row[i - 3] : Value(0);
    if (eob[i] <= band) {
      if (IO::kDecoding) row[i] = prediction;
      return;
    }
    const bool last = band + 1 == eob[i];
    const uint32_t neighbours = (previous_row ? small_magnitude_of(previous_row[i]) * 3 : 0) +
                                (i >= 3 ? small_magnitude_of(row[i - 3]) : 0);
    const uint32_t context = last ? kLastContext0 + bc : kCoefficientContext0 + bc * 9 + neighbours;
    const int32_t q = IO::kDecoding ? 0 : (residual ? residual[i] : int32_t(row[i]));
    const uint32_t magnitude = uint32_t(q < 0 ? -int64_t(q) : q);
    const uint32_t value =
        code_token_value<decltype(lane)::value>(io, context, magnitude, kCoefficientLiterals);
    if (value == 0) {
      if (IO::kDecoding) {
        if (last) io.failed = true;  // the last coded entry is non-zero by definition of eob
        row[i] = prediction;
      }
      return;
    }
    const uint32_t negative = io.raw_bit(q < 0);
    if (IO::kDecoding) {
      if (value > uint32_t(format::kMaxQuantized)) {
        io.failed = true;
        row[i] = prediction;
        return;
      }
      const Value magnitude_value = Value(int32_t(value));
      row[i] = (negative ? -magnitude_value : magnitude_value) + prediction;
    }
  });
}

}  // namespace rans
}  // namespace tdct
