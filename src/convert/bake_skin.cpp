#include "bake_skin.h"

#include <algorithm>
#include <array>
#include <memory>
#include <cmath>
#include <cstdint>
#include <set>

#include "gltf/accessor.h"
#include "gltf_util.h"
#include "scene_evaluator.h"
#include "tdct_format.h"
#include "tdct_gltf.h"

namespace tdct::gltf {
namespace {

using nlohmann::json;
using scene::Matrix4;
using scene::Pose;
using scene::PrimitiveInstance;
using scene::SceneEvaluator;

constexpr int kArrayBuffer = buffer_target::kArrayBuffer;
constexpr uint32_t kNoTarget = UINT32_MAX;

// Inverse of an affine matrix (column-major); false when its 3x3 part is singular.
bool invert_affine(const Matrix4& m, Matrix4& inverse) {
  auto a = [&](int row, int col) { return m[size_t(col * 4 + row)]; };
  double cof[3][3];
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) {
      const int r1 = (row + 1) % 3, r2 = (row + 2) % 3, c1 = (col + 1) % 3, c2 = (col + 2) % 3;
      cof[row][col] = a(r1, c1) * a(r2, c2) - a(r1, c2) * a(r2, c1);
    }
  const double det = a(0, 0) * cof[0][0] + a(0, 1) * cof[0][1] + a(0, 2) * cof[0][2];
  if (!std::isfinite(det) || std::abs(det) < 1e-30) return false;
  inverse = {};
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) inverse[size_t(col * 4 + row)] = cof[col][row] / det;  // adjugate / det
  for (int row = 0; row < 3; ++row)
    inverse[size_t(12 + row)] = -(inverse[size_t(row)] * m[12] + inverse[size_t(4 + row)] * m[13] + inverse[size_t(8 + row)] * m[14]);
  inverse[15] = 1;
  return true;
}

// Indices as JSON unsigned numbers, as parsed files have them (check_primitive_accessors() insists).
uint64_t tagged(Document& doc, int accessor) {
  doc.json["bufferViews"][doc.json["accessors"][size_t(accessor)]["bufferView"].get<size_t>()]["target"] = kArrayBuffer;
  return uint64_t(accessor);
}

// A SCALAR float accessor of keys x targets weights, zero except one 1.0 per key at hot[k] (kNoTarget: none),
// stored sparse: dense one-hot weights would cost keys x targets floats per animation.
int add_one_hot_weights(Document& doc, size_t keys, size_t targets, const std::vector<uint32_t>& hot) {
  std::vector<uint32_t> indices;
  for (size_t k = 0; k < keys; ++k)
    if (hot[k] != kNoTarget) indices.push_back(uint32_t(k * targets + hot[k]));
  json accessor = {{"count", keys * targets}, {"componentType", component::kFloat}, {"type", "SCALAR"}};
  if (!indices.empty()) {
    const std::vector<float> ones(indices.size(), 1.0f);
    int index_view = 0, index_type = component::kUnsignedInt;
    if (keys * targets <= 65536) {
      const std::vector<uint16_t> small(indices.begin(), indices.end());
      index_type = component::kUnsignedShort;
      index_view = add_buffer_view(doc, small.data(), small.size() * sizeof(uint16_t));
    } else {
      index_view = add_buffer_view(doc, indices.data(), indices.size() * sizeof(uint32_t));
    }
    const int value_view = add_buffer_view(doc, ones.data(), ones.size() * sizeof(float));
    accessor["sparse"] = {{"count", indices.size()},
                          {"indices", {{"bufferView", uint64_t(index_view)}, {"componentType", index_type}}},
                          {"values", {{"bufferView", uint64_t(value_view)}}}};
  }  // else: an accessor without data is all zeros (the base for every key)
  doc.json["accessors"].push_back(std::move(accessor));
  return int(doc.json["accessors"].size() - 1);
}

// Removes the animation's weights channels on `node` and the samplers only they used; returns the accessors
// those samplers read.
std::vector<int> drop_weights_channels(json& animation, int node) {
  if (!animation.contains("channels") || !animation["channels"].is_array()) return {};
  json kept = json::array();
  std::set<size_t> dropped_samplers;
  for (json& c : animation["channels"]) {
    const json& target = object_member(c, "target");
    if (target.value("node", -1) == node && target.value("path", std::string()) == "weights")
      dropped_samplers.insert(c.value("sampler", size_t(0)));
    else
      kept.push_back(c);
  }
  animation["channels"] = kept;
  for (const json& c : kept) dropped_samplers.erase(c.value("sampler", size_t(0)));
  std::vector<int> detached;
  if (dropped_samplers.empty() || !animation.contains("samplers")) return detached;
  json samplers = json::array();
  std::vector<size_t> remap;
  for (size_t s = 0; s < animation["samplers"].size(); ++s) {
    remap.push_back(samplers.size());
    if (dropped_samplers.count(s)) {
      const json& sampler = animation["samplers"][s];
      for (const char* key : {"input", "output"})
        if (sampler.contains(key) && sampler[key].is_number_integer()) detached.push_back(sampler[key].get<int>());
    } else {
      samplers.push_back(animation["samplers"][s]);
    }
  }
  animation["samplers"] = samplers;
  for (json& c : animation["channels"]) c["sampler"] = remap[c.value("sampler", size_t(0))];
  return detached;
}

// The frames baked for one node: every animation's driving key times, concatenated in animation order.
struct FramePlan {
  std::vector<Pose> poses;
  std::vector<size_t> first, count;  // per animation: its range in `poses` (count 0: no channel is added)
};

FramePlan plan_frames(const SceneEvaluator& eval, const std::vector<PrimitiveInstance>& instances) {
  FramePlan plan;
  const size_t animations = eval.animation_count();
  plan.first.assign(animations, 0);
  plan.count.assign(animations, 0);
  for (size_t a = 0; a < animations; ++a) {
    std::vector<double> times;
    for (const PrimitiveInstance& p : instances) {
      const std::vector<double> t = eval.driving_times(int(a), p);
      times.insert(times.end(), t.begin(), t.end());
    }
    std::sort(times.begin(), times.end());
    times.erase(std::unique(times.begin(), times.end()), times.end());
    if (times.empty()) {
      // The animation does not move this mesh: one key holding its pose (the static one), so that playing it
      // still shows the right shape rather than whatever the previous animation left.
      const std::vector<double> all = eval.keyframe_times(int(a));
      if (all.empty()) continue;
      times.push_back(all.front());
    }
    plan.first[a] = plan.poses.size();
    plan.count[a] = times.size();
    for (double t : times) plan.poses.push_back({int(a), t, -1});
  }
  if (plan.poses.empty()) plan.poses.push_back({});  // no animation: the static pose
  return plan;
}

void require_finite(const std::vector<float>& values, const std::string& where) {
  for (float x : values)
    if (!std::isfinite(x)) throw ConvertError(kExitBadInput, where + ": baking the skin gives non-finite positions");
}

}  // namespace

BakeSkinResult bake_skins(Document& doc) {
  BakeSkinResult result;
  json& root = doc.json;
  std::unique_ptr<SceneEvaluator> evaluator;
  try {
    evaluator = std::make_unique<SceneEvaluator>(doc);
  } catch (const Error& e) {
    throw ConvertError(kExitBadInput, std::string("--bake-skin: ") + e.what());
  }
  const SceneEvaluator& eval = *evaluator;
  const json& all_nodes = array_member(root, "nodes");  // never create members the input lacks

  // Skinned mesh nodes of the default scene, in scene order (an instance's primitives are contiguous).
  std::vector<int> skinned;
  for (const PrimitiveInstance& p : eval.instances()) {
    const json& node = all_nodes[size_t(p.node)];
    if (node.contains("skin") && (skinned.empty() || skinned.back() != p.node)) skinned.push_back(p.node);
  }
  for (size_t n = 0; n < all_nodes.size(); ++n)
    if (all_nodes[n].contains("skin") && all_nodes[n].contains("mesh") &&
        std::find(skinned.begin(), skinned.end(), int(n)) == skinned.end())
      result.warnings.push_back("--bake-skin: nodes[" + std::to_string(n) + "] is skinned but not in the scene: left as it is");
  if (skinned.empty()) {
    result.warnings.push_back("--bake-skin: no skinned mesh in the scene");
    return result;
  }
  json& nodes = root["nodes"];

  std::vector<int> detached;  // accessors the baked primitives, channels and skins no longer name
  for (int node_index : skinned) {
    json& node = nodes[size_t(node_index)];
    const int mesh_index = node["mesh"].get<int>();
    const std::string where = "nodes[" + std::to_string(node_index) + "] (meshes[" + std::to_string(mesh_index) + "])";
    for (size_t n = 0; n < nodes.size(); ++n)
      if (int(n) != node_index && nodes[n].value("mesh", -1) == mesh_index)
        throw ConvertError(kExitUnsupported, "--bake-skin: " + where + ": the mesh is also drawn by nodes[" +
                                                 std::to_string(n) + "]; baking needs one node per skinned mesh");
    json& mesh = root["meshes"][size_t(mesh_index)];
    std::vector<PrimitiveInstance> node_instances;
    for (const PrimitiveInstance& p : eval.instances())
      if (p.node == node_index) node_instances.push_back(p);
    for (const PrimitiveInstance& p : node_instances) {
      const json& prim = mesh["primitives"][size_t(p.primitive)];
      if (prim.contains("extensions") && (prim["extensions"].contains(kDracoExtensionName) ||
                                          prim["extensions"].contains(kExtensionName)))
        throw ConvertError(kExitUnsupported, "--bake-skin: " + where + " is already compressed; decompress it first");
    }

    const FramePlan plan = plan_frames(eval, node_instances);
    const size_t F = plan.poses.size(), T = F - 1;
    if (F >= format::kMaxFrames)
      throw ConvertError(kExitUnsupported, "--bake-skin: " + where + ": " + std::to_string(F) +
                                               " frames, more than a TDCT stream holds");
    // The node's world matrix at each frame: the baked vertices live in its space.
    std::vector<Matrix4> to_node(F);
    std::vector<std::array<double, 9>> normal_to_node(F);  // world -> node for normals: the world matrix transposed
    for (size_t f = 0; f < F; ++f) {
      const Matrix4 world = eval.world_matrices(plan.poses[f])[size_t(node_index)];
      if (!invert_affine(world, to_node[f]))
        throw ConvertError(kExitUnsupported, "--bake-skin: " + where + ": the node's world matrix is singular");
      for (int row = 0; row < 3; ++row)
        for (int col = 0; col < 3; ++col) normal_to_node[f][size_t(col * 3 + row)] = world[size_t(row * 4 + col)];
    }

    for (const PrimitiveInstance& p : node_instances) {
      json& prim = mesh["primitives"][size_t(p.primitive)];
      const std::string prim_where = where + ".primitives[" + std::to_string(p.primitive) + "]";
      json& attributes = prim["attributes"];
      const size_t V = eval.vertex_count(p);
      std::vector<double> positions, normals;
      try {
        positions = eval.trajectories(p, plan.poses);
        if (attributes.contains("NORMAL") && eval.has_normals(p)) normals = eval.normal_trajectories(p, plan.poses);
      } catch (const Error& e) {
        throw ConvertError(kExitBadInput, "--bake-skin: " + prim_where + ": " + e.what());
      }
      // Frame-major, node space, float32 as stored.
      std::vector<float> local(F * V * 3), local_normals(normals.empty() ? 0 : F * V * 3);
      for (size_t v = 0; v < V; ++v)
        for (size_t f = 0; f < F; ++f) {
          const double* x = &positions[(v * F + f) * 3];
          const Matrix4& m = to_node[f];
          for (int r = 0; r < 3; ++r)
            local[(f * V + v) * 3 + size_t(r)] = float(m[size_t(r)] * x[0] + m[size_t(4 + r)] * x[1] + m[size_t(8 + r)] * x[2] + m[size_t(12 + r)]);
          if (normals.empty()) continue;
          const double* n = &normals[(v * F + f) * 3];
          const std::array<double, 9>& nm = normal_to_node[f];
          double y[3];
          for (int r = 0; r < 3; ++r) y[r] = nm[size_t(r)] * n[0] + nm[size_t(3 + r)] * n[1] + nm[size_t(6 + r)] * n[2];
          const double length = std::sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2]);
          for (int r = 0; r < 3; ++r)
            local_normals[(f * V + v) * 3 + size_t(r)] = float(length > 0 ? y[r] / length : (r == 2 ? 1.0 : 0.0));
        }
      require_finite(local, prim_where);
      require_finite(local_normals, prim_where);

      // The old geometry accessors are detached (kept if something else still reads them).
      for (const auto& a : attributes.items()) {
        const std::string& name = a.key();
        if (name == "POSITION" || (name == "NORMAL" && !local_normals.empty()) || name.rfind("JOINTS_", 0) == 0 ||
            name.rfind("WEIGHTS_", 0) == 0)
          detached.push_back(a.value().get<int>());
      }
      for (const json& t : array_member(prim, "targets"))
        for (const auto& a : t.items()) detached.push_back(a.value().get<int>());
      for (auto it = attributes.begin(); it != attributes.end();)
        it = it.key().rfind("JOINTS_", 0) == 0 || it.key().rfind("WEIGHTS_", 0) == 0 ? attributes.erase(it) : std::next(it);
      if (attributes.contains("TANGENT"))
        result.warnings.push_back("--bake-skin: " + prim_where + ": TANGENT is not baked (it keeps its bind-pose values)");

      attributes["POSITION"] = tagged(doc, add_float_accessor(doc, local.data(), V, "VEC3", true, true));
      if (!local_normals.empty())
        attributes["NORMAL"] = tagged(doc, add_float_accessor(doc, local_normals.data(), V, "VEC3", true, false));
      prim.erase("targets");
      if (T > 0) {
        json targets = json::array();
        std::vector<float> delta(V * 3);
        for (size_t f = 1; f < F; ++f) {
          json target;
          for (size_t i = 0; i < V * 3; ++i) delta[i] = local[f * V * 3 + i] - local[i];
          target["POSITION"] = tagged(doc, add_float_accessor(doc, delta.data(), V, "VEC3", true, true));
          if (!local_normals.empty()) {
            for (size_t i = 0; i < V * 3; ++i) delta[i] = local_normals[f * V * 3 + i] - local_normals[i];
            target["NORMAL"] = tagged(doc, add_float_accessor(doc, delta.data(), V, "VEC3", true, false));
          }
          targets.push_back(std::move(target));
        }
        prim["targets"] = std::move(targets);
      }
      ++result.primitives_baked;
    }
    // Default weights are zeros: the base, animation 0's first key.
    mesh.erase("weights");
    if (mesh.contains("extras") && mesh["extras"].is_object()) {
      mesh["extras"].erase("targetNames");
      if (mesh["extras"].empty()) mesh.erase("extras");
    }
    node.erase("skin");
    node.erase("weights");

    for (size_t a = 0; a < array_member(root, "animations").size(); ++a) {
      json& animation = root["animations"][a];
      const std::vector<int> freed = drop_weights_channels(animation, node_index);
      detached.insert(detached.end(), freed.begin(), freed.end());
      if (T == 0 || a >= plan.count.size() || plan.count[a] == 0) continue;
      std::vector<float> times;
      std::vector<uint32_t> hot;
      for (size_t k = 0; k < plan.count[a]; ++k) {
        const size_t frame = plan.first[a] + k;
        times.push_back(float(plan.poses[frame].time));
        hot.push_back(frame == 0 ? kNoTarget : uint32_t(frame - 1));
      }
      const int input = add_float_accessor(doc, times.data(), times.size(), "SCALAR", true, true);
      const int output = add_one_hot_weights(doc, times.size(), T, hot);
      json& samplers = animation["samplers"];
      if (!samplers.is_array()) samplers = json::array();
      samplers.push_back({{"input", uint64_t(input)}, {"output", uint64_t(output)}, {"interpolation", "STEP"}});
      json& channels = animation["channels"];
      if (!channels.is_array()) channels = json::array();
      channels.push_back({{"sampler", samplers.size() - 1}, {"target", {{"node", uint64_t(node_index)}, {"path", "weights"}}}});
    }
    ++result.nodes_baked;
    result.frames = std::max(result.frames, int(F));
  }

  // Skins no node uses any more are removed (renumbering node.skin).
  if (root.contains("skins") && root["skins"].is_array()) {
    std::vector<char> used(root["skins"].size(), 0);
    for (const json& n : nodes)
      if (n.contains("skin") && n["skin"].is_number_unsigned() && n["skin"].get<size_t>() < used.size()) used[n["skin"].get<size_t>()] = 1;
    json skins = json::array();
    std::vector<size_t> remap;
    for (size_t s = 0; s < used.size(); ++s) {
      remap.push_back(skins.size());
      if (used[s]) {
        skins.push_back(root["skins"][s]);
      } else if (root["skins"][s].contains("inverseBindMatrices")) {
        detached.push_back(root["skins"][s]["inverseBindMatrices"].get<int>());
      }
    }
    for (json& n : nodes)
      if (n.contains("skin")) n["skin"] = remap[n["skin"].get<size_t>()];
    if (skins.empty()) root.erase("skins");
    else root["skins"] = std::move(skins);
  }

  // Detached accessors nothing references any more keep their JSON entry (other indices stay valid) but lose their
  // data, so compact() drops the bytes.
  const std::vector<int> uses = accessor_use_counts(doc);
  for (int a : detached) {
    if (a < 0 || size_t(a) >= uses.size() || uses[size_t(a)] > 0) continue;
    json& accessor = root["accessors"][size_t(a)];
    make_dataless(accessor, accessor.value("count", size_t(1)), accessor.value("componentType", component::kFloat));
  }
  return result;
}

}  // namespace tdct::gltf
