#include "share_key_times.h"

#include <cstring>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "gltf/accessor.h"
#include "gltf_util.h"

namespace tdct::gltf {
namespace {

using nlohmann::json;

// Extensions known to hold no accessor index (materials, textures, lights, visibility, quantisation, Draco's
// attribute ids, XMP, levels of detail of nodes): renumbering accessors cannot break them.
bool names_no_accessor(const std::string& name) {
  static const char* prefixes[] = {"KHR_materials_", "KHR_texture_", "KHR_lights_", "EXT_texture_", "EXT_lights_",
                                   "KHR_node_visibility", "KHR_mesh_quantization", "KHR_draco_mesh_compression",
                                   "KHR_xmp", "MSFT_texture_dds", "MSFT_lod"};
  for (const char* p : prefixes)
    if (name.rfind(p, 0) == 0) return true;
  return false;
}

// Every extension name the document uses: extensionsUsed and the keys of every "extensions" object, wherever it
// sits (an extension missing from extensionsUsed still counts).
void collect_extension_names(const json& j, std::set<std::string>& names) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (it.key() == "extensions" && it.value().is_object())
        for (auto e = it.value().begin(); e != it.value().end(); ++e) names.insert(e.key());
      collect_extension_names(it.value(), names);
    }
  } else if (j.is_array()) {
    for (const json& v : j) collect_extension_names(v, names);
  }
}

// Applies `f` to every accessor reference of the core spec (the same ones accessor_use_counts counts).
template <typename F>
void for_each_accessor_reference(json& root, F&& f) {
  auto visit = [&](json& v) {
    if (v.is_number_integer()) f(v);
  };
  if (root.contains("meshes") && root["meshes"].is_array())
    for (json& mesh : root["meshes"]) {
      if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array()) continue;
      for (json& prim : mesh["primitives"]) {
        if (!prim.is_object()) continue;
        if (prim.contains("attributes") && prim["attributes"].is_object())
          for (auto& a : prim["attributes"].items()) visit(a.value());
        if (prim.contains("indices")) visit(prim["indices"]);
        if (prim.contains("targets") && prim["targets"].is_array())
          for (json& t : prim["targets"])
            if (t.is_object())
              for (auto& a : t.items()) visit(a.value());
      }
    }
  if (root.contains("skins") && root["skins"].is_array())
    for (json& skin : root["skins"])
      if (skin.is_object() && skin.contains("inverseBindMatrices")) visit(skin["inverseBindMatrices"]);
  if (root.contains("animations") && root["animations"].is_array())
    for (json& anim : root["animations"]) {
      if (!anim.is_object() || !anim.contains("samplers") || !anim["samplers"].is_array()) continue;
      for (json& s : anim["samplers"]) {
        if (!s.is_object()) continue;
        if (s.contains("input")) visit(s["input"]);
        if (s.contains("output")) visit(s["output"]);
      }
    }
}

// A key-time accessor that may be merged into another: plain float data, nothing of the user's attached to it.
bool mergeable_times(const json& acc) {
  if (!acc.is_object() || !acc.contains("bufferView") || acc.contains("sparse")) return false;
  if (acc.contains("name") || acc.contains("extras") || acc.contains("extensions") || acc.contains("normalized"))
    return false;
  const json component = acc.value("componentType", json()), type = acc.value("type", json()),
             count = acc.value("count", json());
  return component.is_number_integer() && component.get<int64_t>() == 5126 && type.is_string() &&
         type.get<std::string>() == "SCALAR" && count.is_number_unsigned() && count.get<uint64_t>() > 0;
}

}  // namespace

SharedKeyTimes share_identical_key_times(Document& doc) {
  SharedKeyTimes result;
  if (!doc.json.contains("animations") || !doc.json["animations"].is_array() || !doc.json.contains("accessors") ||
      !doc.json["accessors"].is_array())
    return result;
  std::set<std::string> extensions;
  collect_extension_names(doc.json, extensions);
  for (const json& name : array_member(doc.json, "extensionsUsed"))
    if (name.is_string()) extensions.insert(name.get<std::string>());
  for (const std::string& name : extensions)
    if (!names_no_accessor(name)) {
      result.skipped_unknown_extension = true;
      return result;
    }

  json& accessors = doc.json["accessors"];
  const size_t accessor_count = accessors.size();
  const std::vector<int> uses = accessor_use_counts(doc);
  std::vector<int> replaced_by(accessor_count, -1);
  for (json& animation : doc.json["animations"]) {
    if (!animation.is_object() || !animation.contains("samplers") || !animation["samplers"].is_array()) continue;
    json& samplers = animation["samplers"];
    // Accessors this animation's samplers use as inputs, and how often: only those used there alone, and only as
    // inputs, are merged (an accessor also used as an output or elsewhere keeps its identity).
    // An accessor index, or -1 when the value is none (the validator reports those; they are left as they are).
    auto index_of = [&](const json& sampler, const char* key) -> int {
      const json v = sampler.is_object() ? sampler.value(key, json()) : json();
      if (!v.is_number_integer() || v.get<int64_t>() < 0 || uint64_t(v.get<int64_t>()) >= accessor_count) return -1;
      return int(v.get<int64_t>());
    };
    std::map<int, int> input_uses, output_uses;
    for (const json& s : samplers) {
      if (const int in = index_of(s, "input"); in >= 0) input_uses[in]++;
      if (const int out = index_of(s, "output"); out >= 0) output_uses[out]++;
    }
    // The lowest-numbered accessor with each set of times, keyed by count then by the float bits.
    std::map<std::pair<uint32_t, std::string>, int> first_with_times;
    for (const auto& [index, count] : input_uses) {
      if (uses[size_t(index)] != count || output_uses.count(index) || !mergeable_times(accessors[size_t(index)]))
        continue;
      std::vector<float> times;
      try {
        times = read_accessor_floats(doc, index);
      } catch (const Error&) {  // bad data is the validator's and the codec's to report, not ours
        continue;
      }
      std::string bits(times.size() * sizeof(float), '\0');
      if (!times.empty()) std::memcpy(bits.data(), times.data(), bits.size());
      const auto key = std::make_pair(uint32_t(times.size()), std::move(bits));
      const auto [it, inserted] = first_with_times.emplace(key, index);
      if (!inserted) replaced_by[size_t(index)] = it->second;
    }
    for (json& s : samplers) {
      const int in = index_of(s, "input");
      if (in >= 0 && replaced_by[size_t(in)] >= 0) s["input"] = uint64_t(replaced_by[size_t(in)]);  // unsigned, as parsed
    }
  }

  // Take the merged accessors out and renumber every reference to the others.
  std::vector<int> new_index(accessor_count, -1);
  json kept = json::array();
  for (size_t i = 0; i < accessor_count; ++i) {
    if (replaced_by[i] >= 0) {
      ++result.removed_accessors;
      continue;
    }
    new_index[i] = int(kept.size());
    kept.push_back(std::move(accessors[i]));
  }
  if (result.removed_accessors == 0) {  // nothing moved out of `accessors` but the kept ones: put them back
    accessors = std::move(kept);
    return result;
  }
  accessors = std::move(kept);
  for_each_accessor_reference(doc.json, [&](json& v) {
    const int64_t i = v.get<int64_t>();
    if (i >= 0 && uint64_t(i) < accessor_count) v = uint64_t(new_index[size_t(i)]);
  });
  return result;
}

}  // namespace tdct::gltf
