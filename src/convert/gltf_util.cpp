#include "gltf_util.h"

#include <algorithm>
#include <filesystem>
#include <set>

#include "gltf/accessor.h"
#include "gltf/json_number.h"
#include "tdct_gltf.h"

namespace tdct::gltf {

const nlohmann::json& array_member(const nlohmann::json& j, const char* key) {
  static const nlohmann::json empty = nlohmann::json::array();
  return j.is_object() && j.contains(key) && j[key].is_array() ? j[key] : empty;
}

const nlohmann::json& object_member(const nlohmann::json& j, const char* key) {
  static const nlohmann::json empty = nlohmann::json::object();
  return j.is_object() && j.contains(key) && j[key].is_object() ? j[key] : empty;
}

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

}  // namespace

bool extensions_may_name_accessors(const nlohmann::json& root) {
  std::set<std::string> extensions;
  collect_extension_names(root, extensions);
  for (const json& name : array_member(root, "extensionsUsed"))
    if (name.is_string()) extensions.insert(name.get<std::string>());
  for (const std::string& name : extensions)
    if (!names_no_accessor(name)) return true;
  return false;
}

uint32_t remove_accessors(nlohmann::json& root, const std::vector<bool>& removed) {
  if (!root.contains("accessors") || !root["accessors"].is_array()) return 0;
  json& accessors = root["accessors"];
  const size_t accessor_count = accessors.size();
  std::vector<int> new_index(accessor_count, -1);
  uint32_t count = 0;
  json kept = json::array();
  for (size_t i = 0; i < accessor_count; ++i) {
    if (i < removed.size() && removed[i]) {
      ++count;
      continue;
    }
    new_index[i] = int(kept.size());
    kept.push_back(std::move(accessors[i]));
  }
  accessors = std::move(kept);
  if (count == 0) return 0;  // nothing moved out of `accessors` but the kept ones, all put back
  for_each_accessor_reference(root, [&](json& v) {
    const int64_t i = v.get<int64_t>();
    if (i >= 0 && uint64_t(i) < accessor_count) v = uint64_t(new_index[size_t(i)]);
  });
  return count;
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
  a["min"] = float_array_json(lo.data(), lo.size());
  a["max"] = float_array_json(hi.data(), hi.size());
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

namespace {

void collect_buffer_view_references(const nlohmann::json& node, std::vector<bool>& used) {
  if (node.is_object()) {
    for (auto it = node.begin(); it != node.end(); ++it) {
      // Indices we assign are signed JSON integers, parsed ones unsigned: take both.
      if (it.key() == "bufferView" && it.value().is_number_integer() && it.value().get<int64_t>() >= 0 &&
          it.value().get<uint64_t>() < used.size())
        used[it.value().get<size_t>()] = true;
      else
        collect_buffer_view_references(it.value(), used);
    }
  } else if (node.is_array()) {
    for (const auto& child : node) collect_buffer_view_references(child, used);
  }
}

}  // namespace

uint64_t estimated_file_bytes(const Document& doc) {
  const nlohmann::json& views = array_member(doc.json, "bufferViews");
  // Views that something other than an accessor's own data refers to (images, sparse parts, extension streams)
  // count whole; a view only accessors read counts the bytes those accessors span, so that an accessor which
  // loses its data frees its bytes even when it shares the view (exporters often pack many into one view).
  std::vector<bool> whole(views.size(), false);
  std::vector<uint64_t> spans(views.size(), 0);
  for (auto it = doc.json.begin(); it != doc.json.end(); ++it)
    if (it.key() != "accessors") collect_buffer_view_references(it.value(), whole);
  for (const auto& acc : array_member(doc.json, "accessors")) {
    if (!acc.is_object()) continue;
    if (acc.contains("sparse")) collect_buffer_view_references(acc["sparse"], whole);
    const auto view = acc.find("bufferView");
    if (view == acc.end() || !view->is_number_integer() || view->get<int64_t>() < 0 || view->get<uint64_t>() >= views.size())
      continue;
    const int component_type = acc.value("componentType", component::kFloat);
    const uint32_t size = component_byte_size(component_type);
    const uint64_t component_bytes = size ? size : 4;  // validated on load; 4 as before for anything else
    int components = 1;
    try {
      components = component_count(acc.value("type", std::string("SCALAR")));
    } catch (const Error&) {
    }
    const uint64_t element = component_bytes * uint64_t(components);
    const uint64_t stride = views[view->get<size_t>()].value("byteStride", element);
    const uint64_t count = acc.value("count", uint64_t(0));
    spans[view->get<size_t>()] += count ? (count - 1) * stride + element : 0;
  }
  uint64_t json_bytes = dump_json(doc.json).size(), bin_bytes = 0;
  for (size_t i = 0; i < views.size(); ++i) {
    const uint64_t length = views[i].value("byteLength", uint64_t(0));
    const uint64_t used = whole[i] ? length : std::min(length, spans[i]);
    if (used == 0) {
      json_bytes -= std::min<uint64_t>(json_bytes, dump_json(views[i]).size() + 1);  // compact() drops it
      continue;
    }
    bin_bytes += (used + 3) / 4 * 4;
  }
  return 12 + 8 + (json_bytes + 3) / 4 * 4 + (bin_bytes ? 8 + bin_bytes : 0);
}

namespace {
const char* const kRewrittenMembers[] = {"accessors", "bufferViews", "buffers", "extensionsUsed", "extensionsRequired"};
}

DocumentCheckpoint::DocumentCheckpoint(const Document& doc, const std::string& object)
    : pointer_(object), object_(doc.json.at(pointer_)) {
  for (const char* name : kRewrittenMembers) {
    const bool has = doc.json.contains(name);
    had_member_.push_back(has);
    members_.emplace_back(name, has ? doc.json[name] : nlohmann::json());
  }
  for (const auto& b : doc.buffers) buffer_sizes_.push_back(b.size());
}

void DocumentCheckpoint::restore(Document& doc) const {
  doc.json.at(pointer_) = object_;  // assigns in place: references to the object stay valid
  for (size_t i = 0; i < members_.size(); ++i) {
    if (had_member_[i]) doc.json[members_[i].first] = members_[i].second;
    else doc.json.erase(members_[i].first);
  }
  doc.buffers.resize(buffer_sizes_.size());
  for (size_t i = 0; i < buffer_sizes_.size(); ++i) doc.buffers[i].resize(buffer_sizes_[i]);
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
