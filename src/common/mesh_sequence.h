// A dynamic mesh with constant connectivity: the codec's input and output, with no glTF in it.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace tdct {

struct MeshSequence {
  uint32_t vertex_count = 0;
  uint32_t frame_count = 0;
  // Frame-major positions: positions[(f * vertex_count + v) * 3 + axis]. Frame 0 is the base mesh.
  std::vector<float> positions;
  // Triangle list, 3 vertex indices per face (used for neighbourhoods and for writing meshes).
  std::vector<uint32_t> triangles;

  const float* frame(uint32_t f) const { return positions.data() + size_t(f) * vertex_count * 3; }
  float* frame(uint32_t f) { return positions.data() + size_t(f) * vertex_count * 3; }
};

}  // namespace tdct
