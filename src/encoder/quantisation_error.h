// The squared error of uniform dead-zone quantisation of DCT coefficients (the basis is orthonormal, so it is
// the squared reconstruction error), and the bisection that finds the largest step within an error budget.
#pragma once
#include <cstddef>
#include <vector>

namespace tdct {

// sum over c, in order from +0, of (|c| - m * step)^2, m = floor(min(|c| * (1 / step) + rounding, kMaxQuantized)).
// The definition: the other functions here give the same doubles.
double squared_error(const std::vector<double>& coefficients, double step, double rounding);

// squared_error() at eight steps in one pass over the coefficients (each lane the same operations in the same
// order; AVX2 where the CPU has it, else plain code).
constexpr int kErrorLanes = 8;
void squared_errors(const std::vector<double>& coefficients, const double (&steps)[kErrorLanes], double rounding,
                    double (&totals)[kErrorLanes]);
// The plain-code path of squared_errors() (what a CPU without AVX2 runs), for the tests.
void squared_errors_portable(const std::vector<double>& coefficients, const double (&steps)[kErrorLanes],
                             double rounding, double (&totals)[kErrorLanes]);

// The bisection on log(step) over [log min_step, log max_step], 24 halvings, keeping the lower bound `a` where
// squared_error(exp(mid)) <= budget (else the upper): returns exp(a). Three halvings per pass over the
// coefficients (the seven midpoints they may need, from the same bounds and formula as one at a time), so the
// result is that of the one-at-a-time bisection.
double largest_step_within(const std::vector<double>& coefficients, double min_step, double max_step, double rounding,
                           double budget);

}  // namespace tdct
