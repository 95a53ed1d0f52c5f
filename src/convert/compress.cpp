// gltf-tdct compress: every triangle primitive with morph targets becomes a Draco-coded base mesh
// (KHR_draco_mesh_compression, edgebreaker valence) plus a TDCT motion stream (EXT_tdct_compression);
// everything else in the file is kept as it is.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <memory>
#include <set>

#include "bake_skin.h"
#include "common/parallel.h"
#include "gltf/accessor.h"
#include "gltf/document.h"
#include "gltf/json_number.h"
#include "gltf_util.h"
#include "lod.h"
#include "scene/scene_evaluator.h"
#include "tdct_decoder.h"
#include "tdct_format.h"
#include "tdct_gltf.h"

namespace tdct::gltf {
namespace {

using nlohmann::json;

// Extensions that change how buffer data is read: rewriting a file that requires one of these could corrupt it.
bool extension_is_safe_to_pass_through(const std::string& name) {
  static const char* prefixes[] = {"KHR_materials_", "KHR_texture_", "KHR_lights_", "EXT_texture_",
                                   "KHR_mesh_quantization", "KHR_node_visibility", "EXT_lights_"};
  for (const char* p : prefixes)
    if (name.rfind(p, 0) == 0) return true;
  return name == kDracoExtensionName;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

struct TargetData {
  std::vector<std::vector<float>> position, normal, tangent;  // per target, V x 3 (empty when absent)
};

// Draco and level-of-detail ordering rewrite the base attributes: only possible if no one else reads them.
bool base_is_rewritable(const json& prim, const std::vector<int>& uses) {
  for (const auto& a : prim["attributes"].items())
    if (uses[a.value().get<size_t>()] > 1) return false;
  return !(prim.contains("indices") && uses[prim["indices"].get<size_t>()] > 1);
}

// Why a triangle primitive's base cannot be Draco-coded ("" = it can).
std::string why_base_not_compressible(const json& prim) {
  if (prim.value("mode", 4) != 4) return "not a triangle list (mode " + std::to_string(prim.value("mode", 4)) + ")";
  if (!prim.contains("attributes") || !prim["attributes"].contains("POSITION")) return "no POSITION attribute";
  if (prim.contains("extensions") && (prim["extensions"].contains(kDracoExtensionName) ||
                                      prim["extensions"].contains(kExtensionName)))
    return "already compressed";
  return "";
}

// What makes a primitive's motion compressible, or why not (empty string = compressible).
std::string why_not_compressible(const json& prim, const std::vector<int>& uses) {
  std::string base = why_base_not_compressible(prim);
  if (!base.empty()) return base;
  if (!prim.contains("targets") || prim["targets"].empty()) return "no morph targets";
  if (prim["targets"].size() >= format::kMaxFrames) return "too many morph targets";
  for (const auto& t : prim["targets"])
    for (const auto& a : t.items())
      if (a.key() != "POSITION" && a.key() != "NORMAL" && a.key() != "TANGENT")
        return "morph target attribute " + a.key() + " is not supported";
  for (const auto& t : prim["targets"])
    for (const auto& a : t.items())
      if (uses[a.value().get<size_t>()] > 1) return "a morph target accessor is shared with another primitive";
  return "";
}

void require_finite(const std::vector<float>& v, const std::string& what) {
  for (float x : v)
    if (!std::isfinite(x)) throw ConvertError(kExitBadInput, what + " contains NaN or infinite values");
}

// Replaces a primitive's base attributes and indices by a KHR_draco_mesh_compression stream: the accessors keep
// their indices but lose their data (count, type and POSITION min/max describe the decoded mesh).
void attach_draco_base(Document& doc, json& prim, const DracoOutput& draco) {
  const uint32_t V = draco.decoded_vertex_count;
  json ext;
  ext["bufferView"] = add_buffer_view(doc, draco.bytes.data(), draco.bytes.size());
  ext["attributes"] = json::object();
  for (auto& [name, id] : draco.attribute_ids) ext["attributes"][name] = id;
  prim["extensions"][kDracoExtensionName] = ext;
  for (const auto& a : prim["attributes"].items()) {
    json& acc = doc.json["accessors"][a.value().get<size_t>()];
    const bool joints = a.key().rfind("JOINTS_", 0) == 0;
    const bool weights = a.key().rfind("WEIGHTS_", 0) == 0;
    make_dataless(acc, V, joints ? 5123 : weights ? draco.weights_component_type : 5126);
    if (weights && draco.weights_component_type != 5126) acc["normalized"] = true;
    if (a.key() == "POSITION") set_min_max(acc, draco.decoded_positions.data(), V, 3);
  }
  const int index_type = V > 65535 ? 5125 : 5123;
  if (prim.contains("indices")) {
    make_dataless(doc.json["accessors"][prim["indices"].get<size_t>()], draco.decoded_indices.size(), index_type);
  } else {
    doc.json["accessors"].push_back({{"count", draco.decoded_indices.size()}, {"componentType", index_type}, {"type", "SCALAR"}});
    prim["indices"] = doc.json["accessors"].size() - 1;
  }
}

// Static and skinned meshes: the share of the vertex-error target their Draco base may use; the keyed tracks that
// move them get the rest, sqrt(1 - share^2) of it (the two errors are independent, so their squares add).
constexpr double kStaticPositionShare = 0.7071067811865476;

// The angle of a Draco normal/tangent quantisation step (octahedral: about 180 degrees / 2^bits).
constexpr double kNormalStepDegrees = 0.75;

// Reads a primitive's base attributes (all of them, as floats) and its triangle list.
struct BaseMesh {
  uint32_t vertex_count = 0;
  std::vector<uint32_t> indices;
  std::map<std::string, std::vector<float>> attributes;
  std::map<std::string, int> components;
};

BaseMesh read_base_mesh(const Document& doc, const json& prim, const std::string& where) {
  BaseMesh base;
  for (const auto& a : prim["attributes"].items()) {
    base.attributes[a.key()] = read_accessor_floats(doc, a.value().get<int>());
    base.components[a.key()] = component_count(doc.json["accessors"][a.value().get<size_t>()]["type"].get<std::string>());
    require_finite(base.attributes[a.key()], where + " " + a.key());
  }
  base.vertex_count = uint32_t(base.attributes["POSITION"].size() / 3);
  if (prim.contains("indices")) {
    base.indices = read_indices(doc, prim["indices"].get<int>());
  } else {
    for (uint32_t i = 0; i < base.vertex_count; ++i) base.indices.push_back(i);
  }
  for (uint32_t i : base.indices)
    if (i >= base.vertex_count) throw ConvertError(kExitBadInput, where + ": index out of range");
  base.indices.resize(base.indices.size() / 3 * 3);
  return base;
}

// ---- Draco bits from the error budget (issue 16) ----

// Width and height of a PNG or JPEG image from its header (0, 0 when the format is not recognised).
std::pair<uint32_t, uint32_t> image_size(const uint8_t* p, size_t n) {
  auto be16 = [&](size_t i) { return uint32_t(p[i]) << 8 | p[i + 1]; };
  auto be32 = [&](size_t i) { return be16(i) << 16 | be16(i + 2); };
  static const uint8_t kPng[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  if (n >= 24 && std::equal(kPng, kPng + 8, p)) return {be32(16), be32(20)};
  if (n < 4 || p[0] != 0xFF || p[1] != 0xD8) return {0, 0};
  for (size_t i = 2; i + 9 < n;) {  // JPEG: walk the segments to the first start-of-frame
    if (p[i] != 0xFF) return {0, 0};
    const uint8_t marker = p[i + 1];
    if (marker == 0xFF) { ++i; continue; }
    if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC)
      return {be16(i + 7), be16(i + 5)};
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD9)) { i += 2; continue; }
    i += 2 + be16(i + 2);
  }
  return {0, 0};
}

// The largest side, in texels, of an image of the document (0 when unknown: remote, KTX2, WebP...).
uint32_t image_largest_side(const Document& doc, size_t image) {
  const json& images = array_member(doc.json, "images");
  if (image >= images.size() || !images[image].is_object()) return 0;
  const json& img = images[image];
  std::vector<uint8_t> head;
  if (img.contains("bufferView") && img["bufferView"].is_number_unsigned()) {
    const json& views = array_member(doc.json, "bufferViews");
    const size_t v = img["bufferView"].get<size_t>();
    if (v >= views.size()) return 0;
    const size_t buffer = views[v].value("buffer", size_t(0)), offset = views[v].value("byteOffset", size_t(0));
    const size_t length = views[v].value("byteLength", size_t(0));
    if (buffer >= doc.buffers.size() || offset + length > doc.buffers[buffer].size()) return 0;
    head.assign(doc.buffers[buffer].begin() + long(offset), doc.buffers[buffer].begin() + long(offset + length));
  } else if (img.contains("uri") && img["uri"].is_string()) {
    const std::string uri = img["uri"].get<std::string>();
    if (uri.rfind("data:", 0) == 0) {
      const size_t comma = uri.find(',');
      if (comma == std::string::npos) return 0;
      uint32_t bits = 0;
      int count = 0;
      for (size_t i = comma + 1; i < uri.size() && head.size() < 65536; ++i) {
        const char c = uri[i];
        const int v = c >= 'A' && c <= 'Z' ? c - 'A' : c >= 'a' && c <= 'z' ? c - 'a' + 26
                    : c >= '0' && c <= '9' ? c - '0' + 52 : c == '+' ? 62 : c == '/' ? 63 : -1;
        if (v < 0) break;
        bits = bits << 6 | uint32_t(v);
        if ((count += 6) >= 8) head.push_back(uint8_t(bits >> (count -= 8)));
      }
    } else if (uri.find("://") == std::string::npos) {
      std::string path;
      for (size_t i = 0; i < uri.size(); ++i) {  // percent-decoding, as the loader does
        if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(uint8_t(uri[i + 1])) && std::isxdigit(uint8_t(uri[i + 2]))) {
          path += char(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
          i += 2;
        } else {
          path += uri[i];
        }
      }
      std::ifstream in(std::filesystem::path(doc.base_dir) / path, std::ios::binary);
      head.resize(65536);
      in.read(reinterpret_cast<char*>(head.data()), std::streamsize(head.size()));
      head.resize(size_t(std::max<std::streamsize>(0, in.gcount())));
    }
  }
  const auto [w, h] = image_size(head.data(), head.size());
  return std::max(w, h);
}

// The largest texture (in texels per side) that the primitive's material samples with TEXCOORD_n, any n; 0 when
// it samples none or their sizes are unknown. Texture references are objects with an "index" under a key ending
// in "Texture" (core and extension materials alike).
uint32_t largest_texture_side(const Document& doc, const json& prim) {
  const json& materials = array_member(doc.json, "materials");
  if (!prim.contains("material") || !prim["material"].is_number_unsigned() || prim["material"].get<size_t>() >= materials.size())
    return 0;
  const json& textures = array_member(doc.json, "textures");
  uint32_t largest = 0;
  std::function<void(const json&)> visit = [&](const json& node) {
    if (!node.is_object()) return;
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string& key = it.key();
      const json& value = it.value();
      const bool texture_ref = key.size() >= 7 && key.compare(key.size() - 7, 7, "Texture") == 0 && value.is_object() &&
                               value.contains("index") && value["index"].is_number_unsigned();
      if (texture_ref) {
        const size_t t = value["index"].get<size_t>();
        if (t >= textures.size() || !textures[t].is_object()) continue;
        std::vector<size_t> sources;  // the core source and any extension's (KHR_texture_basisu, EXT_texture_webp)
        if (textures[t].contains("source") && textures[t]["source"].is_number_unsigned()) sources.push_back(textures[t]["source"].get<size_t>());
        for (const auto& e : object_member(textures[t], "extensions").items())
          if (e.value().is_object() && e.value().contains("source") && e.value()["source"].is_number_unsigned())
            sources.push_back(e.value()["source"].get<size_t>());
        for (size_t source : sources) largest = std::max(largest, image_largest_side(doc, source));
      } else {
        visit(value);
      }
    }
  };
  visit(materials[prim["material"].get<size_t>()]);
  return largest;
}

// The error budget of a primitive's Draco base, resolving every count left at kBitsFromBudget:
// - positions: Draco rounds each coordinate to a grid of (2^b - 1) steps over the largest extent of the bounding
//   box, so the vertex rmse is step / 2; b is the fewest bits keeping that within `position_share` of the target
//   (% of the bbox diagonal);
// - normals and tangents: by angle, a quantisation step of kNormalStepDegrees whatever the target (8 bits);
// - texture coordinates: half a texel at the size of the largest texture the material samples (1024 when there is
//   none or its size is unknown), over the coordinates' largest extent;
// - skin weights: unorm8, unorm16 below a 0.02 % target (their rounding moves vertices near joints).
DracoSettings draco_bits_from_budget(const Document& doc, const json& prim, const BaseMesh& base,
                                     const CompressOptions& options, double position_share) {
  DracoSettings s = options.draco;
  const double target = options.codec.step_mode == StepMode::TargetRmse ? options.codec.target_rmse_percent
                                                                         : default_preset().target_rmse_percent;
  auto extent = [&](const std::string& name, double* diagonal) {
    const auto it = base.attributes.find(name);
    if (it == base.attributes.end() || base.vertex_count == 0) return 0.0;
    const int c = base.components.at(name);
    double largest = 0, d2 = 0;
    for (int k = 0; k < c; ++k) {
      float lo = it->second[size_t(k)], hi = lo;
      for (uint32_t v = 0; v < base.vertex_count; ++v) {
        lo = std::min(lo, it->second[size_t(v) * size_t(c) + size_t(k)]);
        hi = std::max(hi, it->second[size_t(v) * size_t(c) + size_t(k)]);
      }
      largest = std::max(largest, double(hi) - lo);
      d2 += (double(hi) - lo) * (double(hi) - lo);
    }
    if (diagonal) *diagonal = std::sqrt(d2);
    return largest;
  };
  auto bits_for_steps = [](double steps, int lo, int hi) {  // fewest b with 2^b - 1 >= steps
    return std::clamp(int(std::ceil(std::log2(std::max(1.0, steps) + 1))), lo, hi);
  };
  if (s.position_bits == kBitsFromBudget) {
    double diagonal = 0;
    const double range = extent("POSITION", &diagonal);
    const double rmse = position_share * target / 100.0 * diagonal;  // allowed vertex rmse, model units
    s.position_bits = range > 0 && rmse > 0 ? bits_for_steps(range / (2 * rmse), 8, 24) : 12;
  }
  // Shading shows a normal's angle, whatever the vertex error: a fixed 0.75 degree step (8 bits, as gltfpack's -vn 8).
  const int direction_bits = bits_for_steps(180.0 / kNormalStepDegrees, 6, 16);
  if (s.normal_bits == kBitsFromBudget) s.normal_bits = direction_bits;
  if (s.tangent_bits == kBitsFromBudget) s.tangent_bits = direction_bits;
  if (s.texcoord_bits == kBitsFromBudget) {
    double range = 0;
    for (const auto& [name, values] : base.attributes)
      if (name.rfind("TEXCOORD_", 0) == 0) range = std::max(range, extent(name, nullptr));
    uint32_t texels = largest_texture_side(doc, prim);
    if (texels == 0) texels = 1024;
    s.texcoord_bits = range > 0 ? bits_for_steps(2.0 * texels * range, 8, 20) : 12;
  }
  if (s.weights_bits == kBitsFromBudget) s.weights_bits = target >= 0.02 ? 8 : 16;
  return s;
}

// A primitive without morph targets: only its base goes through Draco (compress --draco-static).
PrimitiveReport compress_static_primitive(Document& doc, int mesh, int primitive, const CompressOptions& options) {
  json& prim = doc.json["meshes"][mesh]["primitives"][primitive];
  const std::string where = "meshes[" + std::to_string(mesh) + "].primitives[" + std::to_string(primitive) + "]";
  BaseMesh base = read_base_mesh(doc, prim, where);
  PrimitiveReport report;
  report.mesh = mesh;
  report.primitive = primitive;
  if (base.indices.empty()) {
    report.note = "no triangles";
    return report;
  }
  DracoInput in;
  in.vertex_count = base.vertex_count;
  in.indices = base.indices;
  for (auto& [name, values] : base.attributes) in.attributes.push_back({name, base.components[name], values});
  // The base's error shows in every frame of a static or skinned mesh: it gets its share of the target.
  DracoSettings settings = draco_bits_from_budget(doc, prim, base, options, kStaticPositionShare);
  settings.connect_seams = true;  // no morph targets: the vertex order is free
  // Draco's smallest setting: measured 12-19 % smaller than speed 5 on Fox and CesiumMan (4678 -> 4113 B,
  // 19354 -> 15647 B); the slower encode does not matter at these sizes.
  settings.encode_speed = settings.decode_speed = 0;
  DracoOutput draco = encode_draco(in, settings);
  attach_draco_base(doc, prim, draco);
  report.draco_bytes = draco.bytes.size();
  report.vertices = draco.decoded_vertex_count;
  report.note = "static: Draco base only";
  return report;
}

// The morph weights a loader shows each morph-target primitive with (the union of the poses `gltf-tdct compare`
// measures: every animation's driving key times for every node drawing it, or the static pose), S rows of T
// weights per (mesh, primitive). Read from the input before anything is rewritten; empty for a primitive no node
// draws, or when the scene cannot be evaluated (the encoder then measures the coded frames themselves).
using ShownWeights = std::map<std::pair<int, int>, std::vector<float>>;

ShownWeights shown_weights(const Document& doc) {
  ShownWeights shown;
  std::unique_ptr<scene::SceneEvaluator> evaluator;
  try {
    evaluator = std::make_unique<scene::SceneEvaluator>(doc);
  } catch (const std::exception&) {
    return shown;
  }
  const scene::SceneEvaluator& e = *evaluator;
  for (const scene::PrimitiveInstance& p : e.instances()) {
    const size_t T = e.target_count(p);
    if (T == 0) continue;
    std::vector<scene::Pose> poses;
    for (size_t a = 0; a < e.animation_count(); ++a)
      for (double t : e.driving_times(int(a), p)) poses.push_back({int(a), t, -1});
    if (poses.empty()) poses.push_back({});
    std::vector<float>& rows = shown[{p.mesh, p.primitive}];
    for (const scene::Pose& pose : poses) {
      const std::vector<double> w = e.morph_weights(pose)[size_t(p.node)];
      for (size_t t = 0; t < T; ++t) rows.push_back(t < w.size() ? float(w[t]) : 0.0f);
    }
  }
  return shown;
}

// Whether most target displacements are exactly zero (localised morph targets, as in the Khronos morph samples):
// then the motion stream codes the targets on the decoded base (PrimitiveCompressor, carry_base_error).
constexpr double kSparseTargetShare = 0.25;
bool sparse_targets(const std::vector<std::vector<float>>& deltas, uint32_t T) {
  uint64_t zero = 0, total = 0;
  for (uint32_t t = 0; t < T; ++t) {
    const std::vector<float>& d = deltas[t];
    for (size_t i = 0; i + 2 < d.size(); i += 3) {
      zero += d[i] == 0 && d[i + 1] == 0 && d[i + 2] == 0;
      ++total;
    }
  }
  return total > 0 && double(zero) >= kSparseTargetShare * double(total);
}

class PrimitiveCompressor {
 public:
  PrimitiveCompressor(Document& doc, int mesh, int prim, const CompressOptions& options, bool draco, bool lod,
                      const std::vector<float>* shown_weights = nullptr)
      : doc_(doc), prim_(doc.json["meshes"][mesh]["primitives"][prim]), options_(options), draco_(draco), lod_(lod),
        shown_weights_(shown_weights) {
    report_.mesh = mesh;
    report_.primitive = prim;
  }

  PrimitiveReport run() {
    const std::string where =
        "meshes[" + std::to_string(report_.mesh) + "].primitives[" + std::to_string(report_.primitive) + "]";
    auto stage_start = std::chrono::steady_clock::now();
    json& attributes = prim_["attributes"];
    BaseMesh base_mesh = read_base_mesh(doc_, prim_, where);
    const std::vector<float>& base = base_mesh.attributes["POSITION"];
    const uint32_t input_vertices = base_mesh.vertex_count;
    const std::vector<uint32_t>& indices = base_mesh.indices;

    TargetData targets;
    const json& target_list = prim_["targets"];
    bool has_normals = false, has_tangents = false;
    for (const auto& t : target_list) {
      auto read = [&](const char* name, std::vector<std::vector<float>>& out) {
        if (t.contains(name)) {
          out.push_back(read_accessor_floats(doc_, t[name].get<int>()));
          require_finite(out.back(), where + " morph target " + name);
          if (out.back().size() != size_t(input_vertices) * 3)
            throw ConvertError(kExitBadInput, where + ": morph target " + name + " count differs from POSITION");
          return true;
        }
        out.emplace_back();
        return false;
      };
      read("POSITION", targets.position);
      has_normals |= read("NORMAL", targets.normal);
      has_tangents |= read("TANGENT", targets.tangent);
    }
    if (has_normals && !attributes.contains("NORMAL")) has_normals = false;   // nothing to add deltas to
    if (has_tangents && !attributes.contains("TANGENT")) has_tangents = false;

    std::map<std::string, std::vector<float>>& base_attributes = base_mesh.attributes;
    std::map<std::string, int>& components = base_mesh.components;

    std::vector<uint32_t> point_to_input;  // decoded point -> input vertex
    std::vector<uint32_t> decoded_indices = indices;
    std::vector<float> decoded_base = base;
    std::map<std::string, std::vector<float>> decoded_attributes;
    DracoOutput draco_output;
    if (draco_) {
      DracoInput in;
      in.vertex_count = input_vertices;
      in.indices = indices;
      for (auto& [name, values] : base_attributes) in.attributes.push_back({name, components[name], values});
      // The base's error shows only in frame 0 (the motion stream codes the other frames from the input): the whole
      // target, and no coarser than 12 bits, the precision the motion codec was tuned with.
      DracoSettings settings = draco_bits_from_budget(doc_, prim_, base_mesh, options_, 1.0);
      if (options_.draco.position_bits == kBitsFromBudget) {
        settings.position_bits = std::max(12, settings.position_bits);
        // A --max-error cap: the base's own largest error (half a quantisation step on each axis of the largest
        // extent) within half the cap, since every frame's error starts from it.
        if (options_.codec.max_error_percent > 0) {
          float lo[3] = {base[0], base[1], base[2]}, hi[3] = {base[0], base[1], base[2]};
          for (uint32_t v = 0; v < input_vertices; ++v)
            for (int a = 0; a < 3; ++a) {
              lo[a] = std::min(lo[a], base[v * 3 + a]);
              hi[a] = std::max(hi[a], base[v * 3 + a]);
            }
          double extent = 0, diagonal2 = 0;
          for (int a = 0; a < 3; ++a) {
            extent = std::max(extent, double(hi[a]) - lo[a]);
            diagonal2 += (double(hi[a]) - lo[a]) * (double(hi[a]) - lo[a]);
          }
          const double allowed = 0.5 * options_.codec.max_error_percent / 100.0 * std::sqrt(diagonal2);
          while (settings.position_bits < 30 &&
                 0.5 * extent / double((uint64_t(1) << settings.position_bits) - 1) * std::sqrt(3.0) > allowed)
            ++settings.position_bits;
        }
      }
      // Draco's smallest setting (same vertex order map, same motion stream): cow's base 13550 -> 9937 B.
      settings.encode_speed = settings.decode_speed = 0;
      draco_output = encode_draco(in, settings);
      point_to_input = draco_output.decoded_to_input;
      decoded_indices = draco_output.decoded_indices;
      decoded_base = draco_output.decoded_positions;
      DracoDecoded decoded = decode_draco(draco_output.bytes.data(), draco_output.bytes.size());
      for (auto& [name, id] : draco_output.attribute_ids) decoded_attributes[name] = decoded.attributes_by_id[id];
    } else {
      for (uint32_t i = 0; i < input_vertices; ++i) point_to_input.push_back(i);
      decoded_attributes = base_attributes;
    }
    if (lod_) order_for_levels_of_detail(base, targets, point_to_input, decoded_indices, decoded_base, decoded_attributes);
    report_.stages.draco = seconds_since(stage_start);
    stage_start = std::chrono::steady_clock::now();
    const uint32_t V = uint32_t(point_to_input.size());
    const uint32_t T = uint32_t(target_list.size()), F = T + 1;
    if (V == 0) throw ConvertError(kExitBadInput, where + ": the mesh has no referenced vertices");

    // Frames in decoded point order: frame 0 is what the decoder has, frame f the original base + target.
    MeshSequence seq;
    seq.vertex_count = V;
    seq.frame_count = F;
    seq.triangles = decoded_indices;
    seq.positions.resize(size_t(F) * V * 3);
    std::copy(decoded_base.begin(), decoded_base.end(), seq.positions.begin());
    std::vector<uint32_t> frame_targets(T);
    for (uint32_t t = 0; t < T; ++t) frame_targets[t] = t;
    // What the motion stream codes for frame f of a channel: the input's own frame (original base + target), which
    // also corrects the Draco base's quantisation error in every frame, or, for sparse targets (most displacements
    // exactly zero), the decoded base + the target, which carries the base's error into the frames instead: a
    // vertex the target does not move then has a zero residual, where correcting the base would code quantisation
    // noise at every vertex of every frame (MorphStressTest at --target-error 0.05: 20,548 -> 16,456 B; the
    // all-zero NORMAL/TANGENT targets of AnimatedMorphSphere: 16,108 -> 15,296 B). `decoded_values` (point
    // order, 3 per point) is the base the decoder has.
    auto fill_frames = [&](const std::vector<float>& original_base, const std::vector<std::vector<float>>& deltas,
                           int base_components, const float* decoded_values, std::vector<float>& out) {
      const bool carry_base_error = draco_ && sparse_targets(deltas, T);
      for (uint32_t f = 1; f < F; ++f) {
        const std::vector<float>& d = deltas[frame_targets[f - 1]];
        for (uint32_t p = 0; p < V; ++p)
          for (int a = 0; a < 3; ++a) {
            float b = carry_base_error ? decoded_values[size_t(p) * 3 + a]
                                       : original_base[size_t(point_to_input[p]) * base_components + a];
            out[(size_t(f) * V + p) * 3 + a] = d.empty() ? b : b + d[size_t(point_to_input[p]) * 3 + a];
          }
      }
    };
    fill_frames(base, targets.position, 3, seq.positions.data(), seq.positions);

    std::vector<DirectionSequence> directions;
    std::vector<std::string> channel_names{"POSITION"};
    auto add_direction = [&](const char* name, uint8_t type, const std::vector<std::vector<float>>& deltas) {
      DirectionSequence d;
      d.channel_type = type;
      d.values.resize(size_t(F) * V * 3);
      const std::vector<float>& decoded = decoded_attributes[name];
      const int c = components[name];
      for (uint32_t p = 0; p < V; ++p)
        for (int a = 0; a < 3; ++a) d.values[size_t(p) * 3 + a] = decoded[size_t(p) * c + a];
      fill_frames(base_attributes[name], deltas, c, d.values.data(), d.values);
      directions.push_back(std::move(d));
      channel_names.push_back(name);
    };
    if (has_normals) add_direction("NORMAL", format::kChannelNormal, targets.normal);
    if (has_tangents) add_direction("TANGENT", format::kChannelTangent, targets.tangent);

    report_.stages.sequence = seconds_since(stage_start);
    EncoderInput input;
    input.positions = &seq;
    for (auto& d : directions) input.directions.push_back(&d);
    // Rate control on the frames a loader shows (the weights' blends of the targets, with the base's own error).
    ShownFrames shown;
    std::vector<float> input_base(size_t(V) * 3);
    if (shown_weights_ && !shown_weights_->empty() && shown_weights_->size() % T == 0) {
      for (uint32_t p = 0; p < V; ++p)
        for (int a = 0; a < 3; ++a) input_base[p * 3 + a] = base[size_t(point_to_input[p]) * 3 + a];
      shown.weights = *shown_weights_;
      shown.original_base = input_base.data();
      input.shown = &shown;
    }
    EncodeResult encoded;
    try {
      encoded = encode(input, options_.codec);
    } catch (const std::invalid_argument& e) {
      throw ConvertError(kExitBadInput, where + ": " + e.what());
    }
    // The header flag, not covered by any CRC, tells loaders that the stream's vertices are the Draco points in
    // level order (without Draco the base itself is in that order and the flag stays 0).
    if (lod_ && draco_) encoded.stream[7] |= format::kFlagLevelOrder;
    report_.stages.encoder = encoded.stats.stage_seconds;
    stage_start = std::chrono::steady_clock::now();

    // Error of every frame against the input (frame 0 carries the Draco quantisation error).
    double diag2 = 0;
    {
      float lo[3] = {base[0], base[1], base[2]}, hi[3] = {base[0], base[1], base[2]};
      for (uint32_t v = 0; v < input_vertices; ++v)
        for (int a = 0; a < 3; ++a) {
          lo[a] = std::min(lo[a], base[v * 3 + a]);
          hi[a] = std::max(hi[a], base[v * 3 + a]);
        }
      for (int a = 0; a < 3; ++a) diag2 += double(hi[a] - lo[a]) * (hi[a] - lo[a]);
    }
    std::vector<float> original_frame0(size_t(V) * 3);
    for (uint32_t p = 0; p < V; ++p)
      for (int a = 0; a < 3; ++a) original_frame0[p * 3 + a] = base[size_t(point_to_input[p]) * 3 + a];
    double rmse_sum = 0, max_error = 0;
    for (uint32_t f = 0; f < F; ++f) {
      // The input's frame (the coded frame may hold the decoded base + the target instead: carry_base_error).
      std::vector<float> input_frame(original_frame0);
      if (f > 0 && !targets.position[frame_targets[f - 1]].empty())
        for (uint32_t p = 0; p < V; ++p)
          for (int a = 0; a < 3; ++a)
            input_frame[p * 3 + a] += targets.position[frame_targets[f - 1]][size_t(point_to_input[p]) * 3 + a];
      const float* original = input_frame.data();
      const float* decoded = encoded.decoded[0].data() + size_t(f) * V * 3;
      const float* base_decoded = encoded.decoded[0].data();
      double sum = 0;
      for (uint32_t p = 0; p < V; ++p) {
        double e2 = 0;
        for (int a = 0; a < 3; ++a) {
          // What a loader shows: the base plus the stored delta, both float32.
          const float delta = decoded[p * 3 + a] - base_decoded[p * 3 + a];
          const float shown = base_decoded[p * 3 + a] + delta;
          double e = double(shown) - original[p * 3 + a];
          e2 += e * e;
        }
        sum += e2;
        max_error = std::max(max_error, std::sqrt(e2));
      }
      rmse_sum += std::sqrt(sum / V);
    }

    // Rewrite the JSON: base via Draco (or untouched), targets without data, the stream in buffer 0.
    if (draco_) {
      attach_draco_base(doc_, prim_, draco_output);
      report_.draco_bytes = draco_output.bytes.size();
    }
    json lod_json;
    if (lod_) {
      // A plain index accessor per coarser level, numbered like the primitive's accessors (stream order without
      // Draco, where the base is rewritten in that order; the Draco-decoded order with Draco).
      std::vector<int> level_accessors;
      for (size_t l = 0; l + 1 < lod_plan_.level_indices.size(); ++l)
        level_accessors.push_back(add_index_accessor(doc_, lod_plan_.level_indices[l].data(), lod_plan_.level_indices[l].size()));
      if (draco_) {
        level_accessors.push_back(prim_["indices"].get<int>());
      } else {
        for (const auto& a : attributes.items()) {
          const size_t accessor = a.value().get<size_t>();
          json& acc = doc_.json["accessors"][accessor];
          const std::vector<float>& values = decoded_attributes[a.key()];
          if (a.key().rfind("JOINTS_", 0) == 0) {
            std::vector<uint16_t> joints(values.begin(), values.end());
            make_dataless(acc, V, 5123);
            acc["bufferView"] = add_buffer_view(doc_, joints.data(), joints.size() * 2);
          } else {
            make_dataless(acc, V);
            acc["bufferView"] = add_buffer_view(doc_, values.data(), values.size() * sizeof(float));
            if (a.key() == "POSITION") set_min_max(acc, values.data(), V, 3);
          }
        }
        const int full = add_index_accessor(doc_, decoded_indices.data(), decoded_indices.size());
        if (prim_.contains("indices")) {
          // Keep the primitive's own accessor index (other JSON may name it); point it at the new data.
          json& acc = doc_.json["accessors"][prim_["indices"].get<size_t>()];
          acc = doc_.json["accessors"][size_t(full)];
          doc_.json["accessors"].erase(size_t(full));  // the last accessor: erasing it renumbers nothing
          level_accessors.push_back(prim_["indices"].get<int>());
        } else {
          prim_["indices"] = full;
          level_accessors.push_back(full);
        }
      }
      lod_json = {{"vertexCounts", lod_plan_.order.vertex_counts}, {"indices", level_accessors}};
    }
    const size_t width = size_t(V) * 3;
    for (uint32_t f = 1; f < F; ++f) {
      const uint32_t t = frame_targets[f - 1];
      json& target = prim_["targets"][t];
      for (size_t ch = 0; ch < channel_names.size(); ++ch) {
        if (!target.contains(channel_names[ch])) {
          // A target without this attribute still gets decoded deltas; only existing accessors are kept.
          continue;
        }
        json& acc = doc_.json["accessors"][target[channel_names[ch]].get<size_t>()];
        make_dataless(acc, V);
        acc["type"] = "VEC3";
        std::vector<float> delta(width);
        const float* value = encoded.decoded[ch].data() + size_t(f) * width;
        const float* base_value = encoded.decoded[ch].data();
        for (size_t i = 0; i < width; ++i) delta[i] = value[i] - base_value[i];
        // glTF requires min/max on POSITION targets only; on NORMAL/TANGENT deltas they would only cost JSON.
        if (channel_names[ch] == "POSITION") set_min_max(acc, delta.data(), V, 3);
      }
    }
    json ext;
    ext["bufferView"] = add_buffer_view(doc_, encoded.stream.data(), encoded.stream.size());
    ext["channels"] = channel_names;
    ext["frameTargets"] = frame_targets;
    tdct_stream_info info;
    tdct_read_info(encoded.stream.data(), encoded.stream.size(), &info);
    std::vector<uint64_t> layer_ends(info.layer_end_offset, info.layer_end_offset + info.layer_count);
    ext["layerByteOffsets"] = layer_ends;
    // Reported figures, not data: 6 significant digits say enough.
    ext["quality"] = {{"rmse", round_significant(rmse_sum / F, 6)}, {"maxError", round_significant(max_error, 6)},
                      {"bboxDiagonal", round_significant(std::sqrt(diag2), 6)}};
    if (lod_) ext["lod"] = lod_json;
    prim_["extensions"][kExtensionName] = ext;

    report_.compressed = true;
    report_.vertices = V;
    report_.frames = F;
    report_.clusters = encoded.stats.clusters;
    report_.layers = info.layer_count;
    report_.stream_bytes = encoded.stream.size();
    report_.diagonal = std::sqrt(diag2);
    report_.rmse = rmse_sum / F;
    report_.max_error = max_error;
    report_.encode_seconds = encoded.stats.encode_seconds;
    report_.rate_control = encoded.stats.rate_control_note;
    report_.max_error_met = options_.codec.max_error_percent <= 0 || encoded.stats.max_error_met;
    report_.stages.measure = seconds_since(stage_start);
    report_.note = std::to_string(T) + " targets, channels";
    for (auto& n : channel_names) report_.note += " " + n;
    return report_;
  }

  // Levels of detail of the mesh as the stream numbers it (the Draco-decoded mesh, or the input), simplified with
  // the animation in mind; then every per-point array is put in level order, the stream's vertex order. Without
  // Draco the base accessors are rewritten in that order, so the levels' indices are renumbered too; with Draco
  // the accessors keep the Draco order, the levels keep its numbering and the stream says "level order" in its
  // header (a loader recomputes the order from the levels' index accessors).
  void order_for_levels_of_detail(const std::vector<float>& base, const TargetData& targets,
                                  std::vector<uint32_t>& point_to_input, std::vector<uint32_t>& decoded_indices,
                                  std::vector<float>& decoded_base,
                                  std::map<std::string, std::vector<float>>& decoded_attributes) {
    const uint32_t V = uint32_t(point_to_input.size());
    MeshFrames frames;
    frames.vertex_count = V;
    frames.frame_count = uint32_t(targets.position.size()) + 1;
    frames.positions.resize(size_t(frames.frame_count) * V * 3);
    for (uint32_t f = 0; f < frames.frame_count; ++f)
      for (uint32_t p = 0; p < V; ++p)
        for (int a = 0; a < 3; ++a) {
          const size_t i = size_t(point_to_input[p]) * 3 + a;
          const bool moved = f > 0 && !targets.position[f - 1].empty();
          frames.positions[(size_t(f) * V + p) * 3 + a] = moved ? base[i] + targets.position[f - 1][i] : base[i];
        }
    lod_plan_ = plan_levels_of_detail(decoded_indices, frames, options_.lod_levels, options_.lod_ratio);
    if (lod_plan_.level_indices.size() < 2) {  // nothing coarser: a plain primitive
      lod_ = false;
      return;
    }
    const std::vector<uint32_t>& order = lod_plan_.order.order;
    std::vector<uint32_t> stream_index(V);
    for (uint32_t s = 0; s < V; ++s) stream_index[order[s]] = s;
    auto permute = [&](auto& values) {
      const size_t c = values.size() / V;
      std::remove_reference_t<decltype(values)> out(values.size());
      for (uint32_t s = 0; s < V; ++s)
        for (size_t k = 0; k < c; ++k) out[s * c + k] = values[size_t(order[s]) * c + k];
      values.swap(out);
    };
    permute(point_to_input);
    permute(decoded_base);
    for (auto& [name, values] : decoded_attributes) permute(values);
    for (uint32_t& i : decoded_indices) i = stream_index[i];
    if (!draco_)
      for (auto& level : lod_plan_.level_indices)
        for (uint32_t& i : level) i = stream_index[i];
  }

 private:
  LodPlan lod_plan_;
  Document& doc_;
  json& prim_;
  const CompressOptions& options_;
  bool draco_;
  bool lod_;
  const std::vector<float>* shown_weights_;
  PrimitiveReport report_;
};

// The whole-file rule: when the compressed output came out larger than the input (JSON overhead on a tiny file,
// say), it is replaced by the input's own content: the input's bytes when both are .glb and nothing relative to
// the input's folder would break, else the input document saved in the output's form; if even that is larger than
// the compressed file, the compressed file stays.
void write_input_instead(const std::string& input, const std::string& output, const Document& compressed,
                         CompressReport& report) {
  namespace fs = std::filesystem;
  const uint64_t compressed_bytes = report.output_bytes;
  const Document original = load_input(input);
  auto is_glb = [](const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext == ".glb";
  };
  bool relative_uris = false;
  for (const char* list : {"buffers", "images"})
    for (const auto& item : array_member(original.json, list))
      relative_uris |= item.contains("uri") && item["uri"].is_string() && item["uri"].get<std::string>().rfind("data:", 0) != 0;
  std::error_code ec;
  const bool same_folder = fs::equivalent(fs::absolute(input).parent_path(), fs::absolute(output).parent_path(), ec);
  if (is_glb(input) && is_glb(output) && (!relative_uris || same_folder)) {
    std::ifstream in(input, std::ios::binary);
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in.good() && !in.eof()) throw ConvertError(kExitBadInput, input + ": cannot read");
    try {
      save_bytes(bytes, output, input);
    } catch (const Error& e) {
      throw ConvertError(kExitOutputFailed, e.what());
    }
  } else {
    save_output(original, output, input);
  }
  report.output_bytes = asset_size(output, load(output));
  if (report.output_bytes > compressed_bytes) {  // the input re-saved is larger still: keep the compressed file
    save_output(compressed, output, input);
    report.output_bytes = asset_size(output, load(output));
    report.warnings.push_back("the output (" + std::to_string(report.output_bytes) + " B) is larger than the input (" +
                              std::to_string(report.input_bytes) + " B), and the input re-saved as " +
                              fs::path(output).extension().string() + " would be larger still");
    return;
  }
  report.primitives.clear();
  report.tracks = TrackReport{};
  report.warnings.push_back("the compressed file (" + std::to_string(compressed_bytes) +
                            " B) would be larger than the input (" + std::to_string(report.input_bytes) +
                            " B): wrote the input's content unchanged (" + std::to_string(report.output_bytes) + " B)");
}

}  // namespace

CompressReport compress_file(const std::string& input, const std::string& output, const CompressOptions& options) {
  CompressReport report;
  const ScopedThreadCount threads(options.threads);
  auto stage_start = std::chrono::steady_clock::now();
  Document doc = load_input(input);
  report.input_bytes = asset_size(input, doc);
  report.stages.load = seconds_since(stage_start);
  for (const auto& name : array_member(doc.json, "extensionsRequired")) {
    std::string n = name.is_string() ? name.get<std::string>() : "?";
    if (n == kExtensionName) throw ConvertError(kExitUnsupported, input + ": already compressed with " + n);
    if (!extension_is_safe_to_pass_through(n))
      throw ConvertError(kExitUnsupported, input + ": requires extension " + n +
                                               ", which gltf-tdct cannot safely rewrite");
  }
  if (options.bake_skin)
    for (std::string& w : bake_skins(doc).warnings) report.warnings.push_back(std::move(w));
  const ShownWeights shown = shown_weights(doc);  // before the tracks are rewritten
  auto shown_of = [&](size_t m, size_t p) -> const std::vector<float>* {
    auto it = shown.find({int(m), int(p)});
    return it == shown.end() ? nullptr : &it->second;
  };
  // Tracks first: their vertex-error check evaluates the animation on the input's own meshes. When static and
  // skinned bases are Draco-coded too, their error and the tracks' share the target (kStaticPositionShare).
  stage_start = std::chrono::steady_clock::now();
  TrackOptions track_options = options.tracks;
  bool static_meshes = false;  // primitives without morph targets, which Draco will code
  for (const auto& mesh : array_member(doc.json, "meshes"))
    for (const auto& prim : array_member(mesh, "primitives")) static_meshes |= array_member(prim, "targets").empty();
  if (static_meshes && options.draco_static && options.use_draco && options.draco.position_bits == kBitsFromBudget)
    track_options.target_vertex_rmse_percent *= std::sqrt(1.0 - kStaticPositionShare * kStaticPositionShare);
  report.tracks = compress_animation_tracks(doc, track_options, report.warnings);
  report.stages.tracks = seconds_since(stage_start);
  // The morph weights' error (at most morph_share of the target, see TrackOptions) and the motion stream's add up:
  // the motion stream gets what is left, sqrt(target^2 - measured^2) with the weights' measured vertex rmse,
  // assuming the two are uncorrelated (the share itself, often far above what the weights reach, would leave the
  // whole below the target).
  CompressOptions coding = options;
  if (report.tracks.morph_vertex_rmse_percent > 0 && coding.codec.step_mode == StepMode::TargetRmse) {
    const double target = coding.codec.target_rmse_percent;
    const double used = std::min(std::min(0.9, options.tracks.morph_share) * target, report.tracks.morph_vertex_rmse_percent);
    coding.codec.target_rmse_percent = std::sqrt(target * target - used * used);
  }
  const std::vector<int> uses = accessor_use_counts(doc);
  const bool tty = options.progress && isatty(2);
  // Never create members the input lacks (a null "meshes" would make the output invalid).
  json no_meshes = json::array();
  json& meshes = doc.json.contains("meshes") && doc.json["meshes"].is_array() ? doc.json["meshes"] : no_meshes;
  size_t total = 0, done = 0;
  for (auto& mesh : meshes) total += array_member(mesh, "primitives").size();
  // Never larger: a primitive whose coded form does not make the file smaller is put back as it was (levels of
  // detail add data on purpose and are exempt). `file_bytes` follows the document as primitives are committed.
  const bool never_larger = options.lod_levels <= 1;
  uint64_t file_bytes = never_larger ? estimated_file_bytes(doc) : 0;
  auto code_or_keep = [&](size_t m, size_t p, auto&& code) {
    const std::string where = "meshes[" + std::to_string(m) + "].primitives[" + std::to_string(p) + "]";
    if (!never_larger) return code();
    DocumentCheckpoint checkpoint(doc, "/meshes/" + std::to_string(m) + "/primitives/" + std::to_string(p));
    PrimitiveReport coded = code();
    // The extension names the primitive needs are part of its cost (the first one coded pays for them).
    const json& extensions = object_member(doc.json["meshes"][m]["primitives"][p], "extensions");
    for (const char* name : {kExtensionName, kDracoExtensionName})
      if (extensions.contains(name)) {
        add_extension_name(doc.json, "extensionsUsed", name);
        add_extension_name(doc.json, "extensionsRequired", name);
      }
    const uint64_t after = estimated_file_bytes(doc);
    if (after < file_bytes) {
      file_bytes = after;
      return coded;
    }
    checkpoint.restore(doc);
    PrimitiveReport kept;
    kept.mesh = int(m);
    kept.primitive = int(p);
    kept.note = "kept as it was: coding it (" + std::to_string(coded.draco_bytes + coded.stream_bytes) +
                " B of Draco and motion data) would make the file " + std::to_string(after - file_bytes) +
                " B larger";
    report.warnings.push_back(where + " " + kept.note);
    return kept;
  };
  for (size_t m = 0; m < meshes.size(); ++m) {
    for (size_t p = 0; p < array_member(meshes[m], "primitives").size(); ++p) {
      const json& prim = meshes[m]["primitives"][p];
      check_primitive_accessors(doc, prim, input);
      const bool base_rewritable = prim.contains("attributes") && base_is_rewritable(prim, uses);
      std::string reason = why_not_compressible(prim, uses);
      ++done;
      if (reason == "no morph targets" && options.draco_static && options.use_draco && base_rewritable &&
          why_base_not_compressible(prim).empty()) {
        report.primitives.push_back(
            code_or_keep(m, p, [&] { return compress_static_primitive(doc, int(m), int(p), coding); }));
        continue;
      }
      if (!reason.empty()) {
        PrimitiveReport r;
        r.mesh = int(m);
        r.primitive = int(p);
        r.note = reason;
        report.primitives.push_back(r);
        if (prim.contains("targets"))
          report.warnings.push_back("meshes[" + std::to_string(m) + "].primitives[" + std::to_string(p) +
                                    "] passed through unchanged: " + reason);
        continue;
      }
      const bool draco = options.use_draco && base_rewritable;
      const bool lod = options.lod_levels > 1 && base_rewritable;
      if ((options.use_draco || options.lod_levels > 1) && !base_rewritable)
        report.warnings.push_back("meshes[" + std::to_string(m) + "].primitives[" + std::to_string(p) +
                                  "]: base attributes are shared with another primitive; base kept as it is (no Draco, no levels of detail)");
      if (tty) std::fprintf(stderr, "\r[%zu/%zu] compressing meshes[%zu].primitives[%zu]...", done, total, m, p);
      report.primitives.push_back(
          code_or_keep(m, p, [&] { return PrimitiveCompressor(doc, int(m), int(p), coding, draco, lod, shown_of(m, p)).run(); }));
      if (report.primitives.back().compressed && !report.primitives.back().rate_control.empty())
        report.warnings.push_back("meshes[" + std::to_string(m) + "].primitives[" + std::to_string(p) +
                                  "]: " + report.primitives.back().rate_control);
    }
  }
  if (tty) std::fprintf(stderr, "\r%60s\r", "");
  for (const PrimitiveReport& r : report.primitives) report.stages.add(r.stages);
  stage_start = std::chrono::steady_clock::now();
  bool any = false, any_draco = false;
  for (auto& r : report.primitives) {
    any |= r.compressed;
    any_draco |= r.draco_bytes > 0;
  }
  if (!any && report.tracks.animations == 0)
    report.warnings.push_back("nothing was coded (no morph targets or animation tracks that coding makes smaller): the output holds the input's content");
  if (any || report.tracks.animations > 0) {
    add_extension_name(doc.json, "extensionsUsed", kExtensionName);
    add_extension_name(doc.json, "extensionsRequired", kExtensionName);
  }
  if (any_draco) {
    add_extension_name(doc.json, "extensionsUsed", kDracoExtensionName);
    add_extension_name(doc.json, "extensionsRequired", kDracoExtensionName);
  }
  add_msft_lod(doc);  // levels of detail (EXT_tdct_compression.lod) shown to every loader as MSFT_lod nodes
  compact(doc);
  save_output(doc, output, input);
  report.output_bytes = asset_size(output, load(output));
  report.stages.write = seconds_since(stage_start);
  // --bake-skin replaces skins by key frames on purpose; the result is compared with the baked form, not the input.
  if (never_larger && !options.bake_skin && report.output_bytes > report.input_bytes)
    write_input_instead(input, output, doc, report);
  return report;
}

}  // namespace tdct::gltf
