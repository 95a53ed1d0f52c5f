// Encoder side of the static-table rANS coder (src/decoder/rans_coder.h): counts to normalised frequencies,
// table serialisation, the token-recording IO policy for rans_syntax.h, and the reverse-order interleaved encode.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "rans_coder.h"

namespace tdct {
namespace rans {

// LSB-first raw bits, the writer of BitReader.
class BitWriter {
 public:
  // count in [0, 32]; bits of value above count must be zero.
  void bits(uint32_t value, int count);
  void exp_golomb(uint32_t value);
  // Appends another writer's bits.
  void append(const BitWriter& other);
  // The bytes so far, the last one zero-padded.
  std::vector<uint8_t> bytes() const;
  size_t bit_count() const { return bytes_.size() * 8 - size_t((8 - used_) % 8); }

 private:
  std::vector<uint8_t> bytes_;
  int used_ = 8;  // bits used in bytes_.back(); 8: start a new byte
};

// Frequencies summing to 2^precision from symbol counts: every counted symbol gets at least 1, the rest in
// proportion, rounding settled by the adjustments that cost the fewest bits (ties: the lowest symbol). Integer
// arithmetic only: every platform gives the same tables. Returns the alphabet (last counted symbol + 1), 0 when
// nothing was counted (frequency then all zero) or when more symbols were counted than 2^precision.
uint32_t normalise_frequencies(const uint64_t* counts, uint32_t alphabet, uint32_t* frequency,
                               int precision = kProbBits);

// log2(x) in units of 2^-16 for x in [1, 2^20], exact to the last unit's rounding down, by integer squaring.
uint64_t log2_fixed(uint32_t x);

// The serialised table (rans_coder.h read_table) of `frequency` at kProbBits (multiples of
// 2^(kProbBits - precision)), and its size in bits.
void write_table(BitWriter& out, const uint32_t* frequency, uint32_t alphabet, int precision);
uint64_t table_bits(const uint32_t* frequency, uint32_t alphabet, int precision);

// Per-context symbol counts and, once normalised, the tables the encoder uses.
struct ContextTables {
  explicit ContextTables(uint32_t contexts) : counts(size_t(contexts) * kMaxAlphabet, 0), frequency(counts.size(), 0),
                                              cumulative(counts.size(), 0), alphabet(contexts, 0),
                                              precision(contexts, kProbBits), shared(contexts, 0) {}
  uint32_t contexts() const { return uint32_t(alphabet.size()); }
  void count(uint32_t context, uint32_t symbol) { ++counts[size_t(context) * kMaxAlphabet + symbol]; }
  // Normalises every context's counts, at the precision that minimises table bits + coded bits, neighbouring
  // contexts sharing one table where that costs fewer bits.
  void normalise();
  // Presence bit and table of every context (rans_coder.h read_context_tables).
  void write(BitWriter& out) const;

  std::vector<uint64_t> counts;
  std::vector<uint32_t> frequency, cumulative;
  std::vector<uint32_t> alphabet;  // 0: absent
  std::vector<int> precision;      // of each present context's table: the one with the fewest bits in all
  std::vector<uint8_t> shared;     // 1: the same table as the previous present context (sent as one bit)
};

struct Token {
  uint32_t context;
  uint8_t symbol;
  uint8_t lane;
};

// The encoder's IO policy for rans_syntax.h: tokens are recorded in decoding order (and counted), raw bits written
// at once. `context_offset` selects the channel's block of contexts.
struct RansEncodeIO {
  static constexpr bool kDecoding = false;
  std::vector<Token>* tokens;
  BitWriter* raw_bits;
  ContextTables* tables;
  uint32_t context_offset = 0;
  bool failed = false;
  template <int kLane>
  uint32_t symbol(uint32_t context, uint32_t value) {
    tokens->push_back({context_offset + context, uint8_t(value), uint8_t(kLane)});
    tables->count(context_offset + context, value);
    return value;
  }
  uint32_t raw(uint32_t value, int count) {
    raw_bits->bits(value, count);
    return value;
  }
  uint32_t raw_bit(uint32_t value) {
    raw_bits->bits(value, 1);
    return value;
  }
  uint32_t raw_bit_if(uint32_t enable, uint32_t value) {
    if (enable) raw_bits->bits(value, 1);
    return enable ? value : 0u;
  }
};

// The word stream (rans_coder.h Decoder) of `tokens` (decoding order) with the normalised `tables`. Every token's
// symbol must have a non-zero frequency in its context.
std::vector<uint8_t> encode_tokens(const std::vector<Token>& tokens, const ContextTables& tables);

// u32 raw byte count, raw bytes, words (rans_coder.h parse_unit).
std::vector<uint8_t> make_unit(const std::vector<uint8_t>& raw, const std::vector<uint8_t>& words);

}  // namespace rans
}  // namespace tdct
