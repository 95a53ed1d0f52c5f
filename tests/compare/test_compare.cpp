#include <gtest/gtest.h>
#include <meshoptimizer.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "../corpus_skip.h"
#include "testgen/animation_generator.h"
#include "compare.h"
#include "gltf/document.h"
#include "gltf/morph_sequence_writer.h"
#include "tdct_gltf.h"

namespace tdct::compare {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "tdct_compare_test.XXXXXX").string();
    if (!::mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

MeshSequence small_animation(uint32_t frames = 12) {
  testgen::GeneratorOptions options;
  options.target_vertices = 600;
  options.frames = frames;
  options.seed = 7;
  return testgen::generate(options);
}

void expect_exact(const FormComparison& form, const std::string& label) {
  ASSERT_FALSE(form.primitives.empty()) << label;
  for (const PrimitiveComparison& p : form.primitives) {
    ASSERT_TRUE(p.compared) << label << " mesh " << p.mesh << " primitive " << p.primitive << ": " << p.note;
    EXPECT_EQ(0.0, p.stats.rmse) << label;
    EXPECT_EQ(0.0, p.stats.max_error) << label;
    EXPECT_EQ(0.0, p.stats.kg) << label;
  }
}

TEST(Compare, EveryCorpusFileAgainstItselfHasExactlyZeroError) {
  const fs::path corpus = TDCT_CORPUS_DIR;
  if (!fs::is_directory(corpus)) TDCT_SKIP_WITHOUT_CORPUS("corpus absent: " << corpus);
  const char* files[] = {"AnimatedMorphCube/glTF/AnimatedMorphCube.gltf", "AnimatedMorphSphere/glTF/AnimatedMorphSphere.gltf",
                         "MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf", "MorphStressTest/glTF/MorphStressTest.gltf",
                         "SimpleMorph/glTF/SimpleMorph.gltf", "SimpleSkin/SimpleSkin.gltf", "CesiumMan/CesiumMan.glb",
                         "RobotExpressive/RobotExpressive.glb", "classic/cow.glb"};
  for (const char* name : files) {
    const std::string path = (corpus / name).string();
    const CompareReport r = compare_files(path, path);
    expect_exact(r.animated, std::string(name) + " animated");
    expect_exact(r.keyframes, std::string(name) + " key-frame form");
    EXPECT_TRUE(r.matched_by_primitive) << name;
    EXPECT_EQ(0u, r.targets_dropped) << name;
    EXPECT_EQ(0u, r.channels_dropped) << name;
    EXPECT_FALSE(r.keyframes_resampled) << name;
    EXPECT_EQ(r.bytes_a, r.bytes_b) << name;
  }
  // AnimatedMorphCube: one weights channel with 127 keys; 24 vertices, 2 targets.
  const CompareReport cube = compare_files((corpus / files[0]).string(), (corpus / files[0]).string());
  EXPECT_EQ(127u, cube.animated.primitives.at(0).stats.frames);
  EXPECT_EQ(3u, cube.keyframes.primitives.at(0).stats.frames);
  EXPECT_EQ(24u, cube.keyframes.primitives.at(0).stats.vertices);
}

TEST(Compare, DracoReorderedCopyShowsOnlyTheValueError) {
  TempDir dir;
  const MeshSequence sequence = small_animation();
  gltf::write_morph_sequence(sequence, dir.file("in.glb"));
  gltf::CompressOptions options;
  options.tracks.enabled = false;  // the animation stays exact: only the vertex values and order change
  options.codec.step_mode = StepMode::Fixed;
  options.codec.step_relative = 1e-6;  // a tiny motion step: what remains is mostly Draco's 12-bit base
  const gltf::CompressReport compressed = gltf::compress_file(dir.file("in.glb"), dir.file("out.glb"), options);
  ASSERT_EQ(1u, compressed.primitives.size());
  const gltf::PrimitiveReport& truth = compressed.primitives[0];  // measured with Draco's exact vertex map
  ASSERT_TRUE(truth.compressed);
  ASSERT_EQ(sequence.vertex_count, truth.vertices) << "the test needs a mesh Draco does not split";

  const CompareReport r = compare_files(dir.file("in.glb"), dir.file("out.glb"));
  const ErrorStats& keyframes = r.keyframes.primitives.at(0).stats;
  EXPECT_EQ(sequence.frame_count, keyframes.frames);
  EXPECT_GT(keyframes.rmse, 0.0);
  // Within float32 rounding: the file's targets are deltas from the base, which compare adds back.
  EXPECT_NEAR(truth.rmse, keyframes.rmse, 1e-5 * truth.rmse);
  EXPECT_NEAR(truth.max_error, keyframes.max_error, 1e-5 * truth.max_error);
  EXPECT_NEAR(truth.diagonal, keyframes.diagonal, 1e-6 * truth.diagonal);
  // The file's animation shows the frames one by one (STEP, one-hot weights): the same numbers.
  const ErrorStats& animated = r.animated.primitives.at(0).stats;
  EXPECT_EQ(sequence.frame_count, animated.frames);
  EXPECT_NEAR(keyframes.rmse, animated.rmse, 1e-9 * keyframes.rmse);
  EXPECT_EQ(0u, r.targets_dropped);
  EXPECT_FALSE(r.keyframes_resampled);
  EXPECT_GT(r.animated.bpfv_file, 0.0);
}

// Two vertices share a frame-0 position but move apart; B stores them swapped. Matching on frame 0 alone
// would pair one of them with the wrong one; trajectory matching finds each one's own.
TEST(Compare, CoincidentVerticesWithDifferentMotionMatchTheirOwnTrajectory) {
  TempDir dir;
  MeshSequence a;
  a.vertex_count = 4;
  a.frame_count = 3;
  a.triangles = {0, 1, 2, 0, 2, 3};
  for (uint32_t f = 0; f < a.frame_count; ++f) {
    const float t = float(f);
    const float frame[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0};  // vertex 3 starts on vertex 0
    a.positions.insert(a.positions.end(), frame, frame + 12);
    a.frame(f)[2] = t;        // vertex 0 rises
    a.frame(f)[3 * 3 + 2] = -t;  // vertex 3 sinks
  }
  MeshSequence b = a;
  for (uint32_t f = 0; f < b.frame_count; ++f)
    for (int c = 0; c < 3; ++c) std::swap(b.frame(f)[c], b.frame(f)[9 + c]);
  b.triangles = {3, 1, 2, 3, 2, 0};
  gltf::write_morph_sequence(a, dir.file("a.glb"));
  gltf::write_morph_sequence(b, dir.file("b.glb"));
  const CompareReport r = compare_files(dir.file("a.glb"), dir.file("b.glb"));
  expect_exact(r.keyframes, "key-frame form");
  expect_exact(r.animated, "animated");
}

// gltfpack may merge or renumber meshes; then every A primitive is matched against all of B's vertices.
TEST(Compare, RestructuredMeshesAreMatchedAgainstAllOfBsVertices) {
  TempDir dir;
  const gltf::Document a = gltf::build_morph_sequence_document(small_animation());
  gltf::Document b = a;
  json& root = b.json;
  root["meshes"].push_back(root["meshes"][0]);  // the geometry moves to mesh 1 on a new node 1
  root["nodes"].push_back({{"mesh", 1}});
  root["nodes"][0].erase("mesh");
  root["scenes"][0]["nodes"] = json::array({0, 1});
  for (json& channel : root["animations"][0]["channels"]) channel["target"]["node"] = 1;
  gltf::save(a, dir.file("a.glb"));
  gltf::save(b, dir.file("b.glb"));
  const CompareReport r = compare_files(dir.file("a.glb"), dir.file("b.glb"));
  EXPECT_FALSE(r.matched_by_primitive);
  expect_exact(r.animated, "animated");
  expect_exact(r.keyframes, "key-frame form");
}

// Re-packs every bufferView whose length is a multiple of 4 as an EXT_meshopt_compression ATTRIBUTES
// stream of 4-byte elements appended to buffer 0; the view itself moves to a URI-less fallback buffer
// (zeros, same offsets), as gltfpack lays it out. Returns the GLB bytes (buffer 0 = BIN chunk).
std::vector<uint8_t> meshopt_glb(const gltf::Document& source, size_t truncate_streams_to = 0) {
  json root = source.json;
  std::vector<uint8_t> bin = source.buffers.at(0);
  const size_t fallback_length = bin.size();
  for (json& view : root["bufferViews"]) {
    const size_t length = view["byteLength"].get<size_t>();
    if (length % 4 != 0) continue;
    const uint8_t* data = source.buffers[0].data() + view.value("byteOffset", size_t(0));
    std::vector<uint8_t> encoded(meshopt_encodeVertexBufferBound(length / 4, 4));
    encoded.resize(meshopt_encodeVertexBuffer(encoded.data(), encoded.size(), data, length / 4, 4));
    while (bin.size() % 4) bin.push_back(0);
    const size_t stream_length = truncate_streams_to ? truncate_streams_to : encoded.size();
    view["extensions"]["EXT_meshopt_compression"] = {{"buffer", 0}, {"byteOffset", bin.size()},
                                                     {"byteLength", stream_length}, {"byteStride", 4},
                                                     {"count", length / 4}, {"mode", "ATTRIBUTES"}};
    bin.insert(bin.end(), encoded.begin(), encoded.end());
    view["buffer"] = 1;
  }
  while (bin.size() % 4) bin.push_back(0);
  root["buffers"] = json::array({{{"byteLength", bin.size()}},
                                 {{"byteLength", fallback_length},
                                  {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}}});
  root["extensionsUsed"] = json::array({"EXT_meshopt_compression"});
  root["extensionsRequired"] = json::array({"EXT_meshopt_compression"});
  std::string text = root.dump();
  while (text.size() % 4) text += ' ';
  std::vector<uint8_t> glb;
  auto u32 = [&](uint32_t v) {
    for (int i = 0; i < 4; ++i) glb.push_back(uint8_t(v >> (8 * i)));
  };
  u32(0x46546C67);  // "glTF", version 2, total length
  u32(2);
  u32(uint32_t(12 + 8 + text.size() + 8 + bin.size()));
  u32(uint32_t(text.size()));
  u32(0x4E4F534A);  // JSON
  glb.insert(glb.end(), text.begin(), text.end());
  u32(uint32_t(bin.size()));
  u32(0x004E4942);  // BIN
  glb.insert(glb.end(), bin.begin(), bin.end());
  return glb;
}

void write_file(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::FILE* out = std::fopen(path.c_str(), "wb");
  ASSERT_NE(nullptr, out);
  ASSERT_EQ(bytes.size(), std::fwrite(bytes.data(), 1, bytes.size(), out));
  ASSERT_EQ(0, std::fclose(out));
}

TEST(Compare, MeshoptCompressedCopyDecodesToExactlyTheOriginal) {
  TempDir dir;
  const gltf::Document original = gltf::build_morph_sequence_document(small_animation());
  gltf::save(original, dir.file("a.glb"));
  write_file(dir.file("b.glb"), meshopt_glb(original));
  const CompareReport r = compare_files(dir.file("a.glb"), dir.file("b.glb"));
  expect_exact(r.keyframes, "key-frame form");
  expect_exact(r.animated, "animated");
  EXPECT_EQ(0u, r.targets_dropped);

  // A truncated stream is an error, not silently zero geometry.
  write_file(dir.file("truncated.glb"), meshopt_glb(original, 8));
  EXPECT_THROW(compare_files(dir.file("a.glb"), dir.file("truncated.glb")), gltf::Error);
}

}  // namespace
}  // namespace tdct::compare
