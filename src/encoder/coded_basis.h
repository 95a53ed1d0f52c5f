// A temporal basis coded in the stream (format 2.1, kTransformCodedBasis): the principal components of a block's
// residual trajectories, quantised, in place of the DCT. Trajectories that share a few temporal shapes (a cyclic
// gait) put their energy in a few components where the DCT spreads it over many bands.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace tdct {

struct CodedBlockBasis {
  uint32_t n = 0;                  // the block's frames; n components (the basis is square)
  std::vector<uint8_t> exponents;  // component k's values are float(q) * 2^-exponents[k]
  std::vector<int32_t> q;          // component k's quantised values at [k * n], frame order
  std::vector<float> table;        // the dequantised basis as the decoder holds it: frame f's entries at [f * n]
};

// The eigenvectors of R R^T (R: the block's n x width residual, row l = frame l, at `block`), by decreasing
// eigenvalue, each quantised with a power-of-two step that makes its error in the synthesised trajectories
// about 1/64 of what quantising its coefficients at `reference_step` costs (the step scales with the component's
// singular value). Deterministic: the same doubles give the same basis (each vector's sign fixed by its largest
// entry). Requires 1 <= n <= width.
CodedBlockBasis principal_basis(const double* block, size_t width, uint32_t n, double reference_step);

// The block's coefficients on the quantised basis, in place of its residual: x = B^-1 R, so that the decoder's
// synthesis B x gives back R up to the coefficients' own quantisation.
void project_on_basis(const CodedBlockBasis& basis, double* block, size_t width);

}  // namespace tdct
