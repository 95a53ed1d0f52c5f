#include "affine_fit.h"

namespace tdct {

AffineSolver::AffineSolver(const AffineNormalMatrix& normal) {
  identity_term_ = Affine34::Zero();
  if (normal.count == 0) {  // an empty set: the identity map
    inverse_ = Eigen::Matrix4d::Identity();
    identity_term_.block<3, 3>(0, 0) = Eigen::Matrix3d::Identity();
    return;
  }
  const Eigen::Matrix4d& m = normal.m;
  const double n = normal.count;
  // Scatter of the points about their mean: trace(sum d d^T) - n |mean|^2.
  Eigen::Vector3d sum = m.block<3, 1>(0, 3);
  double scatter = m.block<3, 3>(0, 0).trace() - sum.squaredNorm() / n;
  if (!(scatter > 0)) scatter = 0;
  lambda_ = 1e-6 * scatter + 1e-12 * n;
  Eigen::Matrix4d regularised = m;
  for (int i = 0; i < 3; ++i) regularised(i, i) += lambda_;
  inverse_ = regularised.ldlt().solve(Eigen::Matrix4d::Identity());
  Affine34 identity = Affine34::Zero();
  identity.block<3, 3>(0, 0) = lambda_ * Eigen::Matrix3d::Identity();
  identity_term_ = identity * inverse_;
}

Affine34 AffineSolver::solve(const Affine34& b) const { return b * inverse_ + identity_term_; }

}  // namespace tdct
