#include "gltf/draco_codec.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>

#include <draco/compression/config/compression_shared.h>
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/compression/mesh/mesh_edgebreaker_encoder.h>
#include <draco/mesh/mesh.h>

#include "gltf/document.h"

namespace tdct::gltf {
namespace {

bool starts_with(const std::string& text, const char* prefix) { return text.rfind(prefix, 0) == 0; }

draco::GeometryAttribute::Type draco_type(const std::string& gltf_name) {
  if (gltf_name == "POSITION") return draco::GeometryAttribute::POSITION;
  if (gltf_name == "NORMAL") return draco::GeometryAttribute::NORMAL;
  if (starts_with(gltf_name, "TEXCOORD_")) return draco::GeometryAttribute::TEX_COORD;
  if (starts_with(gltf_name, "COLOR_")) return draco::GeometryAttribute::COLOR;
  return draco::GeometryAttribute::GENERIC;
}

int quantization_bits(const std::string& gltf_name, const DracoSettings& settings) {
  // Skin weights are integers already (see skin_weight_integers) or, with weights_bits 0, exact floats.
  if (starts_with(gltf_name, "WEIGHTS_")) return 0;
  switch (draco_type(gltf_name)) {
    case draco::GeometryAttribute::POSITION: return settings.position_bits;
    case draco::GeometryAttribute::NORMAL: return settings.normal_bits;
    case draco::GeometryAttribute::TEX_COORD: return settings.texcoord_bits;
    default: return gltf_name == "TANGENT" ? settings.tangent_bits : settings.generic_bits;
  }
}

// Joint indices must stay exact integers; everything else is float (quantized by Draco), except skin weights
// when weights_bits is set.
bool is_integer_attribute(const std::string& gltf_name, const DracoSettings& settings) {
  return starts_with(gltf_name, "JOINTS_") || (starts_with(gltf_name, "WEIGHTS_") && settings.weights_bits > 0);
}

// A vertex's weights as integers of `maximum` that sum exactly to it (largest remainder: the rounding errors,
// at most one unit each, go to the weights that lost the most), so the normalized values still sum to one.
std::vector<float> skin_weight_integers(const std::vector<float>& weights, int components, uint32_t maximum) {
  std::vector<float> out(weights.size());
  const size_t n = size_t(components);
  for (size_t v = 0; v * n < weights.size(); ++v) {
    const float* w = &weights[v * n];
    double sum = 0;
    for (size_t c = 0; c < n; ++c) sum += std::max(0.0f, w[c]);
    if (!(sum > 0)) continue;  // all zero (an unused vertex): stays zero
    uint32_t q[4] = {0, 0, 0, 0}, total = 0;
    double remainder[4] = {0, 0, 0, 0};
    for (size_t c = 0; c < n; ++c) {
      const double exact = double(std::max(0.0f, w[c])) / sum * maximum;
      q[c] = uint32_t(std::floor(exact));
      remainder[c] = exact - q[c];
      total += q[c];
    }
    while (total < maximum) {  // at most n - 1 rounds; ties to the lower component index (deterministic)
      size_t best = 0;
      for (size_t c = 1; c < n; ++c)
        if (remainder[c] > remainder[best]) best = c;
      ++q[best];
      remainder[best] = -1;
      ++total;
    }
    // A weight that was not zero stays at least one unit (taken from the largest): a joint must not end up used
    // with weight zero (the validator's ACCESSOR_JOINTS_USED_ZERO_WEIGHT) because of rounding.
    for (size_t c = 0; c < n; ++c) {
      if (q[c] != 0 || !(w[c] > 0)) continue;
      size_t largest = 0;
      for (size_t k = 1; k < n; ++k)
        if (q[k] > q[largest]) largest = k;
      if (q[largest] <= 1) break;
      --q[largest];
      q[c] = 1;
    }
    for (size_t c = 0; c < n; ++c) out[v * n + c] = float(q[c]);
  }
  return out;
}

template <typename T>
void set_values(draco::PointAttribute& attribute, const DracoInput::Attribute& source, uint32_t vertex_count) {
  const size_t components = size_t(source.components);
  std::vector<T> value(components);
  for (uint32_t v = 0; v < vertex_count; ++v) {
    for (size_t c = 0; c < components; ++c) value[c] = T(source.values[v * components + c]);
    attribute.SetAttributeValue(draco::AttributeValueIndex(v), value.data());
  }
}

void check_input(const DracoInput& input) {
  if (input.vertex_count == 0 || input.indices.empty() || input.indices.size() % 3)
    throw Error("encode_draco: need vertices and a non-empty triangle list");
  for (uint32_t index : input.indices)
    if (index >= input.vertex_count)
      throw Error("encode_draco: index " + std::to_string(index) + " >= vertex count " +
                  std::to_string(input.vertex_count));
  bool has_position = false;
  for (const auto& attribute : input.attributes) {
    if (attribute.components < 1 || attribute.components > 4 ||
        attribute.values.size() != size_t(input.vertex_count) * size_t(attribute.components))
      throw Error("encode_draco: attribute " + attribute.gltf_name + " has the wrong size");
    has_position |= attribute.gltf_name == "POSITION" && attribute.components == 3;
  }
  if (!has_position) throw Error("encode_draco: a 3-component POSITION attribute is required");
}

// One Draco point per input vertex, identity mapping, no deduplication (see the header).
std::unique_ptr<draco::Mesh> build_mesh(const DracoInput& input, const DracoSettings& settings,
                                        std::map<std::string, int>& attribute_index) {
  auto mesh = std::make_unique<draco::Mesh>();
  mesh->set_num_points(input.vertex_count);
  for (size_t i = 0; i < input.indices.size(); i += 3)
    mesh->AddFace({draco::PointIndex(input.indices[i]), draco::PointIndex(input.indices[i + 1]),
                   draco::PointIndex(input.indices[i + 2])});
  for (size_t a = 0; a < input.attributes.size(); ++a) {
    const DracoInput::Attribute& original = input.attributes[a];
    // An attribute equal to an earlier one of the same kind and precision (exporters often write TEXCOORD_1 as a
    // copy of TEXCOORD_0) names that one's Draco attribute: the extension maps both to one id, coded once.
    // MorphStressTest's main primitive: 6,605 -> 5,623 B (gzip -9 had already found the copy).
    bool shared = false;
    for (size_t e = 0; e < a && !shared; ++e) {
      const DracoInput::Attribute& earlier = input.attributes[e];
      if (earlier.components == original.components && draco_type(earlier.gltf_name) == draco_type(original.gltf_name) &&
          quantization_bits(earlier.gltf_name, settings) == quantization_bits(original.gltf_name, settings) &&
          is_integer_attribute(earlier.gltf_name, settings) == is_integer_attribute(original.gltf_name, settings) &&
          starts_with(earlier.gltf_name, "WEIGHTS_") == starts_with(original.gltf_name, "WEIGHTS_") &&
          std::memcmp(earlier.values.data(), original.values.data(), original.values.size() * sizeof(float)) == 0) {
        attribute_index[original.gltf_name] = attribute_index[earlier.gltf_name];
        shared = true;
      }
    }
    if (shared) continue;
    const bool weights = starts_with(original.gltf_name, "WEIGHTS_") && settings.weights_bits > 0;
    DracoInput::Attribute quantized;
    if (weights) {
      quantized = original;
      quantized.values = skin_weight_integers(original.values, original.components,
                                              settings.weights_bits == 8 ? 255u : 65535u);
    }
    const DracoInput::Attribute& source = weights ? quantized : original;
    const bool integer = is_integer_attribute(source.gltf_name, settings);
    const draco::DataType data_type =
        integer ? (weights && settings.weights_bits == 8 ? draco::DT_UINT8 : draco::DT_UINT16) : draco::DT_FLOAT32;
    draco::GeometryAttribute geometry;
    geometry.Init(draco_type(source.gltf_name), nullptr, uint8_t(source.components), data_type, false,
                  int64_t(draco::DataTypeLength(data_type)) * source.components, 0);
    const int id = mesh->AddAttribute(geometry, /*identity_mapping=*/true, input.vertex_count);
    if (id < 0) throw Error("encode_draco: Draco rejected attribute " + source.gltf_name);
    if (integer && data_type == draco::DT_UINT8) set_values<uint8_t>(*mesh->attribute(id), source, input.vertex_count);
    else if (integer) set_values<uint16_t>(*mesh->attribute(id), source, input.vertex_count);
    else set_values<float>(*mesh->attribute(id), source, input.vertex_count);
    attribute_index[source.gltf_name] = id;
  }
  return mesh;
}

std::unique_ptr<draco::Mesh> decode_mesh(const uint8_t* data, size_t size) {
  draco::DecoderBuffer buffer;
  buffer.Init(reinterpret_cast<const char*>(data), size);
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
  if (!decoded.ok()) throw Error("Draco stream cannot be decoded: " + decoded.status().error_msg_string());
  std::unique_ptr<draco::Mesh> mesh = std::move(decoded).value();
  if (!mesh || mesh->num_points() == 0) throw Error("Draco stream holds no mesh");
  return mesh;
}

std::vector<float> point_values(const draco::PointAttribute& attribute, uint32_t point_count) {
  const int components = attribute.num_components();
  std::vector<float> values(size_t(point_count) * size_t(components));
  for (uint32_t p = 0; p < point_count; ++p)
    if (!attribute.ConvertValue<float>(attribute.mapped_index(draco::PointIndex(p)), int8_t(components),
                                       &values[size_t(p) * size_t(components)]))
      throw Error("Draco attribute " + std::to_string(attribute.unique_id()) + " cannot be read as float");
  return values;
}

std::vector<uint32_t> triangle_list(const draco::Mesh& mesh) {
  std::vector<uint32_t> indices;
  indices.reserve(size_t(mesh.num_faces()) * 3);
  for (draco::FaceIndex f(0); f < mesh.num_faces(); ++f)
    for (draco::PointIndex p : mesh.face(f)) indices.push_back(p.value());
  return indices;
}

}  // namespace

DracoOutput encode_draco(const DracoInput& input, const DracoSettings& settings) {
  check_input(input);
  std::map<std::string, int> attribute_index;
  if (settings.weights_bits != 0 && settings.weights_bits != 8 && settings.weights_bits != 16)
    throw Error("encode_draco: weights_bits must be 0, 8 or 16");
  for (int bits : {settings.position_bits, settings.normal_bits, settings.texcoord_bits, settings.tangent_bits,
                   settings.generic_bits})
    if (bits < 0 || bits > 30) throw Error("encode_draco: quantization bits must be resolved to 0..30");
  const std::unique_ptr<draco::Mesh> mesh = build_mesh(input, settings, attribute_index);
  if (settings.connect_seams) {
    if (!mesh->DeduplicateAttributeValues()) throw Error("encode_draco: Draco could not merge attribute values");
    mesh->DeduplicatePointIds();
  }

  draco::EncoderOptions options = draco::EncoderOptions::CreateDefaultOptions();
  options.SetSpeed(settings.encode_speed, settings.decode_speed);
  options.SetGlobalInt("edgebreaker_method", draco::MESH_EDGEBREAKER_VALENCE_ENCODING);
  for (const auto& [name, id] : attribute_index) {
    const int bits = quantization_bits(name, settings);
    if (bits > 0 && !is_integer_attribute(name, settings)) options.SetAttributeInt(id, "quantization_bits", bits);
  }
  // The encoder is used directly (not draco::Encoder) to reach its attribute encoding data below.
  draco::MeshEdgebreakerEncoder encoder;
  encoder.SetMesh(*mesh);
  draco::EncoderBuffer buffer;
  const draco::Status status = encoder.Encode(options, &buffer);
  if (!status.ok()) throw Error("Draco encoding failed: " + status.error_msg_string());

  DracoOutput out;
  out.weights_component_type = weights_component_type(settings.weights_bits);
  out.bytes.assign(buffer.data(), buffer.data() + buffer.size());
  for (const auto& [name, id] : attribute_index) out.attribute_ids[name] = int(mesh->attribute(id)->unique_id());

  const std::unique_ptr<draco::Mesh> decoded = decode_mesh(out.bytes.data(), out.bytes.size());
  out.decoded_vertex_count = decoded->num_points();
  out.decoded_indices = triangle_list(*decoded);
  const draco::PointAttribute* position =
      decoded->GetAttributeByUniqueId(uint32_t(out.attribute_ids.at("POSITION")));
  if (!position) throw Error("Draco round trip lost the POSITION attribute");
  out.decoded_positions = point_values(*position, out.decoded_vertex_count);

  if (settings.connect_seams) return out;  // merged points: no per-point map to the input
  // Decoded position value k was encoded from corner encoded_attribute_value_index_to_corner_map[k]
  // of the encoder's corner table; that corner's point is the input vertex.
  const auto& value_to_corner =
      encoder.GetAttributeEncodingData(attribute_index.at("POSITION"))->encoded_attribute_value_index_to_corner_map;
  out.decoded_to_input.resize(out.decoded_vertex_count);
  for (uint32_t p = 0; p < out.decoded_vertex_count; ++p) {
    const uint32_t value = position->mapped_index(draco::PointIndex(p)).value();
    if (value >= value_to_corner.size()) throw Error("Draco round trip: decoded point without an encoded corner");
    out.decoded_to_input[p] = mesh->CornerToPointId(value_to_corner[value]).value();
  }
  return out;
}

int weights_component_type(int weights_bits) { return weights_bits == 8 ? 5121 : weights_bits == 16 ? 5123 : 5126; }

std::vector<float> coded_skin_weights(const std::vector<float>& weights, int components, int weights_bits) {
  if (weights_bits != 8 && weights_bits != 16) return weights;
  const uint32_t maximum = weights_bits == 8 ? 255u : 65535u;
  std::vector<float> out = skin_weight_integers(weights, components, maximum);
  for (float& w : out) w = float(w / double(maximum));  // glTF's normalized integer -> float
  return out;
}

std::vector<float> quantised_positions(const std::vector<float>& xyz, int bits) {
  if (xyz.size() < 3) return xyz;
  // As draco::AttributeQuantizationTransform and draco::Quantizer / Dequantizer compute it, in float.
  float lo[3] = {xyz[0], xyz[1], xyz[2]}, hi[3] = {xyz[0], xyz[1], xyz[2]};
  for (size_t i = 0; i < xyz.size(); ++i) {
    lo[i % 3] = std::min(lo[i % 3], xyz[i]);
    hi[i % 3] = std::max(hi[i % 3], xyz[i]);
  }
  float range = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  if (range == 0.f) range = 1.f;
  const float max_quantized = float((1u << bits) - 1);
  const float inverse_delta = max_quantized / range, delta = range / max_quantized;
  std::vector<float> out(xyz.size());
  for (size_t i = 0; i < xyz.size(); ++i) {
    const float q = std::floor((xyz[i] - lo[i % 3]) * inverse_delta + 0.5f);
    out[i] = q * delta + lo[i % 3];
  }
  return out;
}

DracoDecoded decode_draco(const uint8_t* data, size_t size) {
  const std::unique_ptr<draco::Mesh> mesh = decode_mesh(data, size);
  DracoDecoded out;
  out.vertex_count = mesh->num_points();
  out.indices = triangle_list(*mesh);
  for (int i = 0; i < mesh->num_attributes(); ++i) {
    const draco::PointAttribute& attribute = *mesh->attribute(i);
    const int id = int(attribute.unique_id());
    out.attributes_by_id[id] = point_values(attribute, out.vertex_count);
    out.components_by_id[id] = attribute.num_components();
  }
  return out;
}

}  // namespace tdct::gltf
