// Levels of detail (issue 7): compress --lod with and without Draco, the MSFT_lod nodes every loader sees, the
// level vertex order of the stream, and decompress --lod against the full decode.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "../corpus_skip.h"
#include "gltf/accessor.h"
#include "gltf/document.h"
#include "gltf_util.h"
#include "lod.h"
#include "tdct_format.h"
#include "tdct_decoder.h"
#include "tdct_header.h"
#include "tdct_gltf.h"

namespace {

namespace fs = std::filesystem;
using namespace tdct::gltf;
using nlohmann::json;

const std::string kSphere = std::string(TDCT_SAMPLES_DIR) + "/AnimatedMorphSphere/AnimatedMorphSphere.gltf";

fs::path scratch_dir() {
  fs::path d = fs::temp_directory_path() / ("tdct_lod_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// Frame 0 = base POSITION, frame t+1 = base + target t, of one primitive of a plain (decoded) document.
std::vector<std::vector<float>> frames_of(const Document& doc, const json& prim) {
  std::vector<std::vector<float>> frames{read_accessor_floats(doc, prim["attributes"]["POSITION"].get<int>())};
  for (const auto& t : prim["targets"]) {
    std::vector<float> f = frames[0];
    const auto d = read_accessor_floats(doc, t["POSITION"].get<int>());
    for (size_t i = 0; i < f.size(); ++i) f[i] += d[i];
    frames.push_back(f);
  }
  return frames;
}

const json& tdct_ext(const Document& doc) { return doc.json["meshes"][0]["primitives"][0]["extensions"][kExtensionName]; }

// The stream's vertex order as a loader recomputes it (identity unless the header says "level order").
std::vector<uint32_t> stream_order(const Document& compressed, const Document& plain) {
  const json& ext = tdct_ext(compressed);
  const json& view = compressed.json["bufferViews"][ext["bufferView"].get<size_t>()];
  const uint8_t flags = compressed.buffers[0][view.value("byteOffset", size_t(0)) + 7];
  const auto levels = ext["lod"]["indices"].get<std::vector<int>>();
  const uint32_t V = ext["lod"]["vertexCounts"].back().get<uint32_t>();
  if (!(flags & tdct::format::kFlagLevelOrder)) {
    std::vector<uint32_t> identity(V);
    for (uint32_t v = 0; v < V; ++v) identity[v] = v;
    return identity;
  }
  std::vector<std::vector<uint32_t>> coarse;
  for (size_t l = 0; l + 1 < levels.size(); ++l) coarse.push_back(read_indices(plain, levels[l]));
  return level_order(coarse, V).order;
}

class Lod : public ::testing::TestWithParam<bool> {  // parameter: Draco base mesh
 protected:
  void SetUp() override {
    if (!fs::exists(kSphere)) TDCT_SKIP_WITHOUT_CORPUS(kSphere << " not found");
    dir_ = scratch_dir();
    CompressOptions options;
    options.use_draco = GetParam();
    options.lod_levels = 3;
    compress_file(kSphere, (dir_ / "lod.glb").string(), options);
    decompress_file((dir_ / "lod.glb").string(), (dir_ / "full.glb").string(), {});
    compressed_ = load((dir_ / "lod.glb").string());
    full_ = load((dir_ / "full.glb").string());
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  fs::path dir_;
  Document compressed_, full_;
};

TEST_P(Lod, StreamIsInLevelOrderOnlyWithDraco) {
  const json& ext = tdct_ext(compressed_);
  ASSERT_TRUE(ext.contains("lod"));
  const json& view = compressed_.json["bufferViews"][ext["bufferView"].get<size_t>()];
  const uint8_t flags = compressed_.buffers[0][view.value("byteOffset", size_t(0)) + 7];
  EXPECT_EQ(flags, GetParam() ? tdct::format::kFlagLevelOrder : 0);
  EXPECT_EQ(compressed_.json["meshes"][0]["primitives"][0]["extensions"].contains(kDracoExtensionName), GetParam());
}

// Format 2.0: one vertex range per level, so that a level decode reads only its own ranges' substreams.
TEST_P(Lod, StreamHasOneVertexRangePerLevel) {
  const json& ext = tdct_ext(compressed_);
  const json& view = compressed_.json["bufferViews"][ext["bufferView"].get<size_t>()];
  const uint8_t* stream = compressed_.buffers[0].data() + view.value("byteOffset", size_t(0));
  const auto counts = ext["lod"]["vertexCounts"].get<std::vector<uint32_t>>();
  ASSERT_EQ(counts.size(), 3u);
  tdct::format::Header h;
  ASSERT_EQ(tdct::parse_header(stream, view["byteLength"].get<size_t>(), h), TDCT_OK);
  EXPECT_EQ(h.version_major, tdct::format::kVersionMajor);
  ASSERT_EQ(h.range_count, 3u);
  EXPECT_EQ(h.range_first[1], counts[0]);
  EXPECT_EQ(h.range_first[2], counts[1]);
}

// In the compressed file and in the full decode: the node's MSFT_lod ids name nodes whose meshes share every
// accessor of the full mesh and differ only in indices; index counts fall level by level; a level's indices
// reference only the vertices of its prefix of the stream.
TEST_P(Lod, MsftLodLevelsShareTheAccessorsAndUseOnlyTheirPrefix) {
  const std::vector<uint32_t> order = stream_order(compressed_, full_);
  std::vector<uint32_t> stream_index(order.size());
  for (uint32_t s = 0; s < order.size(); ++s) stream_index[order[s]] = s;
  const auto counts = tdct_ext(compressed_)["lod"]["vertexCounts"].get<std::vector<uint32_t>>();
  ASSERT_EQ(counts.size(), 3u);
  for (const Document* doc : {&compressed_, &full_}) {
    SCOPED_TRACE(doc == &full_ ? "full decode" : "compressed");
    const json& root = doc->json;
    EXPECT_NE(std::find(root["extensionsUsed"].begin(), root["extensionsUsed"].end(), "MSFT_lod"), root["extensionsUsed"].end());
    EXPECT_FALSE(root.contains("extensionsRequired") &&
                 std::find(root["extensionsRequired"].begin(), root["extensionsRequired"].end(), "MSFT_lod") !=
                     root["extensionsRequired"].end());
    const json& node = root["nodes"][0];
    ASSERT_TRUE(node["extensions"].contains("MSFT_lod"));
    const auto ids = node["extensions"]["MSFT_lod"]["ids"].get<std::vector<size_t>>();
    ASSERT_EQ(ids.size(), 2u);
    const json& fine = root["meshes"][node["mesh"].get<size_t>()]["primitives"][0];
    size_t previous = read_indices(*doc, fine["indices"].get<int>()).size();
    if (doc == &compressed_ && GetParam()) previous = root["accessors"][fine["indices"].get<size_t>()]["count"];
    for (size_t k = 0; k < ids.size(); ++k) {
      const json& level_node = root["nodes"][ids[k]];
      for (const json& scene : root["scenes"])
        EXPECT_EQ(std::count(scene["nodes"].begin(), scene["nodes"].end(), ids[k]), 0) << "level nodes are not in a scene";
      const json& prim = root["meshes"][level_node["mesh"].get<size_t>()]["primitives"][0];
      EXPECT_EQ(prim["attributes"], fine["attributes"]);
      EXPECT_EQ(prim["targets"], fine["targets"]);
      EXPECT_NE(prim["indices"], fine["indices"]);
      EXPECT_FALSE(prim.contains("extensions"));
      const std::vector<uint32_t> indices = read_indices(*doc, prim["indices"].get<int>());
      EXPECT_LT(indices.size(), previous);
      previous = indices.size();
      const uint32_t n = counts[counts.size() - 2 - k];
      for (uint32_t i : indices) ASSERT_LT(stream_index.at(i), n) << "level " << k + 1;
      // The level node plays the same morph weights animation.
      size_t channels = 0;
      for (const json& a : root["animations"])
        for (const json& c : a["channels"]) channels += c["target"].value("node", -1) == int(ids[k]);
      EXPECT_GT(channels, 0u);
    }
  }
}

TEST_P(Lod, LevelDecodeIsThePrefixOfTheFullDecode) {
  const std::vector<uint32_t> order = stream_order(compressed_, full_);
  const auto counts = tdct_ext(compressed_)["lod"]["vertexCounts"].get<std::vector<uint32_t>>();
  const auto full_frames = frames_of(full_, full_.json["meshes"][0]["primitives"][0]);
  for (uint32_t level = 1; level <= 3; ++level) {  // 3: clamped to the coarsest
    SCOPED_TRACE(level);
    DecompressOptions d;
    d.coarser_levels = level;
    decompress_file((dir_ / "lod.glb").string(), (dir_ / "level.glb").string(), d);
    Document coarse = load((dir_ / "level.glb").string());
    EXPECT_EQ(coarse.json["nodes"].size(), 1u);
    EXPECT_EQ(coarse.json["meshes"].size(), 1u);
    EXPECT_FALSE(coarse.json.contains("extensionsUsed") &&
                 std::find(coarse.json["extensionsUsed"].begin(), coarse.json["extensionsUsed"].end(), "MSFT_lod") !=
                     coarse.json["extensionsUsed"].end());
    const json& prim = coarse.json["meshes"][0]["primitives"][0];
    const auto frames = frames_of(coarse, prim);
    const uint32_t n = counts[counts.size() - 1 - std::min<size_t>(level, counts.size() - 1)];
    ASSERT_EQ(frames[0].size(), size_t(n) * 3);
    for (size_t f = 0; f < frames.size(); ++f)
      for (uint32_t s = 0; s < n; ++s)
        for (int a = 0; a < 3; ++a)
          ASSERT_EQ(frames[f][s * 3 + a], full_frames[f][size_t(order[s]) * 3 + a]) << "frame " << f << " vertex " << s;
    const auto indices = read_indices(coarse, prim["indices"].get<int>());
    EXPECT_FALSE(indices.empty());
    for (uint32_t i : indices) ASSERT_LT(i, n);
  }
}

// The full decode is the animation: with Draco the base keeps the Draco order, so the same file compressed without
// levels has the same vertex order and differs only by the two encodings' errors.
TEST_P(Lod, FullDecodeMatchesTheSameCompressionWithoutLevels) {
  if (!GetParam()) GTEST_SKIP() << "without Draco the levels reorder the base accessors";
  CompressOptions options;
  compress_file(kSphere, (dir_ / "plain.glb").string(), options);
  decompress_file((dir_ / "plain.glb").string(), (dir_ / "plain_full.glb").string(), {});
  const Document plain_compressed = load((dir_ / "plain.glb").string()), plain = load((dir_ / "plain_full.glb").string());
  const double bound = tdct_ext(compressed_)["quality"]["maxError"].get<double>() +
                       tdct_ext(plain_compressed)["quality"]["maxError"].get<double>() + 1e-6;
  const auto a = frames_of(full_, full_.json["meshes"][0]["primitives"][0]);
  const auto b = frames_of(plain, plain.json["meshes"][0]["primitives"][0]);
  ASSERT_EQ(a.size(), b.size());
  for (size_t f = 0; f < a.size(); ++f) {
    ASSERT_EQ(a[f].size(), b[f].size());
    for (size_t v = 0; v < a[f].size() / 3; ++v) {
      double e2 = 0;
      for (int k = 0; k < 3; ++k) e2 += (double(a[f][v * 3 + k]) - b[f][v * 3 + k]) * (double(a[f][v * 3 + k]) - b[f][v * 3 + k]);
      ASSERT_LE(std::sqrt(e2), bound) << "frame " << f << " vertex " << v;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(DracoAndPlain, Lod, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& p) { return p.param ? "Draco" : "NoDraco"; });

TEST(LevelOrder, CoarseVerticesComeFirstInIncreasingOrder) {
  const LevelOrder o = level_order({{4, 1, 4}, {4, 2, 1, 0, 1, 4}}, 6);
  EXPECT_EQ(o.order, (std::vector<uint32_t>{1, 4, 0, 2, 3, 5}));
  EXPECT_EQ(o.vertex_counts, (std::vector<uint32_t>{2, 4, 6}));
  EXPECT_TRUE(level_order({{7}}, 6).order.empty());
}

// A level must follow the animation: its surface stays close to every full-resolution vertex in every frame.
TEST(LevelOrder, SurfaceErrorOfTheFullMeshIsZero) {
  MeshFrames frames;
  frames.vertex_count = 4;
  frames.frame_count = 2;
  frames.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 0, 0, 1, 1, 0, 1, 0, 1, 1, 1, 1, 1};
  EXPECT_EQ(animation_surface_error(frames, {0, 1, 2, 1, 3, 2}).max, 0.0);
  // One triangle of the square: vertex 3 is sqrt(2)/2 from the diagonal edge in both frames.
  EXPECT_NEAR(animation_surface_error(frames, {0, 1, 2}).max, std::sqrt(0.5), 1e-9);
}

}  // namespace
