// The compress pipeline's stages (primitive_stages.h), the option policy (resolve_compress_options), the in-memory
// compress_document, serialisation without writing, and the metrics module, all on data built in memory: no file
// is read or written.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <set>

#include "common/metrics.h"
#include "gltf/accessor.h"
#include "gltf/document.h"
#include "gltf/morph_sequence_writer.h"
#include "gltf_util.h"
#include "primitive_stages.h"
#include "tdct_decoder.h"
#include "tdct_format.h"
#include "tdct_gltf.h"

namespace {

using namespace tdct::gltf;
using nlohmann::json;

// An n x n grid waving over `frames` frames (frame 0 flat).
tdct::MeshSequence wave(uint32_t n, uint32_t frames) {
  tdct::MeshSequence s;
  s.vertex_count = n * n;
  s.frame_count = frames;
  for (uint32_t f = 0; f < frames; ++f)
    for (uint32_t j = 0; j < n; ++j)
      for (uint32_t i = 0; i < n; ++i) {
        const float x = float(i) / float(n - 1), y = float(j) / float(n - 1);
        s.positions.insert(s.positions.end(), {x, y, f == 0 ? 0.0f : 0.1f * std::sin(6.2831853f * (x + float(f) / float(frames)))});
      }
  for (uint32_t j = 0; j + 1 < n; ++j)
    for (uint32_t i = 0; i + 1 < n; ++i) {
      const uint32_t a = j * n + i;
      s.triangles.insert(s.triangles.end(), {a, a + 1, a + n + 1, a, a + n + 1, a + n});
    }
  return s;
}

// The morph-target key-frame document import-obj writes, as parsed from its .glb (parsed JSON number types).
Document wave_document(uint32_t n = 12, uint32_t frames = 16) {
  const std::vector<uint8_t> glb = to_glb_bytes(build_morph_sequence_document(wave(n, frames), 24));
  return parse(glb.data(), glb.size(), "", "wave.glb");
}

json& first_primitive(Document& doc) { return doc.json["meshes"][0]["primitives"][0]; }

TEST(Stages, ReadMorphPrimitiveReadsBaseAndEveryTarget) {
  Document doc = wave_document(6, 5);
  const MorphPrimitive p = read_morph_primitive(doc, first_primitive(doc), "here");
  EXPECT_EQ(p.base.vertex_count, 36u);
  EXPECT_EQ(p.base.indices.size(), 5u * 5u * 2u * 3u);
  ASSERT_EQ(p.targets.position.size(), 4u);
  const tdct::MeshSequence s = wave(6, 5);
  for (uint32_t t = 0; t < 4; ++t)
    for (size_t i = 0; i < 36 * 3; ++i)
      EXPECT_NEAR(p.base.attributes.at("POSITION")[i] + p.targets.position[t][i], s.positions[(t + 1) * 108 + i], 1e-6);
  EXPECT_FALSE(p.has_normals);
}

TEST(Stages, ReadMorphPrimitiveNamesTheObjectWithNonFiniteValues) {
  Document doc = wave_document(4, 3);
  const json& acc = doc.json["accessors"][first_primitive(doc)["targets"][1]["POSITION"].get<size_t>()];
  const json& view = doc.json["bufferViews"][acc["bufferView"].get<size_t>()];
  float* values = reinterpret_cast<float*>(doc.buffers[0].data() + view.value("byteOffset", size_t(0)) +
                                           acc.value("byteOffset", size_t(0)));
  values[4] = NAN;
  try {
    read_morph_primitive(doc, first_primitive(doc), "meshes[0].primitives[0]");
    FAIL() << "NaN accepted";
  } catch (const ConvertError& e) {
    EXPECT_EQ(e.code, kExitBadInput);
    EXPECT_NE(std::string(e.what()).find("meshes[0].primitives[0] morph target POSITION contains NaN"), std::string::npos)
        << e.what();
  }
}

TEST(Stages, CodeBaseWithoutDracoIsTheInputAndWithDracoMapsEveryPointToAnInputVertex) {
  Document doc = wave_document(8, 4);
  const MorphPrimitive p = read_morph_primitive(doc, first_primitive(doc), "p");
  const CodedBase plain = code_base(p, nullptr);
  EXPECT_FALSE(plain.draco);
  EXPECT_EQ(plain.indices, p.base.indices);
  EXPECT_EQ(plain.positions, p.base.attributes.at("POSITION"));
  for (uint32_t v = 0; v < plain.point_to_input.size(); ++v) EXPECT_EQ(plain.point_to_input[v], v);

  DracoSettings settings = DracoSettings::from_budget();
  settings.position_bits = 14, settings.normal_bits = settings.tangent_bits = settings.texcoord_bits = 10;
  settings.weights_bits = 8;
  const CodedBase draco = code_base(p, &settings);
  ASSERT_TRUE(draco.draco);
  ASSERT_FALSE(draco.draco_output.bytes.empty());
  ASSERT_EQ(draco.positions.size(), draco.point_to_input.size() * 3);
  const std::vector<float>& input = p.base.attributes.at("POSITION");
  for (size_t q = 0; q < draco.point_to_input.size(); ++q) {
    ASSERT_LT(draco.point_to_input[q], p.base.vertex_count);
    for (int a = 0; a < 3; ++a)  // 14 bits over a unit extent
      EXPECT_NEAR(draco.positions[q * 3 + a], input[size_t(draco.point_to_input[q]) * 3 + a], 1.0 / (1 << 13));
  }
  EXPECT_EQ(draco.indices.size(), p.base.indices.size());
}

TEST(Stages, OrderLevelsPutsEveryPerPointArrayInLevelOrder) {
  Document doc = wave_document(16, 6);
  const MorphPrimitive p = read_morph_primitive(doc, first_primitive(doc), "p");
  const CodedBase before = code_base(p, nullptr);
  const LeveledBase leveled = order_levels(before, p, 3, 0.25);
  ASSERT_TRUE(leveled.has_levels());
  const uint32_t V = uint32_t(before.point_to_input.size());
  const std::vector<uint32_t>& order = leveled.plan.order.order;
  ASSERT_EQ(order.size(), V);
  for (uint32_t s = 0; s < V; ++s) {
    EXPECT_EQ(leveled.base.point_to_input[s], before.point_to_input[order[s]]);
    for (int a = 0; a < 3; ++a) EXPECT_EQ(leveled.base.positions[s * 3 + a], before.positions[size_t(order[s]) * 3 + a]);
  }
  // Without Draco the levels are renumbered too: level l only uses the first vertexCounts[l] stream vertices.
  const auto& counts = leveled.plan.order.vertex_counts;
  ASSERT_EQ(counts.size(), leveled.plan.level_indices.size());
  for (size_t l = 0; l < counts.size(); ++l)
    for (uint32_t i : leveled.plan.level_indices[l]) EXPECT_LT(i, counts[l]);
  // The full triangle list is the same set of triangles over the same input vertices.
  std::multiset<std::array<uint32_t, 3>> a, b;
  for (size_t t = 0; t < before.indices.size(); t += 3) {
    a.insert({before.point_to_input[before.indices[t]], before.point_to_input[before.indices[t + 1]],
              before.point_to_input[before.indices[t + 2]]});
    b.insert({leveled.base.point_to_input[leveled.base.indices[t]], leveled.base.point_to_input[leveled.base.indices[t + 1]],
              leveled.base.point_to_input[leveled.base.indices[t + 2]]});
  }
  EXPECT_EQ(a, b);
}

TEST(Stages, OrderLevelsLeavesATinyMeshAlone) {
  Document doc = wave_document(2, 3);  // two triangles: nothing coarser exists
  const MorphPrimitive p = read_morph_primitive(doc, first_primitive(doc), "p");
  const CodedBase before = code_base(p, nullptr);
  const LeveledBase leveled = order_levels(before, p, 3, 0.25);
  EXPECT_FALSE(leveled.has_levels());
  EXPECT_EQ(leveled.base.point_to_input, before.point_to_input);
  EXPECT_EQ(leveled.base.indices, before.indices);
}

TEST(Stages, BuildSequenceHasTheDecodedBaseThenTheInputFrames) {
  Document doc = wave_document(6, 4);
  const MorphPrimitive p = read_morph_primitive(doc, first_primitive(doc), "p");
  CodedBase base = code_base(p, nullptr);
  // A reversed point order and a shifted "decoded" base, to see each come through.
  std::reverse(base.point_to_input.begin(), base.point_to_input.end());
  const uint32_t V = uint32_t(base.point_to_input.size());
  for (uint32_t q = 0; q < V; ++q)
    for (int a = 0; a < 3; ++a)
      base.positions[q * 3 + a] = p.base.attributes.at("POSITION")[size_t(base.point_to_input[q]) * 3 + a] + 0.5f;
  const MotionSequence seq = build_sequence(p, base);
  ASSERT_EQ(seq.positions.frame_count, 4u);
  EXPECT_EQ(seq.channel_names, std::vector<std::string>{"POSITION"});
  EXPECT_EQ(seq.frame_targets, (std::vector<uint32_t>{0, 1, 2}));
  const tdct::MeshSequence input = wave(6, 4);
  for (uint32_t q = 0; q < V; ++q)
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(seq.positions.frame(0)[q * 3 + a], base.positions[q * 3 + a]);
      for (uint32_t f = 1; f < 4; ++f)
        EXPECT_NEAR(seq.positions.frame(f)[q * 3 + a], input.frame(f)[size_t(base.point_to_input[q]) * 3 + a], 1e-6);
    }
}

// The whole primitive through the stages, as compress_document runs them.
struct Coded {
  MorphPrimitive input;
  LeveledBase base;
  MotionSequence sequence;
  tdct::EncodeResult encoded;
};

Coded code_wave(bool level_order) {
  Document doc = wave_document(16, 8);
  Coded c;
  c.input = read_morph_primitive(doc, first_primitive(doc), "p");
  c.base = order_levels(code_base(c.input, nullptr), c.input, 3, 0.25);
  c.sequence = build_sequence(c.input, c.base.base);
  tdct::EncoderParams params = tdct::default_preset();
  params.auto_tune = false;
  params.clusters = 4;
  params.level_order = level_order;
  c.encoded = encode_motion(c.sequence, params, "p");
  return c;
}

TEST(Stages, EncodeMotionWritesTheLevelOrderFlagFromItsParameterOnly) {
  const Coded flagged = code_wave(true), plain = code_wave(false);
  ASSERT_GT(flagged.encoded.stream.size(), 8u);
  EXPECT_EQ(flagged.encoded.stream[7], tdct::format::kFlagLevelOrder);
  EXPECT_EQ(plain.encoded.stream[7], 0);
  // The flag changes nothing else.
  std::vector<uint8_t> unflagged = flagged.encoded.stream;
  unflagged[7] = 0;
  EXPECT_EQ(unflagged, plain.encoded.stream);
  tdct_stream_info info;
  EXPECT_EQ(tdct_read_info(flagged.encoded.stream.data(), flagged.encoded.stream.size(), &info), TDCT_OK);
}

TEST(Stages, EncodeMotionNamesThePrimitiveWhenTheEncoderRefuses) {
  Coded c = code_wave(false);
  tdct::EncoderParams params = tdct::default_preset();
  params.target_rmse_percent = -1;
  try {
    encode_motion(c.sequence, params, "meshes[3].primitives[1]");
    FAIL() << "a negative target was accepted";
  } catch (const ConvertError& e) {
    EXPECT_EQ(e.code, kExitBadInput);
    EXPECT_EQ(std::string(e.what()).rfind("meshes[3].primitives[1]: ", 0), 0u) << e.what();
  }
}

TEST(Stages, MeasureMotionIsMetricsRmseAndMaxOfWhatALoaderShows) {
  Coded c = code_wave(false);
  const uint32_t V = c.sequence.positions.vertex_count, F = c.sequence.positions.frame_count;
  // Replace the decoded frames by the exact input plus a known error: 0.01 along x on vertex 0 of frame 2.
  c.encoded.decoded[0] = c.sequence.positions.positions;
  for (uint32_t q = 0; q < V; ++q)  // frame 0 is compared with the input's base, which the decoded base is here
    for (int a = 0; a < 3; ++a)
      c.encoded.decoded[0][q * 3 + a] = c.input.base.attributes.at("POSITION")[size_t(c.base.base.point_to_input[q]) * 3 + a];
  c.encoded.decoded[0][(size_t(2) * V + 0) * 3] += 0.01f;
  const MotionError e = measure_motion(c.input, c.base.base, c.sequence, c.encoded);
  const double shown = double(c.encoded.decoded[0][size_t(2) * V * 3]) - double(c.sequence.positions.frame(2)[0]);
  EXPECT_NEAR(e.max_error, std::abs(shown), 1e-12);
  EXPECT_NEAR(e.rmse, std::abs(shown) / std::sqrt(double(V)) / F, 1e-12);
  EXPECT_NEAR(e.diagonal, std::sqrt(2.0), 1e-6);  // the flat unit grid of frame 0
}

TEST(Stages, WriteMotionExtensionLeavesTargetsWithoutDataAndStatesTheQuality) {
  Document doc = wave_document(16, 8);
  json& prim = first_primitive(doc);
  Coded c = code_wave(false);
  const MotionError error = measure_motion(c.input, c.base.base, c.sequence, c.encoded);
  write_motion_extension(doc, prim, c.base, c.sequence, c.encoded, error);
  const json& ext = prim["extensions"][kExtensionName];
  EXPECT_EQ(ext["channels"], json::array({"POSITION"}));
  EXPECT_EQ(ext["frameTargets"].size(), 7u);
  EXPECT_FALSE(ext["layerByteOffsets"].empty());
  EXPECT_EQ(ext["layerByteOffsets"].back().get<uint64_t>(), c.encoded.stream.size());
  EXPECT_NEAR(ext["quality"]["rmse"].get<double>(), error.rmse, 1e-5 * error.rmse);
  EXPECT_EQ(ext["lod"]["vertexCounts"].size(), c.base.plan.level_indices.size());
  for (const auto& t : prim["targets"]) EXPECT_FALSE(doc.json["accessors"][t["POSITION"].get<size_t>()].contains("bufferView"));
}

TEST(Options, TargetErrorIsSharedAndUnchosenTrackCapsFollowIt) {
  CompressOptions o;
  o.target_error_percent = 0.1;
  o.tracks.rotation_degrees = 0.3;
  o.track_caps_given.rotation = true;
  const CompressOptions r = resolve_compress_options(o);
  const TrackOptions defaults;
  EXPECT_DOUBLE_EQ(r.codec.target_rmse_percent, 0.1);
  EXPECT_DOUBLE_EQ(r.tracks.target_vertex_rmse_percent, 0.1);
  EXPECT_DOUBLE_EQ(r.tracks.rotation_degrees, 0.3);  // chosen: as given
  EXPECT_DOUBLE_EQ(r.tracks.translation_relative, defaults.translation_relative * 2);
  EXPECT_DOUBLE_EQ(r.tracks.scale_absolute, defaults.scale_absolute * 2);
  EXPECT_DOUBLE_EQ(r.tracks.weights_absolute, defaults.weights_absolute * 2);
  const CompressOptions again = resolve_compress_options(r);  // idempotent
  EXPECT_DOUBLE_EQ(again.tracks.translation_relative, r.tracks.translation_relative);
  EXPECT_DOUBLE_EQ(again.codec.target_rmse_percent, r.codec.target_rmse_percent);
  // Outside the error-target mode the caps are the defaults.
  CompressOptions fixed;
  fixed.codec.step_mode = tdct::StepMode::Fixed;
  fixed.codec.target_rmse_percent = 0.5;
  EXPECT_DOUBLE_EQ(resolve_compress_options(fixed).tracks.rotation_degrees, defaults.rotation_degrees);
}

TEST(CompressDocument, WorksInMemoryAndIsDeterministic) {
  Document a = wave_document(), b = wave_document();
  std::vector<CompressProgress> seen;
  CompressOptions options;
  options.progress = [&](const CompressProgress& p) { seen.push_back(p); };
  const CompressReport ra = compress_document(a, options);
  options.progress = nullptr;
  const CompressReport rb = compress_document(b, options);
  ASSERT_EQ(ra.primitives.size(), 1u);
  EXPECT_TRUE(ra.primitives[0].compressed);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].done, 1u);
  EXPECT_EQ(seen[0].total, 1u);
  const std::vector<uint8_t> glb = to_glb_bytes(a);
  EXPECT_EQ(ra.output_bytes, glb.size());
  EXPECT_EQ(ra.input_bytes, wave_document().source_bytes);
  EXPECT_LT(ra.output_bytes, ra.input_bytes);
  EXPECT_EQ(glb, to_glb_bytes(b));
  EXPECT_GT(ra.stages.encoder.rate_control + ra.stages.encoder.search + ra.stages.encoder.features, 0);
  // The result loads and decodes like a file would.
  Document loaded = parse(glb.data(), glb.size(), "", "out.glb");
  EXPECT_EQ(decode_extensions(loaded), 1u);
}

TEST(CompressDocument, ADocumentBuiltInMemoryGivesTheSameBytesAsItsParsedForm) {
  Document built = build_morph_sequence_document(wave(12, 16), 24);  // signed JSON integers, never parsed
  Document parsed = wave_document();
  compress_document(built, {});
  compress_document(parsed, {});
  EXPECT_EQ(to_glb_bytes(built), to_glb_bytes(parsed));
}

TEST(CompressDocument, RefusesWhatItCannotRewriteNamingTheDocument) {
  Document doc = wave_document(4, 3);
  doc.json["extensionsRequired"] = json::array({"EXT_meshopt_compression"});
  doc.json["extensionsUsed"] = doc.json["extensionsRequired"];
  try {
    compress_document(doc, {}, "upload.glb");
    FAIL();
  } catch (const ConvertError& e) {
    EXPECT_EQ(e.code, kExitUnsupported);
    EXPECT_EQ(std::string(e.what()).rfind("upload.glb: requires extension EXT_meshopt_compression", 0), 0u) << e.what();
  }
}

TEST(Serialize, GivesTheFilesSaveWritesWithoutWritingThem) {
  const Document doc = wave_document(4, 3);
  const std::string dir = "/nonexistent-folder-for-serialize-test";
  const std::vector<OutputFile> gltf = serialize(doc, dir + "/out.gltf");
  ASSERT_EQ(gltf.size(), 2u);  // the .bin first, then the JSON that names it
  EXPECT_EQ(gltf[0].path, dir + "/out.bin");
  EXPECT_EQ(gltf[1].path, dir + "/out.gltf");
  EXPECT_NE(gltf[1].bytes.find("\"uri\": \"out.bin\""), std::string::npos);
  const std::vector<OutputFile> glb = serialize(doc, dir + "/out.glb");
  ASSERT_EQ(glb.size(), 1u);
  const std::vector<uint8_t> bytes = to_glb_bytes(doc);
  EXPECT_EQ(glb[0].bytes, std::string(bytes.begin(), bytes.end()));
  // Never over the input, even though nothing is written yet (an existing file: this test's own executable).
  SaveOptions options;
  options.input_path = "/proc/self/exe";
  EXPECT_THROW(serialize(doc, "/proc/self/exe", options), Error);
}

TEST(Metrics, DiagonalRmseMaxAndKgFollowMetricsMd) {
  const float box[] = {0, 0, 0, 3, 4, 12, 1, 1, 1};
  EXPECT_DOUBLE_EQ(tdct::metrics::bbox_diagonal(box, 3), 13.0);
  // Strided (vertex-major trajectories): only every second point is frame 0.
  const double strided[] = {0, 0, 0, 9, 9, 9, 3, 4, 12, 9, 9, 9};
  EXPECT_DOUBLE_EQ(tdct::metrics::bbox_diagonal(strided, 2, 6), 13.0);
  EXPECT_EQ(tdct::metrics::bbox_diagonal(box, 0), 0.0);
  // Two vertices, two frames: frame 0 errors 3 and 4 (rmse sqrt(12.5)), frame 1 exact.
  tdct::metrics::PositionErrors e(2, 2);
  e.add(0, 9, 1);
  e.add(1, 0, 1);
  e.add(0, 16, 1);
  e.add(1, 0, 1);
  EXPECT_DOUBLE_EQ(e.rmse(), std::sqrt(12.5) / 2);
  EXPECT_DOUBLE_EQ(e.max_error(), 4.0);
  EXPECT_DOUBLE_EQ(e.kg_percent(), 100 * std::sqrt(25.0 / 4.0));
  EXPECT_EQ(tdct::metrics::PositionErrors::kg_percent(1, 0), 0.0);
}

}  // namespace
