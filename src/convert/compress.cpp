// gltf-tdct compress: every triangle primitive with morph targets becomes a Draco-coded base mesh
// (KHR_draco_mesh_compression, edgebreaker valence) plus a TDCT motion stream (EXT_tdct_compression);
// everything else in the file is kept as it is.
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
#include "error_split.h"
#include "gltf/accessor.h"
#include "gltf/document.h"
#include "gltf/gltf_constants.h"
#include "gltf/json_number.h"
#include "gltf_util.h"
#include "lod.h"
#include "primitive_stages.h"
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

// Draco and level-of-detail ordering rewrite the base attributes: only possible if no one else reads them.
bool base_is_rewritable(const json& prim, const std::vector<int>& uses) {
  for (const auto& a : prim["attributes"].items())
    if (uses[a.value().get<size_t>()] > 1) return false;
  return !(prim.contains("indices") && uses[prim["indices"].get<size_t>()] > 1);
}

// Why a triangle primitive's base cannot be Draco-coded ("" = it can).
std::string why_base_not_compressible(const json& prim) {
  const int mode = prim.value("mode", primitive_mode::kTriangles);
  if (mode != primitive_mode::kTriangles) return "not a triangle list (mode " + std::to_string(mode) + ")";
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


// The angle of a Draco normal/tangent quantisation step (octahedral: about 180 degrees / 2^bits).
constexpr double kNormalStepDegrees = 0.75;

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
// - skin weights: unorm8, unorm16 below a 0.01 % target (their rounding moves vertices near joints: at 0.01 %
//   unorm8 still met the target on CesiumMan, Fox and RobotExpressive, rmse 0.0076, 0.0041, 0.0069 %, and saved
//   7.4, 0.6 and 1.0 kB; at 0.005 % CesiumMan's came out at 0.0052 %). The static and skinned meshes'
//   compress_in_memory decides instead from the rounding's measured effect on the animation.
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
  if (s.weights_bits == kBitsFromBudget) s.weights_bits = target >= 0.01 ? 8 : 16;
  return s;
}

// Whether compress_in_memory Draco-codes this primitive's base alone (a mesh without morph targets).
bool draco_codes_static(const json& prim, const std::vector<int>& uses, const CompressOptions& options) {
  return options.draco_static && options.use_draco && prim.contains("attributes") && base_is_rewritable(prim, uses) &&
         why_base_not_compressible(prim).empty() && why_not_compressible(prim, uses) == "no morph targets";
}

// The static and skinned bases as their Draco coding will decode them (draco_bits_from_budget's bits).
std::vector<ExpectedBase> expected_static_bases(const Document& doc, const CompressOptions& options) {
  const std::vector<int> uses = accessor_use_counts(doc);
  std::vector<ExpectedBase> bases;
  const json& meshes = array_member(doc.json, "meshes");
  for (size_t m = 0; m < meshes.size(); ++m)
    for (size_t p = 0; p < array_member(meshes[m], "primitives").size(); ++p) {
      const json& prim = meshes[m]["primitives"][p];
      if (!draco_codes_static(prim, uses, options)) continue;
      try {
        const BaseMesh base = read_base_mesh(doc, prim, "");
        if (base.indices.empty()) continue;  // not coded ("no triangles")
        const DracoSettings s = draco_bits_from_budget(doc, prim, base, options, options.static_position_share);
        ExpectedBase e;
        e.mesh = int(m), e.primitive = int(p);
        e.positions = quantised_positions(base.attributes.at("POSITION"), s.position_bits);
        for (int set = 0;; ++set) {
          const auto it = base.attributes.find("WEIGHTS_" + std::to_string(set));
          if (it == base.attributes.end() || base.components.at(it->first) != 4) break;
          e.skin_weights.push_back(coded_skin_weights(it->second, 4, s.weights_bits));
        }
        bases.push_back(std::move(e));
      } catch (const Error&) {  // reported when the primitive is coded
      }
    }
  return bases;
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
  DracoSettings settings = draco_bits_from_budget(doc, prim, base, options, options.static_position_share);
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

// A primitive with morph targets: the stages of primitive_stages.h in order, timed.
PrimitiveReport compress_morph_primitive(Document& doc, int mesh, int primitive, const CompressOptions& options,
                                         bool draco, bool lod, const std::vector<float>* shown_weights) {
  json& prim = doc.json["meshes"][mesh]["primitives"][primitive];
  const std::string where = "meshes[" + std::to_string(mesh) + "].primitives[" + std::to_string(primitive) + "]";
  PrimitiveReport report;
  report.mesh = mesh;
  report.primitive = primitive;
  auto stage_start = std::chrono::steady_clock::now();
  const MorphPrimitive input = read_morph_primitive(doc, prim, where);
  report.stages.read_primitive = seconds_since(stage_start);
  DracoSettings settings;
  if (draco) {
    // The base's error shows only in frame 0 (the motion stream codes the other frames from the input): the whole
    // target, and no coarser than 12 bits, the precision the motion codec was tuned with.
    settings = draco_bits_from_budget(doc, prim, input.base, options, 1.0);
    if (options.draco.position_bits == kBitsFromBudget) {
      settings.position_bits = std::max(12, settings.position_bits);
      // A --max-error cap: the base's own largest error (half a quantisation step on each axis of the largest
      // extent) within half the cap, since every frame's error starts from it.
      if (options.codec.max_error_percent > 0) {
        const std::vector<float>& base = input.base.attributes.at("POSITION");
        float lo[3] = {base[0], base[1], base[2]}, hi[3] = {base[0], base[1], base[2]};
        for (uint32_t v = 0; v < input.base.vertex_count; ++v)
          for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], base[v * 3 + a]);
            hi[a] = std::max(hi[a], base[v * 3 + a]);
          }
        double extent = 0, diagonal2 = 0;
        for (int a = 0; a < 3; ++a) {
          extent = std::max(extent, double(hi[a]) - lo[a]);
          diagonal2 += (double(hi[a]) - lo[a]) * (double(hi[a]) - lo[a]);
        }
        const double allowed = 0.5 * options.codec.max_error_percent / 100.0 * std::sqrt(diagonal2);
        while (settings.position_bits < 30 &&
               0.5 * extent / double((uint64_t(1) << settings.position_bits) - 1) * std::sqrt(3.0) > allowed)
          ++settings.position_bits;
      }
    }
    // Draco's smallest setting (same vertex order map, same motion stream): cow's base 13550 -> 9937 B.
    settings.encode_speed = settings.decode_speed = 0;
  }
  LeveledBase coded;
  coded.base = code_base(input, draco ? &settings : nullptr);
  if (lod) {
    const auto levels_start = std::chrono::steady_clock::now();
    coded = order_levels(std::move(coded.base), input, options.lod_levels, options.lod_ratio);
    report.stages.levels = seconds_since(levels_start);
  }
  report.stages.draco = seconds_since(stage_start);
  stage_start = std::chrono::steady_clock::now();
  if (coded.base.point_to_input.empty()) throw ConvertError(kExitBadInput, where + ": the mesh has no referenced vertices");
  const MotionSequence sequence = build_sequence(input, coded.base);
  report.stages.sequence = seconds_since(stage_start);
  // With Draco the stream's vertices are the Draco points in level order, which the header says (without Draco
  // the base itself is rewritten in that order and the flag stays 0).
  EncoderParams params = options.codec;
  params.level_order = coded.has_levels() && coded.base.draco;
  // One vertex range per level (the stream's vertices are in level order): decoding a level reads only its ranges.
  if (coded.has_levels()) params.range_starts = coded.plan.order.vertex_counts;
  const EncodeResult encoded = encode_motion(sequence, params, where, &input, &coded.base, shown_weights);
  report.stages.encoder = encoded.stats.stage_seconds;
  stage_start = std::chrono::steady_clock::now();
  const MotionError error = measure_motion(input, coded.base, sequence, encoded);
  write_motion_extension(doc, prim, coded, sequence, encoded, error);
  report.stages.measure = seconds_since(stage_start);

  report.compressed = true;
  report.vertices = sequence.positions.vertex_count;
  report.frames = sequence.positions.frame_count;
  report.clusters = encoded.stats.clusters;
  report.layers = uint32_t(prim["extensions"][kExtensionName]["layerByteOffsets"].size());
  report.stream_bytes = encoded.stream.size();
  report.header_bytes = encoded.stats.header_bytes;
  report.label_bytes = encoded.stats.label_bytes;
  report.affine_bytes = encoded.stats.affine_bytes;
  report.end_of_block_bytes = encoded.stats.end_of_block_bytes;
  report.coefficient_bytes = encoded.stats.coefficient_bytes;
  report.block_length = encoded.stats.block_length;
  report.affine_bits = encoded.stats.affine_bits;
  report.basis_bytes = encoded.stats.basis_bytes;
  report.coded_basis = encoded.stats.position_transform == tdct::format::kTransformCodedBasis;
  report.draco_bytes = coded.base.draco ? coded.base.draco_output.bytes.size() : 0;
  report.diagonal = error.diagonal;
  report.rmse = error.rmse;
  report.max_error = error.max_error;
  report.encode_seconds = encoded.stats.encode_seconds;
  report.rate_control = encoded.stats.rate_control_note;
  report.rate_control_finer = encoded.stats.rate_control_finer;
  report.max_error_met = options.codec.max_error_percent <= 0 || encoded.stats.max_error_met;
  report.note = std::to_string(input.targets.position.size()) + " targets, channels";
  for (const auto& n : sequence.channel_names) report.note += " " + n;
  return report;
}

bool is_glb_path(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".glb";
}

// An output serialised in memory, with the bytes a user downloads for it: its files plus the external buffers and
// images its JSON names (as asset_size() counts them on disk, resolved from the output's folder).
struct SerializedOutput {
  std::vector<OutputFile> files;
  uint64_t bytes = 0;
};

SerializedOutput serialize_output(const Document& doc, const std::string& output, const std::string& input) {
  namespace fs = std::filesystem;
  SerializedOutput out;
  SaveOptions options;
  options.input_path = input;
  json written;
  try {
    out.files = serialize(doc, output, options, &written);
  } catch (const Error& e) {
    throw ConvertError(kExitOutputFailed, e.what());
  }
  std::map<std::string, uint64_t> sizes;  // the files this output writes itself
  for (const OutputFile& f : out.files) sizes[f.path] = f.bytes.size();
  out.bytes = sizes[output];
  const fs::path dir = fs::path(output).parent_path();
  for (const char* list : {"buffers", "images"})
    for (const auto& item : array_member(written, list)) {
      if (!item.contains("uri") || !item["uri"].is_string()) continue;
      const std::string uri = item["uri"].get<std::string>();
      if (uri.rfind("data:", 0) == 0) continue;
      const std::string path = (dir / uri).string();
      const auto own = sizes.find(path);
      out.bytes += own != sizes.end() ? own->second : file_size(path);
    }
  return out;
}

void write_output(const SerializedOutput& out) {
  try {
    write_files(out.files);
  } catch (const Error& e) {
    throw ConvertError(kExitOutputFailed, e.what());
  }
}

// The whole-file rule: when the compressed output came out larger than the input (JSON overhead on a tiny file,
// say), the input's own content is written instead: its bytes when both are .glb and nothing relative to the
// input's folder would break (source.glb_bytes), else the input document saved in the output's form; if even that is
// larger than the compressed file, the compressed file is written.
SerializedOutput input_instead(const CompressSource& source, const std::string& output,
                               const SerializedOutput& compressed, CompressReport& report) {
  namespace fs = std::filesystem;
  SerializedOutput original;
  if (is_glb_path(output) && source.glb_bytes) {
    const std::vector<uint8_t> bytes = source.glb_bytes();
    original.files.push_back({output, std::string(bytes.begin(), bytes.end())});
    original.bytes = source.bytes;  // the same file, and the same external files from the same folder
  } else {
    original = serialize_output(source.reload(), output, source.path);
  }
  if (original.bytes > compressed.bytes) {  // the input re-saved is larger still: keep the compressed file
    report.warnings.push_back("the output (" + std::to_string(compressed.bytes) + " B) is larger than the input (" +
                              std::to_string(report.input_bytes) + " B), and the input re-saved as " +
                              fs::path(output).extension().string() + " would be larger still");
    return compressed;
  }
  report.primitives.clear();
  report.tracks = TrackReport{};
  report.warnings.push_back("the compressed file (" + std::to_string(compressed.bytes) +
                            " B) would be larger than the input (" + std::to_string(report.input_bytes) +
                            " B): wrote the input's content unchanged (" + std::to_string(original.bytes) + " B)");
  return original;
}

// Non-negative integers as unsigned, as parse() gives them: a document built in memory (signed JSON integers)
// is then coded exactly like its saved and reloaded form, whose index checks expect unsigned values.
void normalize_integers(json& value) {
  if (value.is_number_integer() && !value.is_number_unsigned()) {
    if (value.get<int64_t>() >= 0) value = value.get<uint64_t>();
  } else if (value.is_structured()) {
    for (json& child : value) normalize_integers(child);
  }
}

// compress_document without measuring the .glb (compress_to_file measures the output in its own form).
// A requested figure as the user would type it (4 significant digits) for messages.
std::string number_text(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", value);
  return text;
}

CompressReport compress_in_memory(Document& doc, const CompressOptions& requested, const std::string& name) {
  const CompressOptions options = resolve_compress_options(requested);
  CompressReport report;
  report.input_bytes = doc.source_bytes;
  normalize_integers(doc.json);
  const ScopedThreadCount threads(options.threads);
  for (const auto& ext : array_member(doc.json, "extensionsRequired")) {
    std::string n = ext.is_string() ? ext.get<std::string>() : "?";
    if (n == kExtensionName) throw ConvertError(kExitUnsupported, name + ": already compressed with " + n);
    if (!extension_is_safe_to_pass_through(n))
      throw ConvertError(kExitUnsupported, name + ": requires extension " + n +
                                               ", which gltf-tdct cannot safely rewrite");
  }
  if (options.bake_skin)
    for (std::string& w : bake_skins(doc).warnings) report.warnings.push_back(std::move(w));
  // Repeated frames of vertex caches (baked skins included) before anything reads the targets or their weights.
  if (options.merge_repeated_frames) {
    double tolerance = 0;  // without an error target, exact repeats only
    if (options.codec.step_mode == StepMode::TargetRmse) {
      tolerance = CompressOptions::kRepeatTolerance * options.codec.target_rmse_percent;
      if (options.codec.max_error_percent > 0)
        tolerance = std::min(tolerance, CompressOptions::kRepeatTolerance * options.codec.max_error_percent);
    }
    report.repeated_frames = merge_repeated_frames(doc, tolerance);
  }
  const ShownWeights shown = shown_weights(doc);  // before the tracks are rewritten
  auto shown_of = [&](size_t m, size_t p) -> const std::vector<float>* {
    auto it = shown.find({int(m), int(p)});
    return it == shown.end() ? nullptr : &it->second;
  };
  // Tracks first: their vertex-error check evaluates the animation on the input's own meshes. When static and
  // skinned bases are Draco-coded too, their error and the tracks' share the target (error_split.h).
  auto stage_start = std::chrono::steady_clock::now();
  bool static_meshes = false;  // primitives without morph targets, which Draco will code
  for (const auto& mesh : array_member(doc.json, "meshes"))
    for (const auto& prim : array_member(mesh, "primitives")) static_meshes |= array_member(prim, "targets").empty();
  // The static and skinned bases' share of the target, from the counts they and the tracks code (error_split.h).
  CompressOptions coding = options;
  if (!(coding.static_position_share > 0))
    coding.static_position_share = options.tracks.enabled ? static_error_split(doc).position_share : 1.0;
  // The tracks take what the bases leave of the target: their error check measures with the bases as Draco will
  // decode them (whole bits leave them below their share: Fox 0.0109 % of a 0.014 % budget).
  // Skin weights at 8 bits unless their rounding alone would take the bases past their share of the target
  // (SimpleSkin at 0.01 %: 0.022 % with 8 bits), measured on the animation.
  CompressOptions static_coding = coding;
  std::vector<ExpectedBase> expected_bases;
  if (static_meshes && options.draco_static && options.use_draco) {
    if (options.draco.weights_bits == kBitsFromBudget && options.tracks.target_vertex_rmse_percent > 0) {
      static_coding.draco.weights_bits = 8;
      expected_bases = expected_static_bases(doc, static_coding);
      double base_rmse = 0;
      try {
        base_rmse = expected_bases_vertex_rmse_percent(doc, expected_bases);
      } catch (const Error&) {  // the scene cannot be evaluated: the tracks' check says so
      }
      if (base_rmse > static_coding.static_position_share * options.tracks.target_vertex_rmse_percent) {
        static_coding.draco.weights_bits = 16;
        expected_bases = expected_static_bases(doc, static_coding);
      }
    } else {
      expected_bases = expected_static_bases(doc, static_coding);
    }
  }
  // As for the motion streams (rate_control_finer): more accurate than the default target is a note, not a warning.
  coding.tracks.warn_when_finer = requested.target_error_percent.has_value();
  report.tracks = compress_animation_tracks(doc, coding.tracks, report.warnings, expected_bases);
  report.stages.tracks = seconds_since(stage_start);
  // The morph weights' error (at most morph_share of the target, see TrackOptions; compress_animation_tracks
  // resolves it from the file's counts) and the motion stream's add up:
  // the motion stream gets what is left, target * sqrt(1 - share^2), assuming the two are uncorrelated.
  if (report.tracks.morph_vertex_rmse_percent > 0 && coding.codec.step_mode == StepMode::TargetRmse) {
    const double target = coding.codec.target_rmse_percent;
    const double used = std::min(std::min(0.9, report.tracks.morph_share) * target, report.tracks.morph_vertex_rmse_percent);
    coding.codec.target_rmse_percent = std::sqrt(target * target - used * used);
  }
  const std::vector<int> uses = accessor_use_counts(doc);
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
    for (const char* ext_name : {kExtensionName, kDracoExtensionName})
      if (extensions.contains(ext_name)) {
        add_extension_name(doc.json, "extensionsUsed", ext_name);
        add_extension_name(doc.json, "extensionsRequired", ext_name);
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
      check_primitive_accessors(doc, prim, name);
      const bool base_rewritable = prim.contains("attributes") && base_is_rewritable(prim, uses);
      std::string reason = why_not_compressible(prim, uses);
      ++done;
      if (draco_codes_static(prim, uses, options)) {
        if (options.progress) options.progress({done, total, int(m), int(p)});
        report.primitives.push_back(
            code_or_keep(m, p, [&] { return compress_static_primitive(doc, int(m), int(p), static_coding); }));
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
      if (options.progress) options.progress({done, total, int(m), int(p)});
      report.primitives.push_back(
          code_or_keep(m, p, [&] { return compress_morph_primitive(doc, int(m), int(p), coding, draco, lod, shown_of(m, p)); }));
      // A stream more accurate than the default target is no news to a user who asked for none (--json still
      // reports the note per primitive); a target the user gave is answered either way.
      const PrimitiveReport& coded = report.primitives.back();
      if (coded.compressed && !coded.rate_control.empty() &&
          (!coded.rate_control_finer || requested.target_error_percent))
        report.warnings.push_back("meshes[" + std::to_string(m) + "].primitives[" + std::to_string(p) +
                                  "]: " + coded.rate_control);
    }
  }
  for (const PrimitiveReport& r : report.primitives) report.stages.add(r.stages);
  stage_start = std::chrono::steady_clock::now();
  bool any = false, any_draco = false;
  for (auto& r : report.primitives) {
    any |= r.compressed;
    any_draco |= r.draco_bytes > 0;
  }
  bool any_motion = false;
  for (const PrimitiveReport& r : report.primitives) any_motion |= r.compressed && r.stream_bytes > 0;
  if (!any && report.tracks.animations == 0) {
    report.warnings.push_back("nothing was coded (no morph targets or animation tracks that coding makes smaller): the output holds the input's content");
    if (requested.target_error_percent)
      report.warnings.push_back("target error " + number_text(*requested.target_error_percent) +
                                " % not reached: the output keeps the input's exact values (error 0), coding made nothing smaller");
  }
  if (options.codec.step_mode == StepMode::TargetBpfv && !any_motion)
    report.warnings.push_back("target " + number_text(options.codec.target_bpfv) +
                              " bpfv not applied: it sets the size of motion streams, and no primitive got one (no "
                              "morph targets coded); the rest was coded with the defaults of a vertex error of " +
                              number_text(default_preset().target_rmse_percent) + " %");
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
  report.stages.write = seconds_since(stage_start);
  return report;
}

}  // namespace

CompressOptions resolve_compress_options(const CompressOptions& requested) {
  CompressOptions o = requested;
  if (o.target_error_percent) {
    o.codec.target_rmse_percent = *o.target_error_percent;
    o.tracks.target_vertex_rmse_percent = *o.target_error_percent;
  }
  // The track caps' defaults are for the default target: the ones not chosen follow the target.
  if (o.codec.step_mode == StepMode::TargetRmse) {
    const double scale = o.codec.target_rmse_percent / default_preset().target_rmse_percent;
    const TrackOptions defaults;
    if (!o.track_caps_given.rotation) o.tracks.rotation_degrees = defaults.rotation_degrees * scale;
    if (!o.track_caps_given.translation) o.tracks.translation_relative = defaults.translation_relative * scale;
    if (!o.track_caps_given.scale) o.tracks.scale_absolute = defaults.scale_absolute * scale;
    if (!o.track_caps_given.weights) o.tracks.weights_absolute = defaults.weights_absolute * scale;
  }
  o.tracks.max_vertex_error_percent = o.codec.max_error_percent;  // --max-error holds the tracks' vertices too
  // Without it, the tracks keep the codec's ratio of largest error to rmse where they can.
  o.tracks.max_error_ratio = o.codec.step_mode == StepMode::TargetRmse ? o.codec.max_error_ratio : 0.0;
  // ... and may grow past that where they bind before the vertex target (TrackOptions::growable_caps).
  if (o.codec.step_mode == StepMode::TargetRmse && o.tracks.target_vertex_rmse_percent > 0) {
    TrackOptions::GrowableCaps& g = o.tracks.growable_caps;
    g.rotation |= !o.track_caps_given.rotation;
    g.translation |= !o.track_caps_given.translation;
    g.scale |= !o.track_caps_given.scale;
    g.weights |= !o.track_caps_given.weights;
  }
  o.track_caps_given = {true, true, true, true};  // resolved: applying it again changes nothing
  o.target_error_percent.reset();
  return o;
}

CompressReport compress_document(Document& doc, const CompressOptions& options, const std::string& name) {
  CompressReport report = compress_in_memory(doc, options, name);
  const auto start = std::chrono::steady_clock::now();
  report.output_bytes = to_glb_bytes(doc).size();
  report.stages.write += seconds_since(start);
  return report;
}

CompressReport compress_to_file(Document doc, const CompressSource& source, const std::string& output,
                                const CompressOptions& options) {
  CompressReport report = compress_in_memory(doc, options, source.path);
  report.input_bytes = source.bytes;
  auto start = std::chrono::steady_clock::now();
  SerializedOutput out = serialize_output(doc, output, source.path);
  report.output_bytes = out.bytes;
  // --bake-skin replaces skins by key frames on purpose; --lod adds levels: both are exempt from the whole-file rule.
  if (options.lod_levels <= 1 && !options.bake_skin && report.output_bytes > report.input_bytes) {
    out = input_instead(source, output, out, report);
    report.output_bytes = out.bytes;
  }
  write_output(out);
  report.stages.write += seconds_since(start);
  return report;
}

CompressReport compress_file(const std::string& input, const std::string& output, const CompressOptions& options) {
  namespace fs = std::filesystem;
  const auto start = std::chrono::steady_clock::now();
  Document doc = load_input(input);
  CompressSource source;
  source.path = input;
  source.bytes = asset_size(input, doc);
  // The input's own bytes may be copied when nothing relative to its folder would break.
  bool relative_uris = false;
  for (const char* list : {"buffers", "images"})
    for (const auto& item : array_member(doc.json, list))
      relative_uris |= item.contains("uri") && item["uri"].is_string() && item["uri"].get<std::string>().rfind("data:", 0) != 0;
  std::error_code ec;
  const bool same_folder = fs::equivalent(fs::absolute(input).parent_path(), fs::absolute(output).parent_path(), ec);
  const bool copy_input = is_glb_path(input) && is_glb_path(output) && (!relative_uris || same_folder);
  source.reload = [input] { return load_input(input); };
  if (copy_input)
    source.glb_bytes = [input] {
      std::ifstream in(input, std::ios::binary);
      std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      if (!in.good() && !in.eof()) throw ConvertError(kExitBadInput, input + ": cannot read");
      return bytes;
    };
  const double load_seconds = seconds_since(start);
  CompressReport report = compress_to_file(std::move(doc), source, output, options);
  report.stages.load = load_seconds;
  return report;
}

CompressReport compress_built_document(const Document& built, const std::string& source_path,
                                      const std::string& output, const CompressOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  // The document as a .glb in memory, parsed back: the compressor then sees exactly what it would have read from
  // a staging file (parsed JSON number types, one merged buffer, validation), so the output is the same bytes.
  auto glb = std::make_shared<const std::vector<uint8_t>>(to_glb_bytes(built));
  const std::string base_dir = std::filesystem::path(output).parent_path().string();
  auto parse_glb = [glb, base_dir, source_path] {
    try {
      return parse(glb->data(), glb->size(), base_dir, source_path);
    } catch (const Error& e) {
      throw ConvertError(kExitBadInput, e.what());
    }
  };
  CompressSource source;
  source.path = source_path;
  source.bytes = glb->size();
  source.glb_bytes = [glb] { return *glb; };
  source.reload = parse_glb;
  Document doc = parse_glb();
  const double load_seconds = seconds_since(start);
  CompressReport report = compress_to_file(std::move(doc), source, output, options);
  report.stages.load = load_seconds;
  return report;
}

}  // namespace tdct::gltf
