// Keyed animations at the glTF level (issue 6): sampler inputs and outputs coded per animation, the vertex-error
// control measured the way `gltf-tdct compare` measures it, lossless key times, caps per path, CUBICSPLINE, the
// untouched rest of the file, determinism and damaged streams.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include "../corpus_skip.h"
#include "compare.h"
#include "gltf/accessor.h"
#include "gltf/document.h"
#include "gltf_util.h"
#include "tdct_gltf.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace tdct::gltf;

fs::path scratch_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("tdct_test_tracks_" + name + "_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

std::string corpus_file(const std::string& relative) {
  const fs::path p = fs::path(TDCT_CORPUS_DIR) / relative;
  return fs::exists(p) ? p.string() : std::string();
}

std::vector<uint8_t> file_bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

double rotation_degrees(const float* a, const float* b) {
  double dot = 0, na = 0, nb = 0;
  for (int i = 0; i < 4; ++i) {
    dot += double(a[i]) * b[i];
    na += double(a[i]) * a[i];
    nb += double(b[i]) * b[i];
  }
  return 2 * std::acos(std::min(1.0, std::fabs(dot) / std::sqrt(na * nb))) * 180 / M_PI;
}

// Compresses a skinned corpus asset with the default options, checks the file, decompresses it and compares.
void check_skinned_asset(const std::string& relative) {
  const std::string file = corpus_file(relative);
  if (file.empty()) TDCT_SKIP_WITHOUT_CORPUS(relative << " not found under " << TDCT_CORPUS_DIR << " (../shared/corpus)");
  const fs::path dir = scratch_dir(fs::path(relative).stem().string());
  const fs::path out = dir / "out.glb", plain = dir / "plain.glb", again = dir / "again.glb";
  CompressOptions options;
  const CompressReport report = compress_file(file, out.string(), options);
  const TrackReport& t = report.tracks;
  ASSERT_GT(t.animations, 0u);
  EXPECT_LT(t.stream_bytes, t.accessor_bytes / 2) << "tracks must shrink";
  // The caps grow (together) where they bind before the vertex target: the rotations stay within the grown cap.
  const double rotation_cap = options.tracks.rotation_degrees * t.cap_growth;
  EXPECT_GE(t.cap_growth, 1.0);
  EXPECT_LE(t.cap_growth, TrackOptions::kMaxCapGrowth);
  EXPECT_LE(t.max_rotation_degrees, rotation_cap * 1.0001);
  ASSERT_TRUE(t.vertex_checked);
  EXPECT_LE(t.vertex_rmse_percent, options.tracks.target_vertex_rmse_percent);

  // What compare measures on the file agrees with the encoder's own vertex check (same definition) when the
  // meshes are untouched and only the tracks differ; morph-target meshes add their own codec error.
  const tdct::compare::CompareReport cmp = tdct::compare::compare_files(file, out.string());
  // With the static and skinned bases Draco-coded (the default) the two errors share the target.
  bool meshes_coded = false, bases_coded = false;
  for (const PrimitiveReport& p : report.primitives) meshes_coded |= p.compressed, bases_coded |= p.draco_bytes > 0;
  if (!meshes_coded && !bases_coded) {
    EXPECT_NEAR(cmp.animated.overall.rmse_percent, t.vertex_rmse_percent, 1e-6 + 1e-3 * t.vertex_rmse_percent);
    EXPECT_LE(cmp.animated.overall.rmse_percent, options.tracks.target_vertex_rmse_percent * 1.001);
  } else if (!meshes_coded) {
    // Rate control: the tracks take what the Draco bases leave of the target, measured with the bases as Draco
    // decodes them, so the file reaches the target (within 5 %) or says why not.
    const double target = options.tracks.target_vertex_rmse_percent;
    EXPECT_LE(cmp.animated.overall.rmse_percent, target * 1.02);
    // At the default target, the largest-error refinement's shortfall is the report's note, not a warning.
    bool explained = !t.rate_control.empty();
    for (const std::string& w : report.warnings) explained |= w.rfind("animation tracks: target error", 0) == 0;
    if (!explained) EXPECT_GE(cmp.animated.overall.rmse_percent, target * 0.95);
  } else {
    EXPECT_LE(cmp.animated.overall.rmse_percent, 2 * options.tracks.target_vertex_rmse_percent);
  }
  EXPECT_FALSE(cmp.keyframes_resampled);
  EXPECT_EQ(cmp.channels_dropped, 0u);
  std::printf("%s: %llu -> %llu B; tracks %llu -> %llu B; vertex rmse %.4f %%, max %.4f %%; worst rotation %.4f deg\n",
              relative.c_str(), (unsigned long long)report.input_bytes, (unsigned long long)report.output_bytes,
              (unsigned long long)t.accessor_bytes, (unsigned long long)t.stream_bytes,
              cmp.animated.overall.rmse_percent, cmp.animated.overall.max_percent, t.max_rotation_degrees);

  // The file: the extension on each coded animation, the coded accessors without data.
  const Document coded = load(out.string());
  uint32_t with_extension = 0;
  for (const json& a : coded.json["animations"]) {
    if (!a.contains("extensions") || !a["extensions"].contains(kExtensionName)) continue;
    ++with_extension;
    for (const json& index : a["extensions"][kExtensionName]["accessors"])
      EXPECT_FALSE(coded.json["accessors"][index.get<size_t>()].contains("bufferView"));
  }
  EXPECT_EQ(with_extension, t.animations);

  // Decompressed: plain accessors, the same JSON elsewhere, times exact, rotations within the cap.
  decompress_file(out.string(), plain.string(), {});
  const Document original = load(file), back = load(plain.string());
  for (const char* key : {"nodes", "materials", "scenes", "asset"})
    EXPECT_EQ(original.json.value(key, json()), back.json.value(key, json())) << key;
  // Skins as they were; their inverseBindMatrices may be renumbered (samplers with the same key times share one
  // accessor, and the duplicates are taken out), with the same data.
  ASSERT_EQ(original.json.value("skins", json()).size(), back.json.value("skins", json()).size());
  for (size_t k = 0; k < original.json.value("skins", json()).size(); ++k) {
    json so = original.json["skins"][k], sb = back.json["skins"][k];
    if (so.contains("inverseBindMatrices"))
      EXPECT_EQ(read_accessor_floats(original, so["inverseBindMatrices"].get<int>()),
                read_accessor_floats(back, sb["inverseBindMatrices"].get<int>())) << "skins[" << k << "]";
    so.erase("inverseBindMatrices");
    sb.erase("inverseBindMatrices");
    EXPECT_EQ(so, sb) << "skins[" << k << "]";
  }
  ASSERT_EQ(original.json["animations"].size(), back.json["animations"].size());
  for (size_t a = 0; a < original.json["animations"].size(); ++a) {
    const json& ao = original.json["animations"][a];
    const json& ab = back.json["animations"][a];
    EXPECT_EQ(ao["channels"], ab["channels"]);
    EXPECT_FALSE(ab.contains("extensions") && ab["extensions"].contains(kExtensionName));
    for (size_t s = 0; s < ao["samplers"].size(); ++s) {
      // The same interpolation and fields; the accessors may be renumbered (shared key times), their counts stay.
      json so = ao["samplers"][s], sb = ab["samplers"][s];
      EXPECT_EQ(original.json["accessors"][so["output"].get<size_t>()]["count"],
                back.json["accessors"][sb["output"].get<size_t>()]["count"]);
      for (json* j : {&so, &sb}) j->erase("input"), j->erase("output");
      EXPECT_EQ(so, sb);
      const auto ti = read_accessor_floats(original, ao["samplers"][s]["input"].get<int>());
      const auto tb = read_accessor_floats(back, ab["samplers"][s]["input"].get<int>());
      ASSERT_EQ(ti.size(), tb.size());
      EXPECT_EQ(0, std::memcmp(ti.data(), tb.data(), ti.size() * 4)) << "key times are lossless";
    }
    for (const json& c : ao["channels"]) {
      if (c["target"].value("path", std::string()) != "rotation") continue;
      const json& sampler = ao["samplers"][c["sampler"].get<size_t>()];
      if (sampler.value("interpolation", std::string()) == "CUBICSPLINE") continue;
      const auto qo = read_accessor_floats(original, sampler["output"].get<int>());
      const auto qb = read_accessor_floats(back, ab["samplers"][c["sampler"].get<size_t>()]["output"].get<int>());
      ASSERT_EQ(qo.size(), qb.size());
      for (size_t k = 0; k + 4 <= qo.size(); k += 4)
        EXPECT_LE(rotation_degrees(&qo[k], &qb[k]), rotation_cap * 1.0001);
    }
  }
  // Deterministic.
  compress_file(file, again.string(), options);
  EXPECT_EQ(file_bytes(out), file_bytes(again));
  fs::remove_all(dir);
}

TEST(Tracks, SimpleSkin) { check_skinned_asset("SimpleSkin/SimpleSkin.gltf"); }
TEST(Tracks, Fox) { check_skinned_asset("Fox/Fox.glb"); }
TEST(Tracks, CesiumMan) { check_skinned_asset("CesiumMan/CesiumMan.glb"); }
TEST(Tracks, RobotExpressive) { check_skinned_asset("RobotExpressive/RobotExpressive.glb"); }

// A tiny rigid scene written here: a triangle on a node animated by a CUBICSPLINE rotation (with tangents), a
// STEP translation, a LINEAR scale with irregular key times, and a constant translation on a second node.
fs::path write_keyed_scene(const fs::path& dir) {
  Document doc;
  doc.json = {{"asset", {{"version", "2.0"}}}, {"scene", 0}, {"scenes", {{{"nodes", {0, 1}}}}}};
  const float positions[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const int pos = add_float_accessor(doc, positions, 3, "VEC3", true, true);
  doc.json["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", pos}}}}}}}};
  doc.json["nodes"] = {{{"mesh", 0}}, {{"mesh", 0}, {"translation", {2, 0, 0}}}};
  const int keys = 60;
  std::vector<float> uniform, irregular, cubic, step, scale, constant;
  for (int k = 0; k < keys; ++k) {
    uniform.push_back(float(k) / 30.0f);
    irregular.push_back(float(k) * 0.05f + 0.001f * float(k * k % 7));
    const double a = 0.05 * k;
    const float q[4] = {0, float(std::sin(a / 2)), 0, float(std::cos(a / 2))};
    for (int i = 0; i < 4; ++i) cubic.push_back(0.01f * q[i]);  // in-tangent
    for (int i = 0; i < 4; ++i) cubic.push_back(q[i]);
    for (int i = 0; i < 4; ++i) cubic.push_back(-0.01f * q[i]);  // out-tangent
    step.insert(step.end(), {float(k / 10), 0.5f, 0});
    scale.insert(scale.end(), {1.0f + 0.3f * float(std::sin(0.2 * k)), 1, 1});
    constant.insert(constant.end(), {2, 0, 0});
  }
  const int t_uniform = add_float_accessor(doc, uniform.data(), keys, "SCALAR", true, true);
  const int t_irregular = add_float_accessor(doc, irregular.data(), keys, "SCALAR", true, true);
  const int o_cubic = add_float_accessor(doc, cubic.data(), keys * 3, "VEC4", true, false);
  const int o_step = add_float_accessor(doc, step.data(), keys, "VEC3", true, false);
  const int o_scale = add_float_accessor(doc, scale.data(), keys, "VEC3", true, false);
  const int o_constant = add_float_accessor(doc, constant.data(), keys, "VEC3", true, false);
  doc.json["animations"] = {{
      {"name", "keyed"},
      {"samplers",
       {{{"input", t_uniform}, {"output", o_cubic}, {"interpolation", "CUBICSPLINE"}},
        {{"input", t_uniform}, {"output", o_step}, {"interpolation", "STEP"}},
        {{"input", t_irregular}, {"output", o_scale}},
        {{"input", t_uniform}, {"output", o_constant}}}},
      {"channels",
       {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "rotation"}}}},
        {{"sampler", 1}, {"target", {{"node", 0}, {"path", "translation"}}}},
        {{"sampler", 2}, {"target", {{"node", 0}, {"path", "scale"}}}},
        {{"sampler", 3}, {"target", {{"node", 1}, {"path", "translation"}}}}}},
  }};
  const fs::path path = dir / "keyed.glb";
  save(doc, path.string());
  return path;
}

TEST(Tracks, CubicStepLinearConstantAndSharedTimes) {
  const fs::path dir = scratch_dir("keyed");
  const fs::path in = write_keyed_scene(dir), out = dir / "out.glb", plain = dir / "plain.glb";
  CompressOptions options;
  const CompressReport report = compress_file(in.string(), out.string(), options);
  EXPECT_EQ(report.tracks.animations, 1u);
  EXPECT_EQ(report.tracks.tracks, 6u);  // two time accessors (one shared by three samplers) and four outputs
  EXPECT_EQ(report.tracks.constant_tracks, 1u);
  EXPECT_EQ(report.tracks.uniform_times, 1u);
  decompress_file(out.string(), plain.string(), {});
  const Document a = load(in.string()), b = load(plain.string());
  for (int accessor : {1, 2}) {  // times: exact
    const auto x = read_accessor_floats(a, accessor), y = read_accessor_floats(b, accessor);
    EXPECT_EQ(0, std::memcmp(x.data(), y.data(), x.size() * 4));
  }
  const auto co = read_accessor_floats(a, 3), cb = read_accessor_floats(b, 3);
  ASSERT_EQ(co.size(), cb.size());
  for (size_t k = 0; k < co.size(); k += 12) {
    EXPECT_LE(rotation_degrees(&co[k + 4], &cb[k + 4]), options.tracks.rotation_degrees * report.tracks.cap_growth * 1.0001);
    double norm = 0;
    for (int i = 0; i < 4; ++i) norm += double(cb[k + 4 + i]) * cb[k + 4 + i];
    EXPECT_NEAR(norm, 1.0, 1e-6);                                 // values renormalised
    for (int i : {0, 1, 2, 3, 8, 9, 10, 11}) EXPECT_NEAR(co[k + i], cb[k + i], 1e-3);  // tangents kept at scale
  }
  // Constant: exact. STEP translation: within its cap, and never a whole step off.
  EXPECT_EQ(read_accessor_floats(a, 6), read_accessor_floats(b, 6));
  const auto so = read_accessor_floats(a, 4), sb = read_accessor_floats(b, 4);
  for (size_t i = 0; i < so.size(); ++i) EXPECT_NEAR(so[i], sb[i], 0.01);
  // The vertex check saw the rigid motion and kept it within the target.
  EXPECT_TRUE(report.tracks.vertex_checked);
  EXPECT_LE(report.tracks.vertex_rmse_percent, options.tracks.target_vertex_rmse_percent);
  fs::remove_all(dir);
}

TEST(Tracks, NoTracksLeavesAnimationsByteIdentical) {
  const fs::path dir = scratch_dir("off");
  const fs::path in = write_keyed_scene(dir), out = dir / "out.glb";
  CompressOptions options;
  options.tracks.enabled = false;
  const CompressReport report = compress_file(in.string(), out.string(), options);
  EXPECT_EQ(report.tracks.animations, 0u);
  const Document a = load(in.string()), b = load(out.string());
  EXPECT_EQ(a.json["animations"], b.json["animations"]);
  for (size_t i = 1; i < a.json["accessors"].size(); ++i) EXPECT_EQ(read_accessor_floats(a, int(i)), read_accessor_floats(b, int(i)));
  fs::remove_all(dir);
}

TEST(Tracks, DamagedStreamsAreRejectedWithoutOutput) {
  const fs::path dir = scratch_dir("damaged");
  const fs::path in = write_keyed_scene(dir), out = dir / "out.glb";
  compress_file(in.string(), out.string(), {});
  const Document good = load(out.string());
  const json& ext = good.json["animations"][0]["extensions"][kExtensionName];
  const size_t view = ext["bufferView"].get<size_t>();
  auto expect_rejected = [&](Document doc, const char* what, bool names_the_animation = true) {
    const fs::path bad = dir / "bad.glb", plain = dir / "plain.glb";
    fs::remove(plain);
    save(doc, bad.string());
    try {
      decompress_file(bad.string(), plain.string(), {});
      ADD_FAILURE() << what << ": accepted";
    } catch (const ConvertError& e) {
      EXPECT_EQ(e.code, kExitBadInput) << what;
      if (names_the_animation) EXPECT_NE(std::string(e.what()).find("animations[0]"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(plain)) << what;
  };
  {  // A flipped payload byte: the CRC catches it.
    Document doc = good;
    const json& v = doc.json["bufferViews"][view];
    doc.buffers[0][v.value("byteOffset", size_t(0)) + 30] ^= 0x10;
    expect_rejected(doc, "payload byte");
  }
  {  // One accessor fewer than the stream's tracks.
    Document doc = good;
    doc.json["animations"][0]["extensions"][kExtensionName]["accessors"].erase(0);
    expect_rejected(doc, "accessor list");
  }
  {  // An accessor whose count does not fit its track.
    Document doc = good;
    const size_t first = ext["accessors"][0].get<size_t>();
    doc.json["accessors"][first]["count"] = doc.json["accessors"][first]["count"].get<int>() + 1;
    expect_rejected(doc, "accessor count");
  }
  {  // Listed twice (the stream's track count unchanged: a time accessor replaces an output).
    Document doc = good;
    json& list = doc.json["animations"][0]["extensions"][kExtensionName]["accessors"];
    list[1] = list[0];
    expect_rejected(doc, "listed twice");
  }
  {  // A times track and an output swapped.
    Document doc = good;
    json& list = doc.json["animations"][0]["extensions"][kExtensionName]["accessors"];
    std::swap(list[0], list[2]);
    expect_rejected(doc, "swapped tracks");
  }
  {  // A listed accessor that still has data (rejected when loading or when decoding, whichever sees it first).
    Document doc = good;
    const size_t first = ext["accessors"][0].get<size_t>();
    doc.json["accessors"][first]["bufferView"] = 0;
    expect_rejected(doc, "accessor with a bufferView", false);
  }
  {  // Index out of range.
    Document doc = good;
    doc.json["animations"][0]["extensions"][kExtensionName]["accessors"][0] = 9999;
    expect_rejected(doc, "accessor index");
  }
  fs::remove_all(dir);
}

}  // namespace
