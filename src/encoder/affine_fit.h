// Least-squares affine maps y ~ L d + t over a set of points (eq. 1 and 2 of the paper), regularised
// towards the identity so that flat, collinear or single-vertex sets give a finite, sensible map.
#pragma once
#include <Eigen/Dense>

namespace tdct {

using Affine34 = Eigen::Matrix<double, 3, 4>;  // [L | t]

// Accumulates the frame-independent normal matrix of a point set: sum of [d;1][d;1]^T.
struct AffineNormalMatrix {
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  double count = 0;
  void add(const double d[3]) {
    Eigen::Vector4d h(d[0], d[1], d[2], 1.0);
    m.noalias() += h * h.transpose();
    count += 1;
  }
};

// Solves H = (B + lambda [I | 0]) (M + lambda E)^-1, E = diag(1, 1, 1, 0), for many right-hand sides B
// (one per frame) sharing the same point set. lambda is a tiny multiple of the set's own scatter, so
// well-spread sets are fitted essentially exactly while degenerate directions fall back to the identity.
class AffineSolver {
 public:
  explicit AffineSolver(const AffineNormalMatrix& normal);
  // B = sum of y [d;1]^T over the set.
  Affine34 solve(const Affine34& b) const;
  double lambda() const { return lambda_; }
  // The matrix P = (M + lambda E)^-1 and the identity term lambda [I|0] P, for callers that apply it themselves.
  const Eigen::Matrix4d& inverse() const { return inverse_; }
  const Affine34& identity_term() const { return identity_term_; }

 private:
  Eigen::Matrix4d inverse_;
  Affine34 identity_term_;
  double lambda_ = 0;
};

}  // namespace tdct
