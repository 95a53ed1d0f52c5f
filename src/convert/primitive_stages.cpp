// The stages of compressing one morph-target primitive (primitive_stages.h). Moved out of the former
// PrimitiveCompressor::run (compress.cpp) without changing what they compute: the output bytes are the same.
#include "primitive_stages.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "common/metrics.h"
#include "gltf/accessor.h"
#include "gltf/gltf_constants.h"
#include "gltf/json_number.h"
#include "gltf_util.h"
#include "tdct_decoder.h"
#include "tdct_format.h"
#include "tdct_gltf.h"

namespace tdct::gltf {

using nlohmann::json;

namespace {

void require_finite(const std::vector<float>& v, const std::string& what) {
  for (float x : v)
    if (!std::isfinite(x)) throw ConvertError(kExitBadInput, what + " contains NaN or infinite values");
}

}  // namespace

BaseMesh read_base_mesh(const Document& doc, const json& prim, const std::string& where) {
  BaseMesh base;
  for (const auto& a : prim["attributes"].items()) {
    base.attributes[a.key()] = read_accessor_floats(doc, a.value().get<int>());
    base.components[a.key()] = component_count(doc.json["accessors"][a.value().get<size_t>()]["type"].get<std::string>());
    require_finite(base.attributes[a.key()], where + " " + a.key());
  }
  if (base.components["POSITION"] != 3) throw ConvertError(kExitBadInput, where + " POSITION: not a VEC3 accessor");
  base.vertex_count = uint32_t(base.attributes["POSITION"].size() / 3);
  // Every attribute has one value per vertex (glTF requires equal counts; the Draco coder reads them so).
  for (const auto& [name, values] : base.attributes)
    if (values.size() != size_t(base.vertex_count) * size_t(base.components[name]))
      throw ConvertError(kExitBadInput, where + " " + name + ": " + std::to_string(values.size() / std::max(1, base.components[name])) +
                                            " values for " + std::to_string(base.vertex_count) + " vertices");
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

MorphPrimitive read_morph_primitive(const Document& doc, const json& prim, const std::string& where) {
  MorphPrimitive out;
  out.base = read_base_mesh(doc, prim, where);
  const uint32_t V = out.base.vertex_count;
  for (const auto& t : prim["targets"]) {
    auto read = [&](const char* name, std::vector<std::vector<float>>& list) {
      if (t.contains(name)) {
        list.push_back(read_accessor_floats(doc, t[name].get<int>()));
        require_finite(list.back(), where + " morph target " + name);
        if (list.back().size() != size_t(V) * 3)
          throw ConvertError(kExitBadInput, where + ": morph target " + name + " count differs from POSITION");
        return true;
      }
      list.emplace_back();
      return false;
    };
    read("POSITION", out.targets.position);
    out.has_normals |= read("NORMAL", out.targets.normal);
    out.has_tangents |= read("TANGENT", out.targets.tangent);
  }
  // Deltas with nothing to add them to are not coded.
  if (out.has_normals && !prim["attributes"].contains("NORMAL")) out.has_normals = false;
  if (out.has_tangents && !prim["attributes"].contains("TANGENT")) out.has_tangents = false;
  // The directions the deltas are added to: glTF's VEC3 NORMAL and VEC4 TANGENT.
  if (out.has_normals && out.base.components.at("NORMAL") != 3)
    throw ConvertError(kExitBadInput, where + " NORMAL: not a VEC3 accessor");
  if (out.has_tangents && out.base.components.at("TANGENT") != 4)
    throw ConvertError(kExitBadInput, where + " TANGENT: not a VEC4 accessor");
  return out;
}

CodedBase code_base(const MorphPrimitive& primitive, const DracoSettings* settings) {
  const BaseMesh& mesh = primitive.base;
  CodedBase out;
  if (!settings) {
    for (uint32_t i = 0; i < mesh.vertex_count; ++i) out.point_to_input.push_back(i);
    out.indices = mesh.indices;
    out.positions = mesh.attributes.at("POSITION");
    out.attributes = mesh.attributes;
    return out;
  }
  DracoInput in;
  in.vertex_count = mesh.vertex_count;
  in.indices = mesh.indices;
  for (const auto& [name, values] : mesh.attributes) in.attributes.push_back({name, mesh.components.at(name), values});
  out.draco = true;
  out.draco_output = encode_draco(in, *settings);
  out.point_to_input = out.draco_output.decoded_to_input;
  out.indices = out.draco_output.decoded_indices;
  out.positions = out.draco_output.decoded_positions;
  const DracoDecoded decoded = decode_draco(out.draco_output.bytes.data(), out.draco_output.bytes.size());
  for (const auto& [name, id] : out.draco_output.attribute_ids) out.attributes[name] = decoded.attributes_by_id.at(id);
  return out;
}

LeveledBase order_levels(CodedBase base, const MorphPrimitive& primitive, uint32_t levels, double ratio) {
  const std::vector<float>& input = primitive.base.attributes.at("POSITION");
  const TargetData& targets = primitive.targets;
  const uint32_t V = uint32_t(base.point_to_input.size());
  // The levels are planned on the animation itself (input positions, in decoded point order).
  MeshFrames frames;
  frames.vertex_count = V;
  frames.frame_count = uint32_t(targets.position.size()) + 1;
  frames.positions.resize(size_t(frames.frame_count) * V * 3);
  for (uint32_t f = 0; f < frames.frame_count; ++f)
    for (uint32_t p = 0; p < V; ++p)
      for (int a = 0; a < 3; ++a) {
        const size_t i = size_t(base.point_to_input[p]) * 3 + a;
        const bool moved = f > 0 && !targets.position[f - 1].empty();
        frames.positions[(size_t(f) * V + p) * 3 + a] = moved ? input[i] + targets.position[f - 1][i] : input[i];
      }
  LeveledBase out;
  out.plan = plan_levels_of_detail(base.indices, frames, levels, ratio);
  if (!out.has_levels()) {  // nothing coarser: a plain primitive
    out.plan = LodPlan{};
    out.base = std::move(base);
    return out;
  }
  const std::vector<uint32_t>& order = out.plan.order.order;
  std::vector<uint32_t> stream_index(V);
  for (uint32_t s = 0; s < V; ++s) stream_index[order[s]] = s;
  auto permute = [&](auto& values) {
    const size_t c = values.size() / V;
    std::remove_reference_t<decltype(values)> permuted(values.size());
    for (uint32_t s = 0; s < V; ++s)
      for (size_t k = 0; k < c; ++k) permuted[s * c + k] = values[size_t(order[s]) * c + k];
    values.swap(permuted);
  };
  permute(base.point_to_input);
  permute(base.positions);
  for (auto& [name, values] : base.attributes) permute(values);
  for (uint32_t& i : base.indices) i = stream_index[i];
  // With Draco the levels keep the Draco point numbering (the accessors keep Draco's order; a loader recomputes
  // the level order from the levels' index accessors); without, the base is rewritten in level order.
  if (!base.draco)
    for (auto& level : out.plan.level_indices)
      for (uint32_t& i : level) i = stream_index[i];
  out.base = std::move(base);
  return out;
}

// Whether most target displacements are exactly zero (localised morph targets, as in the Khronos morph samples):
// then the motion stream codes the targets on the decoded base (build_sequence(), carry_base_error).
constexpr double kSparseTargetShare = 0.25;
bool sparse_targets(const std::vector<std::vector<float>>& deltas) {
  uint64_t zero = 0, total = 0;
  for (const std::vector<float>& d : deltas)
    for (size_t i = 0; i + 2 < d.size(); i += 3) {
      zero += d[i] == 0 && d[i + 1] == 0 && d[i + 2] == 0;
      ++total;
    }
  return total > 0 && double(zero) >= kSparseTargetShare * double(total);
}

MotionSequence build_sequence(const MorphPrimitive& primitive, const CodedBase& base) {
  const uint32_t V = uint32_t(base.point_to_input.size());
  const uint32_t T = uint32_t(primitive.targets.position.size()), F = T + 1;
  MotionSequence out;
  MeshSequence& seq = out.positions;
  seq.vertex_count = V;
  seq.frame_count = F;
  seq.triangles = base.indices;
  seq.positions.resize(size_t(F) * V * 3);
  std::copy(base.positions.begin(), base.positions.end(), seq.positions.begin());
  out.frame_targets.resize(T);
  for (uint32_t t = 0; t < T; ++t) out.frame_targets[t] = t;
  // What the motion stream codes for frame f of a channel: the input's own frame (input base + target), which also
  // corrects the Draco base's quantisation error in every frame, or, for sparse targets (most displacements exactly
  // zero), the decoded base + the target, which carries the base's error into the frames instead: a vertex the
  // target does not move then has a zero residual, where correcting the base would code quantisation noise at every
  // vertex of every frame (MorphStressTest at --target-error 0.05: 20,548 -> 16,456 B; the all-zero NORMAL/TANGENT
  // targets of AnimatedMorphSphere: 16,108 -> 15,296 B). Frame 0 of `frames` (point order, 3 per point) is the
  // base the decoder has.
  auto fill_frames = [&](const std::vector<float>& input_base, const std::vector<std::vector<float>>& deltas,
                         int base_components, std::vector<float>& frames) {
    const bool carry_base_error = base.draco && sparse_targets(deltas);
    for (uint32_t f = 1; f < F; ++f) {
      const std::vector<float>& d = deltas[out.frame_targets[f - 1]];
      for (uint32_t p = 0; p < V; ++p)
        for (int a = 0; a < 3; ++a) {
          const float b = carry_base_error ? frames[size_t(p) * 3 + a]
                                           : input_base[size_t(base.point_to_input[p]) * base_components + a];
          frames[(size_t(f) * V + p) * 3 + a] = d.empty() ? b : b + d[size_t(base.point_to_input[p]) * 3 + a];
        }
    }
  };
  fill_frames(primitive.base.attributes.at("POSITION"), primitive.targets.position, 3, seq.positions);
  out.channel_names.push_back("POSITION");
  auto add_direction = [&](const char* name, uint8_t type, const std::vector<std::vector<float>>& deltas) {
    DirectionSequence d;
    d.channel_type = type;
    d.values.resize(size_t(F) * V * 3);
    const std::vector<float>& decoded = base.attributes.at(name);
    const int c = primitive.base.components.at(name);
    for (uint32_t p = 0; p < V; ++p)
      for (int a = 0; a < 3; ++a) d.values[size_t(p) * 3 + a] = decoded[size_t(p) * c + a];
    fill_frames(primitive.base.attributes.at(name), deltas, c, d.values);
    out.directions.push_back(std::move(d));
    out.channel_names.push_back(name);
  };
  if (primitive.has_normals) add_direction("NORMAL", format::kChannelNormal, primitive.targets.normal);
  if (primitive.has_tangents) add_direction("TANGENT", format::kChannelTangent, primitive.targets.tangent);
  return out;
}

EncodeResult encode_motion(const MotionSequence& sequence, const EncoderParams& params, const std::string& where,
                           const MorphPrimitive* primitive, const CodedBase* base,
                           const std::vector<float>* shown_weights) {
  EncoderInput input;
  input.positions = &sequence.positions;
  for (const auto& d : sequence.directions) input.directions.push_back(&d);
  // Rate control on the frames a loader shows (the weights' blends of the targets, with the base's own error).
  ShownFrames shown;
  std::vector<float> input_base;
  const size_t T = sequence.frame_targets.size();
  if (primitive && base && shown_weights && T > 0 && !shown_weights->empty() && shown_weights->size() % T == 0) {
    const std::vector<float>& positions = primitive->base.attributes.at("POSITION");
    const uint32_t V = sequence.positions.vertex_count;
    input_base.resize(size_t(V) * 3);
    for (uint32_t p = 0; p < V; ++p)
      for (int a = 0; a < 3; ++a) input_base[p * 3 + a] = positions[size_t(base->point_to_input[p]) * 3 + a];
    shown.weights = *shown_weights;
    shown.original_base = input_base.data();
    input.shown = &shown;
  }
  try {
    return encode(input, params);
  } catch (const std::invalid_argument& e) {
    throw ConvertError(kExitBadInput, where + ": " + e.what());
  }
}

MotionError measure_motion(const MorphPrimitive& primitive, const CodedBase& base, const MotionSequence& sequence,
                           const EncodeResult& encoded) {
  const std::vector<float>& input = primitive.base.attributes.at("POSITION");
  const MeshSequence& seq = sequence.positions;
  const uint32_t V = seq.vertex_count, F = seq.frame_count;
  MotionError out;
  // The input's frame-0 box (every input vertex, referenced or not), as the stream's quality figures state it.
  out.diagonal = metrics::bbox_diagonal(input.data(), primitive.base.vertex_count);
  std::vector<float> input_frame0(size_t(V) * 3);
  for (uint32_t p = 0; p < V; ++p)
    for (int a = 0; a < 3; ++a) input_frame0[p * 3 + a] = input[size_t(base.point_to_input[p]) * 3 + a];
  metrics::PositionErrors errors(V, F);
  const float* base_decoded = encoded.decoded[0].data();
  for (uint32_t f = 0; f < F; ++f) {
    // The input's frame (the coded frame may hold the decoded base + the target instead: carry_base_error).
    std::vector<float> input_frame(input_frame0);
    const std::vector<float>* target = f > 0 ? &primitive.targets.position[sequence.frame_targets[f - 1]] : nullptr;
    if (target && !target->empty())
      for (uint32_t p = 0; p < V; ++p)
        for (int a = 0; a < 3; ++a) input_frame[p * 3 + a] += (*target)[size_t(base.point_to_input[p]) * 3 + a];
    const float* original = input_frame.data();
    const float* decoded = encoded.decoded[0].data() + size_t(f) * V * 3;
    for (uint32_t p = 0; p < V; ++p) {
      double e2 = 0;
      for (int a = 0; a < 3; ++a) {
        // What a loader shows: the base plus the stored delta, both float32.
        const float delta = decoded[p * 3 + a] - base_decoded[p * 3 + a];
        const float shown = base_decoded[p * 3 + a] + delta;
        const double e = double(shown) - original[p * 3 + a];
        e2 += e * e;
      }
      errors.add(f, e2);
    }
  }
  out.rmse = errors.rmse();
  out.max_error = errors.max_error();
  return out;
}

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
    make_dataless(acc, V, joints ? component::kUnsignedShort : weights ? draco.weights_component_type : component::kFloat);
    if (weights && draco.weights_component_type != component::kFloat) acc["normalized"] = true;
    if (a.key() == "POSITION") set_min_max(acc, draco.decoded_positions.data(), V, 3);
  }
  const int index_type = index_component_type(V);
  if (prim.contains("indices")) {
    make_dataless(doc.json["accessors"][prim["indices"].get<size_t>()], draco.decoded_indices.size(), index_type);
  } else {
    doc.json["accessors"].push_back({{"count", draco.decoded_indices.size()}, {"componentType", index_type}, {"type", "SCALAR"}});
    prim["indices"] = doc.json["accessors"].size() - 1;
  }
}

void write_motion_extension(Document& doc, json& prim, const LeveledBase& coded, const MotionSequence& sequence,
                            const EncodeResult& encoded, const MotionError& error) {
  const CodedBase& base = coded.base;
  const uint32_t V = sequence.positions.vertex_count, F = sequence.positions.frame_count;
  if (base.draco) attach_draco_base(doc, prim, base.draco_output);
  json lod_json;
  if (coded.has_levels()) {
    // A plain index accessor per coarser level, numbered like the primitive's accessors (stream order without
    // Draco, where the base is rewritten in that order; the Draco-decoded order with Draco).
    const LodPlan& plan = coded.plan;
    std::vector<int> level_accessors;
    for (size_t l = 0; l + 1 < plan.level_indices.size(); ++l)
      level_accessors.push_back(add_index_accessor(doc, plan.level_indices[l].data(), plan.level_indices[l].size()));
    if (base.draco) {
      level_accessors.push_back(prim["indices"].get<int>());
    } else {
      for (const auto& a : prim["attributes"].items()) {
        json& acc = doc.json["accessors"][a.value().get<size_t>()];
        const std::vector<float>& values = base.attributes.at(a.key());
        if (a.key().rfind("JOINTS_", 0) == 0) {
          std::vector<uint16_t> joints(values.begin(), values.end());
          make_dataless(acc, V, component::kUnsignedShort);
          acc["bufferView"] = add_buffer_view(doc, joints.data(), joints.size() * 2);
        } else {
          make_dataless(acc, V);
          acc["bufferView"] = add_buffer_view(doc, values.data(), values.size() * sizeof(float));
          if (a.key() == "POSITION") set_min_max(acc, values.data(), V, 3);
        }
      }
      const int full = add_index_accessor(doc, base.indices.data(), base.indices.size());
      if (prim.contains("indices")) {
        // Keep the primitive's own accessor index (other JSON may name it); point it at the new data.
        json& acc = doc.json["accessors"][prim["indices"].get<size_t>()];
        acc = doc.json["accessors"][size_t(full)];
        doc.json["accessors"].erase(size_t(full));  // the last accessor: erasing it renumbers nothing
        level_accessors.push_back(prim["indices"].get<int>());
      } else {
        prim["indices"] = full;
        level_accessors.push_back(full);
      }
    }
    lod_json = {{"vertexCounts", plan.order.vertex_counts}, {"indices", level_accessors}};
  }
  const size_t width = size_t(V) * 3;
  const std::vector<std::string>& channel_names = sequence.channel_names;
  for (uint32_t f = 1; f < F; ++f) {
    json& target = prim["targets"][sequence.frame_targets[f - 1]];
    for (size_t ch = 0; ch < channel_names.size(); ++ch) {
      // A target without this attribute still gets decoded deltas; only existing accessors are kept.
      if (!target.contains(channel_names[ch])) continue;
      json& acc = doc.json["accessors"][target[channel_names[ch]].get<size_t>()];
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
  ext["bufferView"] = add_buffer_view(doc, encoded.stream.data(), encoded.stream.size());
  ext["channels"] = channel_names;
  ext["frameTargets"] = sequence.frame_targets;
  tdct_stream_info info;
  tdct_read_info(encoded.stream.data(), encoded.stream.size(), &info);
  std::vector<uint64_t> layer_ends(info.layer_end_offset, info.layer_end_offset + info.layer_count);
  ext["layerByteOffsets"] = layer_ends;
  // Reported figures, not data: 6 significant digits say enough.
  ext["quality"] = {{"rmse", round_significant(error.rmse, 6)}, {"maxError", round_significant(error.max_error, 6)},
                    {"bboxDiagonal", round_significant(error.diagonal, 6)}};
  if (coded.has_levels()) ext["lod"] = lod_json;
  prim["extensions"][kExtensionName] = ext;
}

}  // namespace tdct::gltf
