// The encoder's step search (quantisation_error.h) against its one-step-at-a-time definition: every lane and
// path bit-identical, and the three-halvings-per-pass bisection equal to the plain 24-halving one.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "common/parallel.h"
#include "quantisation_error.h"

namespace {

std::vector<double> coefficients(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<double> c(n);
  // Mostly small (the high bands), some large, a few exact zeros, negative zero, and a value near the limit.
  for (double& x : c) x = uniform(rng) < 0.05 ? 0.0 : normal(rng) * std::exp(6.0 * uniform(rng) - 4.0);
  c[1] = -0.0;
  c[2] = 3e8;
  return c;
}

TEST(QuantisationError, EveryLaneAndPathEqualsTheOneStepDefinition) {
  // 300007 coefficients: above 2^18, where two threads take four lanes each.
  tdct::ScopedThreadCount two_threads(2);
  for (uint32_t seed : {1u, 2u, 3u, 4u}) {
    const std::vector<double> c = coefficients(seed == 4 ? 300007 : 20011, seed);
    for (double rounding : {0.5, 0.4, 0.0}) {
      double steps[tdct::kErrorLanes];
      for (int k = 0; k < tdct::kErrorLanes; ++k) steps[k] = std::exp(-9.0 + 1.7 * k + 0.01 * seed);
      double lanes[tdct::kErrorLanes], portable[tdct::kErrorLanes];
      tdct::squared_errors(c, steps, rounding, lanes);
      tdct::squared_errors_portable(c, steps, rounding, portable);
      for (int k = 0; k < tdct::kErrorLanes; ++k) {
        const double expected = tdct::squared_error(c, steps[k], rounding);
        EXPECT_EQ(lanes[k], expected) << "lane " << k << " rounding " << rounding;
        EXPECT_EQ(portable[k], expected) << "lane " << k << " rounding " << rounding;
      }
    }
  }
}

// The bisection as it was written before the passes were merged.
double one_halving_at_a_time(const std::vector<double>& c, double min_step, double max_step, double rounding,
                             double budget) {
  double a = std::log(min_step), b = std::log(max_step);
  for (int it = 0; it < 24; ++it) {
    const double mid = 0.5 * (a + b);
    if (tdct::squared_error(c, std::exp(mid), rounding) <= budget) a = mid; else b = mid;
  }
  return std::exp(a);
}

TEST(QuantisationError, MergedBisectionEqualsOneHalvingAtATime) {
  for (uint32_t seed : {4u, 5u}) {
    const std::vector<double> c = coefficients(5003, seed);
    for (double budget : {1e-9, 1e-3, 1.0, 50.0, 1e6, 1e30}) {
      for (double rounding : {0.5, 0.4}) {
        EXPECT_EQ(tdct::largest_step_within(c, 1e-7, 1.0, rounding, budget),
                  one_halving_at_a_time(c, 1e-7, 1.0, rounding, budget))
            << "seed " << seed << " budget " << budget << " rounding " << rounding;
      }
    }
  }
}

}  // namespace
