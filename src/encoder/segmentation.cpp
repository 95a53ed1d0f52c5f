#include "segmentation.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>

#include "affine_fit.h"
#include "common/parallel.h"

namespace tdct {
namespace {

// splitmix64: a fixed, portable generator (std:: distributions differ between standard libraries).
struct SplitMix64 {
  uint64_t state;
  uint64_t next() {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }
};

// Squared distance with eight independent partial sums: vectorisable without reassociating anything (the AVX2
// clone keeps the eight sums in one register; same floats). Under ThreadSanitizer the clones are left out: their
// ifunc resolver runs before the sanitizer's runtime is set up and crashes the program at load.
#if defined(__SANITIZE_THREAD__)
#define TDCT_AVX2_CLONES
#else
#define TDCT_AVX2_CLONES __attribute__((target_clones("avx2", "default")))
#endif
TDCT_AVX2_CLONES
float squared_distance(const float* a, const float* b, size_t n) {
  float lane[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  size_t i = 0;
  for (; i + 8 <= n; i += 8)
    for (int l = 0; l < 8; ++l) {
      float d = a[i + l] - b[i + l];
      lane[l] += d * d;
    }
  float tail = 0;
  for (; i < n; ++i) {
    float d = a[i] - b[i];
    tail += d * d;
  }
  return ((lane[0] + lane[1]) + (lane[2] + lane[3])) + ((lane[4] + lane[5]) + (lane[6] + lane[7])) + tail;
}

// squared_distance(a0, b0, n) and squared_distance(a1, b1, n) at once: the same operations on each (eight lane
// sums, then the same reduction), in two independent chains that keep the adder busy; the same floats.
typedef float Float8 __attribute__((vector_size(32)));
TDCT_AVX2_CLONES
void squared_distance_pair(const float* a0, const float* b0, const float* a1, const float* b1, size_t n,
                           float out[2]) {
  Float8 lane0 = {0, 0, 0, 0, 0, 0, 0, 0}, lane1 = lane0;
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    Float8 x0, y0, x1, y1;
    std::memcpy(&x0, a0 + i, sizeof(x0));
    std::memcpy(&y0, b0 + i, sizeof(y0));
    std::memcpy(&x1, a1 + i, sizeof(x1));
    std::memcpy(&y1, b1 + i, sizeof(y1));
    const Float8 d0 = x0 - y0, d1 = x1 - y1;
    lane0 = lane0 + d0 * d0;
    lane1 = lane1 + d1 * d1;
  }
  float tail0 = 0, tail1 = 0;
  for (; i < n; ++i) {
    const float d0 = a0[i] - b0[i], d1 = a1[i] - b1[i];
    tail0 += d0 * d0;
    tail1 += d1 * d1;
  }
  out[0] = ((lane0[0] + lane0[1]) + (lane0[2] + lane0[3])) + ((lane0[4] + lane0[5]) + (lane0[6] + lane0[7])) + tail0;
  out[1] = ((lane1[0] + lane1[1]) + (lane1[2] + lane1[3])) + ((lane1[4] + lane1[5]) + (lane1[6] + lane1[7])) + tail1;
}

// For each point i in order whose cluster is dirty, sums[labels[i]][t] += x[i][t] for t in [t_begin, t_end): each
// sum on its own (the AVX2 clone converts and adds four at a time; same doubles), one call for all the points.
TDCT_AVX2_CLONES
void add_to_sums(double* sums, const float* x, const uint32_t* labels, const char* dirty, size_t n, size_t d,
                 size_t t_begin, size_t t_end) {
  for (size_t i = 0; i < n; ++i) {
    if (!dirty[labels[i]]) continue;
    double* sum = sums + size_t(labels[i]) * d;
    const float* p = x + i * d;
    for (size_t t = t_begin; t < t_end; ++t) sum[t] += double(p[t]);
  }
}

// The right-hand sides of the cluster fits for `count` (<= kRhsFrames) frames: for each vertex in order,
// B(frame, label) += y [d; 1]^T, i.e. B(r, c) += y[r] * d[c] (c < 3) and B(r, 3) += y[r] (= y[r] * 1, exactly).
// Stored per frame and cluster as four columns of four lanes (rows 0..2, a lane that stays 0), a column being
// one vector operation; each sum takes the same additions in the same order as element by element. Several
// frames per pass keep independent sums in flight (consecutive vertices often share a cluster).
constexpr int kRhsFrames = 4;
typedef double Double4 __attribute__((vector_size(32)));
TDCT_AVX2_CLONES
void accumulate_cluster_rhs(const double* const* frames, int count, const double* base, const uint32_t* labels,
                            uint32_t V, uint32_t k, double* sums) {
  for (uint32_t v = 0; v < V; ++v) {
    const double* d = base + size_t(v) * 3;
    const double d4[4] = {d[0], d[1], d[2], 1.0};
    for (int g = 0; g < count; ++g) {
      const double* y = frames[g] + size_t(v) * 3;
      const Double4 y4 = {y[0], y[1], y[2], 0.0};
      double* b = sums + (size_t(g) * k + labels[v]) * 16;
      for (int c = 0; c < 4; ++c) {
        Double4 column;
        std::memcpy(&column, b + c * 4, sizeof(column));
        const Double4 dc = {d4[c], d4[c], d4[c], d4[c]};
        column = column + y4 * dc;
        std::memcpy(b + c * 4, &column, sizeof(column));
      }
    }
  }
}

void normalise(const Normalisation& norm, const float* x, double out[3]) {
  for (int a = 0; a < 3; ++a) out[a] = (double(x[a]) - norm.center[a]) / norm.scale;
}

}  // namespace

Adjacency Adjacency::from_triangles(uint32_t vertex_count, const std::vector<uint32_t>& triangles) {
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  edges.reserve(triangles.size() * 2);
  for (size_t t = 0; t + 2 < triangles.size(); t += 3) {
    for (int e = 0; e < 3; ++e) {
      uint32_t a = triangles[t + e], b = triangles[t + (e + 1) % 3];
      if (a == b) continue;
      edges.emplace_back(a, b);
      edges.emplace_back(b, a);
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  Adjacency adj;
  adj.offsets.assign(vertex_count + 1, 0);
  for (auto& e : edges) adj.offsets[e.first + 1]++;
  for (uint32_t v = 0; v < vertex_count; ++v) adj.offsets[v + 1] += adj.offsets[v];
  adj.neighbours.resize(edges.size());
  for (size_t i = 0; i < edges.size(); ++i) adj.neighbours[i] = edges[i].second;
  return adj;
}

void k_ring(const Adjacency& adjacency, uint32_t v, uint32_t rings, std::vector<uint32_t>& stamp, uint32_t epoch,
            std::vector<uint32_t>& out) {
  out.clear();
  out.push_back(v);
  stamp[v] = epoch;
  size_t ring_begin = 0;
  for (uint32_t r = 0; r < rings; ++r) {
    size_t ring_end = out.size();
    for (size_t i = ring_begin; i < ring_end; ++i) {
      uint32_t u = out[i];
      for (uint32_t e = adjacency.offsets[u]; e < adjacency.offsets[u + 1]; ++e) {
        uint32_t w = adjacency.neighbours[e];
        if (stamp[w] != epoch) {
          stamp[w] = epoch;
          out.push_back(w);
        }
      }
    }
    ring_begin = ring_end;
  }
}

std::vector<float> vertex_motion_features(const MeshSequence& seq, const Adjacency& adjacency, uint32_t rings,
                                          const Normalisation& norm, const std::vector<uint32_t>& frames,
                                          std::vector<double>* fit_error) {
  const uint32_t V = seq.vertex_count;
  const size_t T = frames.size(), dimension = 12 * T;
  std::vector<float> features(size_t(V) * dimension);
  // Vertex-major copy of the sampled frames, so that each neighbour's trajectory is contiguous.
  std::vector<double> trajectories(size_t(V) * T * 3);
  for (size_t i = 0; i < T; ++i) {
    const float* frame = seq.frame(frames[i]);
    for (uint32_t v = 0; v < V; ++v) normalise(norm, frame + size_t(v) * 3, &trajectories[(size_t(v) * T + i) * 3]);
  }
  if (fit_error) fit_error->assign(V, 0.0);
  // Vertices on threads: each one's fit reads only the input.
  parallel_for(V, 64, [&](size_t v_begin, size_t v_end) {
    std::vector<uint32_t> stamp(V, 0), ring;
    std::vector<double> accumulated(T * 12);
    for (uint32_t v = uint32_t(v_begin); v < v_end; ++v) {
      k_ring(adjacency, v, rings, stamp, v + 1, ring);
      AffineNormalMatrix normal;
      for (uint32_t u : ring) {
        double d[3];
        normalise(norm, seq.frame(0) + size_t(u) * 3, d);
        normal.add(d);
      }
      AffineSolver solver(normal);
      // A_f = sum_u y_{f,u} (P [d_u; 1])^T + identity term: accumulate rank-one updates per neighbour.
      std::fill(accumulated.begin(), accumulated.end(), 0.0);
      for (uint32_t u : ring) {
        double d[3];
        normalise(norm, seq.frame(0) + size_t(u) * 3, d);
        Eigen::Vector4d p = solver.inverse() * Eigen::Vector4d(d[0], d[1], d[2], 1.0);
        const double* y = &trajectories[size_t(u) * T * 3];
        for (size_t i = 0; i < T; ++i) {
          double* a = &accumulated[i * 12];
          for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 4; ++c) a[r * 4 + c] += y[i * 3 + r] * p[c];
        }
      }
      float* out = &features[size_t(v) * dimension];
      for (size_t i = 0; i < T; ++i)
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 4; ++c)
            out[i * 12 + r * 4 + c] = float(accumulated[i * 12 + r * 4 + c] + solver.identity_term()(r, c));
      if (fit_error) {
        double sum = 0;
        for (uint32_t u : ring) {
          double d[3];
          normalise(norm, seq.frame(0) + size_t(u) * 3, d);
          const double* y = &trajectories[size_t(u) * T * 3];
          for (size_t i = 0; i < T; ++i)
            for (int r = 0; r < 3; ++r) {
              const float* a = out + i * 12 + r * 4;
              double e = a[0] * d[0] + a[1] * d[1] + a[2] * d[2] + a[3] - y[i * 3 + r];
              sum += e * e;
            }
        }
        (*fit_error)[v] = sum / (double(ring.size()) * double(T));
      }
    }
  });
  return features;
}

std::vector<uint32_t> kmeans(const float* x, size_t n, size_t d, uint32_t k, uint32_t max_iterations,
                             uint64_t seed) {
  std::vector<uint32_t> labels(n, 0);
  if (n == 0 || k <= 1) return labels;
  if (k > n) k = uint32_t(n);
  SplitMix64 rng{seed};
  std::vector<float> centers(size_t(k) * d);
  // Greedy k-means++ seeding: at each step draw a few candidates by D^2 sampling and keep the one that lowers
  // the potential most. Plain k-means++ too often seeds on outliers (e.g. vertices whose neighbourhood
  // straddles two motions) and then merges two true clusters.
  const int trials = 2 + int(std::log(double(k)));
  std::vector<double> nearest(n, std::numeric_limits<double>::infinity()), candidate(n), best_candidate(n);
  // The center each point is nearest to (the one whose distance is nearest[i]), for the pruning below.
  std::vector<uint32_t> owner(n, 0), candidate_owner(n), best_owner(n);
  auto seed_center = [&](uint32_t j, size_t pick) {
    std::copy(x + pick * d, x + (pick + 1) * d, centers.begin() + size_t(j) * d);
  };
  // Pruning by the triangle inequality, which changes no result: |x_i - y| >= |y - c_o| - |x_i - c_o| for the
  // point's nearest center c_o, so when |y - c_o| exceeds twice |x_i - c_o| (by 0.1 %, far above the rounding of
  // float distances, ~1e-5 relative), y is farther from x_i than c_o and its distance is not needed: the min
  // (or the strict less-than of the assignment) would keep c_o's anyway.
  constexpr double kPruneFactor = 2.002;
  // Loops over the points run on threads (each point's value depends on it alone); sums over the points stay
  // serial, in order.
  size_t pick = size_t(rng.next() % n);
  seed_center(0, pick);
  parallel_for(n, 256, [&](size_t b, size_t e) {
    for (size_t i = b; i < e; ++i) nearest[i] = squared_distance(x + i * d, x + pick * d, d);
  });
  std::vector<double> to_center(k);  // from the trial point to each center so far
  for (uint32_t j = 1; j < k; ++j) {
    double total = 0;
    for (double v : nearest) total += v;
    if (!(total > 0)) {  // every point coincides with a center: the remaining centers are duplicates
      seed_center(j, pick);
      continue;
    }
    double best_potential = std::numeric_limits<double>::infinity();
    size_t best_pick = 0;
    for (int t = 0; t < trials; ++t) {
      double r = rng.uniform() * total, cumulative = 0;
      size_t c = n - 1;
      for (size_t i = 0; i < n; ++i) {
        cumulative += nearest[i];
        if (cumulative > r && nearest[i] > 0) {
          c = i;
          break;
        }
      }
      for (uint32_t q = 0; q < j; ++q) to_center[q] = std::sqrt(double(squared_distance(x + c * d, &centers[size_t(q) * d], d)));
      parallel_for(n, 256, [&](size_t b, size_t e) {
        auto take = [&](size_t i, double distance) {
          candidate[i] = std::min(nearest[i], distance);
          candidate_owner[i] = distance < nearest[i] ? j : owner[i];
        };
        // Unpruned points two at a time (each point's result is its own).
        size_t pending = e;
        for (size_t i = b; i < e; ++i) {
          if (to_center[owner[i]] > kPruneFactor * std::sqrt(nearest[i])) {
            candidate[i] = nearest[i];
            candidate_owner[i] = owner[i];
            continue;
          }
          if (pending == e) {
            pending = i;
            continue;
          }
          float pair[2];
          squared_distance_pair(x + pending * d, x + c * d, x + i * d, x + c * d, d, pair);
          take(pending, pair[0]);
          take(i, pair[1]);
          pending = e;
        }
        if (pending != e) take(pending, squared_distance(x + pending * d, x + c * d, d));
      });
      double potential = 0;
      for (size_t i = 0; i < n; ++i) potential += candidate[i];
      if (potential < best_potential) {
        best_potential = potential;
        best_pick = c;
        best_candidate.swap(candidate);
        best_owner.swap(candidate_owner);
      }
    }
    pick = best_pick;
    seed_center(j, pick);
    nearest.swap(best_candidate);
    owner.swap(best_owner);
  }
  // Every point to its nearest center (the first of equals). nearest[i] is already its distance to owner[i]
  // (the center is a copy of the seeding point, the same floats); centers pruned as above are strictly farther.
  std::vector<double> between(size_t(k) * k);
  parallel_for(k, 4, [&](size_t b, size_t e) {
    for (size_t p = b; p < e; ++p)
      for (uint32_t q = 0; q < k; ++q)
        between[p * k + q] = std::sqrt(double(squared_distance(&centers[p * d], &centers[size_t(q) * d], d)));
  });
  parallel_for(n, 64, [&](size_t b, size_t e) {
    for (size_t i = b; i < e; ++i) {
      double best = std::numeric_limits<double>::infinity();
      const double reach = kPruneFactor * std::sqrt(nearest[i]);
      for (uint32_t j = 0; j < k; ++j) {
        double dist;
        if (j == owner[i])
          dist = nearest[i];
        else if (between[size_t(owner[i]) * k + j] > reach)
          continue;
        else
          dist = squared_distance(x + i * d, &centers[size_t(j) * d], d);
        if (dist < best) {
          best = dist;
          labels[i] = j;
        }
      }
      nearest[i] = best;
    }
  });

  // Hamerly: upper bound to the own center, lower bound to the second closest.
  std::vector<double> upper(n), lower(n, 0.0);
  for (size_t i = 0; i < n; ++i) upper[i] = std::sqrt(nearest[i]);
  std::vector<double> sums(size_t(k) * d), movement(k), half_gap(k), center_distance(size_t(k) * k);
  std::vector<double> center_squared(size_t(k) * k, 0.0);
  std::vector<uint32_t> members(k), previous_labels(n);
  std::vector<float> previous(centers.size());
  // Clusters whose members changed in the last assignment (all at first). Any other cluster has the same members
  // as before, so its sum (in point order), center and distances to other unchanged centers are the same floats:
  // they are kept instead of recomputed.
  std::vector<char> dirty(k, 1);
  for (uint32_t iteration = 0; iteration < max_iterations; ++iteration) {
    // Recompute the centers as their members' means (empty clusters keep their center).
    for (uint32_t j = 0; j < k; ++j)
      if (dirty[j]) std::fill(sums.begin() + long(size_t(j) * d), sums.begin() + long(size_t(j + 1) * d), 0.0);
    std::fill(members.begin(), members.end(), 0u);
    for (size_t i = 0; i < n; ++i) members[labels[i]]++;
    // Dimensions on threads: each sum still adds its points in order.
    parallel_for(d, 16, [&](size_t t_begin, size_t t_end) {
      add_to_sums(sums.data(), x, labels.data(), dirty.data(), n, d, t_begin, t_end);
    });
    previous = centers;
    double max_move = 0;
    for (uint32_t j = 0; j < k; ++j) {
      movement[j] = 0.0;
      if (!dirty[j]) continue;
      if (members[j])
        for (size_t t = 0; t < d; ++t) centers[size_t(j) * d + t] = float(sums[size_t(j) * d + t] / members[j]);
      movement[j] = std::sqrt(double(squared_distance(&centers[size_t(j) * d], &previous[size_t(j) * d], d)));
      max_move = std::max(max_move, movement[j]);
    }
    for (size_t i = 0; i < n; ++i) {
      upper[i] += movement[labels[i]];
      lower[i] -= max_move;
    }
    // The upper triangle (l > j) on threads where either center was recomputed, mirrored: (a - b)^2 and
    // (b - a)^2 are the same floats, so squared_distance() is symmetric exactly.
    parallel_for(k, 4, [&](size_t j_begin, size_t j_end) {
      for (size_t j = j_begin; j < j_end; ++j)
        for (uint32_t l = uint32_t(j) + 1; l < k; ++l)
          if (dirty[j] || dirty[l])
            center_squared[j * k + l] = double(squared_distance(&centers[j * d], &centers[size_t(l) * d], d));
    });
    for (size_t j = 0; j < k; ++j)
      for (size_t l = 0; l < j; ++l) center_squared[j * k + l] = center_squared[l * k + j];
    for (size_t j = 0; j < k; ++j) {
      double best = std::numeric_limits<double>::infinity();
      for (uint32_t l = 0; l < k; ++l)
        if (l != j) best = std::min(best, center_squared[j * k + l]);
      half_gap[j] = 0.5 * std::sqrt(best);
    }
    for (size_t i = 0; i < center_squared.size(); ++i) center_distance[i] = std::sqrt(center_squared[i]);
    previous_labels = labels;
    std::atomic<size_t> changed{0};
    parallel_for(n, 256, [&](size_t b, size_t e) {
      size_t changed_here = 0;
      for (size_t i = b; i < e; ++i) {
        double bound = std::max(half_gap[labels[i]], lower[i]);
        if (upper[i] <= bound) continue;
        upper[i] = std::sqrt(double(squared_distance(x + i * d, &centers[size_t(labels[i]) * d], d)));
        if (upper[i] <= bound) continue;
        double best = std::numeric_limits<double>::infinity(), second = best;
        uint32_t best_label = labels[i];
        const double* from_own = &center_distance[size_t(labels[i]) * k];
        // |x_i - c_j| >= |c_own - c_j| - |x_i - c_own|: a center provably farther than the second nearest so
        // far (margins far above float rounding) would change neither best nor second; skip its distance.
        auto skip = [&](uint32_t j) { return from_own[j] * (1 - 1e-4) - upper[i] * (1 + 1e-4) > second * (1 + 1e-3); };
        // Distances two at a time: with center j, the next center not skipped now is computed too. `second` only
        // falls, so a center skipped now stays skipped; one computed ahead is still tested when its turn comes
        // (and its distance dropped if skipped then), so best and second are those of one at a time.
        uint32_t ahead = k;
        double ahead_dist = 0;
        for (uint32_t j = 0; j < k; ++j) {
          if (skip(j)) continue;
          double dist;
          if (j == labels[i]) {
            dist = upper[i];  // just computed, the same value
          } else if (j == ahead) {
            dist = ahead_dist;
          } else {
            uint32_t next = j + 1;
            while (next < k && (next == labels[i] || skip(next))) ++next;
            if (next < k) {
              float pair[2];
              squared_distance_pair(x + i * d, &centers[size_t(j) * d], x + i * d, &centers[size_t(next) * d], d, pair);
              dist = std::sqrt(double(pair[0]));
              ahead = next;
              ahead_dist = std::sqrt(double(pair[1]));
            } else {
              dist = std::sqrt(double(squared_distance(x + i * d, &centers[size_t(j) * d], d)));
            }
          }
          if (dist < best || (dist == best && j < best_label)) {
            second = best;
            best = dist;
            best_label = j;
          } else if (dist < second) {
            second = dist;
          }
        }
        if (best_label != labels[i]) ++changed_here;
        labels[i] = best_label;
        upper[i] = best;
        lower[i] = second;
      }
      changed += changed_here;
    });
    std::fill(dirty.begin(), dirty.end(), 0);
    for (size_t i = 0; i < n; ++i)
      if (labels[i] != previous_labels[i]) dirty[labels[i]] = dirty[previous_labels[i]] = 1;
    if (changed == 0 && iteration > 0) break;
  }
  return labels;
}

NormalisedFrames NormalisedFrames::of(const MeshSequence& seq, const Normalisation& norm) {
  NormalisedFrames n;
  n.vertex_count = seq.vertex_count;
  n.frame_count = seq.frame_count;
  n.positions.resize(size_t(seq.frame_count) * seq.vertex_count * 3);
  parallel_for(seq.frame_count, 4, [&](size_t f_begin, size_t f_end) {
    for (size_t f = f_begin; f < f_end; ++f)
      for (uint32_t v = 0; v < seq.vertex_count; ++v)
        normalise(norm, seq.frame(uint32_t(f)) + size_t(v) * 3, &n.positions[(f * seq.vertex_count + v) * 3]);
  });
  return n;
}

std::vector<double> fit_cluster_maps(const NormalisedFrames& frames, const std::vector<uint32_t>& labels, uint32_t k) {
  const uint32_t V = frames.vertex_count, T = frames.frame_count - 1;
  std::vector<AffineNormalMatrix> normals(k);
  const double* base = frames.frame(0);
  for (uint32_t v = 0; v < V; ++v) normals[labels[v]].add(&base[size_t(v) * 3]);
  std::vector<AffineSolver> solvers;
  solvers.reserve(k);
  for (uint32_t c = 0; c < k; ++c) solvers.emplace_back(normals[c]);
  std::vector<double> maps(size_t(k) * T * 12);
  // Frames on threads: each frame's maps depend on that frame alone.
  parallel_for(T, 4, [&](size_t f_begin, size_t f_end) {
    std::vector<double> sums(size_t(kRhsFrames) * k * 16);
    for (uint32_t f0 = uint32_t(f_begin) + 1; f0 <= f_end; f0 += kRhsFrames) {
      const int count = int(std::min<size_t>(kRhsFrames, f_end + 1 - f0));
      const double* group[kRhsFrames];
      for (int g = 0; g < count; ++g) group[g] = frames.frame(f0 + uint32_t(g));
      std::fill(sums.begin(), sums.end(), 0.0);
      accumulate_cluster_rhs(group, count, base, labels.data(), V, k, sums.data());
      for (int g = 0; g < count; ++g) {
        const uint32_t f = f0 + uint32_t(g);
        for (uint32_t c = 0; c < k; ++c) {
          const double* b = &sums[(size_t(g) * k + c) * 16];
          Affine34 rhs;
          for (int r = 0; r < 3; ++r)
            for (int col = 0; col < 4; ++col) rhs(r, col) = b[col * 4 + r];
          Affine34 h = solvers[c].solve(rhs);
          double* out = &maps[(size_t(c) * T + (f - 1)) * 12];
          for (int r = 0; r < 3; ++r)
            for (int col = 0; col < 4; ++col) out[r * 4 + col] = h(r, col);
        }
      }
    }
  });
  return maps;
}

void refine_clusters(const NormalisedFrames& frames, const Adjacency& adjacency, uint32_t k, uint32_t iterations,
                     bool global_first_round, std::vector<uint32_t>& labels) {
  const uint32_t V = frames.vertex_count, T = frames.frame_count - 1;
  if (T == 0 || k <= 1) return;
  for (uint32_t it = 0; it < iterations; ++it) {
    std::vector<double> maps = fit_cluster_maps(frames, labels, k);
    std::vector<uint32_t> next = labels;
    std::atomic<size_t> changed{0};
    // Vertices on threads: each one's new label depends on the old labels and the maps only.
    parallel_for(V, 64, [&](size_t v_begin, size_t v_end) {
      std::vector<uint32_t> candidates;
      std::vector<double> trajectory(size_t(T) * 3);  // the vertex's frames 1..T, contiguous
      size_t changed_here = 0;
      for (uint32_t v = uint32_t(v_begin); v < v_end; ++v) {
        candidates.assign(1, labels[v]);
        if (it == 0 && global_first_round)
          for (uint32_t c = 0; c < k; ++c)
            if (c != labels[v]) candidates.push_back(c);
        for (uint32_t e = adjacency.offsets[v]; e < adjacency.offsets[v + 1]; ++e) {
          uint32_t c = labels[adjacency.neighbours[e]];
          if (std::find(candidates.begin(), candidates.end(), c) == candidates.end()) candidates.push_back(c);
        }
        if (candidates.size() == 1) continue;
        const double* d = frames.frame(0) + size_t(v) * 3;
        for (uint32_t f = 1; f <= T; ++f) {  // element by element: a 24-byte copy_n became a memmove call
          const double* y = frames.frame(f) + size_t(v) * 3;
          double* out = &trajectory[size_t(f - 1) * 3];
          out[0] = y[0];
          out[1] = y[1];
          out[2] = y[2];
        }
        double best = std::numeric_limits<double>::infinity();
        uint32_t best_label = labels[v];
        // A candidate's cost from frame f on: the sum over frames, in order, of its rows' squared errors, stopped
        // once at `limit` or above (the partial sums only grow, so such a candidate cannot be chosen).
        auto finish = [&](double cost, uint32_t f, const double* m, double limit) {
          for (const double* y = trajectory.data() + size_t(f - 1) * 3; f <= T && cost < limit; ++f, m += 12, y += 3)
            for (int r = 0; r < 3; ++r) {
              double e = m[r * 4] * d[0] + m[r * 4 + 1] * d[1] + m[r * 4 + 2] * d[2] + m[r * 4 + 3] - y[r];
              cost += e * e;
            }
          return cost;
        };
        // Candidates two at a time, in two independent chains of additions, each stopped at the best cost before
        // the pair: the second one's would be at most that, so it is computed at least as far as one at a time
        // computes it, and a cost it stops at or above cannot be chosen either way. Then chosen in order.
        size_t i = 0;
        for (; i + 1 < candidates.size(); i += 2) {
          const double limit = best;
          const double* ma = &maps[size_t(candidates[i]) * T * 12];
          const double* mb = &maps[size_t(candidates[i + 1]) * T * 12];
          double cost_a = 0, cost_b = 0;
          uint32_t f = 1;
          for (const double* y = trajectory.data(); f <= T && cost_a < limit && cost_b < limit;
               ++f, ma += 12, mb += 12, y += 3) {
            for (int r = 0; r < 3; ++r) {
              double ea = ma[r * 4] * d[0] + ma[r * 4 + 1] * d[1] + ma[r * 4 + 2] * d[2] + ma[r * 4 + 3] - y[r];
              double eb = mb[r * 4] * d[0] + mb[r * 4 + 1] * d[1] + mb[r * 4 + 2] * d[2] + mb[r * 4 + 3] - y[r];
              cost_a += ea * ea;
              cost_b += eb * eb;
            }
          }
          cost_a = finish(cost_a, f, ma, limit);
          cost_b = finish(cost_b, f, mb, limit);
          if (cost_a < best) {
            best = cost_a;
            best_label = candidates[i];
          }
          if (cost_b < best) {
            best = cost_b;
            best_label = candidates[i + 1];
          }
        }
        if (i < candidates.size()) {
          const double cost = finish(0.0, 1, &maps[size_t(candidates[i]) * T * 12], best);
          if (cost < best) {
            best = cost;
            best_label = candidates[i];
          }
        }

        if (best_label != labels[v]) ++changed_here;
        next[v] = best_label;
      }
      changed += changed_here;
    });
    labels.swap(next);
    if (changed == 0) break;
  }
}

}  // namespace tdct
