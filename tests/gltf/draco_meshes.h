// Small meshes that exercise the cases where Draco may change the vertex set.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "gltf/draco_codec.h"

namespace tdct::gltf::testing {

struct NamedMesh {
  std::string name;
  DracoInput input;
};

inline DracoInput::Attribute positions_attribute(std::vector<float> values) {
  return {"POSITION", 3, std::move(values)};
}

// An n x n vertex grid in the z = 0 plane with a gentle bump, 2 triangles per cell.
inline DracoInput grid(uint32_t n) {
  DracoInput mesh;
  mesh.vertex_count = n * n;
  std::vector<float> positions, uvs;
  for (uint32_t y = 0; y < n; ++y)
    for (uint32_t x = 0; x < n; ++x) {
      positions.insert(positions.end(), {float(x), float(y), float((x * 7 + y * 3) % 5) * 0.1f});
      uvs.insert(uvs.end(), {float(x) / float(n - 1), float(y) / float(n - 1)});
    }
  for (uint32_t y = 0; y + 1 < n; ++y)
    for (uint32_t x = 0; x + 1 < n; ++x) {
      const uint32_t a = y * n + x, b = a + 1, c = a + n, d = c + 1;
      mesh.indices.insert(mesh.indices.end(), {a, b, d, a, d, c});
    }
  mesh.attributes = {positions_attribute(positions), {"TEXCOORD_0", 2, uvs}};
  return mesh;
}

// A cube as glTF exporters write it: 24 vertices, 4 per face, so every corner position appears
// three times with different normals and UVs (attribute seams on every edge).
inline DracoInput seamed_cube() {
  DracoInput mesh;
  const float faces[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  std::vector<float> positions, normals, uvs;
  for (uint32_t f = 0; f < 6; ++f) {
    const float* n = faces[f];
    // Two axes spanning the face, chosen so u x v = n (outward orientation).
    const float u[3] = {n[1] + n[2] != 0 ? 1.0f : 0.0f, n[0] != 0 ? 1.0f : 0.0f, 0};
    const float v[3] = {n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0]};
    const float corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    for (const auto& c : corners) {
      for (int k = 0; k < 3; ++k) positions.push_back(n[k] + c[0] * u[k] + c[1] * v[k]);
      normals.insert(normals.end(), n, n + 3);
      uvs.insert(uvs.end(), {(c[0] + 1) / 2, (c[1] + 1) / 2});
    }
    const uint32_t b = f * 4;
    mesh.indices.insert(mesh.indices.end(), {b, b + 1, b + 2, b, b + 2, b + 3});
  }
  mesh.vertex_count = 24;
  mesh.attributes = {positions_attribute(positions), {"NORMAL", 3, normals}, {"TEXCOORD_0", 2, uvs}};
  return mesh;
}

// A grid whose middle column is duplicated: the two halves share positions but not vertices,
// and the duplicates carry identical attributes (the case point deduplication would merge).
inline DracoInput grid_with_duplicate_column(uint32_t n) {
  DracoInput mesh = grid(n);
  const uint32_t column = n / 2;
  std::vector<float>& positions = mesh.attributes[0].values;
  std::vector<float>& uvs = mesh.attributes[1].values;
  std::vector<uint32_t> duplicate(n);
  for (uint32_t y = 0; y < n; ++y) {
    const uint32_t original = y * n + column;
    duplicate[y] = mesh.vertex_count++;
    positions.insert(positions.end(), positions.begin() + original * 3, positions.begin() + original * 3 + 3);
    uvs.insert(uvs.end(), uvs.begin() + original * 2, uvs.begin() + original * 2 + 2);
  }
  // Faces right of the column use the duplicates.
  for (size_t t = 0; t < mesh.indices.size(); t += 3) {
    bool right = false;
    for (int k = 0; k < 3; ++k) right |= mesh.indices[t + k] % n > column;
    if (!right) continue;
    for (int k = 0; k < 3; ++k)
      if (mesh.indices[t + k] % n == column) mesh.indices[t + k] = duplicate[mesh.indices[t + k] / n];
  }
  return mesh;
}

// A fan of three triangles on one edge (a non-manifold edge) plus a bow-tie vertex shared by
// two otherwise separate triangles.
inline DracoInput non_manifold() {
  DracoInput mesh;
  mesh.attributes = {positions_attribute({0, 0, 0, 1, 0, 0, 0.5f, 1, 0, 0.5f, -1, 0, 0.5f, 0, 1,  // fan
                                          3, 0, 0, 4, 1, 0, 4, -1, 0, 2, 1, 0, 2, -1, 0})};     // bow tie at 5
  mesh.vertex_count = 10;
  mesh.indices = {0, 1, 2, 1, 0, 3, 0, 1, 4, 5, 6, 7, 5, 8, 9};
  return mesh;
}

// A grid with extra vertices that no triangle uses, placed first and in the middle.
inline DracoInput with_unreferenced_vertices() {
  DracoInput mesh = grid(4);
  auto& positions = mesh.attributes[0].values;
  auto& uvs = mesh.attributes[1].values;
  for (int extra = 0; extra < 3; ++extra) {
    positions.insert(positions.end(), {9.0f, 9.0f, float(extra)});
    uvs.insert(uvs.end(), {0.5f, 0.5f});
  }
  mesh.vertex_count += 3;
  return mesh;
}

inline std::vector<NamedMesh> draco_test_meshes() {
  return {{"grid", grid(12)},
          {"seamed_cube", seamed_cube()},
          {"duplicate_positions", grid_with_duplicate_column(9)},
          {"non_manifold", non_manifold()},
          {"unreferenced_vertices", with_unreferenced_vertices()}};
}

}  // namespace tdct::gltf::testing
