// End-to-end codec behaviour: recovery of synthetic motion, rate-distortion, determinism, decoder options.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <stdexcept>

#include "codec_test_util.h"
#include "tdct_encoder.h"
#include "testgen/animation_generator.h"

namespace {

using tdct::EncoderParams;
using tdct::StepMode;
using tdct::testgen::Kind;

tdct::MeshSequence make(Kind kind, uint32_t vertices, uint32_t frames, std::vector<uint32_t>* labels = nullptr) {
  tdct::testgen::GeneratorOptions o;
  o.kind = kind;
  o.target_vertices = vertices;
  o.frames = frames;
  o.seed = 11;
  return tdct::testgen::generate(o, labels);
}

tdct::EncodeResult encode(const tdct::MeshSequence& seq, const EncoderParams& params) {
  tdct::EncoderInput input;
  input.positions = &seq;
  return tdct::encode(input, params);
}

EncoderParams fixed_step(double relative, uint32_t clusters = 8) {
  EncoderParams p = tdct::default_preset();
  p.clusters = clusters;
  p.step_mode = StepMode::Fixed;
  p.step_relative = relative;
  return p;
}

// Purity: the share of vertices whose cluster's majority ground-truth group is their own.
double purity(const std::vector<uint32_t>& labels, const std::vector<uint32_t>& truth) {
  std::map<uint32_t, std::map<uint32_t, size_t>> counts;
  for (size_t i = 0; i < labels.size(); ++i) counts[labels[i]][truth[i]]++;
  size_t agree = 0;
  for (auto& cluster : counts) {
    size_t best = 0;
    for (auto& group : cluster.second) best = std::max(best, group.second);
    agree += best;
  }
  return double(agree) / double(labels.size());
}

TEST(Codec, RecoversPiecewiseAffineMotion) {
  std::vector<uint32_t> truth;
  auto seq = make(Kind::PiecewiseAffine, 600, 40, &truth);
  uint32_t groups = 0;
  for (uint32_t l : truth) groups = std::max(groups, l + 1);
  EncoderParams p = tdct::default_preset();
  p.clusters = groups;
  p.step_mode = StepMode::Fixed;
  p.step_relative = 1e-5;
  p.affine_bits = 24;
  auto r = encode(seq, p);
  EXPECT_GE(purity(r.labels, truth), 0.97);
  EXPECT_LT(r.stats.max_error_percent, 2e-3);
  // With a cluster per group the prediction explains the motion: residual spectra cost far less than the
  // same motion coded without prediction (K = 1 cannot follow four different maps).
  p.clusters = 1;
  auto single = encode(seq, p);
  EXPECT_LT(r.stats.coefficient_bytes * 4, single.stats.coefficient_bytes);
}

TEST(Codec, ErrorFallsAsBitsGrow) {
  auto seq = make(Kind::ArticulatedLimbs, 800, 48);
  double previous_error = 1e30;
  size_t previous_bytes = 0;
  for (double step : {4e-3, 1e-3, 2.5e-4, 6e-5}) {
    auto r = encode(seq, fixed_step(step));
    EXPECT_LT(r.stats.rmse, previous_error) << "step " << step;
    EXPECT_GT(r.stream.size(), previous_bytes) << "step " << step;
    previous_error = r.stats.rmse;
    previous_bytes = r.stream.size();
  }
}

TEST(Codec, DecoderReproducesTheEncoderReconstructionBitExactly) {
  auto seq = make(Kind::ClothWave, 500, 30);
  auto r = encode(seq, tdct::default_preset());
  std::vector<float> out;
  ASSERT_EQ(tdct_test::decode_positions(r.stream, r.stream.size(), seq.frame(0), seq.vertex_count, seq.frame_count, out),
            TDCT_OK);
  ASSERT_EQ(out.size(), r.decoded[0].size());
  EXPECT_EQ(0, std::memcmp(out.data(), r.decoded[0].data(), out.size() * sizeof(float)));
  EXPECT_NEAR(tdct_test::mean_rmse(seq, out), r.stats.rmse, 1e-12);
}

TEST(Codec, SameInputSameBytes) {
  auto seq = make(Kind::FacialBlendShapes, 700, 25);
  for (const char* preset : {"paper", "default"}) {
    EncoderParams p;
    ASSERT_TRUE(tdct::preset_by_name(preset, &p));
    EXPECT_EQ(encode(seq, p).stream, encode(seq, p).stream) << preset;
  }
}

TEST(Codec, TargetErrorIsMet) {
  auto seq = make(Kind::TwistingBar, 900, 40);
  for (double target : {0.03, 0.01, 0.003}) {
    EncoderParams p = tdct::default_preset();
    p.target_rmse_percent = target;
    auto r = encode(seq, p);
    EXPECT_LE(r.stats.rmse_percent, target * 1.001) << target;
    EXPECT_GT(r.stats.rmse_percent, target * 0.3) << "rate control far too conservative at " << target;
  }
}

TEST(Codec, TargetBitrateIsMet) {
  auto seq = make(Kind::ArticulatedLimbs, 3000, 40);
  for (double bpfv : {1.0, 3.0, 8.0}) {
    EncoderParams p = tdct::default_preset();
    p.clusters = 8;  // keeps the side information below the smallest target
    p.step_mode = StepMode::TargetBpfv;
    p.target_bpfv = bpfv;
    auto r = encode(seq, p);
    double achieved = 8.0 * r.stream.size() / (double(seq.vertex_count) * seq.frame_count);
    EXPECT_LE(achieved, bpfv) << bpfv;
    EXPECT_GT(achieved, 0.7 * bpfv) << bpfv;
  }
}

TEST(Codec, BlocksAndLayersDecodeConsistently) {
  auto seq = make(Kind::RigidParts, 400, 70);
  for (uint32_t block : {0u, 1u, 16u, 32u, 69u}) {
    EncoderParams p = fixed_step(2e-4);
    p.block_length = block;
    auto r = encode(seq, p);
    EXPECT_LT(r.stats.rmse_percent, 0.05) << "block " << block;
  }
}

// Progressive transmission: every layer boundary lowers the rmse (the mean over frames of the per-frame rmse,
// METRICS.md), for every generated kind, with the default preset and the paper preset.
TEST(Codec, RmseFallsAtEveryLayerBoundary) {
  for (Kind kind : tdct::testgen::all_kinds()) {
    auto seq = make(kind, 600, 90);
    for (EncoderParams p : {tdct::default_preset(), tdct::paper_preset()}) {
      auto r = encode(seq, p);
      tdct_test::expect_rmse_falls_at_every_layer(
          r.stream, seq, [&](const std::vector<float>& out) { return tdct_test::mean_rmse(seq, out); },
          tdct::testgen::kind_name(kind));
    }
  }
}

// Rate control and layer merging decide on errors the encoder computes from its quantised spectra instead of
// decoding each trial (and it throws if the stream it keeps decodes to another rmse). Here: block lengths with a
// short last block, coefficient prediction and a normal channel, each at the target; the reported rmse is the
// decoder's and every layer prefix is no worse than the one before.
TEST(Codec, EncoderErrorsAreTheDecodersAtEveryLayer) {
  for (Kind kind : {Kind::ArticulatedLimbs, Kind::ClothWave}) {
    auto seq = make(kind, 500, 75);
    tdct::DirectionSequence normals;
    normals.channel_type = 1;
    normals.values.resize(seq.positions.size());
    for (size_t i = 0; i + 2 < seq.positions.size(); i += 3) {
      const float* x = &seq.positions[i];
      double len = std::sqrt(double(x[0]) * x[0] + double(x[1]) * x[1] + double(x[2]) * x[2]) + 1e-9;
      for (int a = 0; a < 3; ++a) normals.values[i + a] = float(x[a] / len);
    }
    for (uint32_t block : {0u, 16u})  // 16: five blocks, the last of 10 frames
      for (bool with_normals : {false, true}) {
        EncoderParams p = tdct::default_preset();
        p.auto_tune = false;
        p.block_length = block;
        p.target_rmse_percent = 0.03;
        tdct::EncoderInput input;
        input.positions = &seq;
        if (with_normals) input.directions.push_back(&normals);
        tdct::EncodeResult r;
        ASSERT_NO_THROW(r = tdct::encode(input, p)) << tdct::testgen::kind_name(kind) << " block " << block;
        std::vector<float> positions(r.decoded[0]);
        EXPECT_NEAR(r.stats.rmse, tdct_test::mean_rmse(seq, positions), 1e-12 * r.stats.rmse);
        EXPECT_LE(r.stats.rmse_percent, p.target_rmse_percent);
        if (with_normals) continue;  // decode_positions() takes single-channel streams
        tdct_test::expect_rmse_falls_at_every_layer(
            r.stream, seq, [&](const std::vector<float>& out) { return tdct_test::mean_rmse(seq, out); },
            std::string(tdct::testgen::kind_name(kind)) + " block " + std::to_string(block));
      }
  }
}

// On meshes above a thousand vertices the search over K and the block length compares candidates built on a
// vertex sample; the candidate it picks is then coded on every vertex, exactly as if it had been configured.
TEST(Codec, SampledSearchCodesItsChoiceAsIfConfigured) {
  for (Kind kind : {Kind::ArticulatedLimbs, Kind::ClothWave}) {
    auto seq = make(kind, 2500, 40);
    ASSERT_GT(seq.vertex_count, 2048u);  // sampled every second vertex or sparser
    EncoderParams searched = tdct::default_preset();
    auto r = encode(seq, searched);
    EncoderParams configured = searched;
    configured.auto_tune = false;
    configured.clusters = r.stats.clusters;
    configured.block_length = r.stats.block_length == seq.frame_count - 1 ? 0 : r.stats.block_length;
    configured.affine_bits = r.stats.affine_bits;
    configured.transform = r.stats.position_transform == tdct::format::kTransformCodedBasis ? tdct::Transform::CodedBasis
                                                                                           : tdct::Transform::Dct;
    auto direct = encode(seq, configured);
    EXPECT_EQ(r.stream, direct.stream) << tdct::testgen::kind_name(kind) << " K " << r.stats.clusters << " block "
                                       << r.stats.block_length;
  }
}

TEST(Codec, FrameRangesDeltasAndStridesMatchTheFullDecode) {
  auto seq = make(Kind::ArticulatedLimbs, 300, 20);
  auto r = encode(seq, fixed_step(1e-4));
  const uint32_t V = seq.vertex_count;
  tdct_stream_info info;
  ASSERT_EQ(tdct_read_info(r.stream.data(), r.stream.size(), &info), TDCT_OK);
  std::vector<uint8_t> scratch(size_t(info.scratch_size));
  // Frames 5..11 as deltas into an interleaved buffer with 16-byte vertex stride.
  const uint32_t first = 5, count = 7;
  std::vector<float> out(size_t(count) * V * 4, -1.0f);
  tdct_channel_buffers io = {};
  io.base = seq.frame(0);
  io.output = out.data();
  io.output_size = out.size() * sizeof(float);
  io.output_vertex_stride = 16;
  tdct_decode_options o = {};
  o.first_frame = first;
  o.frame_count = count;
  o.output_deltas = 1;
  ASSERT_EQ(tdct_decode(r.stream.data(), r.stream.size(), &o, &io, 1, scratch.data(), scratch.size()), TDCT_OK);
  for (uint32_t f = 0; f < count; ++f)
    for (uint32_t v = 0; v < V; ++v) {
      for (int a = 0; a < 3; ++a) {
        float full = r.decoded[0][(size_t(first + f) * V + v) * 3 + a];
        ASSERT_EQ(out[(size_t(f) * V + v) * 4 + a], full - seq.frame(0)[v * 3 + a]);
      }
      ASSERT_EQ(out[(size_t(f) * V + v) * 4 + 3], -1.0f);  // the padding lane is untouched
    }
  // A buffer that ends inside the last vertex is refused (the last vertex's padding lane is not needed).
  io.output_size -= 5;
  EXPECT_EQ(tdct_decode(r.stream.data(), r.stream.size(), &o, &io, 1, scratch.data(), scratch.size()),
            TDCT_ERROR_BUFFER_TOO_SMALL);
  // Too little scratch is refused.
  io.output_size += 5;
  EXPECT_EQ(tdct_decode(r.stream.data(), r.stream.size(), &o, &io, 1, scratch.data(), scratch.size() - 1),
            TDCT_ERROR_BUFFER_TOO_SMALL);
}

TEST(Codec, NormalChannelRoundTrips) {
  auto seq = make(Kind::TwistingBar, 400, 24);
  // Per-vertex "normals": the normalised offset from the frame's centroid, a smooth unit vector field.
  tdct::DirectionSequence normals;
  normals.channel_type = 1;
  normals.values.resize(seq.positions.size());
  for (uint32_t f = 0; f < seq.frame_count; ++f)
    for (uint32_t v = 0; v < seq.vertex_count; ++v) {
      const float* x = seq.frame(f) + v * 3;
      double len = std::sqrt(double(x[0]) * x[0] + double(x[1]) * x[1] + double(x[2]) * x[2]) + 1e-9;
      for (int a = 0; a < 3; ++a) normals.values[(size_t(f) * seq.vertex_count + v) * 3 + a] = float(x[a] / len);
    }
  tdct::EncoderInput input;
  input.positions = &seq;
  input.directions.push_back(&normals);
  EncoderParams p = fixed_step(1e-4);
  p.normal_step = 1.0 / 512;
  auto r = tdct::encode(input, p);
  ASSERT_EQ(r.decoded.size(), 2u);
  double worst = 0;
  for (size_t i = 0; i < normals.values.size(); ++i)
    worst = std::max(worst, std::fabs(double(r.decoded[1][i]) - normals.values[i]));
  EXPECT_LT(worst, 0.02);
}

TEST(Codec, EdgeCases) {
  // One vertex, no triangles, more clusters than vertices.
  tdct::MeshSequence one;
  one.vertex_count = 1;
  one.frame_count = 5;
  for (int f = 0; f < 5; ++f) one.positions.insert(one.positions.end(), {0.1f * f, 1.0f, -0.5f * f});
  auto r = encode(one, tdct::default_preset());
  EXPECT_LT(r.stats.max_error_percent, 0.5);
  // One frame: nothing to code but the header.
  tdct::MeshSequence still = make(Kind::ClothWave, 200, 1);
  auto s = encode(still, tdct::paper_preset());
  EXPECT_EQ(s.stats.max_error, 0.0);
  // Two frames; a flat mesh (all z equal) with the 3-ring fits.
  auto flat = make(Kind::ClothWave, 300, 2);
  for (uint32_t v = 0; v < flat.vertex_count; ++v) flat.positions[v * 3 + 2] = 0.0f;
  auto t = encode(flat, tdct::paper_preset());
  EXPECT_TRUE(std::isfinite(t.stats.rmse));
  // All vertices at one point.
  tdct::MeshSequence point = make(Kind::ClothWave, 200, 3);
  for (uint32_t v = 0; v < point.vertex_count; ++v)
    for (int a = 0; a < 3; ++a) point.positions[v * 3 + a] = 2.0f;
  EXPECT_TRUE(std::isfinite(encode(point, tdct::default_preset()).stats.rmse));
}

TEST(Codec, BadInputIsRejectedWithAMessage) {
  auto seq = make(Kind::ClothWave, 200, 4);
  auto nan = seq;
  nan.positions[17] = std::nanf("");
  EXPECT_THROW(encode(nan, tdct::default_preset()), std::invalid_argument);
  auto bad_index = seq;
  bad_index.triangles[4] = seq.vertex_count;
  EXPECT_THROW(encode(bad_index, tdct::default_preset()), std::invalid_argument);
  auto short_positions = seq;
  short_positions.positions.pop_back();
  EXPECT_THROW(encode(short_positions, tdct::default_preset()), std::invalid_argument);
  EncoderParams p = tdct::default_preset();
  p.clusters = 0;
  EXPECT_THROW(encode(seq, p), std::invalid_argument);
}

}  // namespace

namespace {

TEST(Codec, VertexPrefixDecodesExactlyTheFirstVerticesOfTheFullDecode) {
  auto seq = make(Kind::ClothWave, 600, 24);
  auto r = encode(seq, fixed_step(1e-4));
  tdct_stream_info info;
  ASSERT_EQ(tdct_read_info(r.stream.data(), r.stream.size(), &info), TDCT_OK);
  std::vector<uint8_t> scratch(size_t(info.scratch_size));
  const uint32_t V = seq.vertex_count;
  for (uint32_t n : {1u, 37u, 256u, 257u, V}) {
    std::vector<float> out(size_t(n) * seq.frame_count * 3);
    tdct_channel_buffers io = {};
    io.base = seq.frame(0);
    io.output = out.data();
    io.output_size = out.size() * sizeof(float);
    tdct_decode_options o = {};
    o.vertex_count = n;
    ASSERT_EQ(tdct_decode(r.stream.data(), r.stream.size(), &o, &io, 1, scratch.data(), scratch.size()), TDCT_OK);
    for (uint32_t f = 0; f < seq.frame_count; ++f)
      ASSERT_EQ(0, std::memcmp(&out[size_t(f) * n * 3], &r.decoded[0][size_t(f) * V * 3], size_t(n) * 12)) << n;
  }
  tdct_decode_options too_many = {};
  too_many.vertex_count = V + 1;
  std::vector<float> out(size_t(V + 1) * seq.frame_count * 3);
  tdct_channel_buffers io = {};
  io.base = seq.frame(0);
  io.output = out.data();
  io.output_size = out.size() * sizeof(float);
  EXPECT_EQ(tdct_decode(r.stream.data(), r.stream.size(), &too_many, &io, 1, scratch.data(), scratch.size()),
            TDCT_ERROR_INVALID_ARGUMENT);
}

}  // namespace
