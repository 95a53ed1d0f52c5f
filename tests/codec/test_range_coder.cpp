// Range coder and symbol syntax round trips on random and adversarial streams.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "range_coder.h"
#include "tdct_syntax.h"

namespace {

struct Lcg {
  uint64_t s;
  uint32_t next() {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return uint32_t(s >> 33);
  }
};

// Encodes bits[i] with model models[ctx[i]], decodes, compares.
void round_trip_bits(const std::vector<int>& bits, const std::vector<int>& ctx, int contexts) {
  std::vector<uint8_t> bytes;
  {
    tdct::RangeEncoder enc(&bytes);
    std::vector<tdct::BitModel> models(contexts);
    for (size_t i = 0; i < bits.size(); ++i) enc.bit(models[ctx[i]], bits[i]);
    enc.finish();
  }
  tdct::RangeDecoder dec(bytes.data(), bytes.size());
  std::vector<tdct::BitModel> models(contexts);
  for (size_t i = 0; i < bits.size(); ++i) ASSERT_EQ(dec.bit(models[ctx[i]]), bits[i]) << "bit " << i;
  EXPECT_FALSE(dec.overrun());
}

TEST(RangeCoder, RandomBitsWithSkewedContexts) {
  Lcg rng{42};
  std::vector<int> bits, ctx;
  for (int i = 0; i < 200000; ++i) {
    int c = int(rng.next() % 8);
    // Context c emits ones with probability c/8.
    bits.push_back(int(rng.next() % 8) < c ? 1 : 0);
    ctx.push_back(c);
  }
  round_trip_bits(bits, ctx, 8);
}

TEST(RangeCoder, AdversarialRuns) {
  for (int pattern = 0; pattern < 4; ++pattern) {
    std::vector<int> bits, ctx;
    for (int i = 0; i < 100000; ++i) {
      int b = pattern == 0 ? 0 : pattern == 1 ? 1 : pattern == 2 ? i & 1 : (i / 1000) & 1;
      bits.push_back(b);
      ctx.push_back(0);
    }
    round_trip_bits(bits, ctx, 1);
  }
}

TEST(RangeCoder, LongRunsCompressWell) {
  std::vector<uint8_t> bytes;
  tdct::RangeEncoder enc(&bytes);
  tdct::BitModel m;
  for (int i = 0; i < 100000; ++i) enc.bit(m, 0);
  enc.finish();
  EXPECT_LT(bytes.size(), 400u);  // ~0.02 bits per bit at the adaptation limit
}

TEST(RangeCoder, EmptyStreamAndDirectBits) {
  std::vector<uint8_t> bytes;
  {
    tdct::RangeEncoder enc(&bytes);
    enc.direct(0xDEADBEEFu, 32);
    enc.direct(5, 3);
    enc.direct(0, 1);
    enc.finish();
  }
  tdct::RangeDecoder dec(bytes.data(), bytes.size());
  EXPECT_EQ(dec.direct(32), 0xDEADBEEFu);
  EXPECT_EQ(dec.direct(3), 5u);
  EXPECT_EQ(dec.direct(1), 0u);
  EXPECT_FALSE(dec.overrun());
}

TEST(RangeCoder, ReadingPastTheEndIsCountedNotOutOfBounds) {
  uint8_t none = 0;
  tdct::RangeDecoder dec(&none, 0);
  tdct::BitModel m;
  for (int i = 0; i < 1000; ++i) dec.bit(m);
  EXPECT_TRUE(dec.overrun());
}

TEST(Syntax, UnsignedAndSignedValuesIncludingExtremes) {
  std::vector<uint32_t> values{0, 1, 2, 3, 7, 8, 255, 256, 65535, 1u << 20, (1u << 30) - 2, (1u << 31) - 2};
  std::vector<int32_t> signed_values{0, 1, -1, 2, -2, 1000, -1000, int32_t(tdct::format::kMaxQuantized),
                                     -int32_t(tdct::format::kMaxQuantized)};
  Lcg rng{7};
  for (int i = 0; i < 5000; ++i) {
    uint32_t v = rng.next() >> (rng.next() % 32);
    values.push_back(v > (1u << 31) - 2 ? v >> 1 : v);
    signed_values.push_back(int32_t(rng.next() >> (2 + rng.next() % 30)) * ((rng.next() & 1) ? 1 : -1));
  }
  std::vector<uint8_t> bytes;
  {
    tdct::RangeEncoder rc(&bytes);
    tdct::EncodeIO io{rc};
    tdct::UIntModel um;
    tdct::SignedModel sm;
    for (uint32_t v : values) tdct::code_uint(io, um, v);
    for (int32_t v : signed_values) tdct::code_signed(io, sm, v);
    rc.finish();
  }
  tdct::RangeDecoder rc(bytes.data(), bytes.size());
  tdct::DecodeIO io{rc};
  tdct::UIntModel um;
  tdct::SignedModel sm;
  for (uint32_t expected : values) {
    uint32_t v = 0;
    tdct::code_uint(io, um, v);
    ASSERT_EQ(v, expected);
  }
  for (int32_t expected : signed_values) {
    int32_t v = 0;
    tdct::code_signed(io, sm, v);
    ASSERT_EQ(v, expected);
  }
  EXPECT_FALSE(io.failed);
  EXPECT_FALSE(rc.overrun());
}

TEST(Syntax, GarbageNeverDecodesOutOfRangeLabels) {
  Lcg rng{99};
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<uint8_t> garbage(64);
    for (auto& b : garbage) b = uint8_t(rng.next());
    tdct::RangeDecoder rc(garbage.data(), garbage.size());
    tdct::DecodeIO io{rc};
    auto* models = new tdct::LabelModels();
    std::vector<uint16_t> labels(500, 0);
    const uint32_t k = 1 + rng.next() % 37;
    tdct::code_labels(io, *models, k, 500, labels.data());
    delete models;
    if (!io.failed)
      for (uint16_t l : labels) ASSERT_LT(l, k);
  }
}

}  // namespace

namespace {

// A band row coded as differences to the previous vertex decodes back to the same coefficients, including
// entries past their end of block (which take the prediction) and large values.
TEST(Syntax, PredictedBandRowsRoundTrip) {
  Lcg rng{2024};
  const uint32_t vertices = 300;
  const size_t width = size_t(vertices) * 3;
  std::vector<int32_t> previous(width), row(width), residual(width);
  for (int trial = 0; trial < 20; ++trial) {
    for (size_t i = 0; i < width; ++i) {
      previous[i] = int32_t(rng.next() % 7) - 3;
      // Smooth in i (neighbouring vertices alike), with occasional large jumps.
      row[i] = (i >= 3 ? row[i - 3] : 0) + int32_t(rng.next() % 5) - 2 + ((rng.next() % 97) == 0 ? 100000 : 0);
    }
    std::vector<uint16_t> eob(width, 0);
    for (size_t i = 0; i < width; ++i) {
      residual[i] = row[i] - (i >= 3 ? row[i - 3] : 0);
      eob[i] = residual[i] != 0 ? 2 : uint16_t(rng.next() % 2);  // band 1: nonzero differences need eob >= 2
    }
    std::vector<uint8_t> bytes;
    {
      tdct::RangeEncoder rc(&bytes);
      tdct::EncodeIO io{rc};
      auto* m = new tdct::CoefficientModels();
      tdct::code_band(io, *m, 1, vertices, eob.data(), previous.data(), row.data(), residual.data(), true);
      delete m;
      rc.finish();
    }
    tdct::RangeDecoder rc(bytes.data(), bytes.size());
    tdct::DecodeIO io{rc};
    auto* m = new tdct::CoefficientModels();
    std::vector<float> previous_f(previous.begin(), previous.end()), decoded(width, 0.0f);
    tdct::code_band(io, *m, 1, vertices, eob.data(), previous_f.data(), decoded.data(),
                    static_cast<const int32_t*>(nullptr), true);
    delete m;
    ASSERT_FALSE(io.failed);
    for (size_t i = 0; i < width; ++i) ASSERT_EQ(decoded[i], float(row[i])) << i;
  }
}

}  // namespace
