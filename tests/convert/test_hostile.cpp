// Odd but valid glTF (issue 15): hierarchies far deeper than any exporter writes must compress, decompress and
// evaluate correctly, with no recursion growing with the input (a stack overflow would crash the test) and work
// linear in the node count (ctest's timeout bounds it; speeds are measured with the CLI, see the report).
// The malformed counterparts are tests/fuzz/must_fail_gltf.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "gltf/accessor.h"
#include "gltf/document.h"
#include "scene_evaluator.h"
#include "tdct_gltf.h"

namespace tdct::gltf {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct TempDir {
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "tdct_hostile.XXXXXX").string();
    if (!::mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed");
    path = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string file(const std::string& name) const { return (path / name).string(); }
  fs::path path;
};

constexpr double kStep = 0.001;  // each chain node translates its child by this along x

// A morphing mesh (one target moving every vertex by +1 in z, a LINEAR weights channel) on the leaf of a chain of
// `depth` nodes. With `skinned` it is one triangle and every chain node is also a joint of a skin the triangle uses
// (vertex i bound to joint i % depth); without, 200 separate triangles, enough that coding them makes the file
// smaller (compress keeps a primitive whose coded form is not smaller, issue 16).
Document chain_document(size_t depth, bool skinned) {
  Document doc;
  doc.json = {{"asset", {{"version", "2.0"}}}};
  const size_t triangles = skinned ? 1 : 200;
  std::vector<float> positions, target;
  for (size_t t = 0; t < triangles; ++t) {
    const float x = float(t % 20), y = float(t / 20);
    for (float p : {x, y, 0.0f, x + 1, y, 0.0f, x, y + 1, 0.0f}) positions.push_back(p);
    for (int v = 0; v < 3; ++v)
      for (float d : {0.0f, 0.0f, 1.0f}) target.push_back(d);
  }
  const float times[] = {0, 0.5f, 1};
  const float weights[] = {0, 1, 0};
  const size_t vertices = positions.size() / 3;
  json primitive = {
      {"attributes", {{"POSITION", add_float_accessor(doc, positions.data(), vertices, "VEC3", true, true)}}},
      {"targets", {{{"POSITION", add_float_accessor(doc, target.data(), vertices, "VEC3", true, true)}}}}};
  const int input = add_float_accessor(doc, times, 3, "SCALAR", true, true);
  const int output = add_float_accessor(doc, weights, 3, "SCALAR", true, false);
  json nodes = json::array();
  for (size_t i = 0; i + 1 < depth; ++i) nodes.push_back({{"children", {i + 1}}, {"translation", {kStep, 0, 0}}});
  nodes.push_back({{"mesh", 0}});
  if (skinned) {
    const float joints[] = {0, 0, 0, 0, float(1 % depth), 0, 0, 0, float(2 % depth), 0, 0, 0};
    const float skin_weights[] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
    primitive["attributes"]["JOINTS_0"] = add_float_accessor(doc, joints, 3, "VEC4", true, false);
    primitive["attributes"]["WEIGHTS_0"] = add_float_accessor(doc, skin_weights, 3, "VEC4", true, false);
    json joint_list = json::array();
    for (size_t i = 0; i < depth; ++i) joint_list.push_back(i);
    doc.json["skins"] = json::array({{{"joints", joint_list}}});
    nodes[depth - 1]["skin"] = 0;
  }
  doc.json["nodes"] = std::move(nodes);
  doc.json["meshes"] = json::array({json{{"primitives", json::array({primitive})}}});
  doc.json["scenes"] = json::array({{{"nodes", {0}}}});
  doc.json["scene"] = 0;
  json sampler = {{"input", input}, {"output", output}};
  json channel = {{"sampler", 0}, {"target", {{"node", depth - 1}, {"path", "weights"}}}};
  json animation = {{"samplers", json::array({sampler})}, {"channels", json::array({channel})}};
  doc.json["animations"] = json::array({animation});
  return doc;
}

TEST(Hostile, HundredThousandNodeChainRoundTrips) {
  const size_t depth = 100000;
  TempDir tmp;
  save(chain_document(depth, false), tmp.file("chain.glb"));
  CompressOptions options;
  options.progress = nullptr;  // no progress callback
  const CompressReport report = compress_file(tmp.file("chain.glb"), tmp.file("chain.tdct.glb"), options);
  ASSERT_EQ(report.primitives.size(), 1u);
  EXPECT_TRUE(report.primitives[0].compressed);

  // The leaf's world matrix is the sum of the chain's translations, as a loader computes it.
  Document out = load(tmp.file("chain.tdct.glb"));
  decode_extensions(out);
  const scene::SceneEvaluator evaluator(out);
  const std::vector<scene::Matrix4> world = evaluator.world_matrices(scene::Pose{});
  ASSERT_EQ(world.size(), depth);
  EXPECT_NEAR(world[depth - 1][12], kStep * double(depth - 1), 1e-6 * double(depth));
  EXPECT_EQ(world[depth - 1][13], 0.0);
  // At the middle key the morph target is fully on: z = 1 for every vertex, within the largest vertex error the
  // compressor measured on the frames a loader shows (the middle key among them).
  const std::vector<double> x = evaluator.trajectories(evaluator.instances()[0], {scene::Pose{0, 0.5, -1}});
  const double tolerance = report.primitives[0].max_error * (1 + 1e-6);
  ASSERT_GT(tolerance, 0.0);
  ASSERT_LT(tolerance, 0.01);  // the default target: 0.05 % rmse of a 23-unit diagonal, the largest error within 4x
  for (size_t v = 0; v < 3; ++v) EXPECT_NEAR(x[v * 3 + 2], 1.0, tolerance) << "vertex " << v;

  const DecompressReport plain = decompress_file(tmp.file("chain.tdct.glb"), tmp.file("chain.plain.glb"), {});
  EXPECT_EQ(plain.primitives_decoded, 1u);
}

TEST(Hostile, SkinOverATwentyThousandJointChainEvaluates) {
  const size_t depth = 20000;
  const Document doc = chain_document(depth, true);
  const scene::SceneEvaluator evaluator(doc);
  ASSERT_EQ(evaluator.instances().size(), 1u);
  // Every joint of the chain moves the skinned vertices; only the weights channel has keys.
  EXPECT_EQ(evaluator.driving_times(0, evaluator.instances()[0]), (std::vector<double>{0, 0.5, 1}));
  // Vertex i is bound to joint i, whose world translation is (i + 1) kStep along x; the inverse bind matrices
  // default to identity.
  const std::vector<double> x = evaluator.trajectories(evaluator.instances()[0], {scene::Pose{}});
  EXPECT_NEAR(x[0], kStep, 1e-12);
  EXPECT_NEAR(x[3], 1.0 + 2 * kStep, 1e-12);
  EXPECT_NEAR(x[6], 3 * kStep, 1e-12);
  // The root's lever reaches the farthest skinned vertex: (1 + 2 kStep, 0, 0) from the root's origin (kStep, 0, 0).
  const scene::SceneEvaluator::Reach reach = evaluator.reach(scene::Pose{});
  EXPECT_NEAR(reach.lever[0], 1.0 + kStep, 1e-12);
}

// reach() with a factor per instance (the keyed-track coder passes 1 / each primitive's diagonal): the levers
// scale by it, and scale[n] is the largest factor among the instances n moves, on the root too (every joint of
// the chain is an ancestor of the skinned vertices' joints).
TEST(Hostile, ReachScalesEachInstancesDisplacements) {
  const size_t depth = 20000;
  const scene::SceneEvaluator evaluator(chain_document(depth, true));
  const scene::SceneEvaluator::Reach plain = evaluator.reach(scene::Pose{});
  const scene::SceneEvaluator::Reach scaled = evaluator.reach(scene::Pose{}, {2.5});
  EXPECT_NEAR(scaled.lever[0], 2.5 * plain.lever[0], 1e-12);
  EXPECT_EQ(plain.scale[0], 1.0);
  EXPECT_EQ(scaled.scale[0], 2.5);
  EXPECT_EQ(scaled.scale[1], 2.5);
}

TEST(Hostile, LeversOfADeepChainOverAThousandVerticesAreBoundedLinearly) {
  // 1,000 vertices under 100,000 ancestors: the exact per-vertex walk would take 1e8 steps, so reach() bounds
  // each lever by its subtree's vertex box. The bound is never below the exact lever, and at most the box's
  // diagonal above it.
  const size_t depth = 100000, vertices = 1000;
  Document doc = chain_document(depth, false);
  std::vector<float> positions(vertices * 3), zeros(vertices * 3, 0.0f);
  for (size_t v = 0; v < vertices; ++v) {
    positions[v * 3] = float(v % 10);
    positions[v * 3 + 1] = float(v / 10 % 10);
    positions[v * 3 + 2] = float(v / 100);
  }
  json& primitive = doc.json["meshes"][0]["primitives"][0];
  primitive["attributes"]["POSITION"] = add_float_accessor(doc, positions.data(), vertices, "VEC3", true, true);
  primitive["targets"][0]["POSITION"] = add_float_accessor(doc, zeros.data(), vertices, "VEC3", true, true);
  const scene::SceneEvaluator evaluator(doc);
  const scene::SceneEvaluator::Reach reach = evaluator.reach(scene::Pose{});
  const std::vector<scene::Matrix4> world = evaluator.world_matrices(scene::Pose{});
  const std::vector<double> x = evaluator.trajectories(evaluator.instances()[0], {scene::Pose{}});
  const double diagonal = std::sqrt(3.0 * 81.0);
  for (size_t n : {size_t(0), depth / 2, depth - 1}) {
    double exact = 0;
    for (size_t v = 0; v < vertices; ++v)
      exact = std::max(exact, std::sqrt(std::pow(x[v * 3] - world[n][12], 2) + std::pow(x[v * 3 + 1] - world[n][13], 2) +
                                        std::pow(x[v * 3 + 2] - world[n][14], 2)));
    EXPECT_GE(reach.lever[n], exact - 1e-9) << "nodes[" << n << "]";
    EXPECT_LE(reach.lever[n], exact + diagonal) << "nodes[" << n << "]";
  }
  // The bound scales with the instance's factor as the exact lever does.
  const scene::SceneEvaluator::Reach scaled = evaluator.reach(scene::Pose{}, {0.5});
  for (size_t n : {size_t(0), depth / 2, depth - 1}) {
    EXPECT_NEAR(scaled.lever[n], 0.5 * reach.lever[n], 1e-9 * reach.lever[n]) << "nodes[" << n << "]";
    EXPECT_EQ(scaled.scale[n], 0.5) << "nodes[" << n << "]";
  }
}

}  // namespace
}  // namespace tdct::gltf
