// Repeated frames of vertex caches (repeated_frames.h): merged into the first target like them, the weights showing
// the kept ones, the animation drawn the same; left alone wherever targets may be driven by index.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <unistd.h>

#include "common/metrics.h"
#include "compare.h"
#include "gltf/accessor.h"
#include "gltf/document.h"
#include "gltf/morph_sequence_writer.h"
#include "gltf_util.h"
#include "repeated_frames.h"
#include "tdct_gltf.h"
#include "testgen/animation_generator.h"

namespace {

namespace fs = std::filesystem;
using namespace tdct::gltf;
using nlohmann::json;

fs::path scratch_dir() {
  fs::path d = fs::temp_directory_path() / ("tdct_repeat_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// A generated clip of `frames` frames played `loops` times, then the rest pose once more: frame 0, the clip's
// frames 1..F-1 `loops` times over, frame 0.
tdct::MeshSequence looped(tdct::testgen::Kind kind, uint32_t frames, uint32_t loops) {
  tdct::testgen::GeneratorOptions o;
  o.kind = kind;
  o.target_vertices = 400;
  o.frames = frames;
  const tdct::MeshSequence clip = tdct::testgen::generate(o);
  tdct::MeshSequence s = clip;
  const size_t frame_floats = size_t(clip.vertex_count) * 3;
  s.positions.assign(clip.positions.begin(), clip.positions.begin() + frame_floats);
  for (uint32_t l = 0; l < loops; ++l)
    s.positions.insert(s.positions.end(), clip.positions.begin() + frame_floats, clip.positions.end());
  s.positions.insert(s.positions.end(), clip.positions.begin(), clip.positions.begin() + frame_floats);
  s.frame_count = uint32_t(s.positions.size() / frame_floats);
  return s;
}

size_t target_count(const Document& doc) { return doc.json["meshes"][0]["primitives"][0]["targets"].size(); }

// The positions the document's animation shows, through compare (animated form, A's key times).
tdct::compare::CompareReport compare_docs(const Document& a, const Document& b, const std::string& name) {
  const fs::path dir = scratch_dir();
  save(a, (dir / (name + ".a.glb")).string());
  save(b, (dir / (name + ".b.glb")).string());
  return tdct::compare::compare_files((dir / (name + ".a.glb")).string(), (dir / (name + ".b.glb")).string());
}

TEST(RepeatedFrames, ALoopBakedTwiceKeepsOneLoopAndShowsTheSameFrames) {
  const tdct::MeshSequence s = looped(tdct::testgen::Kind::ClothWave, 20, 2);  // 1 + 19 + 19 + 1 frames
  ASSERT_EQ(s.frame_count, 40u);
  const Document input = build_morph_sequence_document(s, 30);
  Document doc = input;
  doc.json["meshes"][0]["extras"]["targetNames"][20] = "second loop, first frame";
  doc.json["nodes"][0]["weights"] = std::vector<float>(39, 0.0f);
  const RepeatedFrames r = merge_repeated_frames(doc, 0.0);  // exact repeats
  EXPECT_EQ(r.meshes, 1u);
  EXPECT_EQ(r.merged, 19u);   // the second loop
  EXPECT_EQ(r.dropped, 1u);   // the rest pose at the end
  EXPECT_EQ(r.removed_accessors, 20u + 1u);  // 20 target accessors, the weights output replaced by its copy
  ASSERT_EQ(target_count(doc), 19u);
  // Names follow the kept targets; mesh.weights shrinks with them.
  EXPECT_EQ(doc.json["meshes"][0]["extras"]["targetNames"].size(), 19u);
  EXPECT_EQ(doc.json["meshes"][0]["extras"]["targetNames"][0], "f1");
  EXPECT_EQ(doc.json["meshes"][0]["weights"].size(), 19u);
  EXPECT_EQ(doc.json["nodes"][0]["weights"].size(), 19u);  // node.weights too
  // Key 20 (frame 20 = the clip's frame 1 again) now shows target 0; the last key shows the base.
  const json& sampler = doc.json["animations"][0]["samplers"][0];
  const std::vector<float> weights = read_accessor_floats(doc, int(sampler["output"].get<int64_t>()));
  ASSERT_EQ(weights.size(), 40u * 19u);
  for (size_t t = 0; t < 19; ++t) {
    EXPECT_EQ(weights[20 * 19 + t], t == 0 ? 1.0f : 0.0f);
    EXPECT_EQ(weights[39 * 19 + t], 0.0f);
  }
  // Every shown frame is the input's, exactly.
  const auto cmp = compare_docs(input, doc, "loop");
  EXPECT_EQ(cmp.animated.overall.max_percent, 0.0);
  EXPECT_GT(cmp.animated.overall.vertex_frames, 0u);
}

TEST(RepeatedFrames, CompressCodesOneLoopAndMeetsTheTarget) {
  const tdct::MeshSequence s = looped(tdct::testgen::Kind::ArticulatedLimbs, 24, 3);
  const Document input = build_morph_sequence_document(s, 30);
  auto compressed = [&](bool merge, CompressReport* report) {
    Document doc = input;
    CompressOptions o;
    o.merge_repeated_frames = merge;
    *report = compress_document(doc, o);
    return doc;
  };
  CompressReport merged_report, kept_report;
  const Document merged = compressed(true, &merged_report);
  const Document kept = compressed(false, &kept_report);
  EXPECT_EQ(merged_report.repeated_frames.merged, 46u);
  EXPECT_EQ(merged_report.repeated_frames.dropped, 1u);
  EXPECT_EQ(kept_report.repeated_frames.merged + kept_report.repeated_frames.dropped, 0u);
  ASSERT_EQ(merged_report.primitives.size(), 1u);
  EXPECT_EQ(merged_report.primitives[0].frames, 24u);  // the base and one loop
  EXPECT_EQ(kept_report.primitives[0].frames, 71u);  // 1 + 3 x 23 + 1
  // Fewer bytes for the same animation, within the default target as compare measures it against the input.
  EXPECT_LT(merged_report.output_bytes, kept_report.output_bytes * 6 / 10);
  const auto cmp = compare_docs(input, merged, "compressed");
  EXPECT_LE(cmp.animated.overall.rmse_percent, 1.02 * 0.05);
  EXPECT_GT(cmp.animated.overall.rmse_percent, 0.5 * 0.05);
}

TEST(RepeatedFrames, NearRepeatsMergeOnlyWithinTheTolerance) {
  tdct::MeshSequence s = looped(tdct::testgen::Kind::ClothWave, 20, 2);
  // The second loop moved by 1e-3 of the diagonal in x: a repeat within 0.2 %, not within 0.05 %.
  const double diagonal = tdct::metrics::bbox_diagonal(s.frame(0), s.vertex_count);
  for (uint32_t f = 20; f < 39; ++f)
    for (uint32_t v = 0; v < s.vertex_count; ++v) s.frame(f)[v * 3] += float(1e-3 * diagonal);
  Document loose = build_morph_sequence_document(s, 30), tight = loose;
  EXPECT_EQ(merge_repeated_frames(loose, 0.2).merged, 19u);
  EXPECT_EQ(merge_repeated_frames(tight, 0.05).merged, 0u);
  EXPECT_EQ(target_count(tight), 38u);  // only the rest pose at the end goes (exactly the base)
}

TEST(RepeatedFrames, TargetsThatMayBeDrivenByIndexStay) {
  const tdct::MeshSequence s = looped(tdct::testgen::Kind::ClothWave, 20, 2);
  {  // weights that blend two targets: blend shapes, not frames
    Document doc = build_morph_sequence_document(s, 30);
    const json& sampler = doc.json["animations"][0]["samplers"][0];
    std::vector<float> w = read_accessor_floats(doc, int(sampler["output"].get<int64_t>()));
    const size_t T = target_count(doc);
    w[5 * T + 4] = 0.5f;
    w[5 * T + 5] = 0.5f;
    doc.json["animations"][0]["samplers"][0]["output"] = add_float_accessor(doc, w.data(), w.size(), "SCALAR", true, false);
    EXPECT_EQ(merge_repeated_frames(doc, 0.0).merged, 0u);
    EXPECT_EQ(target_count(doc), T);
  }
  {  // fewer than kMinFrameTargets targets
    const tdct::MeshSequence short_clip = looped(tdct::testgen::Kind::ClothWave, 6, 2);  // 12 targets
    Document doc = build_morph_sequence_document(short_clip, 30);
    EXPECT_EQ(merge_repeated_frames(doc, 0.0).merged, 0u);
  }
  {  // no animation drives them
    Document doc = build_morph_sequence_document(s, 30);
    doc.json.erase("animations");
    EXPECT_EQ(merge_repeated_frames(doc, 0.0).merged, 0u);
  }
  {  // the sampler also drives another mesh's node: its weights could not follow
    Document doc = build_morph_sequence_document(s, 30);
    doc.json["nodes"].push_back({{"name", "other"}});
    const size_t other = doc.json["nodes"].size() - 1;
    doc.json["scenes"][0]["nodes"].push_back(other);
    doc.json["animations"][0]["channels"].push_back({{"sampler", 0}, {"target", {{"node", other}, {"path", "weights"}}}});
    EXPECT_EQ(merge_repeated_frames(doc, 0.0).merged, 0u);
  }
  {  // CUBICSPLINE keys carry tangents
    Document doc = build_morph_sequence_document(s, 30);
    doc.json["animations"][0]["samplers"][0]["interpolation"] = "CUBICSPLINE";
    EXPECT_EQ(merge_repeated_frames(doc, 0.0).merged, 0u);
  }
  {  // an extension that could name accessors
    Document doc = build_morph_sequence_document(s, 30);
    doc.json["extensionsUsed"] = json::array({"KHR_animation_pointer"});
    const RepeatedFrames r = merge_repeated_frames(doc, 0.0);
    EXPECT_TRUE(r.skipped_unknown_extension);
    EXPECT_EQ(r.merged, 0u);
  }
}

}  // namespace
