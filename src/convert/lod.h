// Levels of detail of an animated primitive (issue 7): nested simplification chosen with the motion in mind,
// the level vertex order the stream uses (coarse levels' vertices first), the MSFT_lod nodes that show the
// levels to standard loaders, and the surface error a level makes over the whole animation.
#pragma once
#include <cstdint>
#include <vector>

#include "gltf/document.h"

namespace tdct::gltf {

// Positions of one primitive over an animation: frame_count x vertex_count x 3 floats.
struct MeshFrames {
  uint32_t vertex_count = 0, frame_count = 0;
  std::vector<float> positions;
  const float* frame(uint32_t f) const { return positions.data() + size_t(f) * vertex_count * 3; }
};

// The vertex order of a level-of-detail primitive: every vertex belongs to the coarsest level whose triangles
// reference it (vertices no coarser level references belong to the finest level); the order lists the vertices
// of level 0, then those new in level 1, ..., each group in increasing index. This is the stream's vertex order
// (spec: "Levels of detail"), recomputable by a loader from the level index accessors alone.
struct LevelOrder {
  std::vector<uint32_t> order;          // stream vertex -> vertex of the indexing the levels use
  std::vector<uint32_t> vertex_counts;  // per level, coarse to fine; the last is vertex_count
};
// `coarse_levels`: the triangles of every level but the finest, coarse to fine. Returns an empty order when an
// index is out of range.
LevelOrder level_order(const std::vector<std::vector<uint32_t>>& coarse_levels, uint32_t vertex_count);

// How the simplification sees the mesh. kMostDeformedFrame was the only strategy before; kBestFrame tries
// several key frames per level and keeps the one whose level follows the whole animation best
// (animation_surface_error on a subset of frames).
enum class LodStrategy { kFrame0, kMostDeformedFrame, kBestFrame };

struct LodPlan {
  std::vector<std::vector<uint32_t>> level_indices;  // coarse to fine; the last is the input triangle list
  LevelOrder order;
};

// Nested levels: each coarser level keeps about `ratio` of the next finer level's triangles and a subset of its
// vertices (edge collapses onto existing vertices; the sloppy simplifier where seams stop collapses). Levels that
// would not shrink are dropped, so the plan may hold fewer than `levels` levels (1 = no coarser level).
LodPlan plan_levels_of_detail(const std::vector<uint32_t>& indices, const MeshFrames& frames, uint32_t levels,
                              double ratio, LodStrategy strategy = LodStrategy::kBestFrame);

// How far the full-resolution animation is from a level's surface: for every vertex and frame, the distance
// from the vertex to the nearest of the level's triangles among the 8 nearest (by centroid) at frame 0, the
// level's triangles moving with their own vertices. rmse = mean over frames of the per-frame rmse; max = the
// largest distance; model units. `frame_step` > 1 samples every n-th frame (frame 0 always).
struct SurfaceError {
  double rmse = 0, max = 0;
};
SurfaceError animation_surface_error(const MeshFrames& frames, const std::vector<uint32_t>& level_indices,
                                     uint32_t frame_step = 1);

// MSFT_lod for every node whose mesh has a primitive with EXT_tdct_compression.lod: one coarser mesh per level
// (copies of the mesh whose primitives share every accessor and differ only in `indices`, without the
// compression extensions), one node per level and node (same mesh-level properties, not in any scene), the
// node's weights animation channels repeated for the level nodes, and MSFT_lod in extensionsUsed. Nodes that
// already carry MSFT_lod are left alone. Returns the number of level nodes added.
uint32_t add_msft_lod(Document& doc);

// Undoes add_msft_lod for a single-level output (decompress --lod N): removes the level nodes of nodes whose
// mesh has a primitive with EXT_tdct_compression.lod, the meshes only they use, their animation channels and
// MSFT_lod itself (and from extensionsUsed when no node keeps it). Call before the primitives are decoded.
void remove_msft_lod(Document& doc);

}  // namespace tdct::gltf
