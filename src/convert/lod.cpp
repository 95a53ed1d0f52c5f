#include "lod.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "common/metrics.h"
#include "gltf_util.h"
#include "tdct_gltf.h"

namespace tdct::gltf {

using nlohmann::json;

constexpr const char* kMsftLod = "MSFT_lod";

LevelOrder level_order(const std::vector<std::vector<uint32_t>>& coarse_levels, uint32_t vertex_count) {
  const uint32_t finest = uint32_t(coarse_levels.size());
  std::vector<uint32_t> level(vertex_count, finest);
  for (uint32_t l = finest; l-- > 0;)
    for (uint32_t v : coarse_levels[l]) {
      if (v >= vertex_count) return {};
      level[v] = l;
    }
  LevelOrder out;
  for (uint32_t l = 0; l <= finest; ++l) {
    for (uint32_t v = 0; v < vertex_count; ++v)
      if (level[v] == l) out.order.push_back(v);
    out.vertex_counts.push_back(uint32_t(out.order.size()));
  }
  return out;
}

namespace {

std::vector<uint32_t> simplify_once(const std::vector<uint32_t>& finer, const float* positions, uint32_t vertex_count,
                                    double ratio) {
  const size_t target = size_t(double(finer.size() / 3) * ratio) * 3;
  if (target < 3) return {};
  std::vector<uint32_t> coarser(finer.size());
  size_t n = meshopt_simplify(coarser.data(), finer.data(), finer.size(), positions, vertex_count, sizeof(float) * 3,
                              target, 1.0f, 0, nullptr);
  // Edge collapses stop at attribute seams; meshes made of many seams (split normals/UVs) only shrink with the
  // sloppy simplifier, which also keeps a subset of the vertices.
  if (n > target + target / 2)
    n = meshopt_simplifySloppy(coarser.data(), finer.data(), finer.size(), positions, vertex_count, sizeof(float) * 3,
                               target, 1.0f, nullptr);
  if (n == 0 || n >= finer.size()) return {};
  coarser.resize(n);
  return coarser;
}

uint32_t most_deformed_frame(const MeshFrames& frames) {
  uint32_t best = 0;
  double largest = 0;
  const float* base = frames.frame(0);
  for (uint32_t f = 1; f < frames.frame_count; ++f) {
    double sum = 0;
    const float* x = frames.frame(f);
    for (size_t i = 0; i < size_t(frames.vertex_count) * 3; ++i) sum += double(x[i] - base[i]) * (x[i] - base[i]);
    if (sum > largest) largest = sum, best = f;
  }
  return best;
}

using Vec3 = std::array<double, 3>;
Vec3 load(const float* p) { return {p[0], p[1], p[2]}; }
Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Squared distance from p to triangle abc (Ericson, Real-Time Collision Detection, 5.1.5).
double point_triangle_distance2(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  auto at = [&](double v, double w) {
    Vec3 q;
    for (int k = 0; k < 3; ++k) q[k] = a[k] + ab[k] * v + ac[k] * w;
    const Vec3 d = sub(p, q);
    return dot(d, d);
  };
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return dot(ap, ap);
  const Vec3 bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return dot(bp, bp);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return at(d1 / (d1 - d3), 0);
  const Vec3 cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return dot(cp, cp);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return at(0, d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return at(1 - w, w);
  }
  const double denom = 1 / (va + vb + vc);
  if (!std::isfinite(denom)) return std::min({dot(ap, ap), dot(bp, bp), dot(cp, cp)});  // degenerate triangle
  return at(vb * denom, vc * denom);
}

}  // namespace

SurfaceError animation_surface_error(const MeshFrames& frames, const std::vector<uint32_t>& level, uint32_t frame_step) {
  constexpr size_t kCandidates = 8;
  const uint32_t V = frames.vertex_count;
  const size_t T = level.size() / 3;
  SurfaceError out;
  if (T == 0 || V == 0) return out;
  // Candidate triangles per vertex: the nearest by centroid at frame 0.
  std::vector<float> centroids(T * 3);
  const float* x0 = frames.frame(0);
  for (size_t t = 0; t < T; ++t)
    for (int k = 0; k < 3; ++k)
      centroids[t * 3 + k] =
          (x0[size_t(level[t * 3]) * 3 + k] + x0[size_t(level[t * 3 + 1]) * 3 + k] + x0[size_t(level[t * 3 + 2]) * 3 + k]) / 3;
  const size_t C = std::min(kCandidates, T);
  std::vector<uint32_t> candidates(size_t(V) * C);
  std::vector<std::pair<float, uint32_t>> nearest;
  for (uint32_t v = 0; v < V; ++v) {
    nearest.clear();
    const float* p = x0 + size_t(v) * 3;
    for (size_t t = 0; t < T; ++t) {
      const float dx = p[0] - centroids[t * 3], dy = p[1] - centroids[t * 3 + 1], dz = p[2] - centroids[t * 3 + 2];
      const float d = dx * dx + dy * dy + dz * dz;
      if (nearest.size() < C) {
        nearest.push_back({d, uint32_t(t)});
        std::push_heap(nearest.begin(), nearest.end());
      } else if (d < nearest.front().first) {
        std::pop_heap(nearest.begin(), nearest.end());
        nearest.back() = {d, uint32_t(t)};
        std::push_heap(nearest.begin(), nearest.end());
      }
    }
    for (size_t i = 0; i < C; ++i) candidates[size_t(v) * C + i] = nearest[i].second;
  }
  double max2 = 0;
  std::vector<double> frame_rmses;  // of the sampled frames
  for (uint32_t f = 0; f < frames.frame_count; f += std::max(1u, frame_step)) {
    const float* x = frames.frame(f);
    double sum = 0;
    for (uint32_t v = 0; v < V; ++v) {
      const Vec3 p = load(x + size_t(v) * 3);
      double best = std::numeric_limits<double>::infinity();
      for (size_t i = 0; i < C; ++i) {
        const uint32_t* tri = &level[size_t(candidates[size_t(v) * C + i]) * 3];
        best = std::min(best, point_triangle_distance2(p, load(x + size_t(tri[0]) * 3), load(x + size_t(tri[1]) * 3),
                                                       load(x + size_t(tri[2]) * 3)));
      }
      sum += best;
      max2 = std::max(max2, best);
    }
    frame_rmses.push_back(metrics::frame_rmse(sum, V));
  }
  out.rmse = metrics::mean_frame_rmse(frame_rmses);  // METRICS.md's mean over frames of the frame rmse
  out.max = std::sqrt(max2);
  return out;
}

LodPlan plan_levels_of_detail(const std::vector<uint32_t>& indices, const MeshFrames& frames, uint32_t levels,
                              double ratio, LodStrategy strategy) {
  const uint32_t V = frames.vertex_count;
  std::vector<uint32_t> candidate_frames;
  if (strategy == LodStrategy::kFrame0) candidate_frames = {0};
  else if (strategy == LodStrategy::kMostDeformedFrame) candidate_frames = {most_deformed_frame(frames)};
  else {
    // The rest pose, the most deformed frame and two frames in between: a level is judged on how well its
    // surface follows every vertex over the animation, not on one pose.
    candidate_frames = {0, most_deformed_frame(frames), frames.frame_count / 3, 2 * frames.frame_count / 3};
    std::sort(candidate_frames.begin(), candidate_frames.end());
    candidate_frames.erase(std::unique(candidate_frames.begin(), candidate_frames.end()), candidate_frames.end());
  }
  const uint32_t frame_step = std::max(1u, frames.frame_count / 12);
  std::vector<std::vector<uint32_t>> fine_to_coarse{indices};
  while (fine_to_coarse.size() < levels) {
    std::vector<uint32_t> best;
    double best_error = std::numeric_limits<double>::infinity();
    for (uint32_t f : candidate_frames) {
      std::vector<uint32_t> coarser = simplify_once(fine_to_coarse.back(), frames.frame(f), V, ratio);
      if (coarser.empty()) continue;
      if (candidate_frames.size() == 1) {
        best = std::move(coarser);
        break;
      }
      const double error = animation_surface_error(frames, coarser, frame_step).rmse;
      if (error < best_error) best_error = error, best = std::move(coarser);
    }
    if (best.empty()) break;  // cannot simplify further
    fine_to_coarse.push_back(std::move(best));
  }
  LodPlan plan;
  plan.level_indices.assign(fine_to_coarse.rbegin(), fine_to_coarse.rend());
  // A level that adds no vertex to the next coarser one cannot be told apart by its vertex count: drop the finer
  // of the two (never the full mesh).
  for (bool changed = true; changed;) {
    changed = false;
    plan.order = level_order({plan.level_indices.begin(), plan.level_indices.end() - 1}, V);
    for (size_t l = 0; l + 1 < plan.level_indices.size() && !changed; ++l)
      if (plan.order.vertex_counts[l] == plan.order.vertex_counts[l + 1]) {
        plan.level_indices.erase(plan.level_indices.begin() + long(l + 1 < plan.level_indices.size() - 1 ? l + 1 : l));
        changed = true;
      }
  }
  return plan;
}

// ---------------------------------------------------------------------------------------------------------
// MSFT_lod

namespace {

// Level accessors of every primitive of a mesh (empty for primitives without levels), coarse to fine.
std::vector<std::vector<int>> mesh_levels(const json& mesh) {
  std::vector<std::vector<int>> out;
  for (const auto& prim : array_member(mesh, "primitives")) {
    out.emplace_back();
    const json& ext = object_member(object_member(prim, "extensions"), kExtensionName);
    for (const auto& a : array_member(object_member(ext, "lod"), "indices"))
      if (a.is_number_integer()) out.back().push_back(a.get<int>());
  }
  return out;
}

size_t level_count(const std::vector<std::vector<int>>& levels) {
  size_t n = 0;
  for (const auto& l : levels) n = std::max(n, l.size());
  return n;
}

}  // namespace

uint32_t add_msft_lod(Document& doc) {
  json& root = doc.json;
  if (!root.contains("nodes") || !root["nodes"].is_array() || !root.contains("meshes")) return 0;
  // One coarser mesh per mesh and level, shared by every node that uses the mesh.
  std::map<size_t, std::vector<size_t>> coarse_meshes;  // mesh -> level meshes, finer to coarser
  const size_t node_count = root["nodes"].size();
  uint32_t added = 0;
  for (size_t n = 0; n < node_count; ++n) {
    const json node = root["nodes"][n];
    if (!node.contains("mesh") || !node["mesh"].is_number_unsigned()) continue;
    if (object_member(node, "extensions").contains(kMsftLod)) continue;
    const size_t m = node["mesh"].get<size_t>();
    if (m >= root["meshes"].size()) continue;
    const std::vector<std::vector<int>> levels = mesh_levels(root["meshes"][m]);
    const size_t L = level_count(levels);
    if (L < 2) continue;
    if (!coarse_meshes.count(m)) {
      for (size_t k = 1; k < L; ++k) {  // k levels coarser than the full mesh
        json mesh = root["meshes"][m];
        for (size_t p = 0; p < mesh["primitives"].size(); ++p) {
          json& prim = mesh["primitives"][p];
          // The accessors are shared: the original primitive's extensions fill them, the copy only draws.
          if (prim.contains("extensions")) {
            prim["extensions"].erase(kExtensionName);
            prim["extensions"].erase(kDracoExtensionName);
            if (prim["extensions"].empty()) prim.erase("extensions");
          }
          if (!levels[p].empty()) prim["indices"] = levels[p][levels[p].size() - 1 - std::min(k, levels[p].size() - 1)];
        }
        if (mesh.contains("name") && mesh["name"].is_string())
          mesh["name"] = mesh["name"].get<std::string>() + " LOD" + std::to_string(k);
        root["meshes"].push_back(mesh);
        coarse_meshes[m].push_back(root["meshes"].size() - 1);
      }
    }
    json ids = json::array();
    for (size_t k = 0; k < coarse_meshes[m].size(); ++k) {
      json level_node = {{"mesh", coarse_meshes[m][k]}};
      for (const char* key : {"skin", "weights"})
        if (node.contains(key)) level_node[key] = node[key];
      // A level node replaces the node: same placement (skinned meshes ignore it, and it would warn).
      if (!node.contains("skin"))
        for (const char* key : {"matrix", "translation", "rotation", "scale"})
          if (node.contains(key)) level_node[key] = node[key];
      level_node["name"] = node.value("name", "node " + std::to_string(n)) + " LOD" + std::to_string(k + 1);
      root["nodes"].push_back(level_node);
      ids.push_back(root["nodes"].size() - 1);
      ++added;
    }
    root["nodes"][n]["extensions"][kMsftLod] = {{"ids", ids}};
    // The level nodes play the node's morph weights animation (same samplers).
    if (root.contains("animations") && root["animations"].is_array())
      for (json& animation : root["animations"]) {
        if (!animation.contains("channels") || !animation["channels"].is_array()) continue;
        const json channels = animation["channels"];
        for (const json& c : channels) {
          const json& target = object_member(c, "target");
          if (target.value("path", "") != "weights" || !target.contains("node") || target["node"] != n) continue;
          for (const json& id : ids) {
            json copy = c;
            copy["target"]["node"] = id;
            animation["channels"].push_back(copy);
          }
        }
      }
  }
  if (added) add_extension_name(root, "extensionsUsed", kMsftLod);
  return added;
}

void remove_msft_lod(Document& doc) {
  json& root = doc.json;
  if (!root.contains("nodes") || !root["nodes"].is_array()) return;
  std::set<size_t> nodes, meshes;
  for (json& node : root["nodes"]) {
    if (!object_member(node, "extensions").contains(kMsftLod) || !node.contains("mesh") ||
        !node["mesh"].is_number_unsigned() || node["mesh"].get<size_t>() >= array_member(root, "meshes").size() ||
        level_count(mesh_levels(root["meshes"][node["mesh"].get<size_t>()])) < 2)
      continue;
    for (const json& id : array_member(node["extensions"][kMsftLod], "ids"))
      if (id.is_number_unsigned() && id.get<size_t>() < root["nodes"].size()) nodes.insert(id.get<size_t>());
    node["extensions"].erase(kMsftLod);
    if (node["extensions"].empty()) node.erase("extensions");
  }
  if (nodes.empty()) return;
  for (size_t n : nodes)
    if (root["nodes"][n].contains("mesh") && root["nodes"][n]["mesh"].is_number_unsigned())
      meshes.insert(root["nodes"][n]["mesh"].get<size_t>());
  for (size_t n = 0; n < root["nodes"].size(); ++n)  // keep meshes that other nodes still use
    if (!nodes.count(n) && root["nodes"][n].contains("mesh") && root["nodes"][n]["mesh"].is_number_unsigned())
      meshes.erase(root["nodes"][n]["mesh"].get<size_t>());
  auto renumber = [](const std::set<size_t>& removed, size_t count) {
    std::vector<int64_t> map(count, -1);
    int64_t next = 0;
    for (size_t i = 0; i < count; ++i)
      if (!removed.count(i)) map[i] = next++;
    return map;
  };
  const std::vector<int64_t> node_map = renumber(nodes, root["nodes"].size());
  const std::vector<int64_t> mesh_map = renumber(meshes, array_member(root, "meshes").size());
  auto remap = [&](json& ref) {  // a node reference: renumbered, or null when removed
    if (ref.is_number_unsigned() && ref.get<size_t>() < node_map.size()) ref = node_map[ref.get<size_t>()];
  };
  auto remap_list = [&](json& list) {
    json kept = json::array();
    for (json id : list) {
      remap(id);
      if (id != -1) kept.push_back(id);
    }
    list = kept;
  };
  if (root.contains("scenes") && root["scenes"].is_array())
    for (json& scene : root["scenes"])
      if (scene.contains("nodes")) remap_list(scene["nodes"]);
  for (json& node : root["nodes"]) {
    if (node.contains("children")) remap_list(node["children"]);
    if (node.contains("mesh") && node["mesh"].is_number_unsigned() && node["mesh"].get<size_t>() < mesh_map.size())
      node["mesh"] = mesh_map[node["mesh"].get<size_t>()];
    if (object_member(node, "extensions").contains(kMsftLod))
      for (json& id : node["extensions"][kMsftLod]["ids"]) remap(id);
  }
  if (root.contains("skins"))
    for (json& skin : root["skins"]) {
      if (skin.contains("joints"))
        for (json& id : skin["joints"]) remap(id);
      if (skin.contains("skeleton")) remap(skin["skeleton"]);
    }
  if (root.contains("animations"))
    for (json& animation : root["animations"]) {
      if (!animation.contains("channels")) continue;
      json kept = json::array();
      for (json c : animation["channels"]) {
        if (c.contains("target") && c["target"].contains("node")) {
          remap(c["target"]["node"]);
          if (c["target"]["node"] == -1) continue;
        }
        kept.push_back(c);
      }
      animation["channels"] = kept;
    }
  json kept_nodes = json::array(), kept_meshes = json::array();
  for (size_t n = 0; n < root["nodes"].size(); ++n)
    if (!nodes.count(n)) kept_nodes.push_back(root["nodes"][n]);
  for (size_t m = 0; m < array_member(root, "meshes").size(); ++m)
    if (!meshes.count(m)) kept_meshes.push_back(root["meshes"][m]);
  root["nodes"] = kept_nodes;
  if (root.contains("meshes")) root["meshes"] = kept_meshes;
  bool still_used = false;
  for (const json& node : root["nodes"]) still_used |= object_member(node, "extensions").contains(kMsftLod);
  if (!still_used) {
    remove_extension_name(root, "extensionsUsed", kMsftLod);
    remove_extension_name(root, "extensionsRequired", kMsftLod);
  }
}

}  // namespace tdct::gltf
