// Motion-based segmentation (section 2.1 of the paper): per-vertex affine motion of each vertex's k-ring
// neighbourhood in every frame, stacked into one vector per vertex, clustered by k-means.
#pragma once
#include <cstdint>
#include <vector>

#include "common/mesh_sequence.h"

namespace tdct {

// Vertex adjacency of a triangle list, compressed rows; duplicate edges removed, sorted neighbours.
struct Adjacency {
  std::vector<uint32_t> offsets;  // vertex_count + 1
  std::vector<uint32_t> neighbours;
  static Adjacency from_triangles(uint32_t vertex_count, const std::vector<uint32_t>& triangles);
  uint32_t degree(uint32_t v) const { return offsets[v + 1] - offsets[v]; }
};

// Vertices within `rings` edges of v (v included), in BFS order. `stamp` is scratch of vertex_count entries,
// zero on the first call; `epoch` must differ on every call.
void k_ring(const Adjacency& adjacency, uint32_t v, uint32_t rings, std::vector<uint32_t>& stamp, uint32_t epoch,
            std::vector<uint32_t>& out);

// Normalised coordinates: (x - center) / scale, the frame in which affine maps are fitted and quantised.
struct Normalisation {
  double center[3] = {0, 0, 0};
  double scale = 1;
};

// A sequence in normalised coordinates, frame-major F x V x 3: computed once, read by every cluster fit.
struct NormalisedFrames {
  uint32_t vertex_count = 0, frame_count = 0;
  std::vector<double> positions;
  const double* frame(uint32_t f) const { return positions.data() + size_t(f) * vertex_count * 3; }
  static NormalisedFrames of(const MeshSequence& sequence, const Normalisation& norm);
};

// The per-vertex feature vectors alpha^v of the paper (12 affine coefficients per frame), for the frames
// listed in `frames` (1..F-1, possibly subsampled to bound memory). Row-major V x (12 * frames.size()).
// When fit_error is given it receives each vertex's mean squared fit residual over its neighbourhood: large
// where the neighbourhood straddles two motions, whose features are then unreliable outliers.
std::vector<float> vertex_motion_features(const MeshSequence& sequence, const Adjacency& adjacency,
                                          uint32_t rings, const Normalisation& norm,
                                          const std::vector<uint32_t>& frames,
                                          std::vector<double>* fit_error = nullptr);

// k-means with k-means++ seeding (deterministic for a seed) and Hamerly's bounds, which give the same
// result as Lloyd's algorithm with far fewer distance evaluations. Returns a label per point, in [0, k).
std::vector<uint32_t> kmeans(const float* points, size_t count, size_t dimension, uint32_t k,
                             uint32_t max_iterations, uint64_t seed);

// Least-squares cluster maps (eq. 2) in normalised coordinates, unquantised: K x (F-1) x 12 doubles
// (row-major [L | t] per frame, frames 1..F-1).
std::vector<double> fit_cluster_maps(const NormalisedFrames& frames, const std::vector<uint32_t>& labels, uint32_t k);

// Re-assigns every vertex to the cluster, among its own and its neighbours' (or among all clusters in the
// first round when global_first_round is set), whose maps predict its trajectory best, then refits;
// `iterations` rounds. Lowers the prediction error the residual coder pays for.
void refine_clusters(const NormalisedFrames& frames, const Adjacency& adjacency, uint32_t k, uint32_t iterations,
                     bool global_first_round, std::vector<uint32_t>& labels);

}  // namespace tdct
