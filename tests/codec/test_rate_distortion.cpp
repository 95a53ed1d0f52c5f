// The encoder's rate-distortion choices (issue 11): the model search (K, block length, affine or no prediction,
// coefficient prediction) keeps the smallest candidate at the target, and short or odd shapes of input encode.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "codec_test_util.h"
#include "tdct_encoder.h"
#include "tdct_format.h"
#include "testgen/animation_generator.h"

namespace {

using tdct::EncoderParams;
using tdct::StepMode;
using tdct::testgen::Kind;

tdct::MeshSequence make(Kind kind, uint32_t vertices, uint32_t frames) {
  tdct::testgen::GeneratorOptions o;
  o.kind = kind;
  o.target_vertices = vertices;
  o.frames = frames;
  o.seed = 5;
  return tdct::testgen::generate(o);
}

tdct::EncodeResult encode(const tdct::MeshSequence& seq, const EncoderParams& params) {
  tdct::EncoderInput input;
  input.positions = &seq;
  return tdct::encode(input, params);
}

// A few localised blend shapes keyed as morph targets: most vertices do not move in a given target, as in the
// Khronos morph samples, where the clusters' affine maps cost more than they save.
tdct::MeshSequence sparse_morph_targets(uint32_t targets) { return make(Kind::FacialBlendShapes, 900, targets + 1); }

// The decoder reproduces the encoder's reconstruction, bit for bit.
void expect_decodes_as_reported(const tdct::MeshSequence& seq, const tdct::EncodeResult& r) {
  std::vector<float> out;
  ASSERT_EQ(tdct_test::decode_positions(r.stream, r.stream.size(), seq.frame(0), seq.vertex_count, seq.frame_count, out),
            TDCT_OK);
  ASSERT_EQ(out.size(), r.decoded[0].size());
  EXPECT_EQ(0, std::memcmp(out.data(), r.decoded[0].data(), out.size() * sizeof(float)));
}

// The model the search chose, encoded alone (no search) at the same target.
EncoderParams alone(EncoderParams p, uint32_t clusters, uint32_t block_length, bool affine, uint32_t affine_bits = 0,
                    bool coded_basis = false) {
  p.auto_tune = false;
  p.transform = coded_basis ? tdct::Transform::CodedBasis : tdct::Transform::Dct;
  p.clusters = clusters;
  p.block_length = block_length;
  p.affine_prediction = affine;
  if (affine_bits) p.affine_bits = affine_bits;
  return p;
}

// A block length longer than the coded frames (2 morph targets, block 4) used to be reported to crash the
// converter: every predictor, K = 1 and K > 1, every step mode.
TEST(ModelChoice, BlockLongerThanTheCodedFramesEncodes) {
  const auto seq = sparse_morph_targets(2);
  for (uint32_t block : {3u, 4u, 4096u})
    for (uint32_t clusters : {1u, 4u})
      for (bool affine : {true, false})
        for (StepMode mode : {StepMode::TargetRmse, StepMode::TargetBpfv, StepMode::Fixed, StepMode::PaperEightBit}) {
          if (!affine && clusters > 1) continue;
          EncoderParams p = alone(tdct::default_preset(), clusters, block, affine);
          p.step_mode = mode;
          p.target_bpfv = 4.0;
          p.step_relative = 1e-4;
          const auto r = encode(seq, p);
          SCOPED_TRACE("block " + std::to_string(block) + ", K " + std::to_string(clusters) + ", affine " +
                       std::to_string(affine) + ", mode " + std::to_string(int(mode)));
          EXPECT_EQ(r.stats.block_length, 2u);  // clamped to the coded frames
          EXPECT_EQ(r.stats.position_predictor, affine ? tdct::format::kPredictAffine : tdct::format::kPredictNone);
          expect_decodes_as_reported(seq, r);
          if (mode == StepMode::TargetRmse) EXPECT_LE(r.stats.rmse_percent, p.target_rmse_percent * 1.001);
        }
}

// Without affine prediction the stream still recovers any motion at a fine step (the residual is the motion).
TEST(ModelChoice, UnpredictedModelRecoversMotionExactly) {
  for (Kind kind : {Kind::PiecewiseAffine, Kind::ClothWave}) {
    const auto seq = make(kind, 500, 12);
    EncoderParams p = alone(tdct::default_preset(), 1, 0, false);
    p.step_mode = StepMode::Fixed;
    p.step_relative = 1e-6;
    const auto r = encode(seq, p);
    EXPECT_EQ(r.stats.position_predictor, tdct::format::kPredictNone);
    EXPECT_LT(r.stats.max_error_percent, 1e-3) << tdct::testgen::kind_name(kind);
    expect_decodes_as_reported(seq, r);
  }
}

// The search sizes every model at the step that bounds its error by the target and keeps the first smallest; that
// model encoded alone gives the same stream, and the other kind of model encoded alone at the same target is not
// smaller.
TEST(ModelChoice, SearchKeepsTheSmallestCandidate) {
  struct Case {
    const char* name;
    tdct::MeshSequence seq;
    bool affine_expected;
  };
  std::vector<Case> cases;
  cases.push_back({"two sparse morph targets", sparse_morph_targets(2), false});
  cases.push_back({"piecewise affine motion, 40 frames", make(Kind::PiecewiseAffine, 1200, 40), true});
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const EncoderParams p = tdct::default_preset();
    const auto searched = encode(c.seq, p);
    const auto& tried = searched.stats.candidates;
    ASSERT_GE(tried.size(), 4u);
    size_t smallest = 0;
    for (size_t i = 1; i < tried.size(); ++i)
      if (tried[i].bytes < tried[smallest].bytes) smallest = i;
    // Both kinds of model were sized.
    EXPECT_TRUE(std::any_of(tried.begin(), tried.end(), [](const auto& t) { return t.affine; }));
    EXPECT_TRUE(std::any_of(tried.begin(), tried.end(), [](const auto& t) { return !t.affine; }));
    const auto& chosen = tried[smallest];
    EXPECT_EQ(searched.stats.clusters, chosen.clusters);
    EXPECT_EQ(searched.stats.block_length, chosen.block_length);
    EXPECT_EQ(searched.stats.position_predictor == tdct::format::kPredictAffine, chosen.affine);
    EXPECT_EQ(chosen.affine, c.affine_expected);
    EXPECT_EQ(searched.stats.affine_bits, chosen.affine_bits);
    const auto same = encode(c.seq, alone(p, chosen.clusters, chosen.block_length, chosen.affine, chosen.affine_bits,
                                          chosen.coded_basis));
    EXPECT_EQ(same.stream, searched.stream);
    // The best candidate of the other kind, alone.
    size_t other = tried.size();
    for (size_t i = 0; i < tried.size(); ++i)
      if (tried[i].affine != chosen.affine && (other == tried.size() || tried[i].bytes < tried[other].bytes)) other = i;
    ASSERT_LT(other, tried.size());
    const auto rival = encode(c.seq, alone(p, tried[other].clusters, tried[other].block_length, tried[other].affine,
                                           tried[other].affine_bits, tried[other].coded_basis));
    EXPECT_LE(rival.stats.rmse_percent, p.target_rmse_percent * 1.001);
    EXPECT_LE(searched.stats.rmse_percent, p.target_rmse_percent * 1.001);
    EXPECT_LT(searched.stream.size(), rival.stream.size());
    expect_decodes_as_reported(c.seq, searched);
  }
}

}  // namespace

namespace {

// Rate control (issue 11): a target error is reached within 5 % below it on every generated kind, short and long.
TEST(RateControl, TargetErrorIsReachedWithinFivePercent) {
  for (Kind kind : tdct::testgen::all_kinds())
    for (uint32_t frames : {3u, 40u})
      for (double target : {0.05, 0.01}) {
        const auto seq = make(kind, 700, frames);
        EncoderParams p = tdct::default_preset();
        p.target_rmse_percent = target;
        const auto r = encode(seq, p);
        SCOPED_TRACE(std::string(tdct::testgen::kind_name(kind)) + ", " + std::to_string(frames) + " frames, target " +
                     std::to_string(target));
        EXPECT_LE(r.stats.rmse_percent, target * 1.0001);
        if (r.stats.rate_control_note.empty()) {
          EXPECT_TRUE(r.stats.target_met);
          EXPECT_GE(r.stats.rmse_percent, 0.95 * target);
        } else {  // only when even the coarsest step is below the target (tiny motion)
          EXPECT_NE(r.stats.rate_control_note.find("smallest stream"), std::string::npos) << r.stats.rate_control_note;
        }
      }
}

// A target bpfv is reached within 10 % below it, or a note says the smallest stream is above it.
TEST(RateControl, TargetBpfvIsReachedWithinTenPercentOrReported) {
  const auto seq = make(Kind::ArticulatedLimbs, 2000, 30);
  for (double bpfv : {0.05, 1.0, 4.0}) {
    EncoderParams p = tdct::default_preset();
    p.clusters = 8;
    p.step_mode = StepMode::TargetBpfv;
    p.target_bpfv = bpfv;
    const auto r = encode(seq, p);
    const double reached = 8.0 * r.stream.size() / (double(seq.vertex_count) * seq.frame_count);
    if (r.stats.target_met) {
      EXPECT_LE(reached, bpfv) << bpfv;
      EXPECT_GE(reached, 0.9 * bpfv) << bpfv;
      EXPECT_TRUE(r.stats.rate_control_note.empty());
    } else {
      EXPECT_GT(reached, bpfv);
      EXPECT_NE(r.stats.rate_control_note.find("below the smallest stream"), std::string::npos) << r.stats.rate_control_note;
    }
  }
  EncoderParams tiny = tdct::default_preset();
  tiny.clusters = 8;
  tiny.step_mode = StepMode::TargetBpfv;
  tiny.target_bpfv = 0.001;  // below the side information alone
  EXPECT_FALSE(encode(seq, tiny).stats.target_met);
}

// --max-error: the cap is met closed loop (the outliers' trajectories re-quantised, the step made finer if needed)
// and the rmse target still holds.
TEST(RateControl, MaxErrorCapIsMet) {
  for (Kind kind : {Kind::ArticulatedLimbs, Kind::ClothWave, Kind::FacialBlendShapes}) {
    const auto seq = make(kind, 900, 30);
    EncoderParams p = tdct::default_preset();
    p.max_error_ratio = 0;
    const auto free = encode(seq, p);
    const double cap = 0.6 * free.stats.max_error_percent;
    p.max_error_percent = cap;
    const auto capped = encode(seq, p);
    SCOPED_TRACE(tdct::testgen::kind_name(kind));
    EXPECT_TRUE(capped.stats.max_error_met);
    EXPECT_TRUE(capped.stats.target_met);
    EXPECT_TRUE(capped.stats.rate_control_note.empty()) << capped.stats.rate_control_note;
    EXPECT_LE(capped.stats.max_error_percent, cap * 1.0001);
    EXPECT_LE(capped.stats.rmse_percent, p.target_rmse_percent * 1.0001);
    expect_decodes_as_reported(seq, capped);
    EXPECT_GT(capped.stats.refined_vertices, 0u);  // the outliers were re-quantised
  }
}

// Rate-distortion optimised quantisation (EncoderParams::rdo_lambda), measured on the real coder at one step and
// one model: it gives up error for bits as its cost says, so the squared error in steps^2 plus lambda x the coded
// bits is below the dead-zone quantiser's, with a smaller stream and a larger error.
TEST(RateDistortion, OptimisedQuantisationLowersTheLagrangianCost) {
  for (Kind kind : {Kind::ClothWave, Kind::TwistingBar, Kind::ArticulatedLimbs}) {
    const auto seq = make(kind, 2000, 60);
    EncoderParams p = alone(tdct::default_preset(), 16, 0, true);
    p.step_mode = StepMode::Fixed;
    p.step_relative = 0.002;
    p.max_error_ratio = 0;  // no outlier refinement: the quantisers alone
    const double lambda = p.rdo_lambda;
    ASSERT_GT(lambda, 0.0);
    auto cost = [&](double rdo_lambda, double* squared, size_t* bytes) {
      p.rdo_lambda = rdo_lambda;
      const auto r = encode(seq, p);
      std::vector<float> out;
      EXPECT_EQ(tdct_test::decode_positions(r.stream, r.stream.size(), seq.frame(0), seq.vertex_count, seq.frame_count, out),
                TDCT_OK);
      double sum = 0;
      for (size_t i = 0; i < out.size(); ++i) sum += (double(out[i]) - seq.positions[i]) * (double(out[i]) - seq.positions[i]);
      const double step = r.stats.position_step;
      *squared = sum / (step * step);
      *bytes = r.stream.size();
      return *squared + lambda * 8.0 * double(r.stream.size());
    };
    double squared_plain, squared_rdo;
    size_t bytes_plain, bytes_rdo;
    const double plain = cost(0, &squared_plain, &bytes_plain);
    const double rdo = cost(lambda, &squared_rdo, &bytes_rdo);
    SCOPED_TRACE(tdct::testgen::kind_name(kind));
    EXPECT_LT(rdo, plain);
    EXPECT_LT(bytes_rdo, bytes_plain);
    EXPECT_GT(squared_rdo, squared_plain);
  }
}

// At a target error the optimised quantiser keeps the dead-zone one's largest error (within 5 %, issue 11: the
// largest error within 4x the rmse); its stream is within 2 % of the dead-zone one's (a few kB streams, where its
// bit estimates are noisy, can come out a little larger: facial blend shapes 2986 against 2977 B).
TEST(RateDistortion, OptimisedQuantisationAtATargetKeepsTheLargestError) {
  for (Kind kind : tdct::testgen::all_kinds()) {
    const auto seq = make(kind, 2000, 60);
    EncoderParams p = tdct::default_preset();
    const auto optimised = encode(seq, p);
    p.rdo_lambda = 0;
    const auto plain = encode(seq, p);
    SCOPED_TRACE(tdct::testgen::kind_name(kind));
    EXPECT_LE(optimised.stats.max_error_percent, 1.05 * plain.stats.max_error_percent);
    EXPECT_LE(double(optimised.stream.size()), 1.02 * double(plain.stream.size()));
    EXPECT_LE(optimised.stats.rmse_percent, p.target_rmse_percent * 1.0001);
    expect_decodes_as_reported(seq, optimised);
  }
}

// A cap below what the finest step can reach is reported, not silently missed.
TEST(RateControl, UnreachableMaxErrorIsReported) {
  const auto seq = make(Kind::ClothWave, 400, 12);
  tdct::ShownFrames shown;
  std::vector<float> original(seq.positions.begin(), seq.positions.begin() + seq.vertex_count * 3);
  for (float& x : original) x += 1e-3f;  // the base the decoder has is off by 1e-3 on each axis
  shown.original_base = original.data();
  // Each target shown alone, and the rest pose twice (where nothing corrects the base's error).
  for (uint32_t s = 0; s < seq.frame_count + 1; ++s)
    for (uint32_t t = 0; t < seq.frame_count - 1; ++t) shown.weights.push_back(s == t ? 1.0f : 0.0f);
  tdct::EncoderInput input;
  input.positions = &seq;
  input.shown = &shown;
  EncoderParams p = tdct::default_preset();
  p.max_error_percent = 1e-4;
  const auto r = tdct::encode(input, p);
  EXPECT_FALSE(r.stats.max_error_met);
  EXPECT_FALSE(r.stats.rate_control_note.empty());
  // The base's own error is a floor: a target below it is reported with what was reached.
  EncoderParams q = tdct::default_preset();
  q.target_rmse_percent = 1e-5;
  const auto floor = tdct::encode(input, q);
  EXPECT_GT(floor.stats.error_floor_percent, 0.0);
  EXPECT_FALSE(floor.stats.target_met);
  EXPECT_NE(floor.stats.rate_control_note.find("below what the base mesh allows"), std::string::npos)
      << floor.stats.rate_control_note;
}

// The rmse rate control measures (tdct_encoder.h, ShownFrames): the larger of the key-frame form's (frame 0 with
// the base's own error, then each coded frame) and the shown blends' mean per-frame rmse, computed here from
// decoded positions independently of the encoder.
double shown_rmse(const tdct::MeshSequence& seq, const tdct::ShownFrames& shown, const std::vector<float>& decoded) {
  const uint32_t V = seq.vertex_count, T = seq.frame_count - 1;
  const size_t width = size_t(V) * 3;
  double coded = 0;
  for (uint32_t f = 0; f < seq.frame_count; ++f) {
    double sum = 0;
    for (size_t i = 0; i < width; ++i) {
      const double e = f == 0 ? double(seq.positions[i]) - double(shown.original_base[i])
                              : double(decoded[f * width + i]) - double(seq.positions[f * width + i]);
      sum += e * e;
    }
    coded += std::sqrt(sum / V);
  }
  coded /= seq.frame_count;
  const size_t S = shown.weights.size() / T;
  double blended = 0;
  for (size_t s = 0; s < S; ++s) {
    double base_weight = 1, sum = 0;
    for (uint32_t t = 0; t < T; ++t) base_weight -= shown.weights[s * T + t];
    for (size_t i = 0; i < width; ++i) {
      double e = base_weight * (double(seq.positions[i]) - double(shown.original_base[i]));
      for (uint32_t t = 0; t < T; ++t)
        e += shown.weights[s * T + t] * (double(decoded[(t + 1) * width + i]) - double(seq.positions[(t + 1) * width + i]));
      sum += e * e;
    }
    blended += std::sqrt(sum / V);
  }
  return std::max(coded, blended / double(S));
}

// Rate control and layer merging measure the shown frames from the quantised values without decoding each trial
// (the decoder's float operations): the reported error is the decoded stream's, the cap holds on it, and no
// layer prefix shows a larger error than a shorter one.
TEST(RateControl, ShownFramesMeasuredWithoutDecodingAreTheDecodedStreams) {
  for (Kind kind : {Kind::FacialBlendShapes, Kind::ClothWave}) {
    SCOPED_TRACE(tdct::testgen::kind_name(kind));
    const auto seq = make(kind, 1500, 20);
    const uint32_t T = seq.frame_count - 1;
    tdct::ShownFrames shown;
    std::vector<float> original(seq.positions.begin(), seq.positions.begin() + seq.vertex_count * 3);
    for (size_t i = 0; i < original.size(); ++i) original[i] += (i % 7 == 0 ? 2e-4f : -1e-4f);
    shown.original_base = original.data();
    // Blends of two neighbouring targets, as a linear weight track between keys shows them.
    for (uint32_t s = 0; s + 1 < T; ++s)
      for (float a : {0.25f, 0.75f})
        for (uint32_t t = 0; t < T; ++t) shown.weights.push_back(t == s ? 1 - a : t == s + 1 ? a : 0.0f);
    tdct::EncoderInput input;
    input.positions = &seq;
    input.shown = &shown;
    EncoderParams p = tdct::default_preset();
    p.max_error_percent = 0.15;
    const auto r = tdct::encode(input, p);
    expect_decodes_as_reported(seq, r);
    EXPECT_NEAR(shown_rmse(seq, shown, r.decoded[0]), r.stats.rmse, 1e-9 * r.stats.rmse);
    EXPECT_TRUE(r.stats.target_met) << r.stats.rate_control_note;
    EXPECT_LE(r.stats.rmse_percent, p.target_rmse_percent * 1.0001);
    if (r.stats.max_error_met) EXPECT_LE(r.stats.max_error_percent, p.max_error_percent * 1.0001);
    tdct_stream_info info;
    ASSERT_EQ(tdct_read_info(r.stream.data(), r.stream.size(), &info), TDCT_OK);
    ASSERT_GT(info.layer_count, 1u);
    tdct_test::expect_rmse_falls_at_every_layer(
        r.stream, seq, [&](const std::vector<float>& out) { return shown_rmse(seq, shown, out); }, "shown frames");
  }
}


// A grid whose left half stays still while the right half translates, coded with more clusters than motions: the
// clusters that share a motion predict its vertices equally well, so consecutive vertices of one motion share one
// label (a label change costs a cluster index, a repeat a fraction of a bit), however the segmentation split them.
TEST(ModelChoice, VerticesOfOneMotionRepeatThePreviousLabel) {
  const uint32_t W = 40, H = 40, F = 12;
  tdct::MeshSequence seq;
  seq.vertex_count = W * H;
  seq.frame_count = F;
  for (uint32_t f = 0; f < F; ++f)
    for (uint32_t y = 0; y < H; ++y)
      for (uint32_t x = 0; x < W; ++x) {
        const float dy = x >= W / 2 ? 0.02f * float(f) : 0.0f;
        for (float c : {float(x) / W, float(y) / H + dy, 0.1f * std::sin(float(x + y))}) seq.positions.push_back(c);
      }
  for (uint32_t y = 0; y + 1 < H; ++y)
    for (uint32_t x = 0; x + 1 < W; ++x) {
      const uint32_t v = y * W + x;
      for (uint32_t i : {v, v + 1, v + W, v + 1, v + W + 1, v + W}) seq.triangles.push_back(i);
    }
  for (uint32_t K : {3u, 6u}) {
    SCOPED_TRACE("K " + std::to_string(K));
    const auto r = encode(seq, alone(tdct::default_preset(), K, 0, true));
    expect_decodes_as_reported(seq, r);
    std::vector<uint32_t> used(K, 0);
    uint32_t changes = 0, pairs = 0;
    for (uint32_t v = 0; v < seq.vertex_count; ++v) {
      ++used[r.labels[v]];
      if (v % W != 0 && v % W != W / 2) {  // v and v - 1 in the same half of one row
        ++pairs;
        changes += r.labels[v] != r.labels[v - 1];
      }
    }
    EXPECT_GT(std::count_if(used.begin(), used.end(), [](uint32_t n) { return n > 0; }), 2);  // a motion was split
    EXPECT_EQ(pairs, H * (W - 2));
    EXPECT_EQ(changes, 0u);
  }
}

// Trajectories that are combinations of two temporal shapes that the DCT does not compact (pseudo-random steps, as
// in a cyclic capture whose frames are not smooth in time), with weights that vary across the mesh in no affine way:
// the search puts them on a coded basis (format 2.1), whose two leading components carry them, and the stream is
// far smaller than the DCT's at the same target; the decoder reproduces the encoder's reconstruction.
TEST(ModelChoice, SharedTemporalShapesGoOnACodedBasis) {
  const uint32_t W = 30, F = 48;
  tdct::MeshSequence seq;
  seq.vertex_count = W * W;
  seq.frame_count = F;
  std::vector<double> shape1(F), shape2(F);
  uint32_t state = 12345;
  auto next = [&] { state = state * 1664525u + 1013904223u; return double(state >> 8) / double(1u << 24) - 0.5; };
  for (uint32_t f = 1; f < F; ++f) {
    shape1[f] = next();
    shape2[f] = next();
  }
  for (uint32_t f = 0; f < F; ++f)
    for (uint32_t y = 0; y < W; ++y)
      for (uint32_t x = 0; x < W; ++x) {
        const double u = double(x) / (W - 1), v = double(y) / (W - 1);
        const double a = 0.05 * std::sin(3.0 * u) * std::cos(2.0 * v), b = 0.03 * u * u * v;
        seq.positions.push_back(float(u + a * shape1[f]));
        seq.positions.push_back(float(v + b * shape2[f]));
        seq.positions.push_back(float(0.1 * u * v + (a + b) * shape1[f] * 0.5));
      }
  for (uint32_t y = 0; y + 1 < W; ++y)
    for (uint32_t x = 0; x + 1 < W; ++x) {
      const uint32_t i = y * W + x;
      seq.triangles.insert(seq.triangles.end(), {i, i + 1, i + W + 1, i, i + W + 1, i + W});
    }
  EncoderParams p = tdct::default_preset();
  const auto searched = encode(seq, p);
  EXPECT_EQ(searched.stats.position_transform, tdct::format::kTransformCodedBasis);
  EXPECT_GT(searched.stats.basis_bytes, 0u);
  EXPECT_LE(searched.stats.rmse_percent, p.target_rmse_percent * 1.0001);
  EXPECT_EQ(searched.stream[5], tdct::format::kVersionMinorCodedBasis);
  expect_decodes_as_reported(seq, searched);
  p.transform = tdct::Transform::Dct;
  const auto dct = encode(seq, p);
  EXPECT_EQ(dct.stats.position_transform, tdct::format::kTransformDct);
  EXPECT_EQ(dct.stream[5], 0);  // without a coded basis the stream stays 2.0
  EXPECT_LE(dct.stats.rmse_percent, p.target_rmse_percent * 1.0001);
  EXPECT_LT(double(searched.stream.size()), 0.7 * double(dct.stream.size()));
}

// The search tries the chosen model's affine maps one and two bits coarser and keeps the smallest stream at the
// target; an explicit precision (search_affine_bits off, as --affine-bits sets it) is used as given.
TEST(ModelChoice, AffinePrecisionIsSearchedUnlessGiven) {
  const auto seq = make(Kind::PiecewiseAffine, 1200, 40);
  EncoderParams p = tdct::default_preset();
  const auto searched = encode(seq, p);
  std::vector<uint32_t> bits;
  for (const auto& c : searched.stats.candidates)
    if (c.affine && c.clusters == searched.stats.clusters && c.block_length == searched.stats.block_length &&
        !c.coded_basis)
      bits.push_back(c.affine_bits);
  std::sort(bits.begin(), bits.end());
  EXPECT_EQ(bits, (std::vector<uint32_t>{p.affine_bits - 2, p.affine_bits - 1, p.affine_bits}));
  EXPECT_GE(searched.stats.affine_bits, p.affine_bits - 2);
  EXPECT_LE(searched.stats.affine_bits, p.affine_bits);
  EXPECT_LE(searched.stats.rmse_percent, p.target_rmse_percent * 1.0001);
  // Each precision alone at the same target: the search's choice is not larger than any.
  for (uint32_t b : bits) {
    EncoderParams given = p;
    given.affine_bits = b;
    given.search_affine_bits = false;
    const auto r = encode(seq, given);
    EXPECT_EQ(r.stats.affine_bits, b);
    for (const auto& c : r.stats.candidates) EXPECT_EQ(c.affine_bits, b);
    if (b == searched.stats.affine_bits) {
      EXPECT_EQ(r.stream, searched.stream);
    }
  }
}

}  // namespace
