#include "coded_basis.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "common/parallel.h"
#include "tdct_format.h"
#include "tdct_syntax.h"

namespace tdct {

CodedBlockBasis principal_basis(const double* block, size_t width, uint32_t n, double reference_step) {
  // The n x n Gram matrix of the frames, each entry summed in column order (rows on threads: the same doubles
  // whatever the thread count).
  Eigen::MatrixXd gram(n, n);
  parallel_for(n, 1, [&](size_t begin, size_t end) {
    for (size_t a = begin; a < end; ++a)
      for (size_t b = 0; b <= a; ++b) {
        const double* ra = block + a * width;
        const double* rb = block + b * width;
        double sum = 0;
        for (size_t i = 0; i < width; ++i) sum += ra[i] * rb[i];
        gram(Eigen::Index(a), Eigen::Index(b)) = sum;
      }
  });
  for (uint32_t a = 0; a < n; ++a)
    for (uint32_t b = a + 1; b < n; ++b) gram(a, b) = gram(b, a);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(gram);
  CodedBlockBasis basis;
  basis.n = n;
  basis.exponents.assign(n, 0);
  basis.q.assign(size_t(n) * n, 0);
  basis.table.assign(size_t(n) * n, 0.0f);
  // A component's error du costs |du|^2 S^2 in the trajectories (S^2 its eigenvalue); quantising its `width`
  // coefficients at the reference step costs about width * step^2 / 12. A step d = g step sqrt(width / n) / S gives
  // (n d^2 / 12) S^2 = g^2 times that. g = 1/8 (1/64 of the coefficients' error) costs a few more basis bytes than
  // g = 1/2 and keeps the search's transform-domain error estimate honest (at g = 1/2 the generated Dance-size
  // sequence's basis looked smaller on the search's estimate and came out 4.7 % larger after rate control). Steps
  // are powers of two, at least 2^-6 of the unit vector's scale and fine enough to keep |q| < 2^24.
  constexpr double kGain = 0.125;
  constexpr int kMinExponent = 6, kMaxExponent = 23;
  for (uint32_t k = 0; k < n; ++k) {
    const Eigen::Index column = Eigen::Index(n - 1 - k);  // the solver sorts eigenvalues increasingly
    Eigen::VectorXd u = solver.eigenvectors().col(column);
    Eigen::Index largest = 0;
    for (Eigen::Index l = 1; l < u.size(); ++l)
      if (std::fabs(u(l)) > std::fabs(u(largest))) largest = l;
    if (u(largest) < 0) u = -u;
    const double singular = std::sqrt(std::max(solver.eigenvalues()(column), 0.0));
    const double step = singular > 0 ? kGain * reference_step * std::sqrt(double(width) / n) / singular : 1.0;
    int exponent = step > 0 ? int(std::ceil(-std::log2(step))) : kMaxExponent;
    exponent = std::min(std::max(exponent, kMinExponent), kMaxExponent);
    basis.exponents[k] = uint8_t(exponent);
    for (uint32_t l = 0; l < n; ++l) {
      const int32_t q = int32_t(std::llround(std::ldexp(u(Eigen::Index(l)), exponent)));
      basis.q[size_t(k) * n + l] = q;
      basis.table[size_t(l) * n + k] = basis_value(q, uint32_t(exponent));
    }
  }
  return basis;
}

void project_on_basis(const CodedBlockBasis& basis, double* block, size_t width) {
  const uint32_t n = basis.n;
  Eigen::MatrixXd b(n, n);
  for (uint32_t l = 0; l < n; ++l)
    for (uint32_t k = 0; k < n; ++k) b(l, k) = double(basis.table[size_t(l) * n + k]);
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(b);
  // Columns on threads, each solved alone: the same doubles whatever the thread count.
  constexpr size_t kColumns = 256;
  parallel_for((width + kColumns - 1) / kColumns, 1, [&](size_t begin, size_t end) {
    Eigen::MatrixXd r(n, kColumns);
    for (size_t t = begin; t < end; ++t) {
      const size_t i0 = t * kColumns, count = std::min(kColumns, width - i0);
      r.resize(n, Eigen::Index(count));
      for (uint32_t l = 0; l < n; ++l)
        for (size_t i = 0; i < count; ++i) r(l, Eigen::Index(i)) = block[size_t(l) * width + i0 + i];
      const Eigen::MatrixXd x = lu.solve(r);
      for (uint32_t k = 0; k < n; ++k)
        for (size_t i = 0; i < count; ++i) block[size_t(k) * width + i0 + i] = x(k, Eigen::Index(i));
    }
  });
}

}  // namespace tdct
