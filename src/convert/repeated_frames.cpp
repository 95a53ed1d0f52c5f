#include "repeated_frames.h"

#include <cmath>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "common/metrics.h"
#include "gltf/accessor.h"
#include "gltf_util.h"

namespace tdct::gltf {
namespace {

using nlohmann::json;

// NORMAL and TANGENT deltas (unit vectors): far below the normal quantiser's default step (0.0078).
constexpr float kUnitTolerance = 1e-4f;
// A weight counts as 0 or 1 within this (exporters write exact 0 and 1; this only absorbs float noise).
constexpr float kWeightNoise = 1e-6f;

int index_in(const json& v, size_t limit) {
  if (!v.is_number_integer()) return -1;
  const int64_t i = v.get<int64_t>();
  return i >= 0 && uint64_t(i) < limit ? int(i) : -1;
}

// One target of one primitive: its attributes (sorted by name, as the JSON object keeps them) and, per attribute,
// the mean of each component, which two targets within the tolerance share within it too (a cheap rejection).
struct Target {
  std::vector<std::pair<std::string, std::vector<float>>> attributes;
  std::vector<std::vector<double>> means;
};

bool all_within(const std::vector<float>& a, const std::vector<float>& b, float tolerance) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!(std::fabs(a[i] - b[i]) <= tolerance)) return false;  // NaN never matches
  return true;
}

bool all_small(const std::vector<float>& a, float tolerance) {
  for (float x : a)
    if (!(std::fabs(x) <= tolerance)) return false;
  return true;
}

// What one mesh's merge needs: its primitives' targets read, the tolerance per primitive and attribute.
struct MeshTargets {
  std::vector<std::vector<Target>> targets;  // [primitive][target]
  std::vector<float> position_tolerance;     // per primitive, model units
  float tolerance(size_t p, const std::string& attribute) const {
    return attribute == "POSITION" ? position_tolerance[p] : kUnitTolerance;
  }
};

bool same_target(const MeshTargets& mt, size_t t, size_t u) {
  for (size_t p = 0; p < mt.targets.size(); ++p) {
    const Target &a = mt.targets[p][t], &b = mt.targets[p][u];
    if (a.attributes.size() != b.attributes.size()) return false;
    for (size_t k = 0; k < a.attributes.size(); ++k) {
      if (a.attributes[k].first != b.attributes[k].first) return false;
      const float tolerance = mt.tolerance(p, a.attributes[k].first);
      for (size_t c = 0; c < a.means[k].size(); ++c)
        if (!(std::fabs(a.means[k][c] - b.means[k][c]) <= tolerance)) return false;
    }
  }
  for (size_t p = 0; p < mt.targets.size(); ++p)
    for (size_t k = 0; k < mt.targets[p][t].attributes.size(); ++k)
      if (!all_within(mt.targets[p][t].attributes[k].second, mt.targets[p][u].attributes[k].second,
                      mt.tolerance(p, mt.targets[p][t].attributes[k].first)))
        return false;
  return true;
}

bool zero_target(const MeshTargets& mt, size_t t) {
  for (size_t p = 0; p < mt.targets.size(); ++p)
    for (const auto& [name, values] : mt.targets[p][t].attributes)
      if (!all_small(values, mt.tolerance(p, name))) return false;
  return true;
}

// The primitive's base POSITION bbox diagonal, as compare normalises by (0 when it cannot be read).
double base_diagonal(const Document& doc, const json& prim) {
  const int position = index_in(object_member(prim, "attributes").value("POSITION", json()),
                                array_member(doc.json, "accessors").size());
  if (position < 0) return 0;
  const std::vector<float> x = read_accessor_floats(doc, position);
  return metrics::bbox_diagonal(x.data(), x.size() / 3);
}

// Weights rows (T per key): each maps to the kept targets by adding the weights of the targets merged into one.
std::vector<float> remap_weights(const std::vector<float>& rows, size_t T, const std::vector<int>& new_index,
                                 size_t kept) {
  std::vector<float> out(rows.size() / T * kept, 0.0f);
  for (size_t r = 0; r < rows.size() / T; ++r)
    for (size_t t = 0; t < T; ++t)
      if (new_index[t] >= 0) out[r * kept + size_t(new_index[t])] += rows[r * T + t];
  return out;
}

json remap_weights_json(const json& weights, size_t T, const std::vector<int>& new_index, size_t kept) {
  std::vector<float> w(T);
  for (size_t t = 0; t < T; ++t) w[t] = weights[t].is_number() ? weights[t].get<float>() : 0.0f;
  json out = json::array();
  for (float x : remap_weights(w, T, new_index, kept)) out.push_back(x);
  return out;
}

// Merges mesh m's repeated targets (see merge_repeated_frames). `orphans` collects the accessors it stops using.
void merge_mesh(Document& doc, size_t m, double tolerance_percent, RepeatedFrames& result, std::vector<bool>& orphans) {
  json& mesh = doc.json["meshes"][m];
  if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array() || mesh["primitives"].empty())
    return;
  json& prims = mesh["primitives"];
  const size_t T = array_member(prims[0], "targets").size();
  if (T < kMinFrameTargets) return;
  for (const json& prim : prims) {
    if (array_member(prim, "targets").size() != T) return;
    for (const json& target : prim["targets"])
      if (!target.is_object() || target.empty()) return;
  }
  // The nodes that draw it, and the samplers that drive their weights (only theirs).
  std::set<size_t> nodes;
  const json& node_list = array_member(doc.json, "nodes");
  for (size_t n = 0; n < node_list.size(); ++n)
    if (node_list[n].is_object() && index_in(node_list[n].value("mesh", json()), SIZE_MAX) == int(m)) nodes.insert(n);
  if (nodes.empty()) return;
  std::set<std::pair<size_t, size_t>> samplers;  // (animation, sampler)
  const json& animations = array_member(doc.json, "animations");
  for (size_t a = 0; a < animations.size(); ++a)
    for (const json& c : array_member(animations[a], "channels")) {
      const json& target = object_member(c, "target");
      const int node = index_in(target.value("node", json()), node_list.size());
      const int s = index_in(c.value("sampler", json()), array_member(animations[a], "samplers").size());
      if (node >= 0 && nodes.count(size_t(node)) && target.value("path", std::string()) == "weights" && s >= 0)
        samplers.insert({a, size_t(s)});
    }
  if (samplers.empty()) return;
  // Those samplers drive nothing else, every key shows one frame or the base, and no tangents come along.
  for (size_t a = 0; a < animations.size(); ++a)
    for (const json& c : array_member(animations[a], "channels")) {
      const int s = index_in(c.value("sampler", json()), array_member(animations[a], "samplers").size());
      if (s < 0 || !samplers.count({a, size_t(s)})) continue;
      const json& target = object_member(c, "target");
      const int node = index_in(target.value("node", json()), node_list.size());
      if (node < 0 || !nodes.count(size_t(node)) || target.value("path", std::string()) != "weights") return;
    }
  const size_t accessor_count = array_member(doc.json, "accessors").size();
  std::map<int, std::vector<float>> outputs;  // output accessor -> its weights rows
  for (const auto& [a, s] : samplers) {
    const json& sampler = animations[a]["samplers"][s];
    if (sampler.value("interpolation", std::string("LINEAR")) == "CUBICSPLINE") return;
    const int output = index_in(sampler.value("output", json()), accessor_count);
    if (output < 0) return;
    if (outputs.count(output)) continue;
    std::vector<float> rows = read_accessor_floats(doc, output);
    if (rows.empty() || rows.size() % T != 0) return;
    for (size_t r = 0; r < rows.size(); r += T) {
      size_t ones = 0;
      for (size_t t = 0; t < T; ++t) {
        const float w = rows[r + t];
        if (std::fabs(w - 1.0f) <= kWeightNoise) ++ones;
        else if (!(std::fabs(w) <= kWeightNoise)) return;  // a blend: targets an application may mix
      }
      if (ones > 1) return;
    }
    outputs[output] = std::move(rows);
  }
  for (size_t n : nodes)
    if (node_list[n].contains("weights") && !(node_list[n]["weights"].is_array() && node_list[n]["weights"].size() == T))
      return;
  if (mesh.contains("weights") && !(mesh["weights"].is_array() && mesh["weights"].size() == T)) return;

  // Read every target, then compare each with the targets kept before it.
  MeshTargets mt;
  mt.targets.resize(prims.size());
  for (size_t p = 0; p < prims.size(); ++p) {
    mt.position_tolerance.push_back(float(tolerance_percent / 100.0 * base_diagonal(doc, prims[p])));
    for (const json& target : prims[p]["targets"]) {
      Target data;
      for (auto it = target.begin(); it != target.end(); ++it) {
        const int accessor = index_in(it.value(), accessor_count);
        if (accessor < 0) return;
        std::vector<float> values = read_accessor_floats(doc, accessor);
        const json& acc = doc.json["accessors"][size_t(accessor)];
        const size_t components = size_t(component_count(acc.value("type", std::string("SCALAR"))));
        std::vector<double> mean(components, 0.0);
        for (size_t i = 0; i < values.size(); ++i) mean[i % components] += values[i];
        for (double& x : mean) x /= double(std::max<size_t>(1, values.size() / components));
        data.attributes.emplace_back(it.key(), std::move(values));
        data.means.push_back(std::move(mean));
      }
      mt.targets[p].push_back(std::move(data));
    }
  }
  std::vector<int> representative(T, -1);  // itself (kept), another kept target, or -1 (equal to the base)
  std::vector<size_t> kept;
  uint32_t merged = 0, dropped = 0;
  for (size_t t = 0; t < T; ++t) {
    if (zero_target(mt, t)) {
      ++dropped;
      continue;
    }
    for (size_t u : kept)
      if (same_target(mt, t, u)) {
        representative[t] = int(u);
        ++merged;
        break;
      }
    if (representative[t] < 0) {
      representative[t] = int(t);
      kept.push_back(t);
    }
  }
  if (kept.empty() || kept.size() == T) return;  // no target left (invalid glTF), or nothing to merge

  std::vector<int> new_index(T, -1);
  for (size_t k = 0; k < kept.size(); ++k) new_index[kept[k]] = int(k);
  for (size_t t = 0; t < T; ++t)
    if (representative[t] >= 0) new_index[t] = new_index[size_t(representative[t])];
  for (json& prim : prims) {
    json targets = json::array();
    for (size_t t = 0; t < T; ++t) {
      if (representative[t] == int(t)) {
        targets.push_back(prim["targets"][t]);
        continue;
      }
      for (auto it = prim["targets"][t].begin(); it != prim["targets"][t].end(); ++it)
        orphans[size_t(it.value().get<int64_t>())] = true;
    }
    prim["targets"] = std::move(targets);
  }
  if (mesh.contains("weights")) mesh["weights"] = remap_weights_json(mesh["weights"], T, new_index, kept.size());
  if (mesh.contains("extras") && mesh["extras"].is_object() && mesh["extras"].contains("targetNames") &&
      mesh["extras"]["targetNames"].is_array() && mesh["extras"]["targetNames"].size() == T) {
    json names = json::array();
    for (size_t t : kept) names.push_back(mesh["extras"]["targetNames"][t]);
    mesh["extras"]["targetNames"] = std::move(names);
  }
  for (size_t n : nodes) {
    json& node = doc.json["nodes"][n];
    if (node.contains("weights")) node["weights"] = remap_weights_json(node["weights"], T, new_index, kept.size());
  }
  std::map<int, int> replaced;  // output accessor -> its remapped copy
  for (const auto& [output, rows] : outputs) {
    const std::vector<float> values = remap_weights(rows, T, new_index, kept.size());
    const int copy = add_float_accessor(doc, values.data(), values.size(), "SCALAR", true, false);
    const json& old = doc.json["accessors"][size_t(output)];
    if (old.contains("name")) doc.json["accessors"][size_t(copy)]["name"] = old["name"];
    replaced[output] = copy;
    orphans.resize(doc.json["accessors"].size(), false);
    orphans[size_t(output)] = true;
  }
  for (const auto& [a, s] : samplers) {
    json& sampler = doc.json["animations"][a]["samplers"][s];
    sampler["output"] = uint64_t(replaced.at(index_in(sampler["output"], SIZE_MAX)));
  }
  ++result.meshes;
  result.merged += merged;
  result.dropped += dropped;
}

}  // namespace

RepeatedFrames merge_repeated_frames(Document& doc, double position_tolerance_percent) {
  RepeatedFrames result;
  if (!doc.json.contains("meshes") || !doc.json["meshes"].is_array() || !doc.json.contains("animations")) return result;
  if (extensions_may_name_accessors(doc.json)) {
    result.skipped_unknown_extension = true;
    return result;
  }
  std::vector<bool> orphans(array_member(doc.json, "accessors").size(), false);
  for (size_t m = 0; m < doc.json["meshes"].size(); ++m) {
    try {
      merge_mesh(doc, m, position_tolerance_percent, result, orphans);
    } catch (const Error&) {  // data that cannot be read: the codec reports it, this pass leaves the mesh alone
    } catch (const nlohmann::json::exception&) {  // JSON of an unexpected shape (the same); read before any change
    }
  }
  // The targets and weights outputs taken out, where nothing else uses them.
  const std::vector<int> uses = accessor_use_counts(doc);
  orphans.resize(uses.size(), false);
  for (size_t i = 0; i < uses.size(); ++i) orphans[i] = orphans[i] && uses[i] == 0;
  result.removed_accessors = remove_accessors(doc.json, orphans);
  return result;
}

}  // namespace tdct::gltf
