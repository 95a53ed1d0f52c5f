// Format 2.0 vertex ranges: streams of 1, 2, 4 and explicitly placed ranges round-trip; a decode of the first
// vertices (a level of detail) reads only the substreams of the ranges it needs and the others' affine map shares;
// every job count gives the same bits.
#include <gtest/gtest.h>

#include <cstring>
#include <thread>
#include <vector>

#include "codec_test_util.h"
#include "tdct_encoder.h"
#include "testgen/animation_generator.h"

namespace {

tdct::MeshSequence sequence(uint32_t vertices, uint32_t frames) {
  tdct::testgen::GeneratorOptions o;
  o.kind = tdct::testgen::Kind::ArticulatedLimbs;
  o.target_vertices = vertices;
  o.frames = frames;
  o.seed = 11;
  return tdct::testgen::generate(o);
}

tdct::EncoderParams params() {
  tdct::EncoderParams p = tdct::default_preset();
  p.clusters = 6;
  p.step_mode = tdct::StepMode::Fixed;
  p.step_relative = 2e-4;
  p.max_layers = 4;
  return p;
}

tdct::EncodeResult encode(const tdct::MeshSequence& seq, const tdct::EncoderParams& p) {
  tdct::EncoderInput input;
  input.positions = &seq;
  return tdct::encode(input, p);
}

uint32_t range_count_of(const std::vector<uint8_t>& stream) {
  tdct::format::Header h;
  EXPECT_EQ(tdct::parse_header(stream.data(), stream.size(), h), TDCT_OK);
  return h.range_count;
}

// Runs every job on its own thread (tdct_run_jobs_function).
void run_on_threads(void*, tdct_job_function job, void* context, uint32_t count) {
  std::vector<std::thread> threads;
  for (uint32_t i = 0; i < count; ++i) threads.emplace_back(job, context, i);
  for (std::thread& t : threads) t.join();
}

// Decodes every frame of the first `vertices` vertices (0: all) of a stream of seq with `jobs` jobs on threads.
int decode(const std::vector<uint8_t>& stream, const tdct::MeshSequence& seq, uint32_t vertices, uint32_t jobs,
           std::vector<float>& out) {
  const tdct_parallel_options parallel = {jobs, run_on_threads, nullptr};
  return tdct_test::decode_positions(stream, stream.size(), seq.frame(0), seq.vertex_count, seq.frame_count, out,
                                     /*max_layers=*/0, vertices, &parallel);
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

TEST(Ranges, StreamsOfOneTwoAndFourRangesRoundTrip) {
  auto seq = sequence(600, 40);
  const uint32_t V = seq.vertex_count;
  struct Plan {
    uint32_t max_ranges;
    std::vector<uint32_t> starts;
    uint32_t expected_ranges;
  } plans[] = {{1, {}, 1}, {2, {}, 2}, {4, {}, 4}, {4, {7, V / 3, V / 3 + 1, V - 5}, 5}};
  for (bool predict : {false, true})
    for (const Plan& plan : plans) {
      tdct::EncoderParams p = params();
      p.coefficient_prediction = predict;
      p.min_range_vertices = 100;
      p.max_ranges = plan.max_ranges;
      p.range_starts = plan.starts;
      auto r = encode(seq, p);
      EXPECT_EQ(range_count_of(r.stream), plan.expected_ranges);
      std::vector<float> out;
      ASSERT_EQ(decode(r.stream, seq, 0, 1, out), TDCT_OK);
      EXPECT_TRUE(same_bits(out, r.decoded[0])) << "the encoder's decoded values are the decoder's";
      EXPECT_LT(r.stats.rmse_percent, 0.05);
    }
}

// The claim under test: a level decode (vertex_count at a range boundary) needs only its ranges' substreams and the
// other ranges' layer-0 substreams (for their affine map shares). Every substream of layers 1.. of the other ranges
// is zeroed in a copy; the level still decodes bit-identically to the intact stream's level, while a full decode
// of the copy is rejected (the zeroed bytes are checked wherever they are needed).
TEST(Ranges, ALevelDecodeReadsOnlyTheSubstreamsItNeeds) {
  auto seq = sequence(600, 40);
  const uint32_t V = seq.vertex_count;
  tdct::EncoderParams p = params();
  const uint32_t level0 = V / 5, level1 = V / 2;
  p.range_starts = {level0, level1};
  auto r = encode(seq, p);
  ASSERT_EQ(range_count_of(r.stream), 3u);
  tdct_stream_info info;
  ASSERT_EQ(tdct_read_info(r.stream.data(), r.stream.size(), &info), TDCT_OK);
  ASSERT_GE(info.layer_count, 2u);

  for (uint32_t needed : {1u, 2u}) {
    const uint32_t vertices = needed == 1 ? level0 : level1;
    std::vector<uint8_t> damaged = r.stream;
    for (uint32_t j = 1; j < info.layer_count; ++j)
      for (uint32_t range = needed; range < 3; ++range) {
        const auto [offset, size] = tdct_test::substream_bytes(r.stream, j, range);
        ASSERT_GT(size, 0u);
        std::memset(damaged.data() + offset, 0, size);
      }
    ASSERT_NE(damaged, r.stream);
    for (uint32_t jobs : {1u, 2u}) {
      std::vector<float> intact, level;
      ASSERT_EQ(decode(r.stream, seq, vertices, jobs, intact), TDCT_OK);
      ASSERT_EQ(decode(damaged, seq, vertices, jobs, level), TDCT_OK) << "level " << needed;
      EXPECT_TRUE(same_bits(intact, level)) << "level " << needed;
      // The level is the full decode's first vertices.
      std::vector<float> full;
      ASSERT_EQ(decode(r.stream, seq, 0, jobs, full), TDCT_OK);
      for (uint32_t f = 0; f < seq.frame_count; ++f)
        ASSERT_EQ(0, std::memcmp(&full[size_t(f) * V * 3], &intact[size_t(f) * vertices * 3],
                                 size_t(vertices) * 12));
      // One vertex more needs the next range: the zeroed bytes are then read and rejected.
      std::vector<float> more;
      EXPECT_EQ(decode(damaged, seq, vertices + 1, jobs, more), TDCT_ERROR_CORRUPT);
      EXPECT_EQ(decode(damaged, seq, 0, jobs, more), TDCT_ERROR_CORRUPT);
    }
  }
  // The other ranges' layer-0 substreams hold map shares every level needs: damaging one fails the first level.
  std::vector<uint8_t> damaged = r.stream;
  const auto [offset, size] = tdct_test::substream_bytes(r.stream, 0, 2);
  damaged[offset + size / 2] ^= 0x40;
  std::vector<float> out;
  EXPECT_EQ(decode(damaged, seq, level0, 1, out), TDCT_ERROR_CORRUPT);
}

TEST(Ranges, EveryJobCountGivesTheSameBits) {
  auto seq = sequence(2000, 30);
  for (bool predict : {false, true}) {
    tdct::EncoderParams p = params();
    p.coefficient_prediction = predict;
    p.min_range_vertices = 256;
    p.max_ranges = 5;
    p.block_length = 8;
    auto r = encode(seq, p);
    ASSERT_EQ(range_count_of(r.stream), 5u);
    for (uint32_t vertices : {0u, 333u, seq.vertex_count / 5 * 2}) {
      std::vector<float> reference;
      ASSERT_EQ(decode(r.stream, seq, vertices, 1, reference), TDCT_OK);
      if (vertices == 0) EXPECT_TRUE(same_bits(reference, r.decoded[0]));
      for (uint32_t jobs : {2u, 3u, 4u, 7u}) {
        std::vector<float> out;
        ASSERT_EQ(decode(r.stream, seq, vertices, jobs, out), TDCT_OK);
        EXPECT_TRUE(same_bits(out, reference)) << jobs << " jobs, " << vertices << " vertices";
      }
    }
  }
}

}  // namespace
