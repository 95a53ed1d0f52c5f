#include "gltf/validate.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "gltf/accessor.h"
#include "gltf/json_util.h"

namespace tdct::gltf {
namespace {

using nlohmann::json;
using detail::item_name;

constexpr int kUnsignedByte = 5121, kUnsignedShort = 5123, kUnsignedInt = 5125, kFloat = 5126;

const json& empty_array() {
  static const json kEmpty = json::array();
  return kEmpty;
}

// obj[key] as an array (a shared empty one when absent); Error when present but not an array.
const json& array_field(const json& obj, const char* key, const std::string& where) {
  const auto it = obj.find(key);
  if (it == obj.end()) return empty_array();
  if (!it->is_array()) throw Error(where + (where.empty() ? "\"" : ".") + key + (where.empty() ? "\"" : "") + " is not an array");
  return *it;
}

std::string field(const std::string& where, const char* key) { return where.empty() ? key : where + "." + key; }

// An index into `array` (`limit` entries): `v` must be a non-negative integer below `limit`.
uint64_t index_value(const json& v, uint64_t limit, const std::string& where, const char* array) {
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<int64_t>() >= 0))
    throw Error(where + ": " + v.dump() + " is not a valid " + array + " index");
  const uint64_t i = v.get<uint64_t>();
  if (i >= limit) throw Error(where + ": " + item_name(array, i) + " does not exist");
  return i;
}

// What the checks need to know about each accessor (validate_accessor() already checked the fields exist).
struct AccessorFacts {
  uint64_t count = 0;
  std::string type;
  int component_type = 0;
  bool has_data = false;  // a bufferView or sparse values; else zeros until an extension supplies them
};

std::string describe_number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", v);
  return text;
}

class Validator {
 public:
  explicit Validator(const Document& doc) : doc_(doc), root_(doc.json) {}

  void run() {
    check_asset();
    collect_accessors();
    check_unbacked_budget();
    check_accessor_alignment();
    count("meshes", meshes_);
    count("skins", skins_);
    count("cameras", cameras_);
    check_nodes();
    check_scenes();
    check_meshes();
    check_reference_budget();
    check_skins();
    check_animations();
  }

 private:
  void count(const char* key, uint64_t& n) { n = array_field(root_, key, "").size(); }

  const AccessorFacts& accessor(const json& v, const std::string& where, uint64_t* index = nullptr) {
    const uint64_t i = index_value(v, accessors_.size(), where, "accessors");
    if (index) *index = i;
    return accessors_[i];
  }

  void check_asset() {
    const auto asset = root_.find("asset");
    if (asset == root_.end() || !asset->is_object()) throw Error("\"asset\" is missing (glTF 2.0 requires asset.version)");
    int major = 0, minor = 0;
    if (!parse_version(*asset, "version", &major, &minor)) throw Error("asset.version is missing or not \"major.minor\"");
    if (major != 2)
      throw Error("asset.version \"" + (*asset)["version"].get<std::string>() + "\": glTF major version " +
                  std::to_string(major) + " is not supported (only 2.x)");
    if (asset->contains("minVersion")) {
      if (!parse_version(*asset, "minVersion", &major, &minor)) throw Error("asset.minVersion is not \"major.minor\"");
      if (major != 2 || minor > 0)
        throw Error("asset.minVersion \"" + (*asset)["minVersion"].get<std::string>() + "\" " +
                    (major > 2 || (major == 2 && minor > 0) ? "is newer than the supported glTF 2.0"
                                                              : "is not a glTF 2.x version"));
    }
  }

  static bool parse_version(const json& asset, const char* key, int* major, int* minor) {
    const auto it = asset.find(key);
    if (it == asset.end() || !it->is_string()) return false;
    const std::string& text = it->get_ref<const std::string&>();
    const size_t dot = text.find('.');
    auto digits = [&](size_t from, size_t to) {
      if (from >= to || to - from > 6) return false;
      for (size_t i = from; i < to; ++i)
        if (text[i] < '0' || text[i] > '9') return false;
      return true;
    };
    if (dot == std::string::npos || !digits(0, dot) || !digits(dot + 1, text.size())) return false;
    *major = std::stoi(text.substr(0, dot));
    *minor = std::stoi(text.substr(dot + 1));
    return true;
  }

  void collect_accessors() {
    const json& accessors = array_field(root_, "accessors", "");
    accessors_.resize(accessors.size());
    for (size_t i = 0; i < accessors.size(); ++i) {
      const json& a = accessors[i];
      AccessorFacts& f = accessors_[i];
      f.count = a.at("count").get<uint64_t>();
      f.type = a.at("type").get<std::string>();
      f.component_type = a.at("componentType").get<int>();
      f.has_data = a.contains("sparse") || (a.contains("bufferView") && !meshopt_compressed(a["bufferView"]));
    }
  }

  // What the ReadPolicy allows data the file does not hold to cost, for this input.
  uint64_t budget() const {
    const ReadPolicy& policy = read_policy();
    const uint64_t ratio = std::max<uint64_t>(1, policy.unbacked_bytes_per_source_byte);
    return std::max(policy.unbacked_floor_bytes,
                    doc_.source_bytes > UINT64_MAX / ratio ? UINT64_MAX : doc_.source_bytes * ratio);
  }

  static uint64_t bytes_of(const AccessorFacts& f) {
    const uint64_t component = f.component_type == kFloat || f.component_type == kUnsignedInt ? 4
                               : f.component_type >= 5122 ? 2 : 1;
    return f.count * uint64_t(component_count(f.type)) * component;  // counts are capped: no overflow
  }

  // Accessors without bufferView cost memory the file does not hold: bound their total by the bytes read
  // (ReadPolicy), so a few hundred bytes of JSON cannot claim gigabytes.
  void check_unbacked_budget() {
    const json& accessors = array_field(root_, "accessors", "");
    const uint64_t allowed = budget();
    uint64_t total = 0;
    for (size_t i = 0; i < accessors.size(); ++i) {
      if (accessors[i].contains("bufferView")) continue;
      // validate_accessor() capped each count at 1 GiB of data, so this sum cannot overflow.
      total += bytes_of(accessors_[i]);
      if (total > allowed)
        throw Error(item_name("accessors", i) + ": accessors without bufferView claim " + std::to_string(total) +
                    " bytes in total, more than the " + std::to_string(allowed) + " allowed for a " +
                    std::to_string(doc_.source_bytes) + "-byte input");
    }
  }

  // Meshes read their accessors once per reference (a morph target is a frame the encoder holds in memory): many
  // references to one accessor amplify it without costing file bytes, so their total has the same bound.
  void check_reference_budget() {
    const json& meshes = array_field(root_, "meshes", "");
    const uint64_t allowed = budget();
    uint64_t total = 0;
    for (size_t m = 0; m < meshes.size(); ++m) {
      const json& primitives = meshes[m]["primitives"];
      for (size_t p = 0; p < primitives.size(); ++p) {
        for (const auto& a : primitives[p]["attributes"].items()) total += bytes_of(accessors_[a.value().get<size_t>()]);
        for (const json& target : array_field(primitives[p], "targets", ""))
          for (const auto& a : target.items()) total += bytes_of(accessors_[a.value().get<size_t>()]);
        if (total > allowed)
          throw Error(item_name("meshes", m) + ".primitives[" + std::to_string(p) + "]: the meshes' accessor references "
                      "add up to " + std::to_string(total) + " bytes, more than the " + std::to_string(allowed) +
                      " allowed for a " + std::to_string(doc_.source_bytes) + "-byte input");
      }
    }
  }

  // An EXT_meshopt_compression bufferView's bytes (in a fallback buffer) are zeros until a decoder expands them.
  bool meshopt_compressed(const json& view_index) const {
    const json& views = array_field(root_, "bufferViews", "");
    if (!view_index.is_number_unsigned() || view_index.get<uint64_t>() >= views.size()) return false;
    const json& view = views[view_index.get<size_t>()];
    const auto extensions = view.find("extensions");
    return extensions != view.end() && extensions->is_object() && extensions->contains("EXT_meshopt_compression");
  }

  // glTF 2.0 3.6.2.4: an accessor's offset, within its bufferView and within the buffer, is a multiple of the
  // component size; so is a stride.
  void check_accessor_alignment() {
    const json& accessors = array_field(root_, "accessors", "");
    const json& views = array_field(root_, "bufferViews", "");
    for (size_t i = 0; i < accessors.size(); ++i) {
      const json& a = accessors[i];
      if (!a.contains("bufferView")) continue;
      const std::string where = item_name("accessors", i);
      const uint64_t size = accessors_[i].component_type == kFloat || accessors_[i].component_type == kUnsignedInt ? 4
                            : accessors_[i].component_type >= 5122 ? 2 : 1;
      const uint64_t offset = detail::get_uint_or(a, "byteOffset", 0, where);
      const json& view = views.at(a["bufferView"].get<size_t>());
      const uint64_t view_offset = detail::get_uint_or(view, "byteOffset", 0, where);
      if (offset % size != 0)
        throw Error(where + ": byteOffset " + std::to_string(offset) + " is not a multiple of the component size " +
                    std::to_string(size));
      if ((view_offset + offset) % size != 0)
        throw Error(where + ": bufferViews[" + std::to_string(a["bufferView"].get<size_t>()) + "].byteOffset " +
                    std::to_string(view_offset) + " + byteOffset " + std::to_string(offset) +
                    " is not a multiple of the component size " + std::to_string(size));
      const uint64_t stride = detail::get_uint_or(view, "byteStride", 0, where);
      if (stride % size != 0)
        throw Error(where + ": byteStride " + std::to_string(stride) + " is not a multiple of the component size " +
                    std::to_string(size));
    }
  }

  // Children indices exist, no node is its own child or has two parents, and the hierarchy has no cycle
  // (a forest). The cycle search follows parent links with a three-state mark: linear, no recursion.
  void check_nodes() {
    const json& nodes = array_field(root_, "nodes", "");
    parent_.assign(nodes.size(), -1);
    for (size_t i = 0; i < nodes.size(); ++i) {
      const std::string where = item_name("nodes", i);
      const json& node = nodes[i];
      if (!node.is_object()) throw Error(where + " is not an object");
      const json& children = array_field(node, "children", where);
      for (size_t k = 0; k < children.size(); ++k) {
        const std::string child_where = where + ".children[" + std::to_string(k) + "]";
        const uint64_t c = index_value(children[k], nodes.size(), child_where, "nodes");
        if (c == i) throw Error(child_where + ": nodes[" + std::to_string(c) + "] is its own child");
        if (parent_[c] == int64_t(i)) throw Error(child_where + ": nodes[" + std::to_string(c) + "] is listed twice");
        if (parent_[c] >= 0)
          throw Error(item_name("nodes", c) + " has two parents: nodes[" + std::to_string(parent_[c]) + "] and " + where);
        parent_[c] = int64_t(i);
      }
      if (node.contains("mesh")) index_value(node["mesh"], meshes_, field(where, "mesh"), "meshes");
      if (node.contains("skin")) index_value(node["skin"], skins_, field(where, "skin"), "skins");
      if (node.contains("camera")) index_value(node["camera"], cameras_, field(where, "camera"), "cameras");
      check_numbers(node, "matrix", 16, where);
      check_numbers(node, "translation", 3, where);
      check_numbers(node, "rotation", 4, where);
      check_numbers(node, "scale", 3, where);
      check_numbers(node, "weights", 0, where);
    }
    std::vector<char> state(nodes.size(), 0);  // 0 unvisited, 1 on the current walk up, 2 known to reach a root
    std::vector<size_t> walk;
    for (size_t start = 0; start < nodes.size(); ++start) {
      walk.clear();
      int64_t n = int64_t(start);
      while (n >= 0 && state[size_t(n)] == 0) {
        state[size_t(n)] = 1;
        walk.push_back(size_t(n));
        n = parent_[size_t(n)];
      }
      if (n >= 0 && state[size_t(n)] == 1)
        throw Error(item_name("nodes", size_t(parent_[size_t(n)])) + ".children: nodes[" + std::to_string(n) +
                    "] is its own ancestor (the node hierarchy has a cycle)");
      for (size_t w : walk) state[w] = 2;
    }
  }

  // obj[key], when present, is an array of finite numbers (of `size` entries unless 0).
  static void check_numbers(const json& obj, const char* key, size_t size, const std::string& where) {
    const auto it = obj.find(key);
    if (it == obj.end()) return;
    const std::string name = field(where, key);
    if (!it->is_array() || (size && it->size() != size))
      throw Error(name + " is not an array of " + (size ? std::to_string(size) + " " : "") + "numbers");
    for (const json& v : *it)
      if (!v.is_number() || !std::isfinite(v.get<double>())) throw Error(name + " holds a non-number " + v.dump());
  }

  void check_scenes() {
    const json& scenes = array_field(root_, "scenes", "");
    if (root_.contains("scene")) index_value(root_["scene"], scenes.size(), "scene", "scenes");
    std::vector<size_t> seen_in(parent_.size(), SIZE_MAX);
    for (size_t s = 0; s < scenes.size(); ++s) {
      const std::string where = item_name("scenes", s);
      if (!scenes[s].is_object()) throw Error(where + " is not an object");
      const json& nodes = array_field(scenes[s], "nodes", where);
      for (size_t k = 0; k < nodes.size(); ++k) {
        const std::string node_where = where + ".nodes[" + std::to_string(k) + "]";
        const uint64_t n = index_value(nodes[k], parent_.size(), node_where, "nodes");
        if (parent_[n] >= 0)
          throw Error(node_where + ": nodes[" + std::to_string(n) + "] is not a root node (it is a child of nodes[" +
                      std::to_string(parent_[n]) + "])");
        if (seen_in[n] == s) throw Error(node_where + ": nodes[" + std::to_string(n) + "] is listed twice");
        seen_in[n] = s;
      }
    }
  }

  void check_meshes() {
    const json& meshes = array_field(root_, "meshes", "");
    mesh_targets_.assign(meshes.size(), 0);
    for (size_t m = 0; m < meshes.size(); ++m) {
      const std::string where = item_name("meshes", m);
      if (!meshes[m].is_object()) throw Error(where + " is not an object");
      const json& primitives = array_field(meshes[m], "primitives", where);
      if (primitives.empty()) throw Error(where + ".primitives is missing or empty");
      for (size_t p = 0; p < primitives.size(); ++p) {
        const size_t targets = check_primitive(primitives[p], where + ".primitives[" + std::to_string(p) + "]");
        if (p > 0 && targets != mesh_targets_[m])
          throw Error(where + ".primitives[" + std::to_string(p) + "] has " + std::to_string(targets) +
                      " morph targets, primitives[0] has " + std::to_string(mesh_targets_[m]));
        mesh_targets_[m] = targets;
      }
      check_numbers(meshes[m], "weights", 0, where);
      if (meshes[m].contains("weights") && meshes[m]["weights"].size() != mesh_targets_[m])
        throw Error(where + ".weights has " + std::to_string(meshes[m]["weights"].size()) + " entries for " +
                    std::to_string(mesh_targets_[m]) + " morph targets");
    }
    const json& nodes = array_field(root_, "nodes", "");
    for (size_t i = 0; i < nodes.size(); ++i) {
      if (!nodes[i].contains("weights")) continue;
      const size_t targets = nodes[i].contains("mesh") ? mesh_targets_[nodes[i]["mesh"].get<size_t>()] : 0;
      if (nodes[i]["weights"].size() != targets)
        throw Error(item_name("nodes", i) + ".weights has " + std::to_string(nodes[i]["weights"].size()) +
                    " entries, its mesh has " + std::to_string(targets) + " morph targets");
    }
  }

  // Returns the primitive's morph target count.
  size_t check_primitive(const json& prim, const std::string& where) {
    if (!prim.is_object()) throw Error(where + " is not an object");
    const auto attributes = prim.find("attributes");
    if (attributes == prim.end() || !attributes->is_object()) throw Error(where + ".attributes is missing");
    uint64_t vertices = 0;
    std::string first;
    for (const auto& a : attributes->items()) {
      const std::string name = where + ".attributes." + a.key();
      const AccessorFacts& f = accessor(a.value(), name);
      if (first.empty()) {
        first = a.key();
        vertices = f.count;
      } else if (f.count != vertices) {
        throw Error(name + " has " + std::to_string(f.count) + " elements, " + first + " has " + std::to_string(vertices));
      }
    }
    if (prim.contains("mode")) {
      const auto& mode = prim["mode"];
      if (!mode.is_number_integer() || mode.get<int64_t>() < 0 || mode.get<int64_t>() > 6)
        throw Error(where + ".mode " + mode.dump() + " is not 0..6");
    }
    if (prim.contains("indices")) {
      uint64_t index = 0;
      const AccessorFacts& f = accessor(prim["indices"], where + ".indices", &index);
      if (f.type != "SCALAR" ||
          (f.component_type != kUnsignedByte && f.component_type != kUnsignedShort && f.component_type != kUnsignedInt))
        throw Error(where + ".indices: accessors[" + std::to_string(index) +
                    "] is not a SCALAR of unsigned byte, short or int");
      if (f.has_data && !first.empty()) {
        // The largest index once per accessor: primitives sharing one would otherwise re-read it each time.
        auto known = max_index_.find(index);
        if (known == max_index_.end()) {
          const std::vector<uint32_t> values = read_indices(doc_, int(index));
          size_t at = 0;
          for (size_t k = 1; k < values.size(); ++k)
            if (values[k] > values[at]) at = k;
          known = max_index_.emplace(index, std::make_pair(values[at], at)).first;
        }
        const auto [largest, at] = known->second;
        if (largest >= vertices)
          throw Error(where + ".indices: accessors[" + std::to_string(index) + "] value " + std::to_string(at) + " is " +
                      std::to_string(largest) + ", the primitive has " + std::to_string(vertices) + " vertices");
      }
    }
    const json& targets = array_field(prim, "targets", where);
    for (size_t t = 0; t < targets.size(); ++t) {
      const std::string target_where = where + ".targets[" + std::to_string(t) + "]";
      if (!targets[t].is_object()) throw Error(target_where + " is not an object");
      for (const auto& a : targets[t].items()) {
        const AccessorFacts& f = accessor(a.value(), target_where + "." + a.key());
        if (!first.empty() && f.count != vertices)
          throw Error(target_where + "." + a.key() + " has " + std::to_string(f.count) + " elements, the base has " +
                      std::to_string(vertices));
      }
    }
    return targets.size();
  }

  void check_skins() {
    const json& skins = array_field(root_, "skins", "");
    skin_joints_.assign(skins.size(), 0);
    const size_t node_count = parent_.size();
    std::vector<size_t> seen_in(node_count, SIZE_MAX);
    for (size_t s = 0; s < skins.size(); ++s) {
      const std::string where = item_name("skins", s);
      if (!skins[s].is_object()) throw Error(where + " is not an object");
      const json& joints = array_field(skins[s], "joints", where);
      if (joints.empty()) throw Error(where + ".joints is missing or empty");
      for (size_t k = 0; k < joints.size(); ++k) {
        const std::string joint_where = where + ".joints[" + std::to_string(k) + "]";
        const uint64_t n = index_value(joints[k], node_count, joint_where, "nodes");
        if (seen_in[n] == s) throw Error(joint_where + ": nodes[" + std::to_string(n) + "] is listed twice");
        seen_in[n] = s;
      }
      skin_joints_[s] = joints.size();
      if (skins[s].contains("skeleton")) index_value(skins[s]["skeleton"], node_count, where + ".skeleton", "nodes");
      if (skins[s].contains("inverseBindMatrices")) {
        uint64_t index = 0;
        const AccessorFacts& f = accessor(skins[s]["inverseBindMatrices"], where + ".inverseBindMatrices", &index);
        if (f.type != "MAT4" || f.component_type != kFloat)
          throw Error(where + ".inverseBindMatrices: accessors[" + std::to_string(index) + "] is not a float MAT4");
        if (f.count < joints.size())
          throw Error(where + ".inverseBindMatrices: accessors[" + std::to_string(index) + "] has " +
                      std::to_string(f.count) + " matrices for " + std::to_string(joints.size()) + " joints");
      }
    }
    // JOINTS_n values index the skin's joint list of every node that draws the mesh with that skin.
    const json& nodes = array_field(root_, "nodes", "");
    const json& meshes = array_field(root_, "meshes", "");
    for (size_t i = 0; i < nodes.size(); ++i) {
      if (!nodes[i].contains("skin") || !nodes[i].contains("mesh")) continue;
      const size_t skin = nodes[i]["skin"].get<size_t>(), mesh = nodes[i]["mesh"].get<size_t>();
      const json& primitives = meshes[mesh]["primitives"];
      for (size_t p = 0; p < primitives.size(); ++p)
        for (const auto& a : primitives[p]["attributes"].items()) {
          if (a.key().rfind("JOINTS_", 0) != 0) continue;
          const uint64_t index = a.value().get<uint64_t>();
          if (!accessors_[index].has_data) continue;
          // The largest (or a non-finite or negative) joint value once per accessor: many nodes may draw one mesh.
          auto known = max_joint_.find(index);
          if (known == max_joint_.end()) {
            const std::vector<float> values = read_accessor_floats(doc_, int(index));
            float worst = 0;
            for (float v : values)
              if (!(v >= 0 && std::isfinite(v))) {
                worst = v;
                break;
              } else if (v > worst) {
                worst = v;
              }
            known = max_joint_.emplace(index, worst).first;
          }
          const float worst = known->second;
          if (!(worst >= 0 && worst < float(skin_joints_[skin])))
            throw Error(item_name("meshes", mesh) + ".primitives[" + std::to_string(p) + "].attributes." + a.key() +
                        ": joint " + describe_number(worst) + " does not exist in skins[" + std::to_string(skin) +
                        "] (" + std::to_string(skin_joints_[skin]) + " joints), used by nodes[" + std::to_string(i) + "]");
        }
    }
  }

  void check_animations() {
    const json& animations = array_field(root_, "animations", "");
    const json& nodes = array_field(root_, "nodes", "");
    for (size_t a = 0; a < animations.size(); ++a) {
      const std::string where = item_name("animations", a);
      const json& animation = animations[a];
      if (!animation.is_object()) throw Error(where + " is not an object");
      const json& samplers = array_field(animation, "samplers", where);
      const json& channels = array_field(animation, "channels", where);
      std::vector<int> interpolation(samplers.size());  // 0 LINEAR, 1 STEP, 2 CUBICSPLINE
      for (size_t s = 0; s < samplers.size(); ++s)
        interpolation[s] = check_sampler(samplers[s], where + ".samplers[" + std::to_string(s) + "]");
      std::vector<std::vector<std::string>> animated(nodes.size());  // paths already animated per node
      for (size_t c = 0; c < channels.size(); ++c) {
        const std::string channel_where = where + ".channels[" + std::to_string(c) + "]";
        const json& channel = channels[c];
        if (!channel.is_object()) throw Error(channel_where + " is not an object");
        if (!channel.contains("sampler")) throw Error(channel_where + ": missing \"sampler\"");
        const uint64_t s = index_value(channel["sampler"], samplers.size(), channel_where + ".sampler", "samplers");
        const auto target = channel.find("target");
        if (target == channel.end() || !target->is_object()) throw Error(channel_where + ".target is missing");
        if (!target->contains("node")) continue;  // e.g. KHR_animation_pointer: not a node property
        const uint64_t n = index_value((*target)["node"], nodes.size(), channel_where + ".target.node", "nodes");
        const auto path_it = target->find("path");
        const std::string path = path_it != target->end() && path_it->is_string() ? path_it->get<std::string>() : "";
        const bool weights = path == "weights";
        if (path != "translation" && path != "rotation" && path != "scale" && !weights)
          throw Error(channel_where + ".target.path " + (path_it == target->end() ? "is missing" : path_it->dump() + " is not translation, rotation, scale or weights"));
        for (const std::string& p : animated[n])
          if (p == path)
            throw Error(channel_where + ": nodes[" + std::to_string(n) + "]." + path + " is already animated by another channel");
        animated[n].push_back(path);
        const std::string sampler_where = where + ".samplers[" + std::to_string(s) + "]";
        const AccessorFacts& input = accessors_[samplers[s]["input"].get<size_t>()];
        const AccessorFacts& output = accessors_[samplers[s]["output"].get<size_t>()];
        const char* expected_type = weights ? "SCALAR" : path == "rotation" ? "VEC4" : "VEC3";
        if (output.type != expected_type)
          throw Error(sampler_where + ".output is " + output.type + ", " + channel_where + " (" + path + ") needs " + expected_type);
        uint64_t per_key = interpolation[s] == 2 ? 3 : 1;
        std::string what = interpolation[s] == 2 ? "3 x " : "";
        if (weights) {
          const json& node = nodes[n];
          const uint64_t targets = node.contains("mesh") ? mesh_targets_[node["mesh"].get<size_t>()] : 0;
          if (targets == 0)
            throw Error(channel_where + ": weights of nodes[" + std::to_string(n) + "], which has no morph targets");
          per_key *= targets;
          what += std::to_string(targets) + " targets x ";
        }
        if (output.count != input.count * per_key)
          throw Error(sampler_where + ": output has " + std::to_string(output.count) + " values, " + what +
                      std::to_string(input.count) + " keys need " + std::to_string(input.count * per_key) + " (" +
                      (interpolation[s] == 2 ? "CUBICSPLINE" : interpolation[s] == 1 ? "STEP" : "LINEAR") + ", " +
                      channel_where + " " + path + ")");
      }
    }
  }

  // Returns 0 for LINEAR, 1 for STEP, 2 for CUBICSPLINE.
  int check_sampler(const json& sampler, const std::string& where) {
    if (!sampler.is_object()) throw Error(where + " is not an object");
    if (!sampler.contains("input") || !sampler.contains("output")) throw Error(where + ": missing \"input\" or \"output\"");
    uint64_t input_index = 0;
    const AccessorFacts& input = accessor(sampler["input"], where + ".input", &input_index);
    accessor(sampler["output"], where + ".output");
    int interpolation = 0;
    if (sampler.contains("interpolation")) {
      const json& value = sampler["interpolation"];
      const std::string name = value.is_string() ? value.get<std::string>() : "";
      if (name == "STEP") interpolation = 1;
      else if (name == "CUBICSPLINE") interpolation = 2;
      else if (name != "LINEAR") throw Error(where + ".interpolation " + value.dump() + " is not LINEAR, STEP or CUBICSPLINE");
    }
    if (input.type != "SCALAR" || input.component_type != kFloat)
      throw Error(where + ".input: accessors[" + std::to_string(input_index) + "] is not a float SCALAR");
    if (interpolation == 2 && input.count < 2) throw Error(where + ": CUBICSPLINE needs at least 2 keys");
    // Once per accessor: samplers often share their key times.
    if (!input.has_data || !checked_times_.insert(input_index).second) return interpolation;
    const std::vector<float> times = read_accessor_floats(doc_, int(input_index));
    for (size_t k = 0; k < times.size(); ++k) {
      if (!std::isfinite(times[k]) || times[k] < 0)
        throw Error(where + ".input: accessors[" + std::to_string(input_index) + "] key time " + std::to_string(k) +
                    " is " + describe_number(times[k]) + " (key times are finite and non-negative)");
      if (k > 0 && !(times[k] > times[k - 1]))
        throw Error(where + ".input: accessors[" + std::to_string(input_index) + "] key time " + std::to_string(k) + " (" +
                    describe_number(times[k]) + ") is not greater than key time " + std::to_string(k - 1) + " (" +
                    describe_number(times[k - 1]) + "); key times must increase strictly");
    }
    return interpolation;
  }

  const Document& doc_;
  const json& root_;
  std::vector<AccessorFacts> accessors_;
  std::vector<int64_t> parent_;
  std::vector<size_t> mesh_targets_, skin_joints_;
  std::map<uint64_t, std::pair<uint32_t, size_t>> max_index_;  // index accessor -> (largest value, its position)
  std::map<uint64_t, float> max_joint_;                         // JOINTS_n accessor -> largest or invalid value
  std::set<uint64_t> checked_times_;                            // sampler input accessors already checked
  uint64_t meshes_ = 0, skins_ = 0, cameras_ = 0;
};

}  // namespace

size_t json_nesting_depth(const uint8_t* text, size_t size) {
  size_t depth = 0, deepest = 0;
  bool in_string = false;
  for (size_t i = 0; i < size; ++i) {
    const uint8_t c = text[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

void validate_document(const Document& doc) { Validator(doc).run(); }

}  // namespace tdct::gltf
