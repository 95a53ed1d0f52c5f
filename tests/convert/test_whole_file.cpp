// Whole files (issue 16): compress never writes a file larger than its input, a primitive or an animation whose
// coded form would not make the file smaller is left as it was, and the JSON's floats are printed shortest.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <unistd.h>

#include "compare.h"
#include "gltf/accessor.h"
#include "gltf/document.h"
#include "gltf/json_number.h"
#include "error_split.h"
#include "gltf_util.h"
#include "tdct_gltf.h"

namespace {

namespace fs = std::filesystem;
using namespace tdct::gltf;
using nlohmann::json;

fs::path scratch_dir() {
  fs::path d = fs::temp_directory_path() / ("tdct_whole_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

std::vector<uint8_t> file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

int add_floats(Document& doc, const std::vector<float>& values, const char* type, bool minmax) {
  return add_float_accessor(doc, values.data(), values.size() / size_t(component_count(type)), type, true, minmax);
}

// The first tiny file: one triangle with two POSITION morph targets and a weights animation of 3 keys.
Document triangle_with_two_targets() {
  Document doc;
  doc.json["asset"] = {{"version", "2.0"}, {"generator", "hand-made"}};
  const int position = add_floats(doc, {0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", true);
  const int t1 = add_floats(doc, {0, 0, 0, 0, 0, 0, 0, 0, 1}, "VEC3", true);
  const int t2 = add_floats(doc, {0, 0, 0, 0, 0.5f, 0, 0, 0, 0}, "VEC3", true);
  const uint32_t indices[3] = {0, 1, 2};
  const int index = add_index_accessor(doc, indices, 3);
  const int times = add_floats(doc, {0, 1, 2}, "SCALAR", true);
  const int weights = add_floats(doc, {0, 0, 1, 0, 0, 1}, "SCALAR", false);
  doc.json["meshes"] = json::array({{{"name", "tri"},
                                     {"primitives", json::array({{{"attributes", {{"POSITION", position}}},
                                                                  {"indices", index},
                                                                  {"targets", json::array({{{"POSITION", t1}}, {{"POSITION", t2}}})}}})},
                                     {"weights", {0, 0}}}});
  doc.json["nodes"] = json::array({{{"mesh", 0}}});
  doc.json["scenes"] = json::array({{{"nodes", {0}}}});
  doc.json["scene"] = 0;
  doc.json["animations"] = json::array({{{"channels", json::array({{{"sampler", 0}, {"target", {{"node", 0}, {"path", "weights"}}}}})},
                                         {"samplers", json::array({{{"input", times}, {"output", weights}}})}}});
  return doc;
}

// The second tiny file: a textured quad (POSITION, NORMAL, TEXCOORD_0, an embedded 1x1 PNG) that spins.
Document textured_quad() {
  Document doc;
  doc.json["asset"] = {{"version", "2.0"}};
  const int position = add_floats(doc, {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0}, "VEC3", true);
  const int normal = add_floats(doc, {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1}, "VEC3", false);
  const int uv = add_floats(doc, {0, 1, 1, 1, 1, 0, 0, 0}, "VEC2", false);
  const uint32_t indices[6] = {0, 1, 2, 0, 2, 3};
  const int index = add_index_accessor(doc, indices, 6);
  static const uint8_t kPng[] = {0x89, 0x50, 0x4E, 0x47, 0x0D, 0x0A, 0x1A, 0x0A, 0x00, 0x00, 0x00, 0x0D, 0x49, 0x48,
                                 0x44, 0x52, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x06, 0x00, 0x00,
                                 0x00, 0x1F, 0x15, 0xC4, 0x89, 0x00, 0x00, 0x00, 0x0D, 0x49, 0x44, 0x41, 0x54, 0x78,
                                 0x9C, 0x63, 0xF8, 0xCF, 0xC0, 0xF0, 0x1F, 0x00, 0x05, 0x00, 0x01, 0xFF, 0x89, 0x99,
                                 0x3D, 0x1D, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4E, 0x44, 0xAE, 0x42, 0x60, 0x82};
  const int image_view = add_buffer_view(doc, kPng, sizeof(kPng));
  doc.json["images"] = json::array({{{"bufferView", image_view}, {"mimeType", "image/png"}}});
  doc.json["samplers"] = json::array({json::object()});
  doc.json["textures"] = json::array({{{"source", 0}, {"sampler", 0}}});
  doc.json["materials"] = json::array({{{"name", "painted"}, {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}});
  doc.json["meshes"] = json::array({{{"primitives", json::array({{{"attributes", {{"POSITION", position}, {"NORMAL", normal}, {"TEXCOORD_0", uv}}},
                                                                  {"indices", index},
                                                                  {"material", 0}}})}}});
  const int times = add_floats(doc, {0, 0.5f, 1}, "SCALAR", true);
  const int rotations = add_floats(doc, {0, 0, 0, 1, 0, 0, 0.70710677f, 0.70710677f, 0, 0, 1, 0}, "VEC4", false);
  doc.json["nodes"] = json::array({{{"mesh", 0}, {"name", "quad"}, {"extras", {{"note", "kept"}}}}});
  doc.json["scenes"] = json::array({{{"nodes", {0}}}});
  doc.json["animations"] = json::array({{{"channels", json::array({{{"sampler", 0}, {"target", {{"node", 0}, {"path", "rotation"}}}}})},
                                         {"samplers", json::array({{{"input", times}, {"output", rotations}}})}}});
  return doc;
}

// The triangles of an n x n vertex grid (row-major vertices), two per cell.
std::vector<uint32_t> grid_triangles(int n) {
  std::vector<uint32_t> tris;
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const uint32_t a = uint32_t(y * n + x), b = a + 1, c = a + uint32_t(n), d = c + 1;
      tris.insert(tris.end(), {a, b, d, a, d, c});
    }
  return tris;
}

// Adds a 40 x 40 grid (1600 vertices) with 8 wave targets, worth coding, as the last mesh of `doc`, and a node
// (after those of triangle_with_two_targets()) that shows it.
void add_wave_grid(Document& doc) {
  const int n = 40;
  std::vector<float> grid;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) grid.insert(grid.end(), {float(x) / n, float(y) / n, 0});
  const std::vector<uint32_t> tris = grid_triangles(n);
  json targets = json::array();
  for (int t = 0; t < 8; ++t) {
    std::vector<float> delta;
    for (int v = 0; v < n * n; ++v) delta.insert(delta.end(), {0, 0, 0.05f * std::sin(0.3f * float(v % n) + 0.7f * float(t))});
    targets.push_back({{"POSITION", add_floats(doc, delta, "VEC3", true)}});
  }
  const int grid_position = add_floats(doc, grid, "VEC3", true);
  const int grid_index = add_index_accessor(doc, tris.data(), tris.size());
  doc.json["meshes"].push_back({{"name", "grid"},
                                {"primitives", json::array({{{"attributes", {{"POSITION", grid_position}}},
                                                             {"indices", grid_index},
                                                             {"targets", targets}}})},
                                {"weights", std::vector<int>(8, 0)}});
  doc.json["nodes"].push_back({{"mesh", doc.json["meshes"].size() - 1}});
  doc.json["scenes"][0]["nodes"].push_back(doc.json["nodes"].size() - 1);
}

// A tiny file whose coded primitives and animations would be larger keeps them as they were: the output is the
// input's content (the same bytes, .glb to .glb) and the report says what was kept and why. From a .gltf with an
// external .bin to a .glb, the input document is written as .glb, no larger than the input.
void expect_input_kept(const Document& doc, const std::string& name) {
  const fs::path dir = scratch_dir();
  const fs::path in = dir / (name + ".glb"), out = dir / (name + ".out.glb");
  save(doc, in.string());
  CompressReport report = compress_file(in.string(), out.string(), {});
  EXPECT_LE(report.output_bytes, report.input_bytes) << name;
  EXPECT_EQ(report.output_bytes, fs::file_size(out)) << name;
  EXPECT_EQ(file_bytes(out), file_bytes(in)) << name << ": the input's bytes were expected";
  bool said_so = false;
  std::string warnings;
  for (const auto& w : report.warnings) said_so |= w.find("kept as it was") != std::string::npos, warnings += w + "\n";
  EXPECT_TRUE(said_so) << name << "\n" << warnings;
  const fs::path gltf = dir / (name + ".gltf");
  save(doc, gltf.string());
  CompressReport from_gltf = compress_file(gltf.string(), (dir / (name + ".from_gltf.glb")).string(), {});
  EXPECT_LE(from_gltf.output_bytes, from_gltf.input_bytes) << name;
  const Document back = load((dir / (name + ".from_gltf.glb")).string());
  EXPECT_EQ(back.json["meshes"], doc.json["meshes"]) << name;
  fs::remove_all(dir);
}

TEST(WholeFile, TinyMorphFileIsNeverLarger) { expect_input_kept(triangle_with_two_targets(), "triangle"); }

TEST(WholeFile, TinyTexturedFileIsNeverLarger) { expect_input_kept(textured_quad(), "quad"); }

// The .glb of `doc` with its JSON text replaced by `text` (padded to 4 bytes), as another writer would make it.
std::vector<uint8_t> glb_with_json_text(const Document& doc, std::string text) {
  const std::vector<uint8_t> glb = to_glb_bytes(doc);
  uint32_t json_length;
  std::memcpy(&json_length, glb.data() + 12, 4);
  while (text.size() % 4) text += ' ';
  std::vector<uint8_t> out(20 + text.size() + (glb.size() - 20 - json_length));
  std::memcpy(out.data(), glb.data(), 20);
  std::memcpy(out.data() + 20, text.data(), text.size());
  std::memcpy(out.data() + 20 + text.size(), glb.data() + 20 + json_length, glb.size() - 20 - json_length);
  const uint32_t total = uint32_t(out.size()), length = uint32_t(text.size());
  std::memcpy(out.data() + 8, &total, 4);
  std::memcpy(out.data() + 12, &length, 4);
  return out;
}

// The last resort: when the coded file as a whole comes out larger than the input although each coded part was
// smaller (here the input writes numbers more tersely than any JSON printer that keeps them floating-point: 1e2
// for 100.0), compress writes the input's bytes and says so.
TEST(WholeFile, FileThatWouldGrowIsWrittenAsTheInput) {
  Document doc;
  doc.json["asset"] = {{"version", "2.0"}};
  add_wave_grid(doc);  // coding it saves about 190 kB; printing the pad as 100.0 costs 200 kB more
  doc.json["nodes"] = json::array({{{"mesh", 0}, {"extras", {{"pad", "PAD"}}}}});
  doc.json["scenes"] = json::array({{{"nodes", {0}}}});
  std::string text = dump_json(doc.json), pad = "[1e2";
  for (int i = 0; i < 100000; ++i) pad += ",1e2";
  text.replace(text.find("\"PAD\""), 5, pad + "]");
  const fs::path dir = scratch_dir();
  const fs::path in = dir / "terse.glb", out = dir / "terse.out.glb";
  save_bytes(glb_with_json_text(doc, text), in.string(), "");
  CompressReport report = compress_file(in.string(), out.string(), {});
  EXPECT_EQ(file_bytes(out), file_bytes(in));
  EXPECT_EQ(report.output_bytes, report.input_bytes);
  EXPECT_TRUE(report.primitives.empty());
  bool said_so = false;
  for (const auto& w : report.warnings) said_so |= w.find("wrote the input's content unchanged") != std::string::npos;
  EXPECT_TRUE(said_so);
  fs::remove_all(dir);
}

// In a file where coding pays overall, a primitive and an animation whose own coded form would not make the file
// smaller are put back exactly as they were, while the rest is coded.
TEST(WholeFile, PrimitiveAndAnimationThatWouldGrowAreKeptAsTheyWere) {
  Document doc = triangle_with_two_targets();  // and beside it the grid
  add_wave_grid(doc);
  const Document original = doc;
  const fs::path dir = scratch_dir();
  save(doc, (dir / "two.glb").string());
  CompressReport report = compress_file((dir / "two.glb").string(), (dir / "two.out.glb").string(), {});
  EXPECT_LT(report.output_bytes, report.input_bytes);
  const Document out = load((dir / "two.out.glb").string());
  // The grid is coded, the triangle is exactly as it was (same JSON, same data).
  EXPECT_TRUE(out.json["meshes"][1]["primitives"][0]["extensions"].contains(kExtensionName));
  const json& tri = out.json["meshes"][0]["primitives"][0];
  EXPECT_FALSE(tri.contains("extensions"));
  EXPECT_EQ(tri, original.json["meshes"][0]["primitives"][0]);
  EXPECT_EQ(read_accessor_floats(out, tri["attributes"]["POSITION"].get<int>()),
            read_accessor_floats(original, 0));
  for (int t = 0; t < 2; ++t)
    EXPECT_EQ(read_accessor_floats(out, tri["targets"][t]["POSITION"].get<int>()),
              read_accessor_floats(original, original.json["meshes"][0]["primitives"][0]["targets"][t]["POSITION"].get<int>()));
  // The 3-key weights animation is not worth a stream either.
  EXPECT_FALSE(out.json["animations"][0].contains("extensions"));
  EXPECT_EQ(read_accessor_floats(out, out.json["animations"][0]["samplers"][0]["output"].get<int>()),
            read_accessor_floats(original, original.json["animations"][0]["samplers"][0]["output"].get<int>()));
  int kept_notes = 0;
  for (const auto& w : report.warnings) kept_notes += w.find("kept as it was") != std::string::npos;
  EXPECT_EQ(kept_notes, 2);
  EXPECT_EQ(report.tracks.kept_animations, 1u);
  fs::remove_all(dir);
}

// Every min/max our output carries is printed in the shortest form that reads back as the same float32 (no
// 17-digit widened doubles), and the base's min/max are its exact extremes.
TEST(WholeFile, MinMaxAreShortestAndExact) {
  Document doc = triangle_with_two_targets();
  add_wave_grid(doc);  // x / 40 and y / 40: 0.025f widened to double is 0.025000000372529030
  const fs::path dir = scratch_dir();
  save(doc, (dir / "in.glb").string());
  CompressOptions options;
  options.use_draco = false;  // exact base positions: their min/max are known
  compress_file((dir / "in.glb").string(), (dir / "out.gltf").string(), options);
  std::ifstream text_in(dir / "out.gltf");
  const std::string text((std::istreambuf_iterator<char>(text_in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text.find("0.97500002384185791"), std::string::npos);
  const Document out = load((dir / "out.gltf").string());
  ASSERT_TRUE(out.json["meshes"][1]["primitives"][0]["extensions"].contains(kExtensionName));
  size_t checked = 0;
  for (const auto& acc : out.json["accessors"]) {
    if (!acc.contains("min")) continue;
    for (const char* key : {"min", "max"})
      for (const auto& v : acc[key]) {
        const float f = v.get<float>();
        char shortest[64];
        const auto end = std::to_chars(shortest, shortest + sizeof(shortest), f).ptr;
        EXPECT_LE(dump_json(v).size(), size_t(end - shortest)) << dump_json(v);
        ++checked;
      }
  }
  EXPECT_GT(checked, 8u * 6);  // the 8 targets' and the base's at least
  const json& base = out.json["accessors"][out.json["meshes"][1]["primitives"][0]["attributes"]["POSITION"].get<size_t>()];
  EXPECT_EQ(dump_json(base["min"]), "[0,0,0]");
  EXPECT_EQ(dump_json(base["max"]), "[0.975,0.975,0]");
  fs::remove_all(dir);
}

// A static textured sheet (a 40 x 40 grid bent into a wave, analytic normals, UVs over [0, 1]) whose material
// samples an image of `texels` x `texels` (only its PNG header: compress reads no pixels).
Document textured_sheet(uint32_t texels) {
  Document doc;
  doc.json["asset"] = {{"version", "2.0"}};
  const int n = 40;
  std::vector<float> position, normal, uv;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const float u = float(x) / (n - 1), v = float(y) / (n - 1);
      position.insert(position.end(), {u, v, 0.1f * std::sin(6.0f * u)});
      const float dz = 0.6f * std::cos(6.0f * u), length = std::sqrt(1 + dz * dz);
      normal.insert(normal.end(), {-dz / length, 0, 1 / length});
      uv.insert(uv.end(), {u, 1 - v});
    }
  const std::vector<uint32_t> tris = grid_triangles(n);
  const int p = add_floats(doc, position, "VEC3", true), nm = add_floats(doc, normal, "VEC3", false);
  const int t = add_floats(doc, uv, "VEC2", false), i = add_index_accessor(doc, tris.data(), tris.size());
  uint8_t png[33] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A, 0, 0, 0, 13, 'I', 'H', 'D', 'R'};
  for (int k = 0; k < 4; ++k) png[16 + k] = png[20 + k] = uint8_t(texels >> (24 - 8 * k));
  doc.json["images"] = json::array({{{"bufferView", add_buffer_view(doc, png, sizeof(png))}, {"mimeType", "image/png"}}});
  doc.json["textures"] = json::array({{{"source", 0}}});
  doc.json["materials"] = json::array({{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}});
  doc.json["meshes"] = json::array({{{"primitives", json::array({{{"attributes", {{"POSITION", p}, {"NORMAL", nm}, {"TEXCOORD_0", t}}},
                                                                  {"indices", i}, {"material", 0}}})}}});
  doc.json["nodes"] = json::array({{{"mesh", 0}}});
  doc.json["scenes"] = json::array({{{"nodes", {0}}}});
  return doc;
}

struct SheetErrors {
  double position_rmse_percent = 0, uv_max = 0, normal_max_degrees = 0;
};

// Compresses the sheet with `options` and measures its decoded base against the input, vertex by vertex (the
// decoded vertices are matched by position: the grid's spacing is far above the quantisation error).
SheetErrors sheet_errors(uint32_t texels, const CompressOptions& options) {
  const fs::path dir = scratch_dir();
  const Document doc = textured_sheet(texels);
  save(doc, (dir / "sheet.glb").string());
  compress_file((dir / "sheet.glb").string(), (dir / "sheet.out.glb").string(), options);
  const Document coded = load((dir / "sheet.out.glb").string());
  EXPECT_TRUE(coded.json["meshes"][0]["primitives"][0]["extensions"].contains(kDracoExtensionName));
  decompress_file((dir / "sheet.out.glb").string(), (dir / "sheet.plain.glb").string(), {});
  const Document plain = load((dir / "sheet.plain.glb").string());
  const json& a = plain.json["meshes"][0]["primitives"][0]["attributes"];
  const auto p = read_accessor_floats(plain, a["POSITION"].get<int>()), n = read_accessor_floats(plain, a["NORMAL"].get<int>());
  const auto t = read_accessor_floats(plain, a["TEXCOORD_0"].get<int>());
  const auto p0 = read_accessor_floats(doc, 0), n0 = read_accessor_floats(doc, 1), t0 = read_accessor_floats(doc, 2);
  SheetErrors e;
  double sum = 0;
  for (size_t v = 0; v * 3 < p.size(); ++v) {
    size_t best = 0;
    double best_d = INFINITY;
    for (size_t u = 0; u * 3 < p0.size(); ++u) {
      double d = 0;
      for (int k = 0; k < 3; ++k) d += std::pow(double(p[v * 3 + k]) - p0[u * 3 + k], 2);
      if (d < best_d) best_d = d, best = u;
    }
    sum += best_d;
    e.uv_max = std::max({e.uv_max, std::fabs(double(t[v * 2]) - t0[best * 2]), std::fabs(double(t[v * 2 + 1]) - t0[best * 2 + 1])});
    double dot = 0;
    for (int k = 0; k < 3; ++k) dot += double(n[v * 3 + k]) * n0[best * 3 + k];
    e.normal_max_degrees = std::max(e.normal_max_degrees, std::acos(std::min(1.0, dot)) * 180 / M_PI);
  }
  const double diagonal = std::sqrt(1 + 1 + 0.2 * 0.2);
  e.position_rmse_percent = 100 * std::sqrt(sum / double(p.size() / 3)) / diagonal;
  fs::remove_all(dir);
  return e;
}

// Whole file by default: a static mesh is Draco-coded with precisions from the error budget. Positions keep the
// vertex rmse within the target (no tracks share it here, error_split.h), UVs within half a texel of the texture the material samples (a quarter
// texel of rounding error), normals by a step of 0.75 degree whatever the target; explicit bits override.
TEST(WholeFile, StaticMeshPrecisionsFollowTheErrorBudget) {
  const CompressOptions defaults;
  const SheetErrors fine_texture = sheet_errors(4096, defaults), coarse_texture = sheet_errors(64, defaults);
  EXPECT_LE(fine_texture.position_rmse_percent, defaults.codec.target_rmse_percent);
  EXPECT_GT(fine_texture.position_rmse_percent, 0.25 * defaults.codec.target_rmse_percent);  // not finer than it needs
  EXPECT_LE(fine_texture.uv_max, 1.0 / (4 * 4096) * 1.001);
  EXPECT_LE(coarse_texture.uv_max, 1.0 / (4 * 64) * 1.001);
  EXPECT_GT(coarse_texture.uv_max, 4 * fine_texture.uv_max);  // fewer bits for the smaller texture
  EXPECT_LT(fine_texture.normal_max_degrees, 0.75);
  EXPECT_GT(fine_texture.normal_max_degrees, 0.05);  // 8 bits, not the 10 of before
  CompressOptions tight = defaults;
  tight.codec.target_rmse_percent = 0.005;  // a finer target: more position bits, the same normal bits
  const SheetErrors finer = sheet_errors(4096, tight);
  EXPECT_LE(finer.position_rmse_percent, 0.005);
  EXPECT_LT(finer.position_rmse_percent, fine_texture.position_rmse_percent / 4);
  EXPECT_NEAR(finer.normal_max_degrees, fine_texture.normal_max_degrees, 0.05);  // by angle: the same 8 bits
  CompressOptions explicit_bits = defaults;
  explicit_bits.draco.position_bits = 8;
  explicit_bits.draco.texcoord_bits = 16;
  const SheetErrors given = sheet_errors(64, explicit_bits);
  EXPECT_GT(given.position_rmse_percent, 2 * fine_texture.position_rmse_percent);
  EXPECT_LT(given.uv_max, coarse_texture.uv_max / 100);
  // --keep-static leaves it as it was.
  CompressOptions keep = defaults;
  keep.draco_static = false;
  const fs::path dir = scratch_dir();
  save(textured_sheet(64), (dir / "sheet.glb").string());
  compress_file((dir / "sheet.glb").string(), (dir / "kept.glb").string(), keep);
  EXPECT_EQ(file_bytes(dir / "kept.glb"), file_bytes(dir / "sheet.glb"));
  fs::remove_all(dir);
}

// Skin weights are unorm8 unless their rounding alone would take the base past its share of the target, as
// measured on the animation: Fox at the default target keeps 8 bits, Fox at 0.005 % and SimpleSkin (10 vertices
// near its joint: 0.022 % with 8 bits) at 0.01 % get 16.
TEST(WholeFile, SkinWeightsAreEightBitsUnlessTheTargetIsFine) {
  const fs::path fox = fs::path(TDCT_CORPUS_DIR) / "Fox" / "Fox.glb";
  if (!fs::exists(fox)) {
    if (std::getenv("CI")) FAIL() << "corpus missing: " << fox;
    GTEST_SKIP() << "corpus missing: " << fox;
  }
  const fs::path dir = scratch_dir();
  CompressOptions options;
  compress_file(fox.string(), (dir / "fox.glb").string(), options);
  options.codec.target_rmse_percent = 0.005;
  options.tracks.target_vertex_rmse_percent = 0.005;
  compress_file(fox.string(), (dir / "fox_fine.glb").string(), options);
  const fs::path simple_skin = fs::path(TDCT_CORPUS_DIR) / "SimpleSkin" / "SimpleSkin.gltf";
  options.codec.target_rmse_percent = 0.01;
  options.tracks.target_vertex_rmse_percent = 0.01;
  compress_file(simple_skin.string(), (dir / "simple_skin.glb").string(), options);
  for (auto [file, type] : {std::pair<const char*, int>{"fox.glb", 5121}, {"fox_fine.glb", 5123}, {"simple_skin.glb", 5123}}) {
    const Document doc = load((dir / file).string());
    const json& prim = doc.json["meshes"][0]["primitives"][0];
    EXPECT_TRUE(prim["extensions"].contains(kDracoExtensionName)) << file;
    EXPECT_EQ(doc.json["accessors"][prim["attributes"]["WEIGHTS_0"].get<size_t>()]["componentType"], type) << file;
  }
  fs::remove_all(dir);
}

// A spinning, swaying rig of 6 nodes over a static sheet, as exporters write it: every sampler has its own
// key-time accessor (here 12 hold the same 120 times), one sampler has other times and one identical time
// accessor carries a name. The sheet's accessors come after the animation's, so removing accessors renumbers them.
// With `sheet_at_root`, the root node shows the sheet too: at the chain's other end from the tip's.
Document rig_with_duplicate_times(bool unknown_extension, bool sheet_at_root = false) {
  Document doc;
  doc.json["asset"] = {{"version", "2.0"}};
  const int keys = 120;
  std::vector<float> times(keys), other_times(keys / 2);
  for (int k = 0; k < keys; ++k) times[size_t(k)] = float(k) / 30;
  for (int k = 0; k < keys / 2; ++k) other_times[size_t(k)] = float(k) / 15 + 0.01f;
  json samplers = json::array(), channels = json::array(), nodes = json::array();
  for (int n = 0; n < 7; ++n) {
    nodes.push_back({{"name", "bone" + std::to_string(n)}, {"extras", {{"index", n}}}});
    if (n + 1 < 7) nodes.back()["children"] = {n + 1};
    for (const char* path : {"rotation", "translation"}) {
      const bool rotation = std::string(path) == "rotation";
      const std::vector<float>& t = n == 6 && rotation ? other_times : times;
      std::vector<float> values;
      for (size_t k = 0; k < t.size(); ++k) {
        const float a = 0.3f * std::sin(t[k] * float(n + 1));
        if (rotation) values.insert(values.end(), {0, std::sin(a / 2), 0, std::cos(a / 2)});
        else values.insert(values.end(), {0.1f * a, 1, 0.05f * float(n)});
      }
      const int input = add_floats(doc, t, "SCALAR", true);
      if (n == 3 && rotation) doc.json["accessors"][size_t(input)]["name"] = "named times";
      const int output = add_floats(doc, values, rotation ? "VEC4" : "VEC3", false);
      channels.push_back({{"sampler", samplers.size()}, {"target", {{"node", n}, {"path", path}}}});
      samplers.push_back({{"input", input}, {"output", output}});
    }
  }
  doc.json["animations"] = json::array({{{"name", "sway"}, {"channels", channels}, {"samplers", samplers}}});
  Document sheet = textured_sheet(256);
  // The sheet's accessors, views and image after the rig's.
  const int first = int(doc.json["accessors"].size());
  for (int i = 0; i < 3; ++i)
    add_floats(doc, read_accessor_floats(sheet, i), sheet.json["accessors"][size_t(i)]["type"].get<std::string>().c_str(), i == 0);
  const std::vector<uint32_t> tris = grid_triangles(40);
  add_index_accessor(doc, tris.data(), tris.size());
  doc.json["meshes"] = json::array({{{"primitives", json::array({{{"attributes", {{"POSITION", first}, {"NORMAL", first + 1}, {"TEXCOORD_0", first + 2}}},
                                                                  {"indices", first + 3}}})}}});
  nodes[6]["mesh"] = 0;
  if (sheet_at_root) nodes[0]["mesh"] = 0;
  if (unknown_extension) {
    nodes[0]["extensions"] = {{"EXT_unknown_rig", {{"accessor", first}}}};
    doc.json["extensionsUsed"] = {"EXT_unknown_rig"};
  }
  doc.json["nodes"] = nodes;
  doc.json["scenes"] = json::array({{{"nodes", {0}}}});
  return doc;
}

// Samplers with the same key times share one accessor in the output, the duplicates are gone, every other
// reference still names the same data (the sheet's exact attributes, without Draco), the user's names and extras
// are as they were, and the decoded key times are the input's.
TEST(WholeFile, IdenticalKeyTimesShareOneAccessor) {
  const Document doc = rig_with_duplicate_times(false);
  const fs::path dir = scratch_dir();
  save(doc, (dir / "rig.glb").string());
  CompressOptions options;
  options.use_draco = false;  // the sheet's attributes stay exact, so their renumbered references can be checked
  const CompressReport report = compress_file((dir / "rig.glb").string(), (dir / "rig.out.glb").string(), options);
  EXPECT_EQ(report.tracks.shared_time_accessors, 11u);  // 14 inputs: 12 alike (one named, kept), 1 other
  EXPECT_EQ(report.tracks.kept_animations, 0u);
  const Document out = load((dir / "rig.out.glb").string());
  EXPECT_EQ(out.json["accessors"].size(), doc.json["accessors"].size() - 11);
  std::set<int> inputs;
  for (const auto& s : out.json["animations"][0]["samplers"]) inputs.insert(s["input"].get<int>());
  EXPECT_EQ(inputs.size(), 3u);
  bool named = false;
  for (int i : inputs) named |= out.json["accessors"][size_t(i)].value("name", std::string()) == "named times";
  EXPECT_TRUE(named);
  EXPECT_EQ(out.json["nodes"], doc.json["nodes"]);
  EXPECT_EQ(out.json["animations"][0]["channels"], doc.json["animations"][0]["channels"]);
  const json& attributes = out.json["meshes"][0]["primitives"][0]["attributes"];
  const json& original = doc.json["meshes"][0]["primitives"][0]["attributes"];
  for (const char* name : {"POSITION", "NORMAL", "TEXCOORD_0"})
    EXPECT_EQ(read_accessor_floats(out, attributes[name].get<int>()), read_accessor_floats(doc, original[name].get<int>())) << name;
  decompress_file((dir / "rig.out.glb").string(), (dir / "rig.plain.glb").string(), {});
  const Document plain = load((dir / "rig.plain.glb").string());
  const json& in_samplers = doc.json["animations"][0]["samplers"];
  for (size_t s = 0; s < in_samplers.size(); ++s)
    EXPECT_EQ(read_accessor_floats(plain, plain.json["animations"][0]["samplers"][s]["input"].get<int>()),
              read_accessor_floats(doc, in_samplers[s]["input"].get<int>())) << "sampler " << s;
  fs::remove_all(dir);
}

// An extension the converter does not know might name accessors by index: nothing is merged or renumbered, and
// the extension is kept as it was.
TEST(WholeFile, KeyTimesAreNotMergedBesideAnUnknownExtension) {
  const Document doc = rig_with_duplicate_times(true);
  const fs::path dir = scratch_dir();
  save(doc, (dir / "rig.glb").string());
  const CompressReport report = compress_file((dir / "rig.glb").string(), (dir / "rig.out.glb").string(), {});
  EXPECT_EQ(report.tracks.shared_time_accessors, 0u);
  const Document out = load((dir / "rig.out.glb").string());
  EXPECT_EQ(out.json["accessors"].size(), doc.json["accessors"].size());
  EXPECT_EQ(out.json["nodes"], doc.json["nodes"]);
  fs::remove_all(dir);
}

// The target's split between static/skinned positions and keyed tracks follows what each codes: share_g =
// sqrt(N_g / (N_g + N_t)), distinct positions counted once (the seam duplicates Draco welds), the whole target to
// positions without tracks; and the Draco positions of the rig's sheet use that share.
TEST(WholeFile, ErrorSplitFollowsTheCountsOfPositionsAndTrackValues) {
  Document doc = rig_with_duplicate_times(false);
  ErrorSplit split = static_error_split(doc);
  EXPECT_EQ(split.position_values, 3u * 1600);
  // 7 rotation samplers (6 of 120 keys, one of 60) and 7 translations of 120 keys.
  EXPECT_EQ(split.track_values, 6u * 120 * 4 + 60 * 4 + 7u * 120 * 3);
  const double expected = std::sqrt(4800.0 / (4800.0 + double(split.track_values)));
  EXPECT_NEAR(split.position_share, expected, 1e-12);
  EXPECT_NEAR(split.track_share(), std::sqrt(1 - expected * expected), 1e-12);
  // A duplicate of every vertex (a seam everywhere) adds no distinct position.
  const json prim = doc.json["meshes"][0]["primitives"][0];
  std::vector<float> p = read_accessor_floats(doc, prim["attributes"]["POSITION"].get<int>());
  const std::vector<float> twice = [&] { std::vector<float> t = p; t.insert(t.end(), p.begin(), p.end()); return t; }();
  doc.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = add_floats(doc, twice, "VEC3", true);
  EXPECT_EQ(static_error_split(doc).position_values, 3u * 1600);
  // Without animations, the positions get the whole target.
  Document still = textured_sheet(64);
  EXPECT_EQ(static_error_split(still).position_share, 1.0);
}

// The target's split between the motion stream and the morph weights' tracks follows the same rule:
// share_w = sqrt(N_w / (N_w + N_m)), N_m = 3 x vertices x targets of the morph-target primitives, N_w = the
// weights samplers' floats, within [kMinMorphShare, kMaxMorphShare].
// End to end, the weights' error on the grid stays within that share of the target.
TEST(WholeFile, MorphSplitFollowsTheCountsOfMotionAndWeightValues) {
  const MorphSplit tiny = morph_error_split(triangle_with_two_targets());
  EXPECT_EQ(tiny.motion_values, 3u * 3 * 2);
  EXPECT_EQ(tiny.weight_values, 6u);
  EXPECT_EQ(tiny.weights_share, MorphSplit::kMaxMorphShare);  // sqrt(6 / 24) = 0.5, clamped
  Document grid = rig_with_duplicate_times(false);
  add_wave_grid(grid);
  const size_t grid_node = grid.json["nodes"].size() - 1;
  std::vector<float> times, weights;
  for (int k = 0; k < 60; ++k) {  // one-hot keys, as a vertex cache converted to morph targets has
    times.push_back(float(k) / 30);
    for (int t = 0; t < 8; ++t) weights.push_back(k % 8 == t ? 1.0f : 0.0f);
  }
  json& animation = grid.json["animations"][0];
  const int sampler = int(animation["samplers"].size());
  animation["samplers"].push_back({{"input", add_floats(grid, times, "SCALAR", true)},
                                   {"output", add_floats(grid, weights, "SCALAR", false)},
                                   {"interpolation", "STEP"}});
  animation["channels"].push_back({{"sampler", sampler}, {"target", {{"node", grid_node}, {"path", "weights"}}}});
  const MorphSplit split = morph_error_split(grid);
  EXPECT_EQ(split.motion_values, 3u * 1600 * 8);
  EXPECT_EQ(split.weight_values, 60u * 8);
  EXPECT_NEAR(split.weights_share, std::sqrt(480.0 / (480.0 + 38400.0)), 1e-12);
  const fs::path dir = scratch_dir();
  save(grid, (dir / "grid.glb").string());
  CompressOptions options;
  options.draco_static = false;
  const CompressReport report = compress_file((dir / "grid.glb").string(), (dir / "grid.out.glb").string(), options);
  ASSERT_TRUE(report.tracks.vertex_checked);
  EXPECT_GT(report.tracks.morph_vertex_rmse_percent, 0.0);
  EXPECT_LE(report.tracks.morph_vertex_rmse_percent, split.weights_share * options.tracks.target_vertex_rmse_percent);
  fs::remove_all(dir);
}

// Rate control on a file without morph targets (issue 11): a sheet moved by a 7-node rig reaches --target-error
// (what compare measures, within 5 %) through its Draco base and the keyed tracks, whose caps grow where they
// bind first, or warns that the tracks' error falls between two steps.
TEST(WholeFile, TargetErrorIsReachedWithoutMorphTargets) {
  const fs::path dir = scratch_dir();
  save(rig_with_duplicate_times(false), (dir / "rig.glb").string());
  for (double target : {0.05, 0.01, 0.002}) {
    SCOPED_TRACE(target);
    CompressOptions options;
    options.target_error_percent = target;
    const CompressReport report = compress_file((dir / "rig.glb").string(), (dir / "rig.out.glb").string(), options);
    ASSERT_EQ(report.tracks.animations, 1u);
    const tdct::compare::CompareReport cmp = tdct::compare::compare_files((dir / "rig.glb").string(), (dir / "rig.out.glb").string());
    const double reached = cmp.animated.overall.rmse_percent;
    std::printf("target %g %%: reached %.5f %%, caps x %.3g\n", target, reached, report.tracks.cap_growth);
    EXPECT_LE(reached, 1.02 * target);
    bool warned = false;
    for (const std::string& w : report.warnings) warned |= w.rfind("animation tracks: target error", 0) == 0;
    if (!warned) EXPECT_GE(reached, 0.95 * target);
    // What the tracks' check predicted (the bases as Draco decodes them) is what the file gives.
    EXPECT_NEAR(report.tracks.vertex_rmse_percent, reached, 0.02 * reached);
  }
  fs::remove_all(dir);
}

// --max-error holds the vertices the tracks move too: met where the tracks can meet it (the rmse then falls short
// of the target, with a warning saying why), reported as not met (max_error_met, exit status 5 on the command line)
// below what the Draco base alone gives.
TEST(WholeFile, MaxErrorCapsTheTracksVertices) {
  const fs::path dir = scratch_dir();
  save(rig_with_duplicate_times(false), (dir / "rig.glb").string());
  CompressOptions options;
  options.target_error_percent = 0.05;
  const CompressReport free = compress_file((dir / "rig.glb").string(), (dir / "free.glb").string(), options);
  const double free_max = tdct::compare::compare_files((dir / "rig.glb").string(), (dir / "free.glb").string()).animated.overall.max_percent;
  options.codec.max_error_percent = 0.6 * free_max;
  const CompressReport capped = compress_file((dir / "rig.glb").string(), (dir / "capped.glb").string(), options);
  const auto cmp = tdct::compare::compare_files((dir / "rig.glb").string(), (dir / "capped.glb").string());
  std::printf("max %.4f %% free, %.4f %% under a %.4f %% cap\n", free_max, cmp.animated.overall.max_percent,
              options.codec.max_error_percent);
  EXPECT_TRUE(free.tracks.max_error_met);
  EXPECT_TRUE(capped.tracks.max_error_met);
  EXPECT_LE(cmp.animated.overall.max_percent, options.codec.max_error_percent * 1.001);
  bool warned = false;
  for (const std::string& w : capped.warnings) warned |= w.find("--max-error") != std::string::npos;
  EXPECT_TRUE(warned);
  options.codec.max_error_percent = 1e-5;  // below the Draco base's own rounding
  const CompressReport unmet = compress_file((dir / "rig.glb").string(), (dir / "unmet.glb").string(), options);
  EXPECT_FALSE(unmet.tracks.max_error_met);
  fs::remove_all(dir);
}

// Without --max-error, the default keeps the largest vertex error the tracks make within the codec's ratio of the
// rmse (issue 11: popping vertices), by making finer only the tracks that make the worst vertices. Against the same
// compression without it (max_error_ratio 0): the largest error within the ratio of that rmse, in about as many
// bytes as the same cap met with every track finer (the --max-error route: 1.7 % smaller here at 0.01 %, the same
// at 0.05 %; 1.3 % larger on Fox), the rmse at 0.7 or more of before; a warning where it falls below the target.
// The rig shows the sheet at both ends of its 7-node chain: the tip's gathers every joint's error.
TEST(WholeFile, LargestErrorsStayWithinTheRatioOfTheRmse) {
  const fs::path dir = scratch_dir();
  save(rig_with_duplicate_times(false, true), (dir / "rig.glb").string());
  const std::string rig = (dir / "rig.glb").string();
  for (double target : {0.05, 0.01}) {
    SCOPED_TRACE(target);
    CompressOptions options;
    options.target_error_percent = target;
    options.codec.max_error_ratio = 0;
    const CompressReport plain = compress_file(rig, (dir / "plain.glb").string(), options);
    const auto before = tdct::compare::compare_files(rig, (dir / "plain.glb").string()).animated.overall;
    const double ratio = tdct::default_preset().max_error_ratio, cap = ratio * before.rmse_percent;
    options.codec.max_error_percent = cap;
    const CompressReport everywhere = compress_file(rig, (dir / "everywhere.glb").string(), options);
    const auto all_finer = tdct::compare::compare_files(rig, (dir / "everywhere.glb").string()).animated.overall;
    options.codec.max_error_percent = 0;
    options.codec.max_error_ratio = ratio;
    const CompressReport refined = compress_file(rig, (dir / "refined.glb").string(), options);
    const auto after = tdct::compare::compare_files(rig, (dir / "refined.glb").string()).animated.overall;
    std::printf("target %g %%: rmse / max %.5f / %.5f %% (%llu B) -> %.5f / %.5f %% (%llu B, %d rounds); every track "
                "finer: %.5f / %.5f %% (%llu B)\n", target, before.rmse_percent, before.max_percent,
                (unsigned long long)plain.output_bytes, after.rmse_percent, after.max_percent,
                (unsigned long long)refined.output_bytes, refined.tracks.refine_rounds, all_finer.rmse_percent,
                all_finer.max_percent, (unsigned long long)everywhere.output_bytes);
    EXPECT_EQ(plain.tracks.refine_rounds, 0);
    ASSERT_GT(before.max_percent, cap) << "the rig must need it";
    EXPECT_GT(refined.tracks.refine_rounds, 0);
    EXPECT_LE(after.max_percent, cap * 1.01);
    EXPECT_LE(refined.output_bytes, everywhere.output_bytes * 1.02);
    EXPECT_GE(after.rmse_percent, 0.7 * before.rmse_percent * 0.98);
    bool warned = false;
    for (const std::string& w : refined.warnings) warned |= w.find("largest vertex errors are kept within") != std::string::npos;
    EXPECT_EQ(warned, after.rmse_percent < 0.95 * target);
  }
  fs::remove_all(dir);
}

// The same on the corpus: Fox's worst vertices are outliers that a few tracks make, and get mended (its largest
// error 0.30 -> 0.18 % at the default target); RobotExpressive's depend on most of its tracks, the refinement
// would halve its rmse, so it is given up and its tracks are the ones without it.
TEST(WholeFile, LargestErrorRefinementMendsOutliersOnly) {
  const fs::path corpus(TDCT_CORPUS_DIR);
  const fs::path fox = corpus / "Fox" / "Fox.glb", robot = corpus / "RobotExpressive" / "RobotExpressive.glb";
  if (!fs::exists(fox) || !fs::exists(robot)) {
    if (std::getenv("CI")) FAIL() << "corpus missing: " << corpus;
    GTEST_SKIP() << "corpus missing: " << corpus;
  }
  const fs::path dir = scratch_dir();
  for (const fs::path& input : {fox, robot}) {
    SCOPED_TRACE(input.filename().string());
    CompressOptions options;
    options.codec.max_error_ratio = 0;
    const CompressReport plain = compress_file(input.string(), (dir / "plain.glb").string(), options);
    const auto before = tdct::compare::compare_files(input.string(), (dir / "plain.glb").string()).animated.overall;
    const CompressReport report = compress_file(input.string(), (dir / "refined.glb").string(), {});
    const auto after = tdct::compare::compare_files(input.string(), (dir / "refined.glb").string()).animated.overall;
    std::printf("%s: rmse / max %.4f / %.4f %% -> %.4f / %.4f %%, %d rounds\n", input.filename().c_str(),
                before.rmse_percent, before.max_percent, after.rmse_percent, after.max_percent, report.tracks.refine_rounds);
    if (input == fox) {
      EXPECT_GT(report.tracks.refine_rounds, 0);
      EXPECT_LT(after.max_percent, 0.7 * before.max_percent);
      EXPECT_GE(after.rmse_percent, 0.7 * before.rmse_percent);
      EXPECT_FALSE(report.tracks.rate_control.empty());  // the default target: a note, no warning
      for (const std::string& w : report.warnings) EXPECT_EQ(w.find("largest vertex errors"), std::string::npos) << w;
    } else {
      // The same track streams (max_error_ratio 0 also lifts the motion codec's cap on its morphed head).
      EXPECT_EQ(report.tracks.refine_rounds, 0);
      EXPECT_TRUE(report.tracks.rate_control.empty());
      EXPECT_EQ(report.tracks.stream_bytes, plain.tracks.stream_bytes);
      EXPECT_EQ(report.tracks.vertex_max_percent, plain.tracks.vertex_max_percent);
    }
  }
  fs::remove_all(dir);
}

// A morph-target grid on its own animated node beside the rig: the grid's tighter share of the target
// (TrackOptions::morph_share) binds first, and only the tracks that move it stay at that alpha; the rig's tracks
// get a larger one. Both conditions still hold.
TEST(WholeFile, TracksThatMoveNoMorphPrimitiveAreNotHeldToItsShare) {
  Document doc = rig_with_duplicate_times(false);
  add_wave_grid(doc);  // its node is the last one, a root
  const size_t grid_node = doc.json["nodes"].size() - 1;
  std::vector<float> times, turns;
  for (int k = 0; k < 120; ++k) {
    times.push_back(float(k) / 30);
    const float a = 0.4f * std::sin(float(k) / 9);
    turns.insert(turns.end(), {std::sin(a / 2), 0, 0, std::cos(a / 2)});
  }
  json& animation = doc.json["animations"][0];
  animation["channels"].push_back({{"sampler", animation["samplers"].size()}, {"target", {{"node", grid_node}, {"path", "rotation"}}}});
  animation["samplers"].push_back({{"input", add_floats(doc, times, "SCALAR", true)}, {"output", add_floats(doc, turns, "VEC4", false)}});
  const fs::path dir = scratch_dir();
  save(doc, (dir / "both.glb").string());
  CompressOptions options;
  options.draco_static = false;  // the tracks' errors alone
  options.tracks.rotation_degrees = 1;  // caps that do not bind: the vertex error does
  options.tracks.translation_relative = 1e-2;
  options.tracks.morph_share = 0.05;  // so that the grid's share binds before the whole target
  const CompressReport report = compress_file((dir / "both.glb").string(), (dir / "both.out.glb").string(), options);
  const TrackReport& t = report.tracks;
  std::printf("alpha %g, morph alpha %g, rmse %.4f %%, morph rmse %.4f %%\n", t.alpha, t.morph_alpha,
              t.vertex_rmse_percent, t.morph_vertex_rmse_percent);
  ASSERT_TRUE(t.vertex_checked);
  EXPECT_GT(t.morph_alpha, 0.0);
  EXPECT_GT(t.alpha, t.morph_alpha);
  EXPECT_LE(t.vertex_rmse_percent, options.tracks.target_vertex_rmse_percent);
  EXPECT_LE(t.morph_vertex_rmse_percent, options.tracks.morph_share * options.tracks.target_vertex_rmse_percent);
  fs::remove_all(dir);
}

}  // namespace

// A grid whose 8 targets each translate it rigidly: one affine map per frame predicts them exactly, so even the
// smallest stream is far more accurate than the default target. That is no warning when no target was asked
// (the note stays in the primitive's report), and a warning when the user asked for that target.
Document rigidly_moving_grid() {
  Document doc;
  doc.json["asset"] = {{"version", "2.0"}};
  const int n = 24;
  std::vector<float> grid;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) grid.insert(grid.end(), {float(x) / n, float(y) / n, 0.1f * float((x * 7 + y * 3) % 5) / n});
  const std::vector<uint32_t> tris = grid_triangles(n);
  json targets = json::array();
  for (int t = 0; t < 8; ++t) {
    std::vector<float> delta;
    for (int v = 0; v < n * n; ++v) delta.insert(delta.end(), {0.125f * float(t + 1), 0, 0});
    targets.push_back({{"POSITION", add_floats(doc, delta, "VEC3", true)}});
  }
  const int position = add_floats(doc, grid, "VEC3", true);
  const int index = add_index_accessor(doc, tris.data(), tris.size());
  doc.json["meshes"] = json::array({{{"primitives", json::array({{{"attributes", {{"POSITION", position}}},
                                                                  {"indices", index},
                                                                  {"targets", targets}}})},
                                     {"weights", std::vector<int>(8, 0)}}});
  doc.json["nodes"] = json::array({{{"mesh", 0}}});
  doc.json["scenes"] = json::array({{{"nodes", {0}}}});
  doc.json["scene"] = 0;
  return doc;
}

TEST(WholeFile, AStreamFinerThanTheDefaultTargetIsNoWarning) {
  auto finer_warnings = [](const CompressReport& report) {
    int count = 0;
    for (const std::string& w : report.warnings) count += w.find("above what the smallest stream gives") != std::string::npos;
    return count;
  };
  Document by_default = rigidly_moving_grid();
  const CompressReport quiet = compress_document(by_default, CompressOptions{}, "grid");
  ASSERT_EQ(quiet.primitives.size(), 1u);
  ASSERT_TRUE(quiet.primitives[0].compressed);
  EXPECT_NE(quiet.primitives[0].rate_control.find("above what the smallest stream gives"), std::string::npos)
      << quiet.primitives[0].rate_control;
  EXPECT_TRUE(quiet.primitives[0].rate_control_finer);
  EXPECT_EQ(finer_warnings(quiet), 0);

  Document asked = rigidly_moving_grid();
  CompressOptions options;
  options.target_error_percent = 0.05;
  const CompressReport told = compress_document(asked, options, "grid");
  EXPECT_EQ(finer_warnings(told), 1);
}
