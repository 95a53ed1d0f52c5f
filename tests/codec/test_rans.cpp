// Static-table rANS (src/decoder/rans_coder.h, src/encoder/rans_encoder.h) and its token syntax
// (src/decoder/rans_syntax.h): exact round trips against a brute-force reference decoder, table serialisation,
// rejection of truncated and corrupted units without out-of-bounds reads (run under ASan/UBSan with
// -DTDCT_SANITIZE=ON), deterministic bytes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "crc32.h"
#include "rans_coder.h"
#include "rans_encoder.h"
#include "rans_syntax.h"

namespace {

using namespace tdct::rans;

struct Lcg {
  uint64_t s;
  uint32_t next() {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return uint32_t(s >> 33);
  }
};

// A plain symbol sequence: symbol[i] in context[i], lane i % kLanes.
struct Symbols {
  std::vector<uint32_t> symbol, context;
  uint32_t contexts = 0;
};

// Encoded unit of a Symbols sequence: the tables of every context in the raw bits, then the words.
std::vector<uint8_t> encode_symbols(const Symbols& in) {
  ContextTables tables(in.contexts);
  std::vector<Token> tokens;
  for (size_t i = 0; i < in.symbol.size(); ++i) {
    tokens.push_back({in.context[i], uint8_t(in.symbol[i]), uint8_t(i % kLanes)});
    tables.count(in.context[i], in.symbol[i]);
  }
  tables.normalise();
  BitWriter raw;
  tables.write(raw);
  return make_unit(raw.bytes(), encode_tokens(tokens, tables));
}

struct Tables {
  std::vector<DecodeTable> storage;
  explicit Tables(uint32_t contexts) : storage(contexts) {}
};

// A unit coded through the syntax's encoder IO: encode(io) records the tokens and raw bits, then the unit is the
// tables of `contexts` contexts (normalised from what was recorded) and those raw bits, then the words.
template <class Encode>
std::vector<uint8_t> encode_unit(uint32_t contexts, Encode&& encode) {
  ContextTables tables(contexts);
  std::vector<Token> tokens;
  BitWriter symbol_bits;
  RansEncodeIO io{&tokens, &symbol_bits, &tables};
  encode(io);
  EXPECT_FALSE(io.failed);
  tables.normalise();
  BitWriter raw;
  tables.write(raw);
  raw.append(symbol_bits);
  return make_unit(raw.bytes(), encode_tokens(tokens, tables));
}

// The fast decoder on a unit: its tables of `contexts` contexts read, then decode(io) on its words and the raw
// bits after the tables. False when it rejects the unit: the unit or a table is malformed, decode fails, the words
// do not end in the final states or the raw bits run out.
template <class Decode>
bool decode_unit(const uint8_t* data, size_t size, uint32_t contexts, Decode&& decode) {
  UnitView unit;
  if (!parse_unit(data, size, unit)) return false;
  BitReader raw(unit.raw, unit.raw_size);
  Tables t(contexts);
  if (!read_context_tables(raw, contexts, t.storage.data())) return false;
  RansDecodeIO io{t.storage.data(), Decoder(unit.words, unit.word_count), raw};
  decode(io);
  return !io.failed && io.rans.finished_cleanly() && !io.raw_bits.overrun();
}

// The plain symbols of a unit; false when it rejects it.
bool decode_symbols(const uint8_t* data, size_t size, const Symbols& shape, std::vector<uint32_t>* out) {
  return decode_unit(data, size, shape.contexts, [&](RansDecodeIO& io) {
    Decoder& dec = io.rans;
    out->clear();
    for (size_t i = 0; i < shape.context.size(); ++i) {
      const DecodeTable& table = io.tables[shape.context[i]];
      const int lane = int(i % kLanes);
      out->push_back(lane == 0 ? dec.decode(table, 0) : lane == 1 ? dec.decode(table, 1) : dec.decode(table, 2));
    }
  });
}

// Brute-force reference: the textbook rANS decode (linear search of the cumulative frequencies, the encoder's
// frequencies), independent of the slot tables and the serialisation.
std::vector<uint32_t> reference_decode(const std::vector<uint8_t>& unit_bytes, const Symbols& in) {
  ContextTables tables(in.contexts);
  for (size_t i = 0; i < in.symbol.size(); ++i) tables.count(in.context[i], in.symbol[i]);
  tables.normalise();
  UnitView unit{};
  EXPECT_TRUE(parse_unit(unit_bytes.data(), unit_bytes.size(), unit));
  // Lane sizes, then one stream per lane.
  auto word_at = [&](size_t w) { return uint32_t(unit.words[2 * w]) | (uint32_t(unit.words[2 * w + 1]) << 8); };
  const size_t lane_words[kLanes] = {word_at(0) | (word_at(1) << 16), word_at(2) | (word_at(3) << 16),
                                     unit.word_count - 4 - (word_at(0) | (word_at(1) << 16)) -
                                         (word_at(2) | (word_at(3) << 16))};
  size_t at[kLanes], end[kLanes];
  size_t start = 4;
  for (int lane = 0; lane < kLanes; ++lane) {
    at[lane] = start;
    start += lane_words[lane];
    end[lane] = start;
  }
  auto word = [&](size_t lane) { return word_at(at[lane]++); };
  uint64_t state[kLanes];
  for (int lane = 0; lane < kLanes; ++lane) {
    const uint32_t low = word(lane);
    state[lane] = low | (uint64_t(word(lane)) << 16);
  }
  std::vector<uint32_t> out;
  for (size_t i = 0; i < in.context.size(); ++i) {
    uint64_t& x = state[i % kLanes];
    const uint32_t slot = uint32_t(x % kProbScale);
    const size_t base = size_t(in.context[i]) * kMaxAlphabet;
    uint32_t s = 0;
    while (!(tables.cumulative[base + s] <= slot && slot < tables.cumulative[base + s] + tables.frequency[base + s]))
      ++s;
    x = tables.frequency[base + s] * (x / kProbScale) + slot - tables.cumulative[base + s];
    while (x < kStateLow) x = x * 65536 + word(i % kLanes);
    out.push_back(s);
  }
  for (uint64_t x : state) EXPECT_EQ(x, kStateLow);
  for (int lane = 0; lane < kLanes; ++lane) EXPECT_EQ(at[lane], end[lane]);
  return out;
}

// 3000 symbols in 3 contexts, context c's alphabet 4 + 10c: the input of the truncation and corruption tests.
Symbols mixed_alphabet_symbols(Lcg& rng) {
  Symbols in;
  in.contexts = 3;
  for (int i = 0; i < 3000; ++i) {
    in.context.push_back(rng.next() % in.contexts);
    in.symbol.push_back(rng.next() % (4 + 10 * in.context.back()));
  }
  return in;
}

void check_round_trip(const Symbols& in) {
  const std::vector<uint8_t> unit = encode_symbols(in);
  std::vector<uint32_t> decoded;
  ASSERT_TRUE(decode_symbols(unit.data(), unit.size(), in, &decoded));
  ASSERT_EQ(decoded, in.symbol);
  ASSERT_EQ(reference_decode(unit, in), in.symbol);
}

TEST(Rans, UniformSymbolsRoundTrip) {
  Lcg rng{1};
  Symbols in;
  in.contexts = 5;
  for (int i = 0; i < 100000; ++i) {
    in.context.push_back(rng.next() % in.contexts);
    in.symbol.push_back(rng.next() % kMaxAlphabet);
  }
  check_round_trip(in);
}

TEST(Rans, SkewedSymbolsRoundTripNearEntropy) {
  // Geometric symbols with a different skew per context, and one context that only ever sees one symbol (zero
  // bits per symbol).
  Lcg rng{7};
  Symbols in;
  in.contexts = 4;
  std::vector<std::vector<uint64_t>> counts(in.contexts, std::vector<uint64_t>(kMaxAlphabet, 0));
  for (int i = 0; i < 200000; ++i) {
    const uint32_t c = rng.next() % in.contexts;
    uint32_t s = 0;
    if (c != 3)
      while (s + 1 < kMaxAlphabet && rng.next() % 16 < 4 * c + 2) ++s;
    else
      s = 9;
    in.context.push_back(c);
    in.symbol.push_back(s);
    ++counts[c][s];
  }
  check_round_trip(in);
  double entropy_bits = 0;
  for (const auto& row : counts) {
    uint64_t total = 0;
    for (uint64_t n : row) total += n;
    for (uint64_t n : row)
      if (n) entropy_bits -= double(n) * std::log2(double(n) / double(total));
  }
  const double coded_bits = 8.0 * double(encode_symbols(in).size());
  EXPECT_LT(coded_bits, entropy_bits * 1.01 + 8 * 200);  // within 1 % of the entropy, plus the tables
}

TEST(Rans, TinyAndEmptyInputs) {
  for (size_t n : {0, 1, 2, 3, 4, 7}) {
    Symbols in;
    in.contexts = 2;
    for (size_t i = 0; i < n; ++i) {
      in.context.push_back(uint32_t(i % 2));
      in.symbol.push_back(uint32_t(i * 5 % kMaxAlphabet));
    }
    check_round_trip(in);
  }
}

TEST(Rans, NormalisedFrequenciesSumExactlyAndKeepEverySymbol) {
  Lcg rng{3};
  for (int trial = 0; trial < 500; ++trial) {
    uint64_t counts[kMaxAlphabet] = {};
    const uint32_t alphabet = 1 + rng.next() % kMaxAlphabet;
    for (uint32_t s = 0; s < alphabet; ++s)
      counts[s] = rng.next() % 3 == 0 ? 0 : (trial % 2 ? uint64_t(rng.next() % 5) : uint64_t(1) << (rng.next() % 30));
    uint32_t frequency[kMaxAlphabet];
    const uint32_t used = normalise_frequencies(counts, kMaxAlphabet, frequency);
    uint32_t sum = 0, last = 0;
    for (uint32_t s = 0; s < kMaxAlphabet; ++s) {
      EXPECT_EQ(counts[s] == 0, frequency[s] == 0) << "symbol " << s;
      sum += frequency[s];
      if (counts[s]) last = s + 1;
    }
    EXPECT_EQ(used, last);
    if (used) {
      EXPECT_EQ(sum, kProbScale);
    }
    uint32_t again[kMaxAlphabet];
    normalise_frequencies(counts, kMaxAlphabet, again);
    EXPECT_TRUE(std::equal(frequency, frequency + kMaxAlphabet, again));
  }
  uint64_t one[kMaxAlphabet] = {};
  one[12] = 99;
  uint32_t frequency[kMaxAlphabet];
  EXPECT_EQ(normalise_frequencies(one, kMaxAlphabet, frequency), 13u);
  EXPECT_EQ(frequency[12], kProbScale);
}

TEST(Rans, FixedPointLog2) {
  for (uint32_t x : {1u, 2u, 3u, 5u, 100u, 4095u, 4096u, 1000000u}) {
    const double exact = std::log2(double(x)) * 65536.0;
    EXPECT_LE(double(log2_fixed(x)), exact + 1e-6) << x;
    EXPECT_GT(double(log2_fixed(x)), exact - 2.0) << x;
  }
}

TEST(Rans, TableSerialisationRoundTrip) {
  Lcg rng{11};
  for (int trial = 0; trial < 400; ++trial) {
    const int precision = trial < 200 ? kProbBits : 7 + trial % (kProbBits - 6);  // [7, kProbBits]: 2^7 > 64 symbols
    uint64_t counts[kMaxAlphabet] = {};
    const uint32_t alphabet = 1 + rng.next() % kMaxAlphabet;
    for (uint32_t s = 0; s < alphabet; ++s) counts[s] = rng.next() % 4 == 0 ? 0 : rng.next() % 1000;
    counts[alphabet - 1] = 1 + rng.next() % 50;
    uint32_t frequency[kMaxAlphabet];
    ASSERT_EQ(normalise_frequencies(counts, kMaxAlphabet, frequency, precision), alphabet);
    for (uint32_t& f : frequency) f <<= kProbBits - precision;
    BitWriter out;
    write_table(out, frequency, alphabet, precision);
    EXPECT_EQ(out.bit_count(), table_bits(frequency, alphabet, precision));
    const std::vector<uint8_t> bytes = out.bytes();
    BitReader in(bytes.data(), bytes.size());
    std::unique_ptr<DecodeTable> table(new DecodeTable());
    ASSERT_TRUE(read_table(in, *table));
    ASSERT_EQ(table->alphabet, alphabet);
    uint32_t slot = 0;
    for (uint32_t s = 0; s < alphabet; ++s) {
      ASSERT_EQ(table->info[s], pack_info(frequency[s], slot));
      for (uint32_t k = 0; k < frequency[s]; ++k, ++slot) ASSERT_EQ(table->symbol[slot], s);
    }
    EXPECT_EQ(slot, kProbScale);
    EXPECT_FALSE(in.overrun());
  }
}

TEST(Rans, MalformedTablesAreRejected) {
  std::unique_ptr<DecodeTable> table(new DecodeTable());
  auto read = [&](const BitWriter& w) {
    const std::vector<uint8_t> bytes = w.bytes();
    BitReader in(bytes.data(), bytes.size());
    return read_table(in, *table);
  };
  // A table by hand: header, then frequencies coded as read_table expects (whatever their values).
  auto write = [](uint32_t alphabet, int precision, std::vector<uint32_t> frequencies) {
    BitWriter w;
    w.bits(alphabet - 1, kAlphabetBits);
    w.bits(uint32_t(precision - 1), kPrecisionBits);
    uint32_t previous = 1u << (precision - 1);
    for (uint32_t f : frequencies) {
      const int order = frequency_code_order(previous);
      w.exp_golomb(f >> order);
      w.bits(f & ((1u << order) - 1u), order);
      previous = f;
    }
    return w;
  };
  // The explicit frequencies reach 2^p: the last symbol would get zero.
  EXPECT_FALSE(read(write(3, kProbBits, {kProbScale / 2, kProbScale / 2})));
  EXPECT_FALSE(read(write(2, kProbBits, {kProbScale + 5})));  // more than 2^p
  EXPECT_FALSE(read(write(3, kProbBits, {100})));              // truncated: the second frequency is missing
  ASSERT_TRUE(read(write(3, kProbBits, {100, 0})));             // valid: 100, 0, rest
  EXPECT_EQ(table->symbol[0], 0u);
  EXPECT_EQ(table->symbol[100], 2u);  // symbol 1 has no slot: never decoded
  EXPECT_EQ(table->info[2], pack_info(kProbScale - 100, 100));
  EXPECT_FALSE(read(write(2, 13, {1})));             // precision 13 does not exist
  EXPECT_FALSE(read(write(2, kProbBits + 1, {1})));  // finer than kProbBits
  ASSERT_TRUE(read(write(2, 3, {3})));               // precision 3: frequencies of 8, scaled to kProbBits
  EXPECT_EQ(table->info[0], pack_info(3u << (kProbBits - 3), 0));
  EXPECT_EQ(table->info[1], pack_info(5u << (kProbBits - 3), 3u << (kProbBits - 3)));
  uint32_t bad[3] = {4096, 0, 0};
  EXPECT_FALSE(build_table(bad, 3, *table));  // last symbol absent: alphabet not minimal
  uint32_t zero_sum[2] = {0, 0};
  EXPECT_FALSE(build_table(zero_sum, 2, *table));
}

TEST(Rans, EveryTruncatedPrefixIsRejected) {
  Lcg rng{5};
  const Symbols in = mixed_alphabet_symbols(rng);
  const std::vector<uint8_t> unit = encode_symbols(in);
  std::vector<uint32_t> decoded;
  for (size_t n = 0; n < unit.size(); ++n) {
    // A copy of exactly n bytes, so that ASan sees any read past the prefix.
    std::vector<uint8_t> prefix(unit.begin(), unit.begin() + long(n));
    EXPECT_FALSE(decode_symbols(prefix.data(), prefix.size(), in, &decoded)) << "prefix of " << n << " bytes";
  }
  EXPECT_TRUE(decode_symbols(unit.data(), unit.size(), in, &decoded));
}

TEST(Rans, CorruptedBytesDecodeSafelyAndMostlyAreRejected) {
  Lcg rng{9};
  const Symbols in = mixed_alphabet_symbols(rng);
  const std::vector<uint8_t> unit = encode_symbols(in);
  int rejected = 0, trials = 2000;
  for (int t = 0; t < trials; ++t) {
    std::vector<uint8_t> bad = unit;
    const int flips = 1 + int(rng.next() % 4);
    for (int k = 0; k < flips; ++k) bad[rng.next() % bad.size()] ^= uint8_t(1u << (rng.next() % 8));
    std::vector<uint32_t> first, second;
    const bool ok = decode_symbols(bad.data(), bad.size(), in, &first);
    EXPECT_EQ(ok, decode_symbols(bad.data(), bad.size(), in, &second));  // deterministic
    EXPECT_EQ(first, second);
    rejected += !ok;
  }
  // A flip in the words usually changes the final states, in the raw bits a table. Not always: near-uniform
  // contexts get coarse tables (few-bit precision, power-of-two frequencies), whose symbol-selecting state bits
  // drop out of the state like raw bits (here about a fifth of the flips decode, to other symbols). Detecting
  // corruption is the layer CRC's job; the decoder's is to stay in bounds and be deterministic.
  EXPECT_GT(rejected, trials * 6 / 10);
}

// ---- The coefficient and end-of-block token syntax ----------------------------------------------------------

struct Block {
  uint32_t vertices = 0, frames = 0;
  bool predict = false;
  std::vector<uint16_t> eob;                // 3V
  std::vector<std::vector<int32_t>> rows;   // frames x 3V quantised coefficients (zero past eob)
};

Block random_block(Lcg& rng, uint32_t vertices, uint32_t frames, bool predict, uint32_t spread) {
  Block b;
  b.vertices = vertices;
  b.frames = frames;
  b.predict = predict;
  b.eob.resize(vertices * 3);
  b.rows.assign(frames, std::vector<int32_t>(vertices * 3, 0));
  for (uint32_t i = 0; i < vertices * 3; ++i) {
    b.eob[i] = uint16_t(rng.next() % (frames + 1));
    for (uint32_t f = 0; f < b.eob[i]; ++f) {
      const uint32_t r = rng.next();
      int32_t q = r % 3 == 0 ? 0 : int32_t(rng.next() % (f == 0 ? spread : 1 + spread / (f + 1)));
      if (r % 7 == 0) q = int32_t(rng.next() % 100000);  // escapes
      if (r % 11 == 0 && !predict) q = int32_t(tdct::format::kMaxQuantized);  // the largest magnitude
      b.rows[f][i] = (r >> 8) & 1 ? -q : q;
    }
    if (b.eob[i]) {
      int32_t& last = b.rows[b.eob[i] - 1][i];
      if (!predict && last == 0) last = 1;
    }
  }
  if (predict) {
    // With prediction, eob counts refer to the differences q(v) - q(v-1): make the difference at eob - 1 non-zero.
    for (uint32_t f = 0; f < frames; ++f)
      for (uint32_t i = 0; i < vertices * 3; ++i) {
        const int32_t before = i >= 3 ? b.rows[f][i - 3] : 0;
        if (f >= b.eob[i]) b.rows[f][i] = before;  // nothing coded: q = its prediction
        if (b.eob[i] && f + 1 == b.eob[i] && b.rows[f][i] == before) b.rows[f][i] = before == 7 ? 8 : 7;
      }
  }
  return b;
}

// Differences of a row for the predicted syntax.
std::vector<int32_t> residual_of(const Block& b, uint32_t band) {
  std::vector<int32_t> r(b.vertices * 3);
  for (uint32_t i = 0; i < r.size(); ++i) r[i] = b.rows[band][i] - (i >= 3 ? b.rows[band][i - 3] : 0);
  return r;
}

std::vector<uint8_t> encode_block(const Block& b) {
  return encode_unit(kContextsPerChannel, [&](RansEncodeIO& io) {
    std::vector<uint16_t> eob = b.eob;
    code_end_of_block_tokens(io, b.vertices, b.frames, eob.data());
    std::vector<uint32_t> active(b.vertices);
    uint32_t active_count = first_active_vertices(b.vertices, active.data());
    for (uint32_t band = 0; band < b.frames; ++band) {
      std::vector<int32_t> row = b.rows[band];
      const std::vector<int32_t> residual = b.predict ? residual_of(b, band) : std::vector<int32_t>();
      active_count = keep_active(b.eob.data(), band, active.data(), active_count);
      code_band_tokens(io, band, b.vertices, b.eob.data(), active.data(), active_count,
                       band ? b.rows[band - 1].data() : nullptr, row.data(), b.predict ? residual.data() : nullptr,
                       b.predict);
    }
  });
}

// Decodes into Value rows (int32_t as the encoder's, float as the decoder's); false when rejected.
template <class Value>
bool decode_block(const uint8_t* data, size_t size, const Block& shape, std::vector<uint16_t>* eob,
                  std::vector<std::vector<Value>>* rows) {
  return decode_unit(data, size, kContextsPerChannel, [&](RansDecodeIO& io) {
    eob->assign(shape.vertices * 3, 0);
    code_end_of_block_tokens(io, shape.vertices, shape.frames, eob->data());
    // Rows start as garbage: the decoder must write every entry.
    rows->assign(shape.frames, std::vector<Value>(shape.vertices * 3, Value(77)));
    std::vector<uint32_t> active(shape.vertices);
    uint32_t active_count = first_active_vertices(shape.vertices, active.data());
    for (uint32_t band = 0; band < shape.frames && !io.failed; ++band) {
      active_count = keep_active(eob->data(), band, active.data(), active_count);
      code_band_tokens(io, band, shape.vertices, eob->data(), active.data(), active_count,
                       band ? (*rows)[band - 1].data() : nullptr, (*rows)[band].data(),
                       static_cast<const int32_t*>(nullptr), shape.predict);
    }
  });
}

TEST(RansSyntax, CoefficientsAndEndOfBlockRoundTrip) {
  Lcg rng{21};
  for (bool predict : {false, true})
    for (uint32_t frames : {1u, 2u, 16u, 40u})
      for (uint32_t vertices : {1u, 2u, 37u, 300u}) {
        const Block b = random_block(rng, vertices, frames, predict, 40);
        const std::vector<uint8_t> unit = encode_block(b);
        std::vector<uint16_t> eob;
        std::vector<std::vector<int32_t>> rows;
        ASSERT_TRUE(decode_block(unit.data(), unit.size(), b, &eob, &rows)) << frames << " " << vertices;
        EXPECT_EQ(eob, b.eob);
        EXPECT_EQ(rows, b.rows);
        std::vector<std::vector<float>> float_rows;
        ASSERT_TRUE(decode_block(unit.data(), unit.size(), b, &eob, &float_rows));
        for (uint32_t f = 0; f < frames; ++f)
          for (uint32_t i = 0; i < vertices * 3; ++i) ASSERT_EQ(float_rows[f][i], float(b.rows[f][i]));
      }
}

TEST(RansSyntax, TruncatedAndCorruptedBlocksAreSafe) {
  Lcg rng{33};
  const Block b = random_block(rng, 60, 16, true, 20);
  const std::vector<uint8_t> unit = encode_block(b);
  std::vector<uint16_t> eob;
  std::vector<std::vector<float>> rows;
  for (size_t n = 0; n < unit.size(); ++n) {
    std::vector<uint8_t> prefix(unit.begin(), unit.begin() + long(n));
    EXPECT_FALSE(decode_block(prefix.data(), prefix.size(), b, &eob, &rows)) << n;
  }
  int rejected = 0;
  const int trials = 1000;
  for (int t = 0; t < trials; ++t) {
    std::vector<uint8_t> bad = unit;
    bad[rng.next() % bad.size()] ^= uint8_t(1u + rng.next() % 255);
    const bool ok = decode_block(bad.data(), bad.size(), b, &eob, &rows);
    if (ok) {
      for (uint16_t e : eob) ASSERT_LE(e, b.frames);  // an accepted unit still obeys the syntax's limits
    }
    rejected += !ok;
  }
  EXPECT_GT(rejected, trials * 6 / 10);  // not all: see CorruptedBytesDecodeSafelyAndMostlyAreRejected
}

// Labels and affine maps (all three predictors), as tokens: exact round trip; every truncated prefix rejected.
TEST(RansSyntax, SideInformationRoundTrip) {
  Lcg rng{45};
  for (uint32_t predictor : {0u, 1u, 2u})
    for (uint32_t clusters : {1u, 3u, 64u}) {
      const uint32_t vertices = 500, frames = 30;
      std::vector<uint16_t> labels(vertices);
      for (uint32_t v = 0; v < vertices; ++v)
        labels[v] = uint16_t(v > 0 && rng.next() % 4 ? labels[v - 1] : rng.next() % clusters);
      int32_t identity[12] = {256, 0, 0, 0, 0, 256, 0, 0, 0, 0, 256, 0};
      std::vector<int32_t> maps(size_t(clusters) * frames * 12);
      for (int32_t& q : maps) q = int32_t(rng.next() % 2001) - 1000 + (rng.next() % 50 == 0 ? 1 << 20 : 0);
      const std::vector<uint8_t> unit_bytes = encode_unit(kSideContexts, [&](RansEncodeIO& io) {
        std::vector<uint16_t> labels_in = labels;
        std::vector<int32_t> maps_in = maps;
        code_labels_tokens(io, clusters, vertices, labels_in.data());
        code_affine_tokens(io, predictor, clusters, frames, identity, maps_in.data());
      });
      auto decode = [&](const std::vector<uint8_t>& bytes, std::vector<uint16_t>* l, std::vector<int32_t>* m) {
        return decode_unit(bytes.data(), bytes.size(), kSideContexts, [&](RansDecodeIO& io) {
          l->assign(vertices, 0);
          m->assign(maps.size(), 0);
          code_labels_tokens(io, clusters, vertices, l->data());
          if (!io.failed) code_affine_tokens(io, predictor, clusters, frames, identity, m->data());
        });
      };
      std::vector<uint16_t> labels_out;
      std::vector<int32_t> maps_out;
      ASSERT_TRUE(decode(unit_bytes, &labels_out, &maps_out));
      EXPECT_EQ(labels_out, labels);
      EXPECT_EQ(maps_out, maps);
      for (size_t n = 0; n < unit_bytes.size(); n += 1 + n / 64) {
        std::vector<uint8_t> prefix(unit_bytes.begin(), unit_bytes.begin() + long(n));
        EXPECT_FALSE(decode(prefix, &labels_out, &maps_out)) << n;
      }
    }
}

TEST(RansSyntax, DeterministicBytes) {
  Lcg a{77}, b{77};
  const std::vector<uint8_t> first = encode_block(random_block(a, 200, 16, true, 30));
  const std::vector<uint8_t> second = encode_block(random_block(b, 200, 16, true, 30));
  EXPECT_EQ(first, second);
  // Frozen: the same input must give the same bytes on every platform and compiler (integer-only encoder).
  EXPECT_EQ(first.size(), 5940u);
  EXPECT_EQ(tdct::crc32(first.data(), first.size()), 3345489245u);
}

}  // namespace
