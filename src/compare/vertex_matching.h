// Vertex correspondence between an original and a re-encoded primitive whose vertices may be reordered,
// split or merged (Draco, gltfpack): nearest neighbour on the whole trajectory, so that coincident
// vertices with different motion still find their own counterpart.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace tdct::compare {

// `frames` positions per vertex, vertex-major: xyz[(v * frames + f) * 3 + c].
struct Trajectories {
  size_t vertices = 0, frames = 0;
  std::vector<double> xyz;
};

// For every vertex of `from`, the index of the vertex of `to` whose trajectory is nearest (least sum of
// squared distances over the frames; ties go to the lower index). Candidates come from a uniform grid on
// frame 0, searched outwards until no unvisited cell can beat the best trajectory found, so the result is
// the exact nearest trajectory. `to` must have at least one vertex and the same frame count.
std::vector<uint32_t> match_trajectories(const Trajectories& from, const Trajectories& to);

}  // namespace tdct::compare
