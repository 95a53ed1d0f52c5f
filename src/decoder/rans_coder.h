// Static-table multi-symbol rANS (decoder side): a candidate entropy layer for TDCT streams (entropy_coder = 1
// in a later 2.x; see src/decoder/rans_coder.md). Header-only, no allocation, no exceptions: the caller owns the
// tables. Every read is bounds-checked: past the end of its buffer a reader returns zeros and remembers it, and a
// stream decodes as valid only if every lane ends in the encoder's initial state with every word consumed, so
// truncation and corruption are caught without the decoder ever reading out of bounds.
//
// Layout of one coded unit (the encoder is src/encoder/rans_encoder.h):
//   raw bits   LSB-first bit stream (frequency tables, then signs and escape suffixes in decoding order)
//   words      16-bit little-endian words: the word counts of lanes 0 and 1 (u32 each, low half first), then
//              each lane's own stream: its 32-bit initial state (low half first), then its renormalisation words
//              in decoding order. One stream per lane, so that a lane's renormalisation never waits for another
//              lane's (with one shared stream every word's position depends on all lanes' earlier states, which
//              chains the lanes together when renormalisation is branch-free).
// Symbols are assigned to lanes by the caller (the coefficient syntax uses the axis, i % 3): the lanes are
// independent dependency chains, which is what lets one core decode several symbols at once.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace tdct {
namespace rans {

constexpr int kProbBits = 10;
constexpr uint32_t kProbScale = 1u << kProbBits;
constexpr uint32_t kStateLow = 1u << 16;  // states live in [2^16, 2^32); one 16-bit word renormalises
constexpr int kLanes = 3;
constexpr uint32_t kMaxAlphabet = 64;
constexpr int kAlphabetBits = 6;   // a table's alphabet size - 1 is sent in 6 bits
constexpr int kPrecisionBits = 4;  // and its precision - 1 (frequencies sent in 1..kProbBits bits) in 4

// LSB-first raw bits. Reads past the end give zero bits; overrun() then says so.
class BitReader {
 public:
  BitReader(const uint8_t* data, size_t size) : data_(data), end_(data + size) {}

  // count in [0, 32].
  uint32_t bits(int count) {
    if (available_ < count) refill();
    const uint32_t value = uint32_t(buffer_ & ((uint64_t(1) << count) - 1u));
    buffer_ >>= count;
    available_ -= count;
    return value;
  }
  uint32_t bit() { return bits(1); }
  // One bit if `enable` (0 or 1), else none (returns 0), without a branch on `enable`: signs of values that may
  // be zero.
  uint32_t bit_if(uint32_t enable) {
    if (available_ < 1) refill();
    const uint32_t value = uint32_t(buffer_) & enable;
    buffer_ >>= enable;
    available_ -= int(enable);
    return value;
  }
  // Order-0 Exp-Golomb (value + 1 = 1 x..x with as many x as leading zeros), at most 31 leading zeros.
  bool exp_golomb(uint32_t& value) {
    int zeros = 0;
    while (bit() == 0) {
      if (++zeros > 31 || overrun()) return false;
    }
    const uint64_t v1 = (uint64_t(1) << zeros) | bits(zeros);
    value = uint32_t(v1 - 1u);
    return true;
  }
  // Some of the zero bits past the end were consumed. Past the first padding byte every byte is padding, so the
  // buffer's top min(available, padding) bits are padding and padding_ > available_ exactly when some was used
  // (checked by the caller when it is done, not on every read).
  bool overrun() const { return padding_ > available_; }

 private:
  // Fills the buffer to more than 56 bits, with zero bytes past the end (counted in padding_).
  void refill() {
    while (available_ <= 56) {
      uint64_t byte = 0;
      if (data_ < end_)
        byte = *data_++;
      else
        padding_ += 8;
      buffer_ |= byte << available_;
      available_ += 8;
    }
  }

  const uint8_t* data_;
  const uint8_t* end_;
  uint64_t buffer_ = 0;
  int available_ = 0;
  int padding_ = 0;
};

// Slot table of one context: symbol[slot] for slot in [0, 2^kProbBits) is the symbol whose cumulative range holds
// the slot; info[s] packs that symbol's frequency f (bits 0-12) and cumulative frequency c (bits 13-25). 1.3 KB a
// context, so that the hot contexts of a stream stay in L1/L2 (a first version with 4-byte entries at 12 bits,
// 16 KB a context, missed L2 on Cow's 50 contexts and decoded slower than the binary coder).
struct DecodeTable {
  uint8_t symbol[kProbScale];
  uint32_t info[kMaxAlphabet];
  uint32_t alphabet;  // symbols [0, alphabet); 0: the context is absent from the stream (must not be decoded)
};

inline uint32_t pack_info(uint32_t frequency, uint32_t cumulative) { return frequency | (cumulative << 13); }

// Builds the slot table from normalised frequencies. Returns false unless they sum to exactly 2^kProbBits with the
// last symbol present (alphabet is the smallest that holds every present symbol).
inline bool build_table(const uint32_t* frequency, uint32_t alphabet, DecodeTable& table) {
  table.alphabet = 0;
  if (alphabet == 0 || alphabet > kMaxAlphabet || frequency[alphabet - 1] == 0) return false;
  uint32_t total = 0;
  for (uint32_t s = 0; s < alphabet; ++s) {
    if (frequency[s] > kProbScale - total) return false;
    total += frequency[s];
  }
  if (total != kProbScale) return false;
  uint32_t slot = 0;
  for (uint32_t s = 0; s < kMaxAlphabet; ++s) {
    const uint32_t f = s < alphabet ? frequency[s] : 0;
    table.info[s] = pack_info(f, slot);
    if (f) std::memset(table.symbol + slot, int(s), f);
    slot += f;
  }
  table.alphabet = alphabet;
  return true;
}

// Serialised table (raw bits): 6 bits alphabet - 1, 4 bits precision p - 1 (p in [1, 12]), then the frequencies
// at precision p (summing to 2^p) of symbols 0 .. alphabet - 2, each in Exp-Golomb of order
// frequency_code_order(the previous symbol's frequency; 2^(p-1) before symbol 0); the last symbol's is what
// remains of 2^p and must be positive. The slot table uses them times 2^(12 - p): a context with few symbols
// sends a coarse table (the encoder picks p for the fewest bits, table included). Absent contexts are not
// serialised (a presence bit precedes each table, read_context_tables).
// Order of the Exp-Golomb code of a frequency: one below the bit length of the previous symbol's, so that a run
// of similar frequencies costs about their bit length each rather than twice it.
inline int frequency_code_order(uint32_t previous) {
  int length = 0;
  while ((previous >> length) != 0) ++length;
  return length >= 2 ? length - 2 : 0;
}

inline bool read_table(BitReader& in, DecodeTable& table) {
  table.alphabet = 0;
  const uint32_t alphabet = in.bits(kAlphabetBits) + 1u;
  const int precision = int(in.bits(kPrecisionBits)) + 1;
  if (precision > kProbBits) return false;
  const uint32_t scale = 1u << precision;
  uint32_t frequency[kMaxAlphabet];
  uint32_t total = 0;
  uint32_t previous = scale / 2;
  for (uint32_t s = 0; s + 1 < alphabet; ++s) {
    uint32_t high = 0;
    const int order = frequency_code_order(previous);
    if (!in.exp_golomb(high) || high >= scale) return false;
    const uint32_t f = (high << order) | in.bits(order);
    if (f >= scale - total) return false;
    frequency[s] = f << (kProbBits - precision);
    total += f;
    previous = f;
  }
  frequency[alphabet - 1] = (scale - total) << (kProbBits - precision);
  if (in.overrun()) return false;
  return build_table(frequency, alphabet, table);
}

// kLanes interleaved rANS states, each with its own word stream.
class Decoder {
 public:
  // `words` holds `word_count` 16-bit words (2 * word_count bytes): the lane sizes, then the lane streams.
  Decoder(const uint8_t* words, size_t word_count) {
    const uint8_t* end = words + 2 * word_count;
    size_t lane_words[kLanes] = {0, 0, 0};
    bool valid = word_count >= 4;
    if (valid) {
      const uint32_t n0 = read_u32(words), n1 = read_u32(words + 4);
      const size_t left = word_count - 4;
      valid = n0 <= left && n1 <= left - n0;
      if (valid) {
        lane_words[0] = n0;
        lane_words[1] = n1;
        lane_words[2] = left - n0 - n1;
      }
    }
    const uint8_t* at = valid ? words + 8 : end;
    for (int lane = 0; lane < kLanes; ++lane) {
      data_[lane] = at;
      at += 2 * lane_words[lane];
      end_[lane] = at;
      const uint32_t low = next_word(lane);
      state_[lane] = low | (next_word(lane) << 16);
    }
    invalid_ = !valid;
  }

  // Decodes one symbol of `table` on `lane` (a constant at the call site keeps the state in a register).
  // A table with no symbols (an absent context: all zero) decodes as symbol 0 and marks the stream invalid.
  uint32_t decode(const DecodeTable& table, int lane) {
    uint32_t x = state_[lane];
    const uint32_t slot = x & (kProbScale - 1u);
    const uint32_t symbol = table.symbol[slot];
    const uint32_t info = table.info[symbol];
    const uint32_t frequency = info & 0x1FFFu;
    x = frequency * (x >> kProbBits) + slot - (info >> 13);
    // Per-lane error flags (a flag shared by the lanes would chain them together through memory).
    bad_[lane] |= uint32_t(frequency == 0);
    // Renormalise without a branch (the outcome is a coin toss): the word is read from the lane's stream, or from
    // a zero word once that is used up (which makes the stream invalid), and consumed only when needed.
    const uint8_t* data = data_[lane];
    const uint32_t need = x < kStateLow;
    const bool inside = end_[lane] - data >= 2;
    const uint8_t* w = inside ? data : kZeroWord;
    const uint32_t word = uint32_t(w[0]) | (uint32_t(w[1]) << 8);
    const uint32_t mask = 0u - need;  // masks, not ?: (which GCC compiles to an unpredictable branch here)
    x = (x & ~mask) | (((x << 16) | word) & mask);
    data_[lane] = data + 2 * size_t(need & uint32_t(inside));
    bad_[lane] |= need & uint32_t(!inside);
    state_[lane] = x;
    return symbol;
  }

  // Every lane back in the encoder's initial state and every word used: the stream was decoded as encoded.
  bool finished_cleanly() const {
    if (invalid_) return false;
    for (int lane = 0; lane < kLanes; ++lane)
      if (bad_[lane] || state_[lane] != kStateLow || data_[lane] != end_[lane]) return false;
    return true;
  }

 private:
  static uint32_t read_u32(const uint8_t* p) {
    return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24);
  }
  uint32_t next_word(int lane) {
    if (end_[lane] - data_[lane] >= 2) {
      const uint32_t w = uint32_t(data_[lane][0]) | (uint32_t(data_[lane][1]) << 8);
      data_[lane] += 2;
      return w;
    }
    invalid_ = true;
    return 0;
  }

  static constexpr uint8_t kZeroWord[2] = {0, 0};
  const uint8_t* data_[kLanes];
  const uint8_t* end_[kLanes];
  uint32_t state_[kLanes];
  uint32_t bad_[kLanes] = {0, 0, 0};  // an absent context decoded, or a word read past the lane's end
  bool invalid_ = false;              // the lane sizes or an initial state did not fit the unit
};

// Tokens of a non-negative integer: values below `literals` are their own token; a larger value v is token
// literals + n with n raw bits, where w = v - literals + 1 = 2^n + bits (an Exp-Golomb class). For values up to
// 2^30 the alphabet is literals + 31 tokens.
inline uint32_t token_of(uint32_t value, uint32_t literals, int* extra_bits, uint32_t* extra) {
  if (value < literals) {
    *extra_bits = 0;
    *extra = 0;
    return value;
  }
  const uint32_t w = value - literals + 1u;
  int n = 0;
  while ((w >> (n + 1)) != 0) ++n;
  *extra_bits = n;
  *extra = w - (1u << n);
  return literals + uint32_t(n);
}


// The tables of `count` contexts (rans_encoder.h ContextTables::write) into tables[0 .. count): one per context,
// so that a context's table is found by address arithmetic (no pointer to load on the decoding path). Each context
// is a presence bit, then for a present one a bit "the same table as the previous present context" or its table.
// An absent context's table is zeroed: decoding from it marks the stream invalid.
inline bool read_context_tables(BitReader& in, uint32_t count, DecodeTable* tables) {
  const DecodeTable* previous = nullptr;
  for (uint32_t c = 0; c < count; ++c) {
    if (in.bit()) {
      if (in.bit()) {
        if (!previous) return false;
        std::memcpy(&tables[c], previous, sizeof(DecodeTable));
      } else if (!read_table(in, tables[c])) {
        return false;
      }
      previous = &tables[c];
    } else {
      std::memset(tables[c].symbol, 0, sizeof(tables[c].symbol));
      std::memset(tables[c].info, 0, sizeof(tables[c].info));
      tables[c].alphabet = 0;
    }
  }
  return !in.overrun();
}

// One coded unit of the prototype (a layer's tokens): u32 little-endian raw byte count, the raw bytes, then the
// 16-bit words (an even number of bytes).
struct UnitView {
  const uint8_t* raw;
  size_t raw_size;
  const uint8_t* words;
  size_t word_count;
};

inline bool parse_unit(const uint8_t* data, size_t size, UnitView& unit) {
  if (size < 4) return false;
  const uint32_t raw_size = uint32_t(data[0]) | (uint32_t(data[1]) << 8) | (uint32_t(data[2]) << 16) |
                            (uint32_t(data[3]) << 24);
  if (raw_size > size - 4 || (size - 4 - raw_size) % 2 != 0) return false;
  unit.raw = data + 4;
  unit.raw_size = raw_size;
  unit.words = data + 4 + raw_size;
  unit.word_count = (size - 4 - raw_size) / 2;
  return unit.word_count >= 4 + size_t(kLanes) * 2;
}

}  // namespace rans
}  // namespace tdct
