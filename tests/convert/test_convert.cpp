// compress -> decompress round trips on real assets: every frame within the error bound, everything the codec
// does not touch unchanged, deterministic bytes, bad input rejected with a code and no output.
#include <map>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>

#include "../corpus_skip.h"
#include "gltf/accessor.h"
#include "gltf/document.h"
#include "gltf/morph_sequence_writer.h"
#include "gltf_util.h"
#include "testgen/animation_generator.h"
#include <unistd.h>
#include "tdct_gltf.h"

namespace {

namespace fs = std::filesystem;
using namespace tdct::gltf;
using nlohmann::json;

// The skins and animations of a document without the accessor indices they hold.
json without_accessor_indices(const json& root) {
  json j = {{"skins", root.value("skins", json())}, {"animations", root.value("animations", json())}};
  if (j["skins"].is_array())
    for (json& skin : j["skins"]) skin.erase("inverseBindMatrices");
  if (j["animations"].is_array())
    for (json& anim : j["animations"])
      for (json& sampler : anim["samplers"]) sampler.erase("input"), sampler.erase("output");
  return j;
}

std::vector<std::string> asset_files() {
  std::vector<std::string> files;
  for (const char* dir : {TDCT_CORPUS_DIR, TDCT_SAMPLES_DIR}) {
    if (!fs::exists(dir)) continue;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      const std::string ext = e.path().extension().string();
      const std::string name = e.path().filename().string();
      if ((ext == ".gltf" || ext == ".glb") && name.find(".tdct.") == std::string::npos) files.push_back(e.path().string());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

fs::path scratch_dir() {
  fs::path d = fs::temp_directory_path() / ("tdct_convert_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// Morph frames of one primitive: frame 0 = base POSITION, frame t+1 = base + target t.
std::vector<std::vector<float>> frames_of(const Document& doc, const json& prim) {
  std::vector<std::vector<float>> frames;
  frames.push_back(read_accessor_floats(doc, prim["attributes"]["POSITION"].get<int>()));
  for (const auto& t : prim["targets"]) {
    std::vector<float> f = frames[0];
    if (t.contains("POSITION")) {
      auto d = read_accessor_floats(doc, t["POSITION"].get<int>());
      for (size_t i = 0; i < f.size(); ++i) f[i] += d[i];
    }
    frames.push_back(f);
  }
  return frames;
}

double diagonal(const std::vector<float>& p) {
  float lo[3] = {p[0], p[1], p[2]}, hi[3] = {p[0], p[1], p[2]};
  for (size_t i = 0; i < p.size(); i += 3)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p[i + a]);
      hi[a] = std::max(hi[a], p[i + a]);
    }
  double d = 0;
  for (int a = 0; a < 3; ++a) d += double(hi[a] - lo[a]) * (hi[a] - lo[a]);
  return std::sqrt(d);
}

// Matches each decoded vertex to the original vertex whose whole trajectory is closest (Draco reorders
// and splits vertices; duplicates at one position may move differently) and returns the largest error.
double max_trajectory_error(const std::vector<std::vector<float>>& original, const std::vector<std::vector<float>>& decoded) {
  const size_t vo = original[0].size() / 3, vd = decoded[0].size() / 3;
  double worst = 0;
  for (size_t d = 0; d < vd; ++d) {
    double best = 1e300;
    for (size_t o = 0; o < vo; ++o) {
      double e = 0;
      for (size_t f = 0; f < original.size() && e < best; ++f)
        for (int a = 0; a < 3; ++a) {
          double x = double(decoded[f][d * 3 + a]) - original[f][o * 3 + a];
          e = std::max(e, x * x);
        }
      best = std::min(best, e);
    }
    worst = std::max(worst, std::sqrt(best));
  }
  return worst;
}

TEST(Convert, EveryAssetRoundTripsWithinItsBoundAndKeepsEverythingElse) {
  auto files = asset_files();
  if (files.empty()) TDCT_SKIP_WITHOUT_CORPUS("no assets: neither " << TDCT_CORPUS_DIR << " nor " << TDCT_SAMPLES_DIR);
  fs::path dir = scratch_dir();
  for (const std::string& file : files) {
    SCOPED_TRACE(file);
    Document original = load(file);
    // The large classic sequences are covered by the benchmark; keep the test quick.
    if (fs::file_size(file) > 2'000'000) continue;
    fs::path compressed = dir / "c.glb", plain = dir / "p.glb";
    CompressOptions options;
    options.codec.target_rmse_percent = 0.05;
    CompressReport report = compress_file(file, compressed.string(), options);
    DecompressReport back = decompress_file(compressed.string(), plain.string(), {});
    Document out = load(plain.string());
    // Untouched parts are identical.
    for (const char* key : {"materials", "nodes", "scenes", "textures", "samplers", "asset"})
      EXPECT_EQ(original.json.value(key, json()), out.json.value(key, json())) << key;
    // Skins and animations too, but for their accessor indices: samplers with the same key times share one
    // accessor in the output and the duplicates are taken out, so the others may be renumbered (their data is
    // checked below and here).
    EXPECT_EQ(without_accessor_indices(original.json), without_accessor_indices(out.json));
    for (size_t k = 0; k < array_member(original.json, "skins").size(); ++k)
      if (original.json["skins"][k].contains("inverseBindMatrices"))
        EXPECT_EQ(read_accessor_floats(original, original.json["skins"][k]["inverseBindMatrices"].get<int>()),
                  read_accessor_floats(out, out.json["skins"][k]["inverseBindMatrices"].get<int>()));
    // Sampler data went through the keyed-track codec: times exact or within 1e-4 of a key interval, rotations
    // within the rotation cap (grown as the report says), other values within a sanity bound (test_tracks_gltf checks the vertex error).
    for (size_t ai = 0; ai < array_member(original.json, "animations").size(); ++ai) {
      const json& anim = original.json["animations"][ai];
      std::map<int, std::string> path_of_sampler;
      for (const auto& c : array_member(anim, "channels"))
        path_of_sampler[c.value("sampler", -1)] = c["target"].value("path", std::string());
      for (size_t si = 0; si < array_member(anim, "samplers").size(); ++si) {
        const json& s = anim["samplers"][si];
        const json& sd = out.json["animations"][ai]["samplers"][si];
        const auto ti = read_accessor_floats(original, s["input"].get<int>());
        const auto td = read_accessor_floats(out, sd["input"].get<int>());
        ASSERT_EQ(ti.size(), td.size());
        for (size_t k = 0; k < ti.size(); ++k)
          EXPECT_LE(std::fabs(ti[k] - td[k]), 1e-4 * (ti.back() - ti.front() + 1e-3) / std::max<size_t>(ti.size() - 1, 1) + 1e-7);
        const auto vo = read_accessor_floats(original, s["output"].get<int>());
        const auto vd = read_accessor_floats(out, sd["output"].get<int>());
        ASSERT_EQ(vo.size(), vd.size());
        const bool rotation = path_of_sampler[int(si)] == "rotation" && s.value("interpolation", std::string()) != "CUBICSPLINE";
        double magnitude = 0;
        for (float v : vo) magnitude = std::max(magnitude, double(std::fabs(v)));
        for (size_t i = 0; i + (rotation ? 4 : 1) <= vo.size(); i += rotation ? 4 : 1) {
          if (rotation) {
            double dot = 0, no = 0, nd = 0;
            for (int c = 0; c < 4; ++c) {
              dot += double(vo[i + c]) * vd[i + c];
              no += double(vo[i + c]) * vo[i + c];
              nd += double(vd[i + c]) * vd[i + c];
            }
            const double degrees = 2 * std::acos(std::min(1.0, std::fabs(dot) / std::sqrt(no * nd))) * 180 / M_PI;
            EXPECT_LE(degrees, options.tracks.rotation_degrees * report.tracks.cap_growth * 1.001 + 1e-3);
          } else {
            EXPECT_LE(std::fabs(double(vo[i]) - vd[i]), 1e-3 * report.tracks.cap_growth * std::max(1.0, magnitude));
          }
        }
      }
    }
    for (const PrimitiveReport& p : report.primitives) {
      if (!p.compressed) continue;
      const json& po = original.json["meshes"][p.mesh]["primitives"][p.primitive];
      const json& pd = out.json["meshes"][p.mesh]["primitives"][p.primitive];
      EXPECT_FALSE(pd.contains("extensions") && pd["extensions"].contains(kExtensionName));
      auto fo = frames_of(original, po), fd = frames_of(out, pd);
      ASSERT_EQ(fo.size(), fd.size());
      double diag = diagonal(fo[0]);
      // The mean error meets the target; single vertices stay within a few percent of the diagonal.
      EXPECT_LE(100.0 * p.rmse / diag, 0.05 * 1.01 + 0.02);  // + the 12-bit Draco base error in frame 0
      EXPECT_LE(100.0 * max_trajectory_error(fo, fd) / diag, 100.0 * p.max_error / diag * 1.0001 + 1e-6);
      EXPECT_LT(100.0 * p.max_error / diag, 2.0);
    }
    EXPECT_GT(back.output_bytes, 0u);
  }
  fs::remove_all(dir);
}

TEST(Convert, OutputIsDeterministicAndNoDracoKeepsTheVertexOrder) {
  auto files = asset_files();
  auto it = std::find_if(files.begin(), files.end(), [](const std::string& f) { return f.find("AnimatedMorphCube") != std::string::npos; });
  if (it == files.end()) TDCT_SKIP_WITHOUT_CORPUS("AnimatedMorphCube not found");
  fs::path dir = scratch_dir();
  CompressOptions options;
  compress_file(*it, (dir / "a.glb").string(), options);
  compress_file(*it, (dir / "b.glb").string(), options);
  std::ifstream a(dir / "a.glb", std::ios::binary), b(dir / "b.glb", std::ios::binary);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(a), {}), std::string(std::istreambuf_iterator<char>(b), {}));
  options.use_draco = false;
  compress_file(*it, (dir / "n.glb").string(), options);
  decompress_file((dir / "n.glb").string(), (dir / "np.glb").string(), {});
  Document original = load(*it), out = load((dir / "np.glb").string());
  const json& po = original.json["meshes"][0]["primitives"][0];
  const json& pd = out.json["meshes"][0]["primitives"][0];
  EXPECT_EQ(read_accessor_floats(original, po["attributes"]["POSITION"].get<int>()),
            read_accessor_floats(out, pd["attributes"]["POSITION"].get<int>()));
  auto fo = frames_of(original, po), fd = frames_of(out, pd);
  double diag = diagonal(fo[0]), worst = 0;
  for (size_t f = 0; f < fo.size(); ++f)
    for (size_t i = 0; i < fo[f].size(); ++i) worst = std::max(worst, std::fabs(double(fo[f][i]) - fd[f][i]));
  EXPECT_LT(100.0 * worst / diag, 0.5);
  fs::remove_all(dir);
}

// -j N: the encoder, the track coder and the scene evaluation split their work over threads; the bytes must not
// depend on how many. A generated morph animation (default and paper presets), and a skinned corpus asset (its
// keyed tracks and vertex-error control) when the corpus is present.
TEST(Convert, BytesDoNotDependOnTheThreadCount) {
  fs::path dir = scratch_dir();
  tdct::testgen::GeneratorOptions g;
  g.kind = tdct::testgen::Kind::ArticulatedLimbs;
  g.target_vertices = 1200;
  g.frames = 30;
  const std::string generated = (dir / "generated.glb").string();
  write_morph_sequence(tdct::testgen::generate(g), generated);
  std::vector<std::string> inputs{generated};
  auto files = asset_files();
  auto fox = std::find_if(files.begin(), files.end(), [](const std::string& f) { return f.find("Fox") != std::string::npos; });
  if (fox != files.end()) inputs.push_back(*fox);
  auto bytes = [](const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
  };
  for (const std::string& input : inputs)
    for (const char* preset : {"default", "paper"}) {
      CompressOptions options;
      ASSERT_TRUE(tdct::preset_by_name(preset, &options.codec));
      options.draco_static = true;
      std::string first;
      for (unsigned threads : {1u, 2u, 3u}) {
        options.threads = threads;
        const fs::path out = dir / ("j" + std::to_string(threads) + ".glb");
        compress_file(input, out.string(), options);
        if (threads == 1)
          first = bytes(out);
        else
          EXPECT_EQ(bytes(out), first) << input << " " << preset << " with " << threads << " threads";
      }
    }
  fs::remove_all(dir);
}

TEST(Convert, BadInputGivesAnErrorCodeAndNoOutput) {
  fs::path dir = scratch_dir();
  auto expect_code = [&](const std::string& in, ExitCode code) {
    fs::path out = dir / "out.glb";
    fs::remove(out);
    try {
      compress_file(in, out.string(), {});
      ADD_FAILURE() << "no error for " << in;
    } catch (const ConvertError& e) {
      EXPECT_EQ(e.code, code) << e.what();
    }
    EXPECT_FALSE(fs::exists(out));
  };
  expect_code((dir / "missing.glb").string(), kExitBadInput);
  { std::ofstream(dir / "garbage.glb") << "glTF garbage"; }
  expect_code((dir / "garbage.glb").string(), kExitBadInput);
  {
    std::ofstream(dir / "meshopt.gltf")
        << R"({"asset":{"version":"2.0"},"extensionsUsed":["EXT_meshopt_compression"],"extensionsRequired":["EXT_meshopt_compression"]})";
  }
  expect_code((dir / "meshopt.gltf").string(), kExitUnsupported);
  {
    // A NaN in a morph target.
    std::ofstream(dir / "nan.gltf") << R"({"asset":{"version":"2.0"},
      "buffers":[{"byteLength":72,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAADAfwAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA"}],
      "bufferViews":[{"buffer":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":36}],
      "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
                   {"bufferView":1,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[0,0,0]}],
      "meshes":[{"primitives":[{"attributes":{"POSITION":0},"targets":[{"POSITION":1}]}],"weights":[0]}]})";
  }
  expect_code((dir / "nan.gltf").string(), kExitBadInput);
  // The input is never overwritten.
  auto files = asset_files();
  if (!files.empty() && files[0].size()) {
    fs::path copy = dir / "in.glb";
    fs::copy_file(files[0], copy);
    auto before = fs::file_size(copy);
    EXPECT_THROW(compress_file(copy.string(), copy.string(), {}), ConvertError);
    EXPECT_EQ(fs::file_size(copy), before);
  }
  fs::remove_all(dir);
}

}  // namespace

namespace {

TEST(Convert, LevelsOfDetailArePrefixesOfTheFullAnimation) {
  auto files = asset_files();
  auto it = std::find_if(files.begin(), files.end(), [](const std::string& f) { return f.find("AnimatedMorphSphere") != std::string::npos; });
  if (it == files.end()) TDCT_SKIP_WITHOUT_CORPUS("AnimatedMorphSphere not found");
  fs::path dir = scratch_dir();
  CompressOptions options;
  options.use_draco = false;
  options.lod_levels = 3;
  compress_file(*it, (dir / "lod.glb").string(), options);
  Document compressed = load((dir / "lod.glb").string());
  const json& ext = compressed.json["meshes"][0]["primitives"][0]["extensions"][kExtensionName];
  ASSERT_TRUE(ext.contains("lod"));
  const auto counts = ext["lod"]["vertexCounts"].get<std::vector<uint32_t>>();
  ASSERT_EQ(counts.size(), 3u);
  EXPECT_LT(counts[0], counts[1]);
  EXPECT_LT(counts[1], counts[2]);
  decompress_file((dir / "lod.glb").string(), (dir / "full.glb").string(), {});
  Document full = load((dir / "full.glb").string());
  auto full_frames = frames_of(full, full.json["meshes"][0]["primitives"][0]);
  for (uint32_t level = 1; level <= 2; ++level) {
    DecompressOptions d;
    d.coarser_levels = level;
    decompress_file((dir / "lod.glb").string(), (dir / "level.glb").string(), d);
    Document coarse = load((dir / "level.glb").string());
    const json& prim = coarse.json["meshes"][0]["primitives"][0];
    auto frames = frames_of(coarse, prim);
    const uint32_t n = counts[2 - level];
    ASSERT_EQ(frames[0].size(), size_t(n) * 3);
    // The level's vertices are exactly the first n vertices of the full decode, in every frame.
    for (size_t f = 0; f < frames.size(); ++f)
      for (size_t i = 0; i < frames[f].size(); ++i) ASSERT_EQ(frames[f][i], full_frames[f][i]) << "level " << level;
    auto indices = read_indices(coarse, prim["indices"].get<int>());
    EXPECT_FALSE(indices.empty());
    for (uint32_t i : indices) ASSERT_LT(i, n);
  }
  fs::remove_all(dir);
}

}  // namespace

namespace {

// gltf_samples/*/X.tdct.glb are frozen outputs of `gltf-tdct compress X.gltf` with the default options. A change
// in these bytes is a change of the encoder or the format: regenerate them on purpose (see gltf_samples/README.md).
TEST(Convert, SampleOutputsAreFrozenAndStillDecode) {
  fs::path dir = scratch_dir();
  size_t checked = 0;
  for (const auto& e : fs::directory_iterator(TDCT_SAMPLES_DIR)) {
    if (!e.is_directory()) continue;
    const std::string name = e.path().filename().string();
    const fs::path source = e.path() / (name + ".gltf"), frozen = e.path() / (name + ".tdct.glb");
    if (!fs::exists(source) || !fs::exists(frozen)) continue;
    SCOPED_TRACE(name);
    compress_file(source.string(), (dir / "again.glb").string(), {});
    std::ifstream a(frozen, std::ios::binary), b(dir / "again.glb", std::ios::binary);
    EXPECT_EQ(std::string(std::istreambuf_iterator<char>(a), {}), std::string(std::istreambuf_iterator<char>(b), {}));
    DecompressReport back = decompress_file(frozen.string(), (dir / "plain.glb").string(), {});
    // A sample too small to gain from coding (SimpleMorph, one triangle) is frozen as its input's content.
    const Document frozen_doc = load(frozen.string());
    if (extension_listed(frozen_doc.json, kExtensionName))
      EXPECT_GT(back.primitives_decoded, 0u);
    else
      EXPECT_EQ(frozen_doc.json["meshes"], load(source.string()).json["meshes"]);
    ++checked;
  }
  EXPECT_EQ(checked, 3u);
  fs::remove_all(dir);
}

}  // namespace

namespace {

TEST(Convert, DracoStaticCodesMeshesWithoutTargetsAndKeepsSkinWeightsNormalised) {
  auto files = asset_files();
  auto it = std::find_if(files.begin(), files.end(), [](const std::string& f) { return f.find("Fox.glb") != std::string::npos; });
  if (it == files.end()) TDCT_SKIP_WITHOUT_CORPUS("Fox.glb not found under " << TDCT_CORPUS_DIR);
  fs::path dir = scratch_dir();
  CompressOptions options;
  options.draco_static = true;
  options.draco.position_bits = 12;  // explicit bits override the error budget
  options.draco.weights_bits = 16;
  CompressReport report = compress_file(*it, (dir / "fox.glb").string(), options);
  EXPECT_LT(report.output_bytes, report.input_bytes);
  Document compressed = load((dir / "fox.glb").string());
  EXPECT_TRUE(compressed.json["meshes"][0]["primitives"][0]["extensions"].contains(kDracoExtensionName));
  decompress_file((dir / "fox.glb").string(), (dir / "plain.glb").string(), {});
  Document original = load(*it), plain = load((dir / "plain.glb").string());
  const json& po = original.json["meshes"][0]["primitives"][0];
  const json& pd = plain.json["meshes"][0]["primitives"][0];
  auto base_o = read_accessor_floats(original, po["attributes"]["POSITION"].get<int>());
  auto base_d = read_accessor_floats(plain, pd["attributes"]["POSITION"].get<int>());
  const double diag = diagonal(base_o);
  EXPECT_LT(100.0 * max_trajectory_error({base_o}, {base_d}) / diag, 0.02);  // 12-bit positions
  // unorm16 weights: each decoded vertex's integers sum exactly to 65535, and each weight is within
  // one unit of the input's; a weight that was not zero stays non-zero. The decoded vertices are a permutation
  // (Draco order) of the input's: match each by its nearest input position.
  const json& wa = plain.json["accessors"][pd["attributes"]["WEIGHTS_0"].get<size_t>()];
  EXPECT_EQ(wa["componentType"], 5123);
  EXPECT_TRUE(wa.value("normalized", false));
  auto weights = read_accessor_floats(plain, pd["attributes"]["WEIGHTS_0"].get<int>());
  auto weights_o = read_accessor_floats(original, po["attributes"]["WEIGHTS_0"].get<int>());
  // Without morph targets equal vertices are merged (connect_seams): fewer, but each is one of the input's.
  ASSERT_LE(weights.size(), weights_o.size());
  for (size_t v = 0; v * 4 < weights.size(); ++v) {
    long sum = 0;
    for (int c = 0; c < 4; ++c) sum += std::lround(weights[v * 4 + c] * 65535.0);
    EXPECT_EQ(sum, 65535) << "vertex " << v;
    size_t nearest = 0;
    double best = INFINITY;
    for (size_t u = 0; u * 3 < base_o.size(); ++u) {
      double d = 0;
      for (int c = 0; c < 3; ++c) d += std::pow(double(base_o[u * 3 + c]) - base_d[v * 3 + c], 2);
      if (d < best) best = d, nearest = u;
    }
    double total = 0;
    for (int c = 0; c < 4; ++c) total += weights_o[nearest * 4 + c];
    for (int c = 0; c < 4; ++c) {
      const double expected = weights_o[nearest * 4 + c] / total;
      EXPECT_NEAR(weights[v * 4 + c], expected, 2.0 / 65535) << "vertex " << v;
      if (weights_o[nearest * 4 + c] > 0) EXPECT_GT(weights[v * 4 + c], 0.0f) << "vertex " << v;
    }
  }
  // --weights-bits 0 keeps them exact floats.
  options.draco.weights_bits = 0;
  compress_file(*it, (dir / "exact.glb").string(), options);
  decompress_file((dir / "exact.glb").string(), (dir / "exact_plain.glb").string(), {});
  Document exact = load((dir / "exact_plain.glb").string());
  const json& pe = exact.json["meshes"][0]["primitives"][0];
  auto weights_e = read_accessor_floats(exact, pe["attributes"]["WEIGHTS_0"].get<int>());
  std::multiset<std::vector<float>> in;
  for (size_t v = 0; v + 4 <= weights_o.size(); v += 4) in.insert({weights_o.begin() + long(v), weights_o.begin() + long(v) + 4});
  for (size_t v = 0; v + 4 <= weights_e.size(); v += 4)
    EXPECT_TRUE(in.count({weights_e.begin() + long(v), weights_e.begin() + long(v) + 4})) << "vertex " << v / 4;
  fs::remove_all(dir);
}

}  // namespace
