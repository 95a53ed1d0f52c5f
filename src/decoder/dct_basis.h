// The orthonormal DCT-II basis of length n, evaluated identically on every platform: the cosine is computed
// from an exact integer reduction of the angle and a fixed polynomial in IEEE double arithmetic, never from
// the platform's libm, whose last bits differ between implementations. The one definition of the basis: the
// encoders and both decoders build it here.
#pragma once
#include <cstdint>

namespace tdct {

// cos(pi * m / (2 n)) for integers m >= 0, n >= 1.
double reproducible_cos_pi(uint64_t m, uint32_t n);

// The first `columns` basis functions of the length-n DCT, sampled at every f < n:
// basis[f * columns + c] = alpha_c * cos(pi * (2 f + 1) * c / (2 n)), alpha_0 = sqrt(1/n), alpha_c = sqrt(2/n),
// rounded to float. Synthesis: x[f] = sum_c basis[f * columns + c] * X[c].
void dct_basis(uint32_t n, uint32_t columns, float* basis);

// dct_basis() with caller-provided scratch for the 4n distinct cosines (no allocation, for the decoders):
// reproducible_cos_pi(m, n) depends on m mod 4n only (it reduces m first), so each of the n * columns entries
// is a table lookup and the floats are those of the direct evaluation.
void dct_basis_with_scratch(uint32_t n, uint32_t columns, double* cosines /* 4n */, float* basis);

}  // namespace tdct
