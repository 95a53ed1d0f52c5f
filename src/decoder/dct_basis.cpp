#include "dct_basis.h"

#include <cmath>

namespace tdct {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Taylor polynomials on [0, pi/4], Horner form; terms up to x^18 / x^19 keep the error below 1e-17.
double cos_poly(double x) {
  double x2 = x * x;
  double r = 1.0 / 6402373705728000.0;  // 1/18!
  r = r * x2 - 1.0 / 20922789888000.0;  // 1/16!
  r = r * x2 + 1.0 / 87178291200.0;
  r = r * x2 - 1.0 / 479001600.0;
  r = r * x2 + 1.0 / 3628800.0;
  r = r * x2 - 1.0 / 40320.0;
  r = r * x2 + 1.0 / 720.0;
  r = r * x2 - 1.0 / 24.0;
  r = r * x2 + 1.0 / 2.0;
  return 1.0 - r * x2;
}

double sin_poly(double x) {
  double x2 = x * x;
  double r = 1.0 / 121645100408832000.0;  // 1/19!
  r = r * x2 - 1.0 / 355687428096000.0;   // 1/17!
  r = r * x2 + 1.0 / 1307674368000.0;
  r = r * x2 - 1.0 / 6227020800.0;
  r = r * x2 + 1.0 / 39916800.0;
  r = r * x2 - 1.0 / 362880.0;
  r = r * x2 + 1.0 / 5040.0;
  r = r * x2 - 1.0 / 120.0;
  r = r * x2 + 1.0 / 6.0;
  return x - r * x2 * x;
}

}  // namespace

double reproducible_cos_pi(uint64_t m, uint32_t n) {
  // The angle is m quarter-turn units of size n: reduce exactly in integers.
  const uint64_t quarter = n, full = 4ull * n;
  uint64_t r = m % full;
  uint64_t quadrant = r / quarter;
  uint64_t within = r - quadrant * quarter;  // angle within the quadrant, in [0, n)
  // cos(q * pi/2 + a): q=0 cos a, q=1 -sin a, q=2 -cos a, q=3 sin a.
  bool use_sin = (quadrant & 1) != 0;
  bool negate = quadrant == 1 || quadrant == 2;
  // Fold a > pi/4 onto pi/2 - a, swapping sin and cos; 2*within > n means a > pi/4.
  if (2 * within > quarter) {
    within = quarter - within;
    use_sin = !use_sin;
  }
  double x = double(within) * (kPi / (2.0 * double(n)));
  double value = use_sin ? sin_poly(x) : cos_poly(x);
  return negate ? -value : value;
}

void dct_basis_with_scratch(uint32_t n, uint32_t columns, double* cosines, float* basis) {
  for (uint32_t m = 0; m < 4 * n; ++m) cosines[m] = reproducible_cos_pi(m, n);
  const double alpha0 = std::sqrt(1.0 / double(n));
  const double alpha = std::sqrt(2.0 / double(n));
  const uint64_t period = 4 * uint64_t(n);
  for (uint32_t f = 0; f < n; ++f) {
    // (2f + 1) c mod 4n, stepped by 2f + 1 per column (no division per entry).
    const uint64_t stride = (2 * uint64_t(f) + 1) % period;
    uint64_t m = 0;
    for (uint32_t c = 0; c < columns; ++c) {
      const double a = c == 0 ? alpha0 : alpha;
      basis[size_t(f) * columns + c] = float(a * cosines[m]);
      m += stride;
      if (m >= period) m -= period;
    }
  }
}

void dct_basis(uint32_t n, uint32_t columns, float* basis) {
  // Direct evaluation, no scratch: the decoder objects allocate nothing (see dct_basis_with_scratch for speed).
  const double alpha0 = std::sqrt(1.0 / double(n));
  const double alpha = std::sqrt(2.0 / double(n));
  for (uint32_t f = 0; f < n; ++f) {
    for (uint32_t c = 0; c < columns; ++c) {
      double a = c == 0 ? alpha0 : alpha;
      basis[size_t(f) * columns + c] = float(a * reproducible_cos_pi(uint64_t(2 * f + 1) * c, n));
    }
  }
}

}  // namespace tdct
