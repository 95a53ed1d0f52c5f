#include <gtest/gtest.h>

#include <cmath>

#include "../corpus_skip.h"
#include "gltf/accessor.h"
#include "gltf/morph_sequence_writer.h"
#include "test_util.h"

namespace tdct::gltf {
namespace {

using nlohmann::json;

// A 4 x 4 grid waving over `frames` frames.
tdct::MeshSequence waving_grid(uint32_t frames) {
  tdct::MeshSequence s;
  const uint32_t n = 4;
  s.vertex_count = n * n;
  s.frame_count = frames;
  for (uint32_t f = 0; f < frames; ++f)
    for (uint32_t y = 0; y < n; ++y)
      for (uint32_t x = 0; x < n; ++x)
        s.positions.insert(s.positions.end(), {0.3f * float(x), 0.3f * float(y), 0.1f * std::sin(float(f + x))});
  for (uint32_t y = 0; y + 1 < n; ++y)
    for (uint32_t x = 0; x + 1 < n; ++x) {
      const uint32_t a = y * n + x;
      s.triangles.insert(s.triangles.end(), {a, a + 1, a + n + 1, a, a + n + 1, a + n});
    }
  return s;
}

void expect_same_sequence(const tdct::MeshSequence& expected, const tdct::MeshSequence& actual) {
  ASSERT_EQ(expected.vertex_count, actual.vertex_count);
  ASSERT_EQ(expected.frame_count, actual.frame_count);
  EXPECT_EQ(expected.triangles, actual.triangles);
  ASSERT_EQ(expected.positions.size(), actual.positions.size());
  // base + (frame - base) rounds twice in float32.
  for (size_t i = 0; i < expected.positions.size(); ++i)
    ASSERT_NEAR(expected.positions[i], actual.positions[i], 1e-6f) << "float " << i;
}

TEST(MorphSequence, WrittenFileHasTheClassicCorpusForm) {
  const tdct::MeshSequence sequence = waving_grid(5);
  testing::TempDir dir;
  write_morph_sequence(sequence, dir.file("wave.glb"), 24);
  const Document doc = load(dir.file("wave.glb"));
  ASSERT_TRUE(doc.was_glb);
  ASSERT_EQ(1u, doc.json["meshes"].size());
  const json& mesh = doc.json["meshes"][0];
  const json& primitive = mesh["primitives"][0];
  EXPECT_EQ(4u, primitive["targets"].size());
  EXPECT_EQ(std::vector<double>(4, 0.0), mesh["weights"].get<std::vector<double>>());
  EXPECT_EQ("f1", mesh["extras"]["targetNames"][0].get<std::string>());
  for (const json& target : primitive["targets"]) {
    const json& accessor = doc.json["accessors"][target["POSITION"].get<int>()];
    EXPECT_TRUE(accessor.contains("min") && accessor.contains("max"));
  }
  ASSERT_EQ(1u, doc.json["animations"].size());
  const json& animation = doc.json["animations"][0];
  ASSERT_EQ(1u, animation["channels"].size());
  EXPECT_EQ("weights", animation["channels"][0]["target"]["path"].get<std::string>());
  EXPECT_EQ("STEP", animation["samplers"][0]["interpolation"].get<std::string>());
  const std::vector<float> times = read_accessor_floats(doc, animation["samplers"][0]["input"].get<int>());
  const std::vector<float> weights = read_accessor_floats(doc, animation["samplers"][0]["output"].get<int>());
  ASSERT_EQ(5u, times.size());
  ASSERT_EQ(5u * 4u, weights.size());
  for (uint32_t key = 0; key < 5; ++key) {
    EXPECT_EQ(float(key) / 24.0f, times[key]);
    for (uint32_t target = 0; target < 4; ++target)
      EXPECT_EQ(key == target + 1 ? 1.0f : 0.0f, weights[key * 4 + target]) << key << " " << target;
  }
  const std::vector<float> normals = read_accessor_floats(doc, primitive["attributes"]["NORMAL"].get<int>());
  for (size_t v = 0; v < normals.size(); v += 3)
    EXPECT_NEAR(1.0f, std::hypot(normals[v], normals[v + 1], normals[v + 2]), 1e-6f);
  expect_same_sequence(sequence, read_morph_sequence(doc, 0, 0));
}

TEST(MorphSequence, SingleFrameHasNoTargetsOrAnimation) {
  const Document doc = build_morph_sequence_document(waving_grid(1));
  EXPECT_FALSE(doc.json["meshes"][0]["primitives"][0].contains("targets"));
  EXPECT_FALSE(doc.json.contains("animations"));
  expect_same_sequence(waving_grid(1), read_morph_sequence(doc, 0, 0));
}

TEST(MorphSequence, InconsistentSequencesAreRejected) {
  tdct::MeshSequence s = waving_grid(3);
  s.positions.pop_back();
  EXPECT_THROW(build_morph_sequence_document(s), Error);
  s = waving_grid(3);
  s.triangles.back() = 99;
  EXPECT_THROW(build_morph_sequence_document(s), Error);
  EXPECT_THROW(build_morph_sequence_document(waving_grid(3), 0.0f), Error);
  EXPECT_THROW(read_morph_sequence(build_morph_sequence_document(waving_grid(2)), 0, 1), Error);
}

// Our writer reproduces the corpus file's structure, and rewriting the cow read back from it gives
// the same frames.
TEST(MorphSequence, ClassicCowReadsAndRewritesInTheSameForm) {
  const std::string cow_path = (testing::corpus_dir() / "classic" / "cow.glb").string();
  if (!std::filesystem::exists(cow_path)) TDCT_SKIP_WITHOUT_CORPUS("corpus file not found: " << cow_path);
  const Document cow = load(cow_path);
  const tdct::MeshSequence sequence = read_morph_sequence(cow, 0, 0);
  EXPECT_EQ(2904u, sequence.vertex_count);
  EXPECT_EQ(204u, sequence.frame_count);
  EXPECT_EQ(5804u * 3, sequence.triangles.size());

  const Document ours = build_morph_sequence_document(sequence, 24);
  const json& a = cow.json["meshes"][0]["primitives"][0];
  const json& b = ours.json["meshes"][0]["primitives"][0];
  for (const char* key : {"attributes", "mode", "material", "indices", "targets"})
    EXPECT_EQ(a.contains(key), b.contains(key)) << key;
  EXPECT_EQ(a["targets"].size(), b["targets"].size());
  EXPECT_EQ(cow.json["meshes"][0]["weights"], ours.json["meshes"][0]["weights"]);
  EXPECT_EQ(cow.json["meshes"][0]["extras"]["targetNames"], ours.json["meshes"][0]["extras"]["targetNames"]);
  EXPECT_EQ(cow.json["animations"][0]["samplers"][0]["interpolation"],
            ours.json["animations"][0]["samplers"][0]["interpolation"]);
  for (const char* sampler_field : {"input", "output"})
    EXPECT_EQ(read_accessor_floats(cow, cow.json["animations"][0]["samplers"][0][sampler_field].get<int>()),
              read_accessor_floats(ours, ours.json["animations"][0]["samplers"][0][sampler_field].get<int>()))
        << sampler_field;
  expect_same_sequence(sequence, read_morph_sequence(ours, 0, 0));
}

}  // namespace
}  // namespace tdct::gltf
