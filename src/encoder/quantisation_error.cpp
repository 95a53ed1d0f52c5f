#include "quantisation_error.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "common/parallel.h"
#include "tdct_format.h"

namespace tdct {
namespace {

// The magnitude is below 2^30 (kMaxQuantized), so truncating through int32 or by rounding towards zero equals
// truncating through int64; the latter forms vectorise.
static_assert(format::kMaxQuantized < (int64_t(1) << 31), "magnitudes fit int32");

void squared_errors_plain(const double* coefficients, size_t n, const double* step, double rounding, double* total) {
  for (int k = 0; k < kErrorLanes; ++k) {
    const double inverse = 1.0 / step[k];
    double sum = 0;
    for (size_t i = 0; i < n; ++i) {
      const double a = std::fabs(coefficients[i]);
      const double magnitude = double(int64_t(std::min(a * inverse + rounding, double(format::kMaxQuantized))));
      const double e = a - magnitude * step[k];
      sum += e * e;
    }
    total[k] = sum;
  }
}

#if defined(__x86_64__)
// The same IEEE operations, four lanes per register (no contraction: TDCT_FP_FLAGS; explicit mul and add).
// min_pd(x, limit) = x < limit ? x : limit and std::min(x, limit) = limit < x ? limit : x agree for finite x.
__attribute__((target("avx2"))) void squared_errors_avx2(const double* coefficients, size_t n, const double* step,
                                                          double rounding, double* total) {
  const __m256d one = _mm256_set1_pd(1.0), r = _mm256_set1_pd(rounding);
  const __m256d limit = _mm256_set1_pd(double(format::kMaxQuantized));
  const __m256d step0 = _mm256_loadu_pd(step), step1 = _mm256_loadu_pd(step + 4);
  const __m256d inv0 = _mm256_div_pd(one, step0), inv1 = _mm256_div_pd(one, step1);
  constexpr int kTruncate = _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC;
  __m256d sum0 = _mm256_setzero_pd(), sum1 = _mm256_setzero_pd();
  for (size_t i = 0; i < n; ++i) {
    const __m256d a = _mm256_set1_pd(std::fabs(coefficients[i]));
    const __m256d m0 = _mm256_round_pd(_mm256_min_pd(_mm256_add_pd(_mm256_mul_pd(a, inv0), r), limit), kTruncate);
    const __m256d m1 = _mm256_round_pd(_mm256_min_pd(_mm256_add_pd(_mm256_mul_pd(a, inv1), r), limit), kTruncate);
    const __m256d e0 = _mm256_sub_pd(a, _mm256_mul_pd(m0, step0)), e1 = _mm256_sub_pd(a, _mm256_mul_pd(m1, step1));
    sum0 = _mm256_add_pd(sum0, _mm256_mul_pd(e0, e0));
    sum1 = _mm256_add_pd(sum1, _mm256_mul_pd(e1, e1));
  }
  _mm256_storeu_pd(total, sum0);
  _mm256_storeu_pd(total + 4, sum1);
}

// Four of the lanes (steps[0..3] -> totals[0..3]), the same operations per lane as above.
__attribute__((target("avx2"))) void squared_errors_avx2_four(const double* coefficients, size_t n, const double* step,
                                                               double rounding, double* total) {
  const __m256d one = _mm256_set1_pd(1.0), r = _mm256_set1_pd(rounding);
  const __m256d limit = _mm256_set1_pd(double(format::kMaxQuantized));
  const __m256d step0 = _mm256_loadu_pd(step);
  const __m256d inv0 = _mm256_div_pd(one, step0);
  constexpr int kTruncate = _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC;
  __m256d sum0 = _mm256_setzero_pd();
  for (size_t i = 0; i < n; ++i) {
    const __m256d a = _mm256_set1_pd(std::fabs(coefficients[i]));
    const __m256d m0 = _mm256_round_pd(_mm256_min_pd(_mm256_add_pd(_mm256_mul_pd(a, inv0), r), limit), kTruncate);
    const __m256d e0 = _mm256_sub_pd(a, _mm256_mul_pd(m0, step0));
    sum0 = _mm256_add_pd(sum0, _mm256_mul_pd(e0, e0));
  }
  _mm256_storeu_pd(total, sum0);
}
#endif

}  // namespace

double squared_error(const std::vector<double>& coefficients, double step, double rounding) {
  const double inverse = 1.0 / step;
  double total = 0;
  for (double c : coefficients) {
    const double magnitude = double(int64_t(std::min(std::fabs(c) * inverse + rounding, double(format::kMaxQuantized))));
    const double e = std::fabs(c) - magnitude * step;
    total += e * e;
  }
  return total;
}

void squared_errors(const std::vector<double>& coefficients, const double (&steps)[kErrorLanes], double rounding,
                    double (&totals)[kErrorLanes]) {
#if defined(__x86_64__)
  if (__builtin_cpu_supports("avx2")) {
    // Large arrays with a second thread free: lanes 0-3 and 4-7 on two threads (each lane's sum keeps its order).
    if (coefficients.size() >= (size_t(1) << 18) && thread_count() > 1) {
      std::vector<std::function<void()>> halves;
      for (int half = 0; half < 2; ++half)
        halves.emplace_back([&, half] {
          squared_errors_avx2_four(coefficients.data(), coefficients.size(), steps + 4 * half, rounding,
                                   totals + 4 * half);
        });
      parallel_invoke(halves);
      return;
    }
    squared_errors_avx2(coefficients.data(), coefficients.size(), steps, rounding, totals);
    return;
  }
#endif
  squared_errors_plain(coefficients.data(), coefficients.size(), steps, rounding, totals);
}

void squared_errors_portable(const std::vector<double>& coefficients, const double (&steps)[kErrorLanes],
                             double rounding, double (&totals)[kErrorLanes]) {
  squared_errors_plain(coefficients.data(), coefficients.size(), steps, rounding, totals);
}

double largest_step_within(const std::vector<double>& coefficients, double min_step, double max_step, double rounding,
                           double budget) {
  double a = std::log(min_step), b = std::log(max_step);
  for (int pass = 0; pass < 8; ++pass) {  // 8 x 3 = 24 halvings
    // Node 0 is the current bracket; node i has children 2i + 1 (error above budget: b = mid) and 2i + 2
    // (within: a = mid).
    double node_a[7], node_b[7], mids[7];
    node_a[0] = a;
    node_b[0] = b;
    for (int i = 0; i < 7; ++i) {
      mids[i] = 0.5 * (node_a[i] + node_b[i]);
      if (2 * i + 2 < 7) {
        node_a[2 * i + 1] = node_a[i], node_b[2 * i + 1] = mids[i];
        node_a[2 * i + 2] = mids[i], node_b[2 * i + 2] = node_b[i];
      }
    }
    double steps[kErrorLanes], totals[kErrorLanes];
    for (int i = 0; i < 7; ++i) steps[i] = std::exp(mids[i]);
    steps[7] = steps[0];  // the eighth lane is not needed
    squared_errors(coefficients, steps, rounding, totals);
    for (int i = 0, depth = 0; depth < 3; ++depth) {
      const bool within = totals[i] <= budget;
      if (within) a = mids[i]; else b = mids[i];
      i = 2 * i + (within ? 2 : 1);
    }
  }
  return std::exp(a);
}

}  // namespace tdct
