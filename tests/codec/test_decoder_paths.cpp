// The decoder's alternative paths give exactly tdct_decode()'s output: coefficients kept in the output buffers
// (the small scratch of tdct_decode_scratch_size()), reconstruction split into jobs run serially or on threads,
// every job count; and the small scratch is refused where the outputs cannot hold the coefficients.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <thread>
#include <vector>

#include "tdct_decoder.h"
#include "tdct_encoder.h"
#include "testgen/animation_generator.h"

namespace {

using tdct::testgen::Kind;

struct Encoded {
  tdct::MeshSequence seq;
  tdct::DirectionSequence normals;
  tdct::EncodeResult result;
};

// Positions (and, with `with_normals`, a normal channel) of a generated animation, fixed step.
Encoded encode(Kind kind, uint32_t vertices, uint32_t frames, uint32_t block_length, bool predict_coefficients,
               bool with_normals) {
  Encoded e;
  tdct::testgen::GeneratorOptions o;
  o.kind = kind;
  o.target_vertices = vertices;
  o.frames = frames;
  o.seed = 5;
  e.seq = tdct::testgen::generate(o);
  tdct::EncoderParams p = tdct::default_preset();
  p.clusters = 8;
  p.step_mode = tdct::StepMode::Fixed;
  p.step_relative = 2e-4;
  p.block_length = block_length;
  p.coefficient_prediction = predict_coefficients;
  p.max_layers = 4;
  tdct::EncoderInput input;
  input.positions = &e.seq;
  if (with_normals) {
    e.normals.channel_type = 1;
    e.normals.values.resize(e.seq.positions.size());
    for (uint32_t f = 0; f < e.seq.frame_count; ++f)
      for (uint32_t v = 0; v < e.seq.vertex_count; ++v) {
        const float* x = e.seq.frame(f) + v * 3;
        const double len = std::sqrt(double(x[0]) * x[0] + double(x[1]) * x[1] + double(x[2]) * x[2]) + 1e-9;
        for (int a = 0; a < 3; ++a)
          e.normals.values[(size_t(f) * e.seq.vertex_count + v) * 3 + a] = float(x[a] / len);
      }
    input.directions.push_back(&e.normals);
    p.normal_step = 1.0 / 512;
  }
  e.result = tdct::encode(input, p);
  return e;
}

void run_on_threads(void*, tdct_job_function job, void* context, uint32_t count) {
  std::vector<std::thread> threads;
  for (uint32_t i = 1; i < count; ++i) threads.emplace_back(job, context, i);
  job(context, 0);
  for (std::thread& t : threads) t.join();
}

// Runs the jobs in reverse order on the calling thread: the result must not depend on the order.
void run_backwards(void* user, tdct_job_function job, void* context, uint32_t count) {
  ++*static_cast<int*>(user);
  for (uint32_t i = count; i-- > 0;) job(context, i);
}

struct Outputs {
  std::vector<std::vector<float>> channels;
  std::vector<tdct_channel_buffers> io;
};

Outputs make_outputs(const Encoded& e, uint32_t frames) {
  Outputs o;
  const uint32_t count = e.normals.values.empty() ? 1 : 2;
  o.channels.resize(count);
  o.io.resize(count);
  for (uint32_t c = 0; c < count; ++c) {
    o.channels[c].assign(size_t(frames) * e.seq.vertex_count * 3, -7.0f);
    o.io[c] = {};
    o.io[c].base = c == 0 ? e.seq.frame(0) : e.normals.values.data();
    o.io[c].output = o.channels[c].data();
    o.io[c].output_size = o.channels[c].size() * sizeof(float);
  }
  return o;
}

// Decodes with tdct_decode and the info's scratch (the reference), then with the small scratch for 1..7 jobs,
// serially, backwards and on threads: every output must be identical.
void expect_all_paths_agree(const Encoded& e, const tdct_decode_options& options) {
  const std::vector<uint8_t>& stream = e.result.stream;
  tdct_stream_info info;
  ASSERT_EQ(tdct_read_info(stream.data(), stream.size(), &info), TDCT_OK);
  const uint32_t frames = options.frame_count ? options.frame_count : info.frame_count - options.first_frame;
  Outputs reference = make_outputs(e, frames);
  std::vector<uint8_t> big(static_cast<size_t>(info.scratch_size));
  ASSERT_EQ(tdct_decode(stream.data(), stream.size(), &options, reference.io.data(), uint32_t(reference.io.size()),
                        big.data(), big.size()),
            TDCT_OK);
  if (options.first_frame == 0 && options.frame_count == 0 && options.max_layers == 0 && !options.output_deltas)
    for (size_t c = 0; c < reference.channels.size(); ++c)
      ASSERT_EQ(reference.channels[c], e.result.decoded[c]) << "the encoder's reconstruction, channel " << c;

  for (uint32_t jobs = 1; jobs <= 7; jobs += 2) {
    for (int runner = 0; runner < 3; ++runner) {
      Outputs out = make_outputs(e, frames);
      uint64_t need = 0;
      ASSERT_EQ(tdct_decode_scratch_size(stream.data(), stream.size(), &options, out.io.data(),
                                         uint32_t(out.io.size()), jobs, &need),
                TDCT_OK);
      EXPECT_LT(need, info.scratch_size + (jobs - 1) * TDCT_JOB_SCRATCH_BYTES(info.block_length))
          << "all frames, packed outputs: the coefficients live in the output";
      std::vector<uint8_t> small(static_cast<size_t>(need));
      int calls = 0;
      tdct_parallel_options parallel = {jobs, runner == 0 ? nullptr : runner == 1 ? run_backwards : run_on_threads,
                                        &calls};
      ASSERT_EQ(tdct_decode_parallel(stream.data(), stream.size(), &options, out.io.data(), uint32_t(out.io.size()),
                                     small.data(), small.size(), &parallel),
                TDCT_OK);
      if (runner == 1 && jobs > 1) EXPECT_EQ(calls, 1);
      for (size_t c = 0; c < out.channels.size(); ++c)
        ASSERT_EQ(out.channels[c], reference.channels[c]) << jobs << " jobs, runner " << runner << ", channel " << c;
      // One byte less is refused.
      EXPECT_EQ(tdct_decode_parallel(stream.data(), stream.size(), &options, out.io.data(), uint32_t(out.io.size()),
                                     small.data(), small.size() - 1, &parallel),
                TDCT_ERROR_BUFFER_TOO_SMALL);
      // The big scratch with jobs: the coefficients stay in the scratch, same output.
      if (runner == 2) {
        Outputs kept = make_outputs(e, frames);
        std::vector<uint8_t> large(size_t(info.scratch_size + (jobs - 1) * TDCT_JOB_SCRATCH_BYTES(info.block_length)));
        ASSERT_EQ(tdct_decode_parallel(stream.data(), stream.size(), &options, kept.io.data(),
                                       uint32_t(kept.io.size()), large.data(), large.size(), &parallel),
                  TDCT_OK);
        for (size_t c = 0; c < kept.channels.size(); ++c) ASSERT_EQ(kept.channels[c], reference.channels[c]);
      }
    }
  }
}

TEST(DecoderPaths, WholeSequenceBlockEqualsTdctDecode) {
  const Encoded e = encode(Kind::ArticulatedLimbs, 900, 41, 0, true, false);
  tdct_decode_options o = {};
  expect_all_paths_agree(e, o);
  o.output_deltas = 1;
  o.first_frame = 1;
  expect_all_paths_agree(e, o);
}

TEST(DecoderPaths, ShortBlocksUnpredictedEqualTdctDecode) {
  // 16-frame blocks and a shorter last block, coefficients coded unpredicted.
  const Encoded e = encode(Kind::TwistingBar, 700, 45, 16, false, false);
  tdct_decode_options o = {};
  expect_all_paths_agree(e, o);
  o.max_layers = 1;  // a progressive prefix
  expect_all_paths_agree(e, o);
}

TEST(DecoderPaths, TwoChannelsEqualTdctDecode) {
  const Encoded e = encode(Kind::ClothWave, 500, 30, 16, true, true);
  tdct_decode_options o = {};
  o.output_deltas = 1;
  expect_all_paths_agree(e, o);
}

TEST(DecoderPaths, SmallScratchIsAboutTheSideInformation) {
  // Peak memory = output + O(V): the scratch holds labels, maps, end-of-block counts, the basis and one chunk per
  // job, far less than the coefficients (the size of the output) that tdct_read_info's scratch holds.
  const Encoded e = encode(Kind::ArticulatedLimbs, 2000, 121, 0, true, false);
  const std::vector<uint8_t>& stream = e.result.stream;
  tdct_stream_info info;
  ASSERT_EQ(tdct_read_info(stream.data(), stream.size(), &info), TDCT_OK);
  Outputs out = make_outputs(e, info.frame_count);
  uint64_t one = 0, two = 0, four = 0;
  ASSERT_EQ(tdct_decode_scratch_size(stream.data(), stream.size(), nullptr, out.io.data(), 1, 1, &one), TDCT_OK);
  ASSERT_EQ(tdct_decode_scratch_size(stream.data(), stream.size(), nullptr, out.io.data(), 1, 2, &two), TDCT_OK);
  ASSERT_EQ(tdct_decode_scratch_size(stream.data(), stream.size(), nullptr, out.io.data(), 1, 4, &four), TDCT_OK);
  const double output = double(out.io[0].output_size);
  // Beyond the one job's fixed-size workspace, under a tenth of the output (here: labels, maps, end-of-block counts).
  EXPECT_LT(double(one - TDCT_JOB_SCRATCH_BYTES(info.block_length)), 0.1 * output);
  EXPECT_GT(double(info.scratch_size), output);
  // Each job beyond the first adds the same workspace, within the documented bound.
  EXPECT_EQ(four - one, 3 * (two - one));
  EXPECT_LE(two - one, TDCT_JOB_SCRATCH_BYTES(info.block_length));
}

TEST(DecoderPaths, SmallScratchNeedsOutputsThatCanHoldTheCoefficients) {
  const Encoded e = encode(Kind::TwistingBar, 400, 33, 16, false, false);
  const std::vector<uint8_t>& stream = e.result.stream;
  tdct_stream_info info;
  ASSERT_EQ(tdct_read_info(stream.data(), stream.size(), &info), TDCT_OK);
  const uint32_t V = info.vertex_count, F = info.frame_count;
  auto needs = [&](const tdct_decode_options* o, const tdct_channel_buffers& io) {
    uint64_t n = 0;
    EXPECT_EQ(tdct_decode_scratch_size(stream.data(), stream.size(), o, &io, 1, 1, &n), TDCT_OK);
    return n;
  };
  std::vector<float> out(size_t(F) * V * 4, 0.0f);
  tdct_channel_buffers io = {};
  io.base = e.seq.frame(0);
  io.output = out.data();
  io.output_size = size_t(F) * V * 12;
  EXPECT_LT(needs(nullptr, io), info.scratch_size);
  // Padded vertices, a frame range, a vertex prefix, an output over the base: the coefficients stay in the scratch.
  tdct_channel_buffers padded = io;
  padded.output_vertex_stride = 16;
  padded.output_size = out.size() * sizeof(float);
  EXPECT_GE(needs(nullptr, padded), info.scratch_size);
  tdct_decode_options part = {};
  part.first_frame = 2;
  EXPECT_GE(needs(&part, io), info.scratch_size);
  part = {};
  part.frame_count = F - 1;
  EXPECT_GE(needs(&part, io), info.scratch_size);
  part = {};
  part.vertex_count = V / 2;
  EXPECT_GE(needs(&part, io), info.scratch_size);
  std::vector<float> aliased(size_t(F) * V * 3);
  std::memcpy(aliased.data() + size_t(V) * 3, e.seq.frame(0), size_t(V) * 12);  // base = frame 1's slot
  tdct_channel_buffers over = io;
  over.base = aliased.data() + size_t(V) * 3;
  over.output = aliased.data();
  EXPECT_GE(needs(nullptr, over), info.scratch_size);
  // ... and a decode given less than that is refused.
  std::vector<uint8_t> small(static_cast<size_t>(needs(nullptr, io)));
  EXPECT_EQ(tdct_decode(stream.data(), stream.size(), nullptr, &padded, 1, small.data(), small.size()),
            TDCT_ERROR_BUFFER_TOO_SMALL);
  // Base as frame 0 of the output itself (first_frame 0) is fine: frame 0 holds no coefficients.
  std::vector<float> shared(size_t(F) * V * 3);
  std::memcpy(shared.data(), e.seq.frame(0), size_t(V) * 12);
  tdct_channel_buffers self = io;
  self.base = shared.data();
  self.output = shared.data();
  const uint64_t n = needs(nullptr, self);
  EXPECT_LT(n, info.scratch_size);
  std::vector<uint8_t> s(static_cast<size_t>(n));
  ASSERT_EQ(tdct_decode(stream.data(), stream.size(), nullptr, &self, 1, s.data(), s.size()), TDCT_OK);
  EXPECT_EQ(shared, e.result.decoded[0]);
}

TEST(DecoderPaths, CorruptLayersAreRejectedWithTheSmallScratch) {
  Encoded e = encode(Kind::ArticulatedLimbs, 600, 25, 0, true, false);
  std::vector<uint8_t>& stream = e.result.stream;
  tdct_stream_info info;
  ASSERT_EQ(tdct_read_info(stream.data(), stream.size(), &info), TDCT_OK);
  Outputs out = make_outputs(e, info.frame_count);
  uint64_t need = 0;
  ASSERT_EQ(tdct_decode_scratch_size(stream.data(), stream.size(), nullptr, out.io.data(), 1, 2, &need), TDCT_OK);
  std::vector<uint8_t> small(static_cast<size_t>(need));
  stream[stream.size() - 3] ^= 0x5A;  // inside the last layer: its CRC fails
  tdct_parallel_options parallel = {2, run_on_threads, nullptr};
  EXPECT_EQ(tdct_decode_parallel(stream.data(), stream.size(), nullptr, out.io.data(), 1, small.data(), small.size(),
                                 &parallel),
            TDCT_ERROR_CORRUPT);
  // Many more jobs than vertex chunks: clamped, same output as one job.
  stream[stream.size() - 3] ^= 0x5A;
  ASSERT_EQ(tdct_decode_scratch_size(stream.data(), stream.size(), nullptr, out.io.data(), 1, 100000, &need), TDCT_OK);
  small.assign(size_t(need), 0);
  parallel.job_count = 100000;
  parallel.run_jobs = run_backwards;
  int calls = 0;
  parallel.user = &calls;
  ASSERT_EQ(tdct_decode_parallel(stream.data(), stream.size(), nullptr, out.io.data(), 1, small.data(), small.size(),
                                 &parallel),
            TDCT_OK);
  EXPECT_EQ(out.channels[0], e.result.decoded[0]);
}

}  // namespace
