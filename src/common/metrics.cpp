// METRICS.md's measures (metrics.h); compiled with TDCT_FP_FLAGS (no contraction) for the same bits everywhere.
#include "common/metrics.h"

namespace tdct::metrics {

template <typename T>
double BoundingBox<T>::diagonal() const {
  if (empty) return 0;
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    const T extent = hi[a] - lo[a];
    d2 += double(extent) * double(extent);
  }
  return std::sqrt(d2);
}

template <typename T>
BoundingBox<T> bounding_box(const T* xyz, size_t points, size_t stride) {
  BoundingBox<T> box;
  if (points == 0) return box;
  box.empty = false;
  for (int a = 0; a < 3; ++a) box.lo[a] = box.hi[a] = xyz[a];
  for (size_t v = 0; v < points; ++v)
    for (int a = 0; a < 3; ++a) {
      box.lo[a] = std::min(box.lo[a], xyz[v * stride + size_t(a)]);
      box.hi[a] = std::max(box.hi[a], xyz[v * stride + size_t(a)]);
    }
  return box;
}

template struct BoundingBox<float>;
template struct BoundingBox<double>;
template BoundingBox<float> bounding_box(const float*, size_t, size_t);
template BoundingBox<double> bounding_box(const double*, size_t, size_t);

double frame_rmse(double squared_error_sum, size_t vertices) {
  return vertices ? std::sqrt(squared_error_sum / double(vertices)) : 0.0;
}

double mean_frame_rmse(const std::vector<double>& frame_rmses) {
  double sum = 0;
  for (double r : frame_rmses) sum += r;
  return frame_rmses.empty() ? 0.0 : sum / double(frame_rmses.size());
}

double PositionErrors::rmse() const {
  std::vector<double> frames;
  frames.reserve(frame_squared_.size());
  for (double s : frame_squared_) frames.push_back(frame_rmse(s, vertices_));
  return mean_frame_rmse(frames);
}

double PositionErrors::kg_percent(double squared_error, double squared_spread) {
  return squared_spread > 0 ? 100 * std::sqrt(squared_error / squared_spread) : 0;
}

}  // namespace tdct::metrics
