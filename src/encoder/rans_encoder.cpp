#include "rans_encoder.h"

#include <algorithm>
#include <stdexcept>

namespace tdct {
namespace rans {

void BitWriter::bits(uint32_t value, int count) {
  for (int i = 0; i < count; ++i) {
    if (used_ == 8) {
      bytes_.push_back(0);
      used_ = 0;
    }
    bytes_.back() = uint8_t(bytes_.back() | (((value >> i) & 1u) << used_));
    ++used_;
  }
}

void BitWriter::exp_golomb(uint32_t value) {
  const uint64_t v1 = uint64_t(value) + 1u;
  int zeros = 0;
  while ((v1 >> (zeros + 1)) != 0) ++zeros;
  bits(0, zeros);
  bits(1, 1);
  bits(uint32_t(v1 - (uint64_t(1) << zeros)), zeros);
}

void BitWriter::append(const BitWriter& other) {
  const size_t n = other.bit_count();
  for (size_t i = 0; i < n; ++i) bits((other.bytes_[i / 8] >> (i % 8)) & 1u, 1);
}

std::vector<uint8_t> BitWriter::bytes() const { return bytes_; }

uint32_t normalise_frequencies(const uint64_t* counts, uint32_t alphabet, uint32_t* frequency, int precision) {
  const uint32_t target = 1u << precision;
  uint64_t total = 0;
  uint32_t used = 0, present = 0;
  for (uint32_t s = 0; s < alphabet; ++s) {
    frequency[s] = 0;
    total += counts[s];
    if (counts[s]) {
      used = s + 1;
      ++present;
    }
  }
  if (used == 0 || present > target) return 0;
  // Nearest proportional share, at least 1 for a counted symbol.
  uint64_t sum = 0;
  for (uint32_t s = 0; s < used; ++s) {
    if (!counts[s]) continue;
    const uint64_t share = (counts[s] * 2 * target + total) / (2 * total);
    frequency[s] = uint32_t(std::max<uint64_t>(share, 1));
    sum += frequency[s];
  }
  // Settle the rounding one unit at a time. Removing a unit from f costs about count / (f - 1/2) (nats, scaled),
  // adding one gains about count / (f + 1/2): integer comparisons (cross-multiplied), so every platform agrees.
  while (sum > target) {
    int best = -1;
    for (uint32_t s = 0; s < used; ++s) {
      if (frequency[s] <= 1) continue;
      // cost(s) < cost(best)  <=>  c_s (2 f_b - 1) < c_b (2 f_s - 1)
      if (best < 0 || counts[s] * (2 * uint64_t(frequency[best]) - 1) < counts[best] * (2 * uint64_t(frequency[s]) - 1))
        best = int(s);
    }
    --frequency[best];
    --sum;
  }
  while (sum < target) {
    int best = -1;
    for (uint32_t s = 0; s < used; ++s) {
      if (!counts[s]) continue;
      // gain(s) > gain(best)  <=>  c_s (2 f_b + 1) > c_b (2 f_s + 1)
      if (best < 0 || counts[s] * (2 * uint64_t(frequency[best]) + 1) > counts[best] * (2 * uint64_t(frequency[s]) + 1))
        best = int(s);
    }
    ++frequency[best];
    ++sum;
  }
  return used;
}

uint64_t log2_fixed(uint32_t x) {
  int n = 0;
  while ((x >> (n + 1)) != 0) ++n;
  uint64_t y = (uint64_t(x) << 30) >> n;  // x / 2^n in [1, 2) as Q30
  uint64_t result = uint64_t(n) << 16;
  for (int bit = 15; bit >= 0; --bit) {
    y = (y * y) >> 30;
    if (y >= (uint64_t(2) << 30)) {
      y >>= 1;
      result |= uint64_t(1) << bit;
    }
  }
  return result;
}

void write_table(BitWriter& out, const uint32_t* frequency, uint32_t alphabet, int precision) {
  out.bits(alphabet - 1u, kAlphabetBits);
  out.bits(uint32_t(precision - 1), kPrecisionBits);
  uint32_t previous = 1u << (precision - 1);
  for (uint32_t s = 0; s + 1 < alphabet; ++s) {
    const uint32_t f = frequency[s] >> (kProbBits - precision);
    const int order = frequency_code_order(previous);
    out.exp_golomb(f >> order);
    out.bits(f & ((1u << order) - 1u), order);
    previous = f;
  }
}

uint64_t table_bits(const uint32_t* frequency, uint32_t alphabet, int precision) {
  uint64_t bits = kAlphabetBits + kPrecisionBits;
  uint32_t previous = 1u << (precision - 1);
  for (uint32_t s = 0; s + 1 < alphabet; ++s) {
    const uint32_t f = frequency[s] >> (kProbBits - precision);
    const int order = frequency_code_order(previous);
    const uint64_t v1 = uint64_t(f >> order) + 1u;
    int zeros = 0;
    while ((v1 >> (zeros + 1)) != 0) ++zeros;
    bits += uint64_t(2 * zeros + 1 + order);
    previous = f;
  }
  return bits;
}

namespace {

// The fewest bits (units of 2^-16 bit: table + symbols) for which a table codes `counts`, over the precisions
// (ties: the finer one); its frequencies scaled to kProbBits, alphabet and precision. Alphabet 0: nothing counted.
struct BestTable {
  uint64_t bits = ~uint64_t(0);
  uint32_t frequency[kMaxAlphabet] = {};
  uint32_t alphabet = 0;
  int precision = kProbBits;
};

BestTable best_table(const uint64_t* counts) {
  BestTable best;
  for (int p = kProbBits; p >= 1; --p) {
    uint32_t candidate[kMaxAlphabet];
    const uint32_t used = normalise_frequencies(counts, kMaxAlphabet, candidate, p);
    if (used == 0) break;
    uint64_t bits = 0;
    for (uint32_t s = 0; s < used; ++s)
      if (counts[s]) bits += counts[s] * ((uint64_t(p) << 16) - log2_fixed(candidate[s]));
    for (uint32_t s = 0; s < used; ++s) candidate[s] <<= kProbBits - p;
    bits += table_bits(candidate, used, p) << 16;
    if (bits < best.bits) {
      best.bits = bits;
      best.alphabet = used;
      best.precision = p;
      std::copy(candidate, candidate + kMaxAlphabet, best.frequency);
    }
  }
  return best;
}

}  // namespace

void ContextTables::normalise() {
  // Greedy grouping in context order: a present context joins the group of the present contexts just before it
  // (and is sent as "the previous table": one bit) when one table for the merged counts costs fewer bits than a
  // table of its own. Sparse neighbouring contexts then share a table instead of each paying for one.
  std::fill(shared.begin(), shared.end(), uint8_t(0));
  std::vector<uint32_t> group;  // present contexts of the current group
  uint64_t group_counts[kMaxAlphabet] = {};
  BestTable group_best;
  auto close_group = [&]() {
    for (uint32_t c : group) {
      const size_t at = size_t(c) * kMaxAlphabet;
      std::copy(group_best.frequency, group_best.frequency + kMaxAlphabet, &frequency[at]);
      alphabet[c] = group_best.alphabet;
      precision[c] = group_best.precision;
      shared[c] = c != group.front();
    }
    group.clear();
  };
  for (uint32_t c = 0; c < contexts(); ++c) {
    const uint64_t* own = &counts[size_t(c) * kMaxAlphabet];
    alphabet[c] = 0;
    if (std::all_of(own, own + kMaxAlphabet, [](uint64_t n) { return n == 0; })) continue;
    const BestTable alone = best_table(own);
    if (!group.empty()) {
      uint64_t merged[kMaxAlphabet];
      for (uint32_t s = 0; s < kMaxAlphabet; ++s) merged[s] = group_counts[s] + own[s];
      const BestTable together = best_table(merged);
      // bits(together) vs bits(group) + bits(alone) + the alias bit the own table would not pay.
      if (together.alphabet && together.bits + (uint64_t(1) << 16) < group_best.bits + alone.bits) {
        std::copy(merged, merged + kMaxAlphabet, group_counts);
        group_best = together;
        group.push_back(c);
        continue;
      }
      close_group();
    }
    std::copy(own, own + kMaxAlphabet, group_counts);
    group_best = alone;
    group.push_back(c);
  }
  if (!group.empty()) close_group();
  for (uint32_t c = 0; c < contexts(); ++c) {
    const size_t at = size_t(c) * kMaxAlphabet;
    uint32_t cumulative_frequency = 0;
    for (uint32_t s = 0; s < kMaxAlphabet; ++s) {
      cumulative[at + s] = cumulative_frequency;
      cumulative_frequency += frequency[at + s];
    }
  }
}

void ContextTables::write(BitWriter& out) const {
  for (uint32_t c = 0; c < contexts(); ++c) {
    out.bits(alphabet[c] ? 1u : 0u, 1);
    if (!alphabet[c]) continue;
    out.bits(shared[c], 1);
    if (!shared[c]) write_table(out, &frequency[size_t(c) * kMaxAlphabet], alphabet[c], precision[c]);
  }
}

std::vector<uint8_t> encode_tokens(const std::vector<Token>& tokens, const ContextTables& tables) {
  uint32_t state[kLanes];
  for (uint32_t& x : state) x = kStateLow;
  std::vector<uint16_t> words[kLanes];  // per lane, emitted last-decoded first
  for (size_t t = tokens.size(); t-- > 0;) {
    const Token& token = tokens[t];
    const size_t at = size_t(token.context) * kMaxAlphabet + token.symbol;
    const uint32_t f = tables.frequency[at], c = tables.cumulative[at];
    if (f == 0) throw std::logic_error("rans: a token's symbol has no frequency in its context");
    uint32_t& x = state[token.lane];
    // Renormalise so that the encoded state stays below 2^32: the decoder reads this word back when its state
    // falls below 2^16.
    const uint64_t x_max = uint64_t((kStateLow >> kProbBits) << 16) * f;
    if (x >= x_max) {
      words[token.lane].push_back(uint16_t(x & 0xFFFFu));
      x >>= 16;
    }
    x = ((x / f) << kProbBits) + (x % f) + c;
  }
  for (int lane = 0; lane < kLanes; ++lane) {
    words[lane].push_back(uint16_t(state[lane] >> 16));
    words[lane].push_back(uint16_t(state[lane] & 0xFFFFu));
  }
  std::vector<uint8_t> bytes;
  auto put16 = [&](uint32_t w) {
    bytes.push_back(uint8_t(w & 0xFFu));
    bytes.push_back(uint8_t(w >> 8));
  };
  for (int lane = 0; lane < 2; ++lane) {
    const uint32_t n = uint32_t(words[lane].size());
    put16(n & 0xFFFFu);
    put16(n >> 16);
  }
  for (int lane = 0; lane < kLanes; ++lane)
    for (size_t w = words[lane].size(); w-- > 0;) put16(words[lane][w]);
  return bytes;
}

std::vector<uint8_t> make_unit(const std::vector<uint8_t>& raw, const std::vector<uint8_t>& words) {
  std::vector<uint8_t> unit;
  unit.reserve(4 + raw.size() + words.size());
  const uint32_t n = uint32_t(raw.size());
  for (int b = 0; b < 4; ++b) unit.push_back(uint8_t(n >> (8 * b)));
  unit.insert(unit.end(), raw.begin(), raw.end());
  unit.insert(unit.end(), words.begin(), words.end());
  return unit;
}

}  // namespace rans
}  // namespace tdct
