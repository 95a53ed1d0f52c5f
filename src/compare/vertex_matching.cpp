#include "vertex_matching.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace tdct::compare {
namespace {

// Points of frame 0 bucketed in cubic cells.
class Grid {
 public:
  explicit Grid(const Trajectories& t) : t_(t) {
    for (int c = 0; c < 3; ++c) {
      lo_[c] = std::numeric_limits<double>::infinity();
      double hi = -lo_[c];
      for (size_t v = 0; v < t.vertices; ++v) {
        lo_[c] = std::min(lo_[c], at(v)[c]);
        hi = std::max(hi, at(v)[c]);
      }
      extent_[c] = hi - lo_[c];
    }
    const double largest = std::max({extent_[0], extent_[1], extent_[2]});
    // About two points per cell on a surface-like cloud; at most 256 cells per axis.
    cell_ = largest > 0 ? largest / std::clamp(std::sqrt(double(t.vertices) / 2), 1.0, 256.0) : 1.0;
    for (int c = 0; c < 3; ++c) dims_[c] = std::min<long>(256, long(extent_[c] / cell_) + 1);
    start_.assign(size_t(dims_[0] * dims_[1] * dims_[2]) + 1, 0);
    std::vector<size_t> cell_of(t.vertices);
    for (size_t v = 0; v < t.vertices; ++v) {
      long ix, iy, iz;
      cell_coords(at(v), ix, iy, iz);
      cell_of[v] = index(ix, iy, iz);
      ++start_[cell_of[v] + 1];
    }
    for (size_t i = 1; i < start_.size(); ++i) start_[i] += start_[i - 1];
    points_.resize(t.vertices);
    std::vector<size_t> fill(start_.begin(), start_.end() - 1);
    for (size_t v = 0; v < t.vertices; ++v) points_[fill[cell_of[v]]++] = uint32_t(v);  // ascending per cell
  }

  uint32_t nearest(const Trajectories& from, size_t v) const {
    const double* query = &from.xyz[v * from.frames * 3];
    long qx, qy, qz;
    cell_coords(query, qx, qy, qz);
    double best = std::numeric_limits<double>::infinity();
    uint32_t best_index = 0;
    const long max_ring = std::max({dims_[0], dims_[1], dims_[2]});
    for (long ring = 0; ring <= max_ring; ++ring) {
      // The cells at Chebyshev distance exactly `ring`: whole z columns on the x/y border, else the two z caps.
      for (long x = std::max(0L, qx - ring); x <= std::min(dims_[0] - 1, qx + ring); ++x)
        for (long y = std::max(0L, qy - ring); y <= std::min(dims_[1] - 1, qy + ring); ++y) {
          const bool border = std::labs(x - qx) == ring || std::labs(y - qy) == ring;
          const long step = border ? 1 : std::max(1L, 2 * ring);
          for (long z = qz - ring; z <= qz + ring; z += step) {
            if (z < 0 || z >= dims_[2]) continue;
            const size_t cell = index(x, y, z);
            for (size_t i = start_[cell]; i < start_[cell + 1]; ++i) {
              const uint32_t candidate = points_[i];
              const double d = trajectory_distance(query, &t_.xyz[candidate * t_.frames * 3], best);
              if (d < best || (d == best && candidate < best_index)) {
                best = d;
                best_index = candidate;
              }
            }
          }
        }
      // Cells beyond this ring are at least ring * cell_ away from the query in frame 0 alone.
      const double reach = double(ring) * cell_;
      if (best <= reach * reach) break;
    }
    return best_index;
  }

 private:
  const double* at(size_t v) const { return &t_.xyz[v * t_.frames * 3]; }

  void cell_coords(const double* p, long& ix, long& iy, long& iz) const {
    long* out[3] = {&ix, &iy, &iz};
    for (int c = 0; c < 3; ++c) {
      const double u = std::floor((p[c] - lo_[c]) / cell_);
      *out[c] = std::clamp(std::isfinite(u) ? long(std::clamp(u, -1e9, 1e9)) : 0L, 0L, dims_[c] - 1);
    }
  }

  size_t index(long x, long y, long z) const { return size_t((x * dims_[1] + y) * dims_[2] + z); }

  // Sum over frames of squared distances; stops early once it exceeds `bound`.
  double trajectory_distance(const double* a, const double* b, double bound) const {
    double sum = 0;
    for (size_t i = 0; i < t_.frames * 3; i += 3) {
      const double dx = a[i] - b[i], dy = a[i + 1] - b[i + 1], dz = a[i + 2] - b[i + 2];
      sum += dx * dx + dy * dy + dz * dz;
      if (sum > bound) return sum;
    }
    return sum;
  }

  const Trajectories& t_;
  double lo_[3], extent_[3], cell_ = 1;
  long dims_[3] = {1, 1, 1};
  std::vector<size_t> start_;
  std::vector<uint32_t> points_;
};

}  // namespace

std::vector<uint32_t> match_trajectories(const Trajectories& from, const Trajectories& to) {
  if (to.vertices == 0) throw std::invalid_argument("match_trajectories: no vertices to match against");
  if (from.frames != to.frames) throw std::invalid_argument("match_trajectories: frame counts differ");
  const Grid grid(to);
  std::vector<uint32_t> match(from.vertices);
  for (size_t v = 0; v < from.vertices; ++v) match[v] = grid.nearest(from, v);
  return match;
}

}  // namespace tdct::compare
