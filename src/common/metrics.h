// The error measures of /work/shared/docs/METRICS.md in one place, for the encoder's rate control, the converter's
// reported quality, the level-of-detail surface error and `gltf-tdct compare`. Each computes exactly what its
// callers computed before (same operations in the same order), so results and output bytes did not change.
// The arithmetic lives in metrics.cpp, compiled without floating-point contraction (TDCT_FP_FLAGS) like the
// encoder, so every caller gets the same bits on every architecture.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace tdct::metrics {

// The axis-aligned box of `points` xyz points, read every `stride` values (3 = packed; compare's vertex-major
// trajectories use 3 x frames to read frame 0). T is the data's own type: float data keeps float bounds.
template <typename T>
struct BoundingBox {
  T lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  bool empty = true;

  // METRICS.md's normaliser: the box diagonal, each extent taken in T and squared in double (0 when empty).
  double diagonal() const;
};

// The box of `points` xyz points read every `stride` values. Defined for float and double.
template <typename T>
BoundingBox<T> bounding_box(const T* xyz, size_t points, size_t stride = 3);

// The frame-0 bounding-box diagonal of xyz points (the frame METRICS.md normalises by).
template <typename T>
double bbox_diagonal(const T* xyz, size_t points, size_t stride = 3) {
  return bounding_box(xyz, points, stride).diagonal();
}

// Frame rmse: sqrt(sum over the frame's vertices of |x - y|^2 / V).
double frame_rmse(double squared_error_sum, size_t vertices);

// METRICS.md's rmse: the mean over frames of the frame rmse (summed in frame order, then divided once).
double mean_frame_rmse(const std::vector<double>& frame_rmses);

// Accumulates per-vertex squared errors in any order (frame-major or vertex-major); rmse() and max_error() are
// METRICS.md's rmse and max_err in model units, kg_percent() the Karni-Gotsman error when spreads were added.
class PositionErrors {
 public:
  PositionErrors(size_t vertices, size_t frames) : vertices_(vertices), frame_squared_(frames, 0.0) {}

  // One vertex of frame `frame`: its squared error |x - y|^2 and, for KG, its squared distance to the frame's
  // centroid |x - E(x)|^2.
  void add(size_t frame, double squared_error, double squared_spread = 0) {
    frame_squared_[frame] += squared_error;
    squared_error_ += squared_error;
    squared_spread_ += squared_spread;
    max_squared_ = std::max(max_squared_, squared_error);
  }

  double rmse() const;
  // sqrt is monotone and correctly rounded: the root of the largest square is the largest root.
  double max_error() const { return std::sqrt(max_squared_); }
  double squared_error() const { return squared_error_; }
  double squared_spread() const { return squared_spread_; }
  double kg_percent() const { return kg_percent(squared_error_, squared_spread_); }

  // KG = 100 * ||A - A'||_F / ||A - E(A)||_F from its two summed terms (0 when A does not spread).
  static double kg_percent(double squared_error, double squared_spread);

 private:
  size_t vertices_;
  std::vector<double> frame_squared_;
  double squared_error_ = 0, squared_spread_ = 0, max_squared_ = 0;
};

}  // namespace tdct::metrics
