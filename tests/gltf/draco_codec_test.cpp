#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "../corpus_skip.h"
#include "draco_meshes.h"
#include "test_util.h"
#include "gltf/accessor.h"
#include "gltf/document.h"
#include "gltf/draco_codec.h"

namespace tdct::gltf {
namespace {

using testing::draco_test_meshes;

// Draco quantizes each attribute on a grid spanning its largest per-component range.
float quantization_step(const DracoInput::Attribute& attribute, uint32_t vertex_count, int bits) {
  float range = 0;
  for (int c = 0; c < attribute.components; ++c) {
    float lo = INFINITY, hi = -INFINITY;
    for (uint32_t v = 0; v < vertex_count; ++v) {
      lo = std::min(lo, attribute.values[v * attribute.components + c]);
      hi = std::max(hi, attribute.values[v * attribute.components + c]);
    }
    range = std::max(range, hi - lo);
  }
  return range / float((1 << bits) - 1);
}

int bits_for(const std::string& name, const DracoSettings& settings) {
  if (name == "POSITION") return settings.position_bits;
  if (name == "NORMAL") return settings.normal_bits;
  if (name.rfind("TEXCOORD_", 0) == 0) return settings.texcoord_bits;
  return settings.generic_bits;
}

// Each triangle rotated so that its smallest index comes first (keeps orientation), then sorted.
// Degenerate triangles (a repeated index) are left out: Edgebreaker drops them (RobotExpressive has some).
std::vector<std::array<uint32_t, 3>> canonical_triangles(const std::vector<uint32_t>& indices) {
  std::vector<std::array<uint32_t, 3>> triangles;
  for (size_t t = 0; t < indices.size(); t += 3) {
    std::array<uint32_t, 3> tri = {indices[t], indices[t + 1], indices[t + 2]};
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) continue;
    std::rotate(tri.begin(), std::min_element(tri.begin(), tri.end()), tri.end());
    triangles.push_back(tri);
  }
  std::sort(triangles.begin(), triangles.end());
  return triangles;
}

void expect_faithful_round_trip(const DracoInput& input, const DracoSettings& settings, const DracoOutput& out) {
  const DracoDecoded decoded = decode_draco(out.bytes.data(), out.bytes.size());
  ASSERT_EQ(out.decoded_vertex_count, decoded.vertex_count);
  EXPECT_EQ(out.decoded_indices, decoded.indices);
  EXPECT_EQ(out.decoded_positions, decoded.attributes_by_id.at(out.attribute_ids.at("POSITION")));
  ASSERT_EQ(out.decoded_vertex_count, out.decoded_to_input.size());
  for (uint32_t source : out.decoded_to_input) ASSERT_LT(source, input.vertex_count);

  // Every decoded value is the quantized value of the input vertex the map names.
  for (const auto& attribute : input.attributes) {
    SCOPED_TRACE(attribute.gltf_name);
    const int id = out.attribute_ids.at(attribute.gltf_name);
    ASSERT_EQ(attribute.components, decoded.components_by_id.at(id));
    const std::vector<float>& values = decoded.attributes_by_id.at(id);
    const int bits = bits_for(attribute.gltf_name, settings);
    // Normals are octahedrally coded: the error bound is a few steps of the [-1, 1] square.
    const float tolerance = attribute.gltf_name == "NORMAL" ? 4.0f / float((1 << bits) - 1)
                            : bits > 0 ? quantization_step(attribute, input.vertex_count, bits)
                                       : 0.0f;
    for (uint32_t p = 0; p < decoded.vertex_count; ++p)
      for (int c = 0; c < attribute.components; ++c)
        ASSERT_NEAR(attribute.values[out.decoded_to_input[p] * attribute.components + c],
                    values[p * attribute.components + c], tolerance)
            << "decoded point " << p << " from input vertex " << out.decoded_to_input[p];
  }

  // The decoded faces are the input faces, orientation kept, once mapped back to input vertices.
  std::vector<uint32_t> mapped(out.decoded_indices.size());
  for (size_t i = 0; i < mapped.size(); ++i) mapped[i] = out.decoded_to_input[out.decoded_indices[i]];
  EXPECT_EQ(canonical_triangles(input.indices), canonical_triangles(mapped));
}

TEST(Draco, StreamUsesEdgebreakerValenceCoding) {
  const DracoOutput out = encode_draco(testing::grid(6));
  ASSERT_GT(out.bytes.size(), 12u);
  EXPECT_EQ("DRACO", std::string(out.bytes.begin(), out.bytes.begin() + 5));
  EXPECT_EQ(1, out.bytes[7]);   // encoder type: triangular mesh
  EXPECT_EQ(1, out.bytes[8]);   // method: MESH_EDGEBREAKER_ENCODING
  EXPECT_EQ(2, out.bytes[11]);  // edgebreaker method: MESH_EDGEBREAKER_VALENCE_ENCODING
}

TEST(Draco, DecodedPointsMapToTheirInputVertices) {
  const DracoSettings settings;
  for (const auto& mesh : draco_test_meshes()) {
    SCOPED_TRACE(mesh.name);
    expect_faithful_round_trip(mesh.input, settings, encode_draco(mesh.input, settings));
  }
}

TEST(Draco, LosslessAttributesDecodeExactly) {
  DracoSettings lossless;
  lossless.position_bits = lossless.normal_bits = lossless.texcoord_bits = lossless.generic_bits = 0;
  for (const auto& mesh : draco_test_meshes()) {
    SCOPED_TRACE(mesh.name);
    expect_faithful_round_trip(mesh.input, lossless, encode_draco(mesh.input, lossless));
  }
}

// A texture coordinate set that copies another (exporters often write TEXCOORD_1 so) names the same Draco
// attribute, coded once: a smaller stream, both sets decode to the same values as before. A set that differs in
// one value, or a kind with other bits, keeps its own attribute.
TEST(Draco, EqualAttributeCopiesShareOneDracoAttribute) {
  DracoInput mesh = testing::grid(24);
  DracoInput::Attribute copy = mesh.attributes[1];
  copy.gltf_name = "TEXCOORD_1";
  DracoInput with_copy = mesh, with_near_copy = mesh;
  with_copy.attributes.push_back(copy);
  copy.values[7] += 1.0f / 64;
  with_near_copy.attributes.push_back(copy);
  const DracoSettings settings;
  const DracoOutput alone = encode_draco(mesh, settings), shared = encode_draco(with_copy, settings),
                    separate = encode_draco(with_near_copy, settings);
  EXPECT_EQ(shared.attribute_ids.at("TEXCOORD_1"), shared.attribute_ids.at("TEXCOORD_0"));
  EXPECT_NE(separate.attribute_ids.at("TEXCOORD_1"), separate.attribute_ids.at("TEXCOORD_0"));
  EXPECT_EQ(shared.bytes.size(), alone.bytes.size());
  EXPECT_GT(separate.bytes.size(), alone.bytes.size() + 100);
  expect_faithful_round_trip(with_copy, settings, shared);
  expect_faithful_round_trip(with_near_copy, settings, separate);
  const DracoDecoded decoded = decode_draco(shared.bytes.data(), shared.bytes.size());
  const DracoDecoded reference = decode_draco(separate.bytes.data(), separate.bytes.size());
  EXPECT_EQ(decoded.attributes_by_id.at(shared.attribute_ids.at("TEXCOORD_1")),
            reference.attributes_by_id.at(separate.attribute_ids.at("TEXCOORD_0")));
  // Equal values of another kind (a COLOR_0 with the UVs' numbers, generic bits) are not shared.
  DracoInput other_kind = mesh;
  other_kind.attributes.push_back({"COLOR_0", 2, mesh.attributes[1].values});
  DracoSettings other_bits = settings;
  other_bits.generic_bits = 10;
  const DracoOutput kinds = encode_draco(other_kind, other_bits);
  EXPECT_NE(kinds.attribute_ids.at("COLOR_0"), kinds.attribute_ids.at("TEXCOORD_0"));
}

// quantised_positions() and coded_skin_weights() predict what a decoder reads back, for the converter's track
// error control: the same floats as Draco's own decode of every test mesh, at several bit depths.
TEST(Draco, PredictedPositionsAreTheDecodedOnes) {
  for (int bits : {8, 11, 14}) {
    DracoSettings settings;
    settings.position_bits = bits;
    for (const auto& mesh : draco_test_meshes()) {
      SCOPED_TRACE(mesh.name + " at " + std::to_string(bits) + " bits");
      const DracoOutput out = encode_draco(mesh.input, settings);
      const auto& attributes = mesh.input.attributes;
      const auto position = std::find_if(attributes.begin(), attributes.end(),
                                         [](const DracoInput::Attribute& a) { return a.gltf_name == "POSITION"; });
      ASSERT_NE(position, attributes.end());
      const std::vector<float> predicted = quantised_positions(position->values, bits);
      ASSERT_EQ(out.decoded_to_input.size(), out.decoded_vertex_count);
      size_t differing = 0;
      for (uint32_t p = 0; p < out.decoded_vertex_count; ++p)
        for (int c = 0; c < 3; ++c)
          differing += predicted[size_t(out.decoded_to_input[p]) * 3 + size_t(c)] != out.decoded_positions[size_t(p) * 3 + size_t(c)];
      EXPECT_EQ(differing, 0u);
    }
  }
}

TEST(Draco, PredictedSkinWeightsAreNormalisedIntegers) {
  const std::vector<float> weights = {0.5f, 0.3f, 0.2f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 0.333f, 0.333f, 0.334f, 0.0f};
  for (int bits : {8, 16}) {
    const std::vector<float> coded = coded_skin_weights(weights, 4, bits);
    const double maximum = bits == 8 ? 255 : 65535;
    ASSERT_EQ(coded.size(), weights.size());
    for (size_t v = 0; v < 3; ++v) {
      double sum = 0;
      for (size_t c = 0; c < 4; ++c) {
        const double units = coded[v * 4 + c] * maximum;
        EXPECT_NEAR(units, std::round(units), 1e-3) << "a whole number of units";
        EXPECT_NEAR(coded[v * 4 + c], weights[v * 4 + c], 1.0 / maximum);
        sum += std::round(units);
      }
      EXPECT_EQ(sum, maximum) << "vertex " << v << " sums to one";
    }
  }
  EXPECT_EQ(coded_skin_weights(weights, 4, 0), weights);  // float weights are kept
}

// Measured with the meshes of draco_meshes.h: identity mapping keeps ordinary meshes, seams and
// coincident vertices 1:1; non-manifold vertices are split and unreferenced vertices dropped.
TEST(Draco, DecodedVertexCountFollowsTheMeshConstruction) {
  for (const auto& mesh : draco_test_meshes()) {
    SCOPED_TRACE(mesh.name);
    const DracoOutput out = encode_draco(mesh.input);
    std::vector<uint32_t> sources = out.decoded_to_input;
    std::sort(sources.begin(), sources.end());
    const bool one_to_one = std::adjacent_find(sources.begin(), sources.end()) == sources.end();
    if (mesh.name == "non_manifold") {
      EXPECT_EQ(13u, out.decoded_vertex_count);  // bow-tie vertex and the fan edge's two ends split
      EXPECT_FALSE(one_to_one);
    } else if (mesh.name == "unreferenced_vertices") {
      EXPECT_EQ(mesh.input.vertex_count - 3, out.decoded_vertex_count);
      EXPECT_TRUE(one_to_one);
    } else {
      EXPECT_EQ(mesh.input.vertex_count, out.decoded_vertex_count);
      EXPECT_TRUE(one_to_one);
    }
  }
}

// Real meshes: every indexed triangle primitive of the corpus, with POSITION, NORMAL, TEXCOORD_0.
TEST(Draco, CorpusPrimitivesMapToTheirInputVertices) {
  const auto files = testing::corpus_files();
  if (files.empty()) TDCT_SKIP_WITHOUT_CORPUS("shared corpus not found at " << testing::corpus_dir());
  const DracoSettings settings;
  for (const auto& file : files) {
    const Document doc = load(file.string());
    const nlohmann::json meshes = doc.json.value("meshes", nlohmann::json::array());
    for (size_t m = 0; m < meshes.size(); ++m)
      for (const auto& primitive : meshes[m]["primitives"]) {
        if (primitive.value("mode", 4) != 4 || !primitive.contains("indices")) continue;
        SCOPED_TRACE(file.filename().string() + " mesh " + std::to_string(m));
        DracoInput input;
        input.indices = read_indices(doc, primitive["indices"].get<int>());
        for (const char* name : {"POSITION", "NORMAL", "TEXCOORD_0"}) {
          if (!primitive["attributes"].contains(name)) continue;
          const std::string type = doc.json["accessors"][primitive["attributes"][name].get<int>()]["type"];
          const std::vector<float> values = read_accessor_floats(doc, primitive["attributes"][name].get<int>());
          const int components = type == "VEC2" ? 2 : 3;
          input.vertex_count = uint32_t(values.size() / size_t(components));
          input.attributes.push_back({name, components, values});
        }
        const DracoOutput out = encode_draco(input, settings);
        expect_faithful_round_trip(input, settings, out);
        // Measured vertex counts, readable with --gtest_output=xml.
        RecordProperty(file.filename().string() + "_mesh" + std::to_string(m),
                       std::to_string(input.vertex_count) + "->" + std::to_string(out.decoded_vertex_count));
      }
  }
}

TEST(Draco, JointIndicesStayExact) {
  DracoInput mesh = testing::grid(5);
  std::vector<float> joints;
  for (uint32_t v = 0; v < mesh.vertex_count; ++v)
    joints.insert(joints.end(), {float(v % 7), float(v % 3 + 40), 0, float(v)});
  mesh.attributes.push_back({"JOINTS_0", 4, joints});
  const DracoOutput out = encode_draco(mesh);
  const DracoDecoded stream = decode_draco(out.bytes.data(), out.bytes.size());
  const std::vector<float>& decoded = stream.attributes_by_id.at(out.attribute_ids.at("JOINTS_0"));
  for (uint32_t p = 0; p < out.decoded_vertex_count; ++p)
    for (int c = 0; c < 4; ++c) ASSERT_EQ(joints[out.decoded_to_input[p] * 4 + c], decoded[p * 4 + c]);
}

TEST(Draco, InvalidInputIsRejected) {
  DracoInput mesh = testing::grid(3);
  mesh.indices.push_back(0);
  EXPECT_THROW(encode_draco(mesh), Error);
  mesh = testing::grid(3);
  mesh.indices.back() = 99;
  EXPECT_THROW(encode_draco(mesh), Error);
  mesh = testing::grid(3);
  mesh.attributes[0].values.pop_back();
  EXPECT_THROW(encode_draco(mesh), Error);
  mesh = testing::grid(3);
  mesh.attributes.erase(mesh.attributes.begin());
  EXPECT_THROW(encode_draco(mesh), Error);
}

TEST(Draco, CorruptStreamsThrow) {
  const DracoOutput out = encode_draco(testing::grid(8));
  const std::vector<uint8_t> garbage(64, 0x5A);
  EXPECT_THROW(decode_draco(garbage.data(), garbage.size()), Error);
  EXPECT_THROW(decode_draco(out.bytes.data(), 0), Error);
  for (size_t size = 1; size < out.bytes.size(); ++size)
    EXPECT_THROW(decode_draco(out.bytes.data(), size), Error) << "prefix " << size;
}

}  // namespace
}  // namespace tdct::gltf
