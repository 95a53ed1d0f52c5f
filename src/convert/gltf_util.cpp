#include "gltf_util.h"

#include "tdct_gltf.h"

#include <algorithm>
#include <filesystem>

namespace tdct::gltf {

const nlohmann::json& array_member(const nlohmann::json& j, const char* key) {
  static const nlohmann::json empty = nlohmann::json::array();
  return j.is_object() && j.contains(key) && j[key].is_array() ? j[key] : empty;
}

const nlohmann::json& object_member(const nlohmann::json& j, const char* key) {
  static const nlohmann::json empty = nlohmann::json::object();
  return j.is_object() && j.contains(key) && j[key].is_object() ? j[key] : empty;
}

std::vector<int> accessor_use_counts(const Document& doc) {
  const auto& j = doc.json;
  std::vector<int> uses(j.contains("accessors") ? j["accessors"].size() : 0, 0);
  auto use = [&](const nlohmann::json& v) {
    if (v.is_number_integer()) {
      int64_t i = v.get<int64_t>();
      if (i >= 0 && size_t(i) < uses.size()) uses[size_t(i)]++;
    }
  };
  for (const auto& mesh : array_member(j, "meshes"))
    for (const auto& prim : array_member(mesh, "primitives")) {
      for (const auto& a : object_member(prim, "attributes").items()) use(a.value());
      if (prim.contains("indices")) use(prim["indices"]);
      for (const auto& t : array_member(prim, "targets"))
        for (const auto& a : t.items()) use(a.value());
    }
  for (const auto& skin : array_member(j, "skins"))
    if (skin.contains("inverseBindMatrices")) use(skin["inverseBindMatrices"]);
  for (const auto& anim : array_member(j, "animations"))
    for (const auto& s : array_member(anim, "samplers")) {
      if (s.contains("input")) use(s["input"]);
      if (s.contains("output")) use(s["output"]);
    }
  return uses;
}

void make_dataless(nlohmann::json& a, size_t count, int component_type) {
  a.erase("bufferView");
  a.erase("byteOffset");
  a.erase("sparse");
  a.erase("normalized");
  a.erase("min");
  a.erase("max");
  a["count"] = count;
  a["componentType"] = component_type;
}

void set_min_max(nlohmann::json& a, const float* data, size_t count, int components) {
  if (count == 0) return;
  std::vector<float> lo(data, data + components), hi(data, data + components);
  for (size_t i = 0; i < count; ++i)
    for (int c = 0; c < components; ++c) {
      lo[c] = std::min(lo[c], data[i * components + c]);
      hi[c] = std::max(hi[c], data[i * components + c]);
    }
  a["min"] = lo;
  a["max"] = hi;
}

void add_extension_name(nlohmann::json& root, const char* list, const std::string& name) {
  auto& l = root[list];
  if (!l.is_array()) l = nlohmann::json::array();
  if (std::find(l.begin(), l.end(), name) == l.end()) l.push_back(name);
}

void remove_extension_name(nlohmann::json& root, const char* list, const std::string& name) {
  if (!root.contains(list)) return;
  auto& l = root[list];
  l.erase(std::remove(l.begin(), l.end(), name), l.end());
  if (l.empty()) root.erase(list);
}

bool any_primitive_uses(const nlohmann::json& root, const std::string& name) {
  for (const auto& mesh : array_member(root, "meshes"))
    for (const auto& prim : array_member(mesh, "primitives"))
      if (prim.contains("extensions") && prim["extensions"].contains(name)) return true;
  return false;
}

bool extension_listed(const nlohmann::json& root, const std::string& name) {
  for (const auto& n : array_member(root, "extensionsUsed"))
    if (n.is_string() && n.get<std::string>() == name) return true;
  return false;
}

uint64_t file_size(const std::string& path) {
  std::error_code ec;
  auto s = std::filesystem::file_size(path, ec);
  return ec ? 0 : uint64_t(s);
}

void check_primitive_accessors(const Document& doc, const nlohmann::json& prim, const std::string& where) {
  const size_t count = array_member(doc.json, "accessors").size();
  auto check = [&](const nlohmann::json& v, const std::string& what) {
    if (!v.is_number_unsigned() || v.get<uint64_t>() >= count)
      throw ConvertError(kExitBadInput, where + ": " + what + " names a missing accessor");
  };
  for (const auto& a : object_member(prim, "attributes").items()) check(a.value(), "attribute " + a.key());
  if (prim.contains("indices")) check(prim["indices"], "indices");
  for (const auto& t : array_member(prim, "targets")) {
    if (!t.is_object()) throw ConvertError(kExitBadInput, where + ": a morph target is not an object");
    for (const auto& a : t.items()) check(a.value(), "morph target " + a.key());
  }
}

Document load_input(const std::string& input) {
  try {
    return load(input);
  } catch (const Error& e) {
    throw ConvertError(kExitBadInput, e.what());
  }
}

void save_output(const Document& doc, const std::string& output, const std::string& input) {
  SaveOptions options;
  options.input_path = input;
  try {
    save(doc, output, options);
  } catch (const Error& e) {
    throw ConvertError(kExitOutputFailed, e.what());
  }
}

uint64_t asset_size(const std::string& path, const Document& doc) {
  uint64_t total = file_size(path);
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  for (const char* list : {"buffers", "images"})
    for (const auto& item : array_member(doc.json, list)) {
      if (!item.contains("uri") || !item["uri"].is_string()) continue;
      const std::string uri = item["uri"].get<std::string>();
      if (uri.rfind("data:", 0) == 0) continue;
      total += file_size((dir / uri).string());
    }
  return total;
}

}  // namespace tdct::gltf
