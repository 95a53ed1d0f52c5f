// The DCT basis against the O(N^2) textbook formula, and the reproducible cosine against libm.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "dct_basis.h"

namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(ReproducibleCos, MatchesLibmEverywhereOnTheDctGrid) {
  for (uint32_t n : {1u, 2u, 3u, 7u, 48u, 203u, 1000u}) {
    for (uint64_t m = 0; m < 8ull * n; m += (n > 100 ? 7 : 1)) {
      // Reduce the angle exactly before libm sees it, or the reference itself is off by an ulp of m*pi.
      double expected = std::cos(kPi * double(m % (4ull * n)) / (2.0 * n));
      EXPECT_NEAR(tdct::reproducible_cos_pi(m, n), expected, 2e-15) << "m=" << m << " n=" << n;
    }
  }
}

TEST(DctBasis, IsOrthonormal) {
  for (uint32_t n : {1u, 2u, 5u, 16u, 203u}) {
    std::vector<float> b(size_t(n) * n);
    tdct::dct_basis(n, n, b.data());
    for (uint32_t c = 0; c < n; ++c)
      for (uint32_t d = c; d < n; d += (n > 50 ? 13 : 1)) {
        double dot = 0;
        for (uint32_t f = 0; f < n; ++f) dot += double(b[f * n + c]) * b[f * n + d];
        EXPECT_NEAR(dot, c == d ? 1.0 : 0.0, 2e-6) << "n=" << n << " c=" << c << " d=" << d;
      }
  }
}

TEST(DctBasis, SynthesisInvertsTheTextbookDctII) {
  for (uint32_t n : {1u, 3u, 8u, 31u, 204u}) {
    std::vector<double> x(n), spectrum(n);
    for (uint32_t f = 0; f < n; ++f) x[f] = std::sin(0.37 * f) + 0.01 * f * f / n - 0.5;
    // X[c] = alpha_c sum_f x[f] cos(pi (2f+1) c / 2n), computed the slow way.
    for (uint32_t c = 0; c < n; ++c) {
      double alpha = c == 0 ? std::sqrt(1.0 / n) : std::sqrt(2.0 / n), sum = 0;
      for (uint32_t f = 0; f < n; ++f) sum += x[f] * std::cos(kPi * (2.0 * f + 1) * c / (2.0 * n));
      spectrum[c] = alpha * sum;
    }
    std::vector<float> b(size_t(n) * n);
    tdct::dct_basis(n, n, b.data());
    for (uint32_t f = 0; f < n; ++f) {
      double y = 0;
      for (uint32_t c = 0; c < n; ++c) y += double(b[f * n + c]) * spectrum[c];
      EXPECT_NEAR(y, x[f], 1e-5) << "n=" << n << " f=" << f;
    }
  }
}

TEST(DctBasis, FirstColumnsAreAPrefixOfTheFullBasis) {
  const uint32_t n = 50, columns = 7;
  std::vector<float> full(n * n), part(n * columns);
  tdct::dct_basis(n, n, full.data());
  tdct::dct_basis(n, columns, part.data());
  for (uint32_t f = 0; f < n; ++f)
    for (uint32_t c = 0; c < columns; ++c) EXPECT_EQ(part[f * columns + c], full[f * n + c]);
}

// The decoders' and the encoder caches' table form must give the direct evaluation's floats bit for bit.
TEST(DctBasis, ScratchTableFormIsBitIdentical) {
  for (uint32_t n = 1; n <= 300; n += (n < 40 ? 1 : 17)) {
    for (uint32_t columns : {n, (n + 1) / 2, 1u}) {
      std::vector<float> direct(size_t(n) * columns), table(size_t(n) * columns);
      std::vector<double> cosines(4 * size_t(n));
      tdct::dct_basis(n, columns, direct.data());
      tdct::dct_basis_with_scratch(n, columns, cosines.data(), table.data());
      for (size_t i = 0; i < direct.size(); ++i)
        ASSERT_EQ(direct[i], table[i]) << "n=" << n << " columns=" << columns << " entry " << i;
    }
  }
  for (uint32_t n : {1024u, 4096u}) {
    std::vector<float> direct(size_t(n) * 9), table(size_t(n) * 9);
    std::vector<double> cosines(4 * size_t(n));
    tdct::dct_basis(n, 9, direct.data());
    tdct::dct_basis_with_scratch(n, 9, cosines.data(), table.data());
    EXPECT_EQ(direct, table) << "n=" << n;
  }
}

}  // namespace
