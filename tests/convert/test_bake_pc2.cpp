// compress --bake-skin (skinned meshes become morph-target key frames) and import-pc2 (point caches): the baked
// shapes equal an independent skinning evaluation, corpus assets compress within bounds, PC2 round trips exactly,
// and every malformed point cache is rejected with its exit code and no output.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "../corpus_skip.h"
#include "bake_skin.h"
#include "compare.h"
#include "gltf/accessor.h"
#include "gltf/document.h"
#include "gltf/morph_sequence_writer.h"
#include "gltf_util.h"
#include "import_pc2.h"
#include "scene_evaluator.h"
#include "tdct_gltf.h"

namespace {

namespace fs = std::filesystem;
using namespace tdct::gltf;
using nlohmann::json;
using Mat = std::array<double, 16>;  // column-major

fs::path scratch_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("tdct_bake_pc2_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string corpus_file(const std::string& relative) {
  const fs::path p = fs::path(TDCT_CORPUS_DIR) / relative;
  return fs::exists(p) ? p.string() : std::string();
}

// ---- an independent skinning evaluation at key times (no interpolation needed: every channel is read at one
// of its own keys), used to check the baker against something other than the SceneEvaluator it is built on.
Mat mul(const Mat& a, const Mat& b) {
  Mat r{};
  for (int c = 0; c < 4; ++c)
    for (int r0 = 0; r0 < 4; ++r0)
      for (int k = 0; k < 4; ++k) r[size_t(c * 4 + r0)] += a[size_t(k * 4 + r0)] * b[size_t(c * 4 + k)];
  return r;
}

// SimpleSkin's keys are unit quaternions to 3 decimals only (norm 1 +- 2.3e-4): normalised, as loaders do.
Mat trs(const std::array<double, 3>& t, const std::array<double, 4>& q, const std::array<double, 3>& s) {
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const double x = q[0] / norm, y = q[1] / norm, z = q[2] / norm, w = q[3] / norm;
  const double m[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)},
                          {2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)},
                          {2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)}};  // [row][col]
  Mat r{};
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) r[size_t(col * 4 + row)] = m[row][col] * s[size_t(col)];
  for (int row = 0; row < 3; ++row) r[size_t(12 + row)] = t[size_t(row)];
  r[15] = 1;
  return r;
}

// World positions of the skinned primitive of `skinned_node` with every channel of `animation` at key `key`.
std::vector<double> skin_at_key(const Document& doc, int skinned_node, int animation, size_t key) {
  const json& root = doc.json;
  const size_t n_nodes = root["nodes"].size();
  std::vector<std::array<double, 3>> t(n_nodes, {0, 0, 0}), s(n_nodes, {1, 1, 1});
  std::vector<std::array<double, 4>> r(n_nodes, {0, 0, 0, 1});
  std::vector<int> parent(n_nodes, -1);
  for (size_t n = 0; n < n_nodes; ++n) {
    const json& node = root["nodes"][n];
    for (size_t k = 0; k < 3 && node.contains("translation"); ++k) t[n][k] = node["translation"][k].get<double>();
    for (size_t k = 0; k < 4 && node.contains("rotation"); ++k) r[n][k] = node["rotation"][k].get<double>();
    for (size_t k = 0; k < 3 && node.contains("scale"); ++k) s[n][k] = node["scale"][k].get<double>();
    for (const json& c : array_member(node, "children")) parent[c.get<size_t>()] = int(n);
  }
  const json& anim = root["animations"][size_t(animation)];
  for (const json& c : anim["channels"]) {
    const json& sampler = anim["samplers"][c["sampler"].get<size_t>()];
    const std::vector<float> out = read_accessor_floats(doc, sampler["output"].get<int>());
    const size_t node = c["target"]["node"].get<size_t>();
    const std::string path = c["target"]["path"];
    const size_t k = path == "rotation" ? 4 : 3;
    for (size_t i = 0; i < k; ++i) {
      const double v = out[key * k + i];
      if (path == "translation") t[node][i] = v;
      else if (path == "rotation") r[node][i] = v;
      else if (path == "scale") s[node][i] = v;
    }
  }
  std::vector<Mat> world(n_nodes);
  for (size_t n = 0; n < n_nodes; ++n) {
    std::vector<size_t> chain;
    for (int p = int(n); p >= 0; p = parent[size_t(p)]) chain.push_back(size_t(p));
    Mat m = trs({0, 0, 0}, {0, 0, 0, 1}, {1, 1, 1});
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) m = mul(m, trs(t[*it], r[*it], s[*it]));
    world[n] = m;
  }
  const json& node = root["nodes"][size_t(skinned_node)];
  const json& skin = root["skins"][node["skin"].get<size_t>()];
  const std::vector<float> ibm = read_accessor_floats(doc, skin["inverseBindMatrices"].get<int>());
  const json& prim = root["meshes"][node["mesh"].get<size_t>()]["primitives"][0];
  const std::vector<float> p = read_accessor_floats(doc, prim["attributes"]["POSITION"].get<int>());
  const std::vector<float> joints = read_accessor_floats(doc, prim["attributes"]["JOINTS_0"].get<int>());
  const std::vector<float> weights = read_accessor_floats(doc, prim["attributes"]["WEIGHTS_0"].get<int>());
  std::vector<double> result(p.size(), 0.0);
  for (size_t v = 0; v < p.size() / 3; ++v)
    for (size_t k = 0; k < 4; ++k) {
      const size_t j = size_t(joints[v * 4 + k]);
      Mat inverse_bind{};
      for (size_t i = 0; i < 16; ++i) inverse_bind[i] = ibm[j * 16 + i];
      const Mat m = mul(world[skin["joints"][j].get<size_t>()], inverse_bind);
      for (int row = 0; row < 3; ++row)
        result[v * 3 + size_t(row)] += weights[v * 4 + k] * (m[size_t(row)] * p[v * 3] + m[size_t(4 + row)] * p[v * 3 + 1] +
                                                             m[size_t(8 + row)] * p[v * 3 + 2] + m[size_t(12 + row)]);
    }
  return result;
}

TEST(BakeSkin, SimpleSkinEqualsAnIndependentSkinningAtEveryKey) {
  const std::string file = corpus_file("SimpleSkin/SimpleSkin.gltf");
  if (file.empty()) TDCT_SKIP_WITHOUT_CORPUS("SimpleSkin.gltf not found under " << TDCT_CORPUS_DIR);
  const Document original = load(file);
  Document baked = original;
  const BakeSkinResult result = bake_skins(baked);
  EXPECT_EQ(result.nodes_baked, 1);
  // The written file reads back the same (sparse weights included).
  const fs::path dir = scratch_dir("simple");
  save(baked, (dir / "baked.glb").string());
  baked = load((dir / "baked.glb").string());

  const json& node = baked.json["nodes"][0];
  EXPECT_FALSE(node.contains("skin"));
  EXPECT_FALSE(baked.json.contains("skins"));
  const json& prim = baked.json["meshes"][0]["primitives"][0];
  EXPECT_FALSE(prim["attributes"].contains("JOINTS_0"));
  EXPECT_FALSE(prim["attributes"].contains("WEIGHTS_0"));
  const tdct::MeshSequence frames = read_morph_sequence(baked, 0, 0);

  const json& anim = original.json["animations"][0];
  const std::vector<float> times = read_accessor_floats(original, anim["samplers"][0]["input"].get<int>());
  ASSERT_EQ(frames.frame_count, times.size());  // one frame per key; the first is the base
  for (size_t key = 0; key < times.size(); ++key) {
    SCOPED_TRACE("key " + std::to_string(key));
    const std::vector<double> expected = skin_at_key(original, 0, 0, key);
    double scale = 0;
    for (double x : expected) scale = std::max(scale, std::abs(x));
    for (size_t i = 0; i < expected.size(); ++i)
      EXPECT_NEAR(frames.frame(uint32_t(key))[i], expected[i], 1e-5 * scale) << "coordinate " << i;
  }

  // The new weights channel: STEP, the original key times, one-hot on target key - 1 (key 0 = the base).
  const json& baked_anim = baked.json["animations"][0];
  const json* channel = nullptr;
  for (const json& c : baked_anim["channels"])
    if (c["target"]["path"] == "weights") channel = &c;
  ASSERT_NE(channel, nullptr);
  EXPECT_EQ(baked_anim.at("channels").size(), 2u);  // the joint's rotation channel is kept
  const json& sampler = baked_anim["samplers"][(*channel)["sampler"].get<size_t>()];
  EXPECT_EQ(sampler["interpolation"], "STEP");
  EXPECT_EQ(read_accessor_floats(baked, sampler["input"].get<int>()), times);
  const std::vector<float> w = read_accessor_floats(baked, sampler["output"].get<int>());
  const size_t T = times.size() - 1;
  ASSERT_EQ(w.size(), times.size() * T);
  for (size_t k = 0; k < times.size(); ++k)
    for (size_t t = 0; t < T; ++t) EXPECT_EQ(w[k * T + t], k > 0 && t == k - 1 ? 1.0f : 0.0f);

  // A loader-style evaluation of the baked file at the original key times shows the original positions.
  const tdct::scene::SceneEvaluator a(original), b(baked);
  const auto& instance = a.instances()[0];
  std::vector<tdct::scene::Pose> poses;
  for (float t : times) poses.push_back({0, t, -1});
  const std::vector<double> pa = a.trajectories(instance, poses), pb = b.trajectories(b.instances()[0], poses);
  ASSERT_EQ(pa.size(), pb.size());
  for (size_t i = 0; i < pa.size(); ++i) EXPECT_NEAR(pa[i], pb[i], 1e-5);
  fs::remove_all(dir);
}

// The skinned node's own transform is ignored by loaders while skinned and applies once baked: a node that is
// also the skeleton's parent, translated, rotated and scaled, still shows the original world positions.
TEST(BakeSkin, BakedVerticesLiveInTheSpaceOfTheMeshNode) {
  const std::string file = corpus_file("SimpleSkin/SimpleSkin.gltf");
  if (file.empty()) TDCT_SKIP_WITHOUT_CORPUS("SimpleSkin.gltf not found under " << TDCT_CORPUS_DIR);
  Document original = load(file);
  original.json["nodes"][0]["translation"] = {1.5, -2, 3};
  original.json["nodes"][0]["rotation"] = {0.2, 0.3, 0.1, std::sqrt(1 - 0.04 - 0.09 - 0.01)};
  original.json["nodes"][0]["scale"] = {2, 0.5, 1.25};
  Document baked = original;
  bake_skins(baked);
  const tdct::scene::SceneEvaluator a(original), b(baked);
  std::vector<tdct::scene::Pose> poses;
  for (double t : a.driving_times(0, a.instances()[0])) poses.push_back({0, t, -1});
  ASSERT_FALSE(poses.empty());
  const std::vector<double> pa = a.trajectories(a.instances()[0], poses), pb = b.trajectories(b.instances()[0], poses);
  ASSERT_EQ(pa.size(), pb.size());
  for (size_t i = 0; i < pa.size(); ++i) EXPECT_NEAR(pa[i], pb[i], 1e-5 * 4);
}

TEST(BakeSkin, WithoutTheOptionSkinsAreKept) {
  const std::string file = corpus_file("SimpleSkin/SimpleSkin.gltf");
  if (file.empty()) TDCT_SKIP_WITHOUT_CORPUS("SimpleSkin.gltf not found under " << TDCT_CORPUS_DIR);
  const fs::path dir = scratch_dir("keep");
  CompressOptions options;
  compress_file(file, (dir / "out.glb").string(), options);
  const Document out = load((dir / "out.glb").string());
  EXPECT_TRUE(out.json["nodes"][0].contains("skin"));
  EXPECT_TRUE(out.json["meshes"][0]["primitives"][0]["attributes"].contains("JOINTS_0"));
  fs::remove_all(dir);
}

TEST(BakeSkin, IsANoOpWithoutSkinsAndRefusesASharedSkinnedMesh) {
  const std::string morph = corpus_file("AnimatedMorphCube/glTF/AnimatedMorphCube.gltf");
  const std::string skin = corpus_file("SimpleSkin/SimpleSkin.gltf");
  if (morph.empty() || skin.empty())
    TDCT_SKIP_WITHOUT_CORPUS("AnimatedMorphCube or SimpleSkin not found under " << TDCT_CORPUS_DIR);
  const fs::path dir = scratch_dir("noop");
  CompressOptions options;
  compress_file(morph, (dir / "plain.glb").string(), options);
  options.bake_skin = true;
  const CompressReport report = compress_file(morph, (dir / "baked.glb").string(), options);
  EXPECT_FALSE(report.warnings.empty());  // "no skinned mesh in the scene"
  std::ifstream a(dir / "plain.glb", std::ios::binary), b(dir / "baked.glb", std::ios::binary);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(a), {}), std::string(std::istreambuf_iterator<char>(b), {}));

  Document doc = load(skin);
  doc.json["nodes"].push_back({{"mesh", 0}});  // a second node drawing the skinned mesh
  doc.json["scenes"][0]["nodes"].push_back(doc.json["nodes"].size() - 1);
  try {
    bake_skins(doc);
    ADD_FAILURE() << "accepted";
  } catch (const ConvertError& e) {
    EXPECT_EQ(e.code, kExitUnsupported) << e.what();
  }
  fs::remove_all(dir);
}

// Bakes and compresses a corpus asset; the compressed file, evaluated as a loader shows it at the original key
// times, stays close to the skinned original; the uncompressed bake is exact to float precision.
void check_corpus_bake(const std::string& relative, double max_rmse_percent, double max_error_percent) {
  const std::string file = corpus_file(relative);
  if (file.empty()) TDCT_SKIP_WITHOUT_CORPUS(relative << " not found under " << TDCT_CORPUS_DIR);
  const fs::path dir = scratch_dir(fs::path(relative).stem().string());
  Document baked = load(file);
  bake_skins(baked);
  save(baked, (dir / "baked.glb").string());
  const tdct::compare::CompareReport exact = tdct::compare::compare_files(file, (dir / "baked.glb").string());
  EXPECT_TRUE(exact.matched_by_primitive);
  EXPECT_LT(exact.animated.overall.max_percent, 1e-3) << "uncompressed bake";  // float32 rounding only
  EXPECT_EQ(exact.channels_dropped, 0u);
  {  // Normals too: the skinned originals' (joint inverse transposes) against the baked ones (node inverse transpose).
    const Document original = load(file);
    const tdct::scene::SceneEvaluator a(original), b(baked);
    for (size_t i = 0; i < a.instances().size(); ++i) {
      const auto& instance = a.instances()[i];
      if (!a.has_normals(instance)) continue;
      std::vector<tdct::scene::Pose> poses;
      for (size_t anim = 0; anim < a.animation_count(); ++anim)
        for (double t : a.driving_times(int(anim), instance)) poses.push_back({int(anim), t, -1});
      const std::vector<double> na = a.normal_trajectories(instance, poses), nb = b.normal_trajectories(b.instances()[i], poses);
      ASSERT_EQ(na.size(), nb.size());
      double worst = 0;
      for (size_t k = 0; k < na.size(); ++k) worst = std::max(worst, std::abs(na[k] - nb[k]));
      EXPECT_LT(worst, 1e-4) << "normals of instance " << i;
    }
  }

  CompressOptions options;
  options.bake_skin = true;
  const CompressReport report = compress_file(file, (dir / "out.glb").string(), options);
  bool any = false;
  for (const PrimitiveReport& p : report.primitives) any |= p.compressed;
  EXPECT_TRUE(any);
  const Document out = load((dir / "out.glb").string());
  for (const json& n : out.json["nodes"])
    if (n.contains("mesh")) EXPECT_FALSE(n.contains("skin"));
  const tdct::compare::CompareReport cmp = tdct::compare::compare_files(file, (dir / "out.glb").string());
  EXPECT_LT(cmp.animated.overall.rmse_percent, max_rmse_percent);
  EXPECT_LT(cmp.animated.overall.max_percent, max_error_percent);
  std::printf("%s: %llu -> %llu B, rmse %.4f %%, max %.4f %% of the bbox diagonal (uncompressed bake: max %.2g %%)\n",
              relative.c_str(), (unsigned long long)cmp.bytes_a, (unsigned long long)cmp.bytes_b,
              cmp.animated.overall.rmse_percent, cmp.animated.overall.max_percent, exact.animated.overall.max_percent);
  EXPECT_FALSE(cmp.keyframes_resampled);
  for (const auto& a : cmp.animations) EXPECT_GE(a.index_b, 0) << a.name;
  fs::remove_all(dir);
}

TEST(BakeSkin, FoxCompressesWithinBounds) { check_corpus_bake("Fox/Fox.glb", 0.1, 1.0); }
TEST(BakeSkin, CesiumManCompressesWithinBounds) { check_corpus_bake("CesiumMan/CesiumMan.glb", 0.1, 1.0); }
// Four skinned meshes, 14 animations (482 frames) and rigid morph-target meshes that stay as they are.
TEST(BakeSkin, RobotExpressiveCompressesWithinBounds) {
  check_corpus_bake("RobotExpressive/RobotExpressive.glb", 0.1, 3.0);
}

// ---- PC2

void put_i32(std::string& s, int32_t v) { s.append(reinterpret_cast<const char*>(&v), 4); }
void put_f32(std::string& s, float v) { s.append(reinterpret_cast<const char*>(&v), 4); }

constexpr int kGrid = 5;                 // kGrid x kGrid vertices
constexpr int kSamples = 7;
constexpr float kStartFrame = 10, kSampleRate = 0.5f;

// A deterministic analytic motion whose values are multiples of 1/256 below 8, so that base + (frame - base) is
// exact in float32 and the round trip can be checked for equality.
float position(int sample, int vertex, int axis) {
  const int i = vertex % kGrid, j = vertex / kGrid;
  const double base[3] = {i * 0.25, j * 0.25, 0};
  const double wave = std::sin(0.9 * sample + 0.7 * i) * std::cos(0.4 * j + 0.3 * sample);
  const double offset = axis == 2 ? 0.5 * wave : axis == 0 ? 0.0625 * sample : 0;
  return float(std::round((base[axis] + offset) * 256) / 256);
}

std::string pc2_bytes(int points = kGrid * kGrid, int samples = kSamples, float rate = kSampleRate) {
  std::string s("POINTCACHE2", 11);
  s.push_back('\0');
  put_i32(s, 1);
  put_i32(s, points);
  put_f32(s, kStartFrame);
  put_f32(s, rate);
  put_i32(s, samples);
  for (int f = 0; f < kSamples; ++f)
    for (int v = 0; v < kGrid * kGrid; ++v)
      for (int a = 0; a < 3; ++a) put_f32(s, position(f, v, a));
  return s;
}

std::string obj_text(int extra_vertices = 0) {
  std::string s = "# grid\n";
  for (int v = 0; v < kGrid * kGrid + extra_vertices; ++v)
    s += "v " + std::to_string(position(0, v % (kGrid * kGrid), 0) + 1) + " 0 0\n";  // positions are not used
  for (int j = 0; j + 1 < kGrid; ++j)
    for (int i = 0; i + 1 < kGrid; ++i) {
      const int a = j * kGrid + i + 1;
      s += "f " + std::to_string(a) + "/1 " + std::to_string(a + 1) + "/2 " + std::to_string(a + kGrid + 1) + " " +
           std::to_string(a + kGrid) + "\n";
    }
  return s;
}

void write_file(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

TEST(ImportPc2, RoundTripsPositionsExactlyWithFrameTimes) {
  const fs::path dir = scratch_dir("pc2");
  write_file(dir / "anim.pc2", pc2_bytes());
  write_file(dir / "base.obj", obj_text());
  ImportPc2Options options;
  options.compress = false;
  options.fps = 30;
  const ImportPc2Report report =
      import_pc2_file((dir / "anim.pc2").string(), (dir / "base.obj").string(), (dir / "out.glb").string(), options);
  EXPECT_EQ(report.frames, uint32_t(kSamples));
  EXPECT_EQ(report.vertices, uint32_t(kGrid * kGrid));
  const Document doc = load((dir / "out.glb").string());
  const tdct::MeshSequence seq = read_morph_sequence(doc, 0, 0);
  ASSERT_EQ(seq.frame_count, uint32_t(kSamples));
  ASSERT_EQ(seq.vertex_count, uint32_t(kGrid * kGrid));
  EXPECT_EQ(seq.triangles.size(), size_t((kGrid - 1) * (kGrid - 1) * 2 * 3));
  for (int f = 0; f < kSamples; ++f)
    for (int v = 0; v < kGrid * kGrid; ++v)
      for (int a = 0; a < 3; ++a)
        ASSERT_EQ(seq.frame(uint32_t(f))[v * 3 + a], position(f, v, a)) << "sample " << f << " vertex " << v;
  const json& sampler = doc.json["animations"][0]["samplers"][0];
  const std::vector<float> times = read_accessor_floats(doc, sampler["input"].get<int>());
  ASSERT_EQ(times.size(), size_t(kSamples));
  for (int f = 0; f < kSamples; ++f) EXPECT_FLOAT_EQ(times[size_t(f)], (kStartFrame + f * kSampleRate) / 30);
  EXPECT_EQ(doc.json["accessors"][sampler["input"].get<size_t>()]["min"][0].get<float>(), times.front());

  // Compressed by default, like import-obj.
  options.compress = true;
  const ImportPc2Report compressed =
      import_pc2_file((dir / "anim.pc2").string(), (dir / "base.obj").string(), (dir / "c.glb").string(), options);
  EXPECT_FALSE(compressed.compression.primitives.empty());
  EXPECT_TRUE(compressed.compression.primitives[0].compressed);
  EXPECT_FALSE(fs::exists(dir / "c.glb.import-pc2.glb"));
  fs::remove_all(dir);
}

int run_cli(const std::vector<std::string>& args) {
  std::string command = TDCT_CLI;
  for (const std::string& a : args) command += " '" + a + "'";
  command += " > /dev/null 2>&1";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(ImportPc2, MalformedCachesAreRejectedWithoutOutput) {
  const fs::path dir = scratch_dir("pc2bad");
  write_file(dir / "base.obj", obj_text());
  write_file(dir / "more.obj", obj_text(1));
  const std::string good = pc2_bytes();
  std::string nan = good;
  const float not_a_number = std::nanf("");
  std::memcpy(&nan[32 + 12 * 7 + 4], &not_a_number, 4);
  std::string signature = good;
  signature[5] = 'X';
  std::string version = good;
  version[12] = 2;
  struct Case {
    const char* name;
    std::string bytes;
    const char* obj;
  };
  const std::vector<Case> cases = {
      {"empty", "", "base.obj"},
      {"truncated header", good.substr(0, 20), "base.obj"},
      {"truncated data", good.substr(0, good.size() - 5), "base.obj"},
      {"trailing bytes", good + "xyz", "base.obj"},
      {"wrong signature", signature, "base.obj"},
      {"wrong version", version, "base.obj"},
      {"lying point count", pc2_bytes(0x7fffffff), "base.obj"},
      {"lying sample count", pc2_bytes(kGrid * kGrid, 0x40000000), "base.obj"},
      {"negative count", pc2_bytes(-3), "base.obj"},
      {"zero sample rate", pc2_bytes(kGrid * kGrid, kSamples, 0), "base.obj"},
      {"negative sample rate", pc2_bytes(kGrid * kGrid, kSamples, -1), "base.obj"},
      {"NaN position", nan, "base.obj"},
      {"vertex count differs from the OBJ", good, "more.obj"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    write_file(dir / "in.pc2", c.bytes);
    ImportPc2Options options;
    options.compress = false;
    try {
      import_pc2_file((dir / "in.pc2").string(), (dir / c.obj).string(), (dir / "out.glb").string(), options);
      ADD_FAILURE() << "accepted";
    } catch (const ConvertError& e) {
      EXPECT_EQ(e.code, kExitBadInput) << e.what();
    }
    EXPECT_FALSE(fs::exists(dir / "out.glb"));
    EXPECT_EQ(run_cli({"import-pc2", (dir / "in.pc2").string(), (dir / c.obj).string(), (dir / "out.glb").string()}),
              int(kExitBadInput));
    EXPECT_FALSE(fs::exists(dir / "out.glb"));
  }
  // Never over an input, and the input survives.
  write_file(dir / "in.pc2", good);
  EXPECT_EQ(run_cli({"import-pc2", (dir / "in.pc2").string(), (dir / "base.obj").string(), (dir / "in.pc2").string(),
                     "--no-compress"}),
            int(kExitOutputFailed));
  EXPECT_EQ(fs::file_size(dir / "in.pc2"), good.size());
  EXPECT_EQ(run_cli({"import-pc2", (dir / "in.pc2").string(), (dir / "missing.obj").string(), (dir / "out.glb").string()}),
            int(kExitBadInput));
  EXPECT_EQ(run_cli({"import-pc2", (dir / "in.pc2").string()}), int(kExitUsage));
  EXPECT_FALSE(fs::exists(dir / "out.glb"));
  EXPECT_EQ(run_cli({"import-pc2", (dir / "in.pc2").string(), (dir / "base.obj").string(), (dir / "out.glb").string(),
                     "--fps", "25"}),
            int(kExitOk));
  EXPECT_TRUE(fs::exists(dir / "out.glb"));
  fs::remove_all(dir);
}

}  // namespace
