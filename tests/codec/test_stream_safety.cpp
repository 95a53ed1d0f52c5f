// Untrusted streams: every truncated prefix, corrupted bytes, header fields out of range, and the golden
// streams frozen for format versions 1.0 (still decoded), 2.0 and 2.1 (what the encoder writes).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

#include "codec_test_util.h"
#include "tdct_encoder.h"
#include "tdct_header.h"
#include "testgen/animation_generator.h"

namespace {

tdct::MeshSequence small_sequence(uint32_t vertices = 150, uint32_t frames = 17) {
  tdct::testgen::GeneratorOptions o;
  o.kind = tdct::testgen::Kind::ArticulatedLimbs;
  o.target_vertices = vertices;
  o.frames = frames;
  return tdct::testgen::generate(o);
}

tdct::EncodeResult encode_small(const tdct::MeshSequence& seq, uint32_t block_length = 0,
                                std::vector<uint32_t> range_starts = {},
                                tdct::Transform transform = tdct::Transform::Dct) {
  tdct::EncoderParams p = tdct::default_preset();
  p.transform = transform;
  p.range_starts = std::move(range_starts);
  p.step_mode = tdct::StepMode::Fixed;
  p.step_relative = 2e-4;
  p.block_length = block_length;
  tdct::EncoderInput input;
  input.positions = &seq;
  return tdct::encode(input, p);
}

// One vertex range, and four (format 2.0: a prefix holds the layers whose every range's substream it holds); the DCT,
// and a coded basis (2.1: range 0's layer 0 carries it).
TEST(StreamSafety, EveryTruncatedPrefixDecodesCoarserOrFailsCleanly) {
  auto seq = small_sequence();
  for (uint32_t case_index = 0; case_index < 8; ++case_index) {
    const uint32_t block = case_index % 2 ? 5u : 0u;
    const bool ranged = case_index % 4 >= 2;
    const tdct::Transform transform = case_index >= 4 ? tdct::Transform::CodedBasis : tdct::Transform::Dct;
    auto r = encode_small(seq, block, ranged ? std::vector<uint32_t>{20, 64, 100} : std::vector<uint32_t>{}, transform);
    ASSERT_EQ(r.stats.position_transform, case_index >= 4 ? tdct::format::kTransformCodedBasis
                                                          : tdct::format::kTransformDct);
    tdct_stream_info full;
    ASSERT_EQ(tdct_read_info(r.stream.data(), r.stream.size(), &full), TDCT_OK);
    double previous_error = 1e30;
    uint32_t previous_layers = 0;
    for (size_t size = 0; size <= r.stream.size(); ++size) {
      // Copy into an exactly sized buffer so that ASan catches any read past the prefix.
      std::vector<uint8_t> prefix(r.stream.begin(), r.stream.begin() + long(size));
      std::vector<float> out;
      int result = tdct_test::decode_positions(prefix, size, seq.frame(0), seq.vertex_count, seq.frame_count, out);
      tdct_stream_info info;
      if (size < full.layer_end_offset[0]) {
        EXPECT_NE(result, TDCT_OK) << "size " << size;
        continue;
      }
      ASSERT_EQ(result, TDCT_OK) << "size " << size;
      ASSERT_EQ(tdct_read_info(prefix.data(), size, &info), TDCT_OK);
      for (float x : out) ASSERT_TRUE(std::isfinite(x));
      if (info.layers_available != previous_layers) {
        double error = tdct_test::mean_rmse(seq, out);
        EXPECT_LE(error, previous_error * (1 + 1e-6)) << "layers " << info.layers_available;
        previous_error = error;
        previous_layers = info.layers_available;
      }
    }
    EXPECT_EQ(previous_layers, full.layer_count);
    EXPECT_NEAR(previous_error, r.stats.rmse, 1e-12);
  }
}

TEST(StreamSafety, CorruptedBytesAreRejectedOrDecodeSafely) {
  auto seq = small_sequence();
  auto r = encode_small(seq, 0, {40, 90});
  uint64_t state = 1234;
  int rejected = 0;
  for (int trial = 0; trial < 600; ++trial) {
    std::vector<uint8_t> bad = r.stream;
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    size_t at = size_t(state >> 33) % bad.size();
    bad[at] ^= uint8_t(1u << ((state >> 20) % 8));
    std::vector<float> out;
    int result = tdct_test::decode_positions(bad, bad.size(), seq.frame(0), seq.vertex_count, seq.frame_count, out);
    if (result != TDCT_OK) ++rejected;
  }
  // Flips in the payload are caught by the layer CRCs; a few header flips (e.g. a step) still decode.
  EXPECT_GT(rejected, 500);
}

TEST(StreamSafety, RandomGarbageWithAValidLookingHeaderNeverCrashes) {
  auto seq = small_sequence();
  for (const std::vector<uint32_t>& ranges : {std::vector<uint32_t>{}, std::vector<uint32_t>{30, 60, 100}}) {
  auto r = encode_small(seq, 0, ranges);
  tdct_stream_info info;
  ASSERT_EQ(tdct_read_info(r.stream.data(), r.stream.size(), &info), TDCT_OK);
  uint64_t state = 77;
  std::vector<uint8_t> scratch(size_t(info.scratch_size));
  std::vector<float> out(size_t(seq.vertex_count) * seq.frame_count * 3);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<uint8_t> bad = r.stream;
    // Keep the header, scramble the payload, and fix the CRCs so that the garbage reaches the range decoder.
    tdct::format::Header h;
    ASSERT_EQ(tdct::parse_header(r.stream.data(), r.stream.size(), h), TDCT_OK);
    const size_t offset = h.payload_offset();
    for (size_t i = offset; i < bad.size(); ++i) {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      bad[i] = uint8_t(state >> 56);
    }
    tdct_test::fix_crcs(bad);
    tdct_channel_buffers io = {};
    io.base = seq.frame(0);
    io.output = out.data();
    io.output_size = out.size() * sizeof(float);
    int result = tdct_decode(bad.data(), bad.size(), nullptr, &io, 1, scratch.data(), scratch.size());
    EXPECT_TRUE(result == TDCT_OK || result == TDCT_ERROR_CORRUPT) << result;
  }
  }
}

TEST(StreamSafety, HeaderFieldsOutOfRangeAreRejected) {
  auto seq = small_sequence();
  auto r = encode_small(seq);
  struct Case {
    size_t offset;
    uint8_t value;
    int expected;
  } cases[] = {
      {0, 'X', TDCT_ERROR_UNSUPPORTED},   // magic
      {4, 3, TDCT_ERROR_UNSUPPORTED},     // major version
      {6, 1, TDCT_ERROR_UNSUPPORTED},     // keyed-track stream type, not a mesh motion
      {7, 1, TDCT_ERROR_UNSUPPORTED},     // unknown flag
      {20, 2, TDCT_ERROR_CORRUPT},        // affine step below the minimum
      {21, 3, TDCT_ERROR_CORRUPT},        // affine predictor
      {22, 0, TDCT_ERROR_CORRUPT},        // no channels
      {23, 0, TDCT_ERROR_CORRUPT},        // no layers
      {40, 0, TDCT_ERROR_CORRUPT},        // range count 0
      {40, 65, TDCT_ERROR_CORRUPT},       // range count above kMaxRanges
      {42, 1, TDCT_ERROR_CORRUPT},        // range table reserved
      {44, 9, TDCT_ERROR_CORRUPT},        // channel type
      {46, 2, TDCT_ERROR_CORRUPT},        // coefficient prediction
      {47, 1, TDCT_ERROR_CORRUPT},        // transform: a coded basis in a 2.0 stream (the byte was reserved)
      {47, 2, TDCT_ERROR_CORRUPT},        // transform
      {54, 1, TDCT_ERROR_UNSUPPORTED},    // layer 0's entropy coder: reserved for 2.x
  };
  for (const Case& c : cases) {
    std::vector<uint8_t> bad = r.stream;
    bad[c.offset] = c.value;
    tdct_stream_info info;
    EXPECT_EQ(tdct_read_info(bad.data(), bad.size(), &info), c.expected) << "offset " << c.offset;
  }
  // Vertex count too large for this decoder: refused before any allocation.
  std::vector<uint8_t> huge = r.stream;
  huge[8] = huge[9] = huge[10] = 0xFF;
  huge[11] = 0x7F;
  tdct_stream_info info;
  EXPECT_EQ(tdct_read_info(huge.data(), huge.size(), &info), TDCT_ERROR_LIMITS);
  EXPECT_EQ(tdct_read_info(nullptr, 10, &info), TDCT_ERROR_INVALID_ARGUMENT);

  // Range starts (a stream of three ranges: starts at 44 and 48): strictly increasing and below the vertex count.
  auto ranged = encode_small(seq, 0, {50, 100});
  ASSERT_EQ(ranged.stream[40], 3);
  auto with_start = [&](size_t at, uint32_t value) {
    std::vector<uint8_t> bad = ranged.stream;
    std::memcpy(&bad[at], &value, 4);  // little-endian hosts
    return tdct_read_info(bad.data(), bad.size(), &info);
  };
  EXPECT_EQ(with_start(44, 50), TDCT_OK);
  EXPECT_EQ(with_start(44, 0), TDCT_ERROR_CORRUPT);    // range 1 starting at range 0's first vertex
  EXPECT_EQ(with_start(48, 50), TDCT_ERROR_CORRUPT);   // not increasing
  EXPECT_EQ(with_start(48, seq.vertex_count), TDCT_ERROR_CORRUPT);  // at the vertex count

  // 2.1: a coded basis (channel record at 44, its transform at 47), and only that transform.
  auto coded = encode_small(seq, 0, {}, tdct::Transform::CodedBasis);
  ASSERT_EQ(coded.stream[5], tdct::format::kVersionMinorCodedBasis);
  ASSERT_EQ(coded.stream[47], tdct::format::kTransformCodedBasis);
  EXPECT_EQ(tdct_read_info(coded.stream.data(), coded.stream.size(), &info), TDCT_OK);
  std::vector<uint8_t> bad = coded.stream;
  bad[47] = 2;
  EXPECT_EQ(tdct_read_info(bad.data(), bad.size(), &info), TDCT_ERROR_CORRUPT);
  bad = coded.stream;
  bad[5] = 0;  // a coded basis needs 2.1
  EXPECT_EQ(tdct_read_info(bad.data(), bad.size(), &info), TDCT_ERROR_CORRUPT);
}

// A coded basis corrupted byte by byte (its CRCs recomputed, so that the entropy decoder sees the change) is rejected
// as corrupt or decodes; never a crash or a read past the stream (ASan), whatever component count or values the
// corrupted bytes give (decode_bases() bounds both before it writes a table).
TEST(StreamSafety, CorruptedCodedBasisIsRejectedOrDecodesSafely) {
  auto seq = small_sequence();
  auto r = encode_small(seq, 0, {}, tdct::Transform::CodedBasis);
  tdct::format::Header h;
  ASSERT_EQ(tdct::parse_header(r.stream.data(), r.stream.size(), h), TDCT_OK);
  uint32_t size = 0, crc = 0;
  tdct::substream_record(r.stream.data(), h, 0, 0, &size, &crc);
  const size_t begin = h.payload_offset(), end = begin + size;  // range 0's layer-0 substream: maps ... bases
  uint32_t rejected = 0;
  for (size_t at = begin; at < end; ++at) {
    std::vector<uint8_t> bad = r.stream;
    bad[at] ^= 0x5A;
    tdct_test::fix_crcs(bad);
    std::vector<float> out;
    const int result = tdct_test::decode_positions(bad, bad.size(), seq.frame(0), seq.vertex_count, seq.frame_count, out);
    ASSERT_TRUE(result == TDCT_OK || result == TDCT_ERROR_CORRUPT) << "byte " << at << ": " << result;
    rejected += result != TDCT_OK;
  }
  EXPECT_GT(rejected, 0u);
}

// The golden input: a 6 x 6 grid under an explicit polynomial motion (no libm, so it is the same everywhere).
tdct::MeshSequence golden_sequence() {
  tdct::MeshSequence s;
  const uint32_t n = 6, frames = 9;
  s.vertex_count = n * n;
  s.frame_count = frames;
  for (uint32_t f = 0; f < frames; ++f)
    for (uint32_t y = 0; y < n; ++y)
      for (uint32_t x = 0; x < n; ++x) {
        float t = float(f) / 8.0f, u = float(x) / 5.0f, v = float(y) / 5.0f;
        s.positions.push_back(u + 0.1f * t * v);
        s.positions.push_back(v - 0.05f * t * t * u);
        s.positions.push_back(0.2f * t * u * v + (x >= 3 ? 0.3f * t : 0.0f));
      }
  for (uint32_t y = 0; y + 1 < n; ++y)
    for (uint32_t x = 0; x + 1 < n; ++x) {
      uint32_t a = y * n + x;
      s.triangles.insert(s.triangles.end(), {a, a + 1, a + n + 1, a, a + n + 1, a + n});
    }
  return s;
}

std::vector<uint8_t> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

const std::string kGoldenDir = std::string(TDCT_TEST_DATA_DIR);
// Format 1.0, frozen before 2.0: the decoder must still decode it to the same floats.
const std::string kGolden1Stream = kGoldenDir + "/golden_v1_0_grid.tdct";
const std::string kGolden1Decoded = kGoldenDir + "/golden_v1_0_grid.f32";
// Format 2.0, three vertex ranges.
const std::string kGolden2Stream = kGoldenDir + "/golden_v2_0_grid.tdct";
const std::string kGolden2Decoded = kGoldenDir + "/golden_v2_0_grid.f32";
// Format 2.1: the same, its positions on a coded basis.
const std::string kGolden21Stream = kGoldenDir + "/golden_v2_1_grid.tdct";
const std::string kGolden21Decoded = kGoldenDir + "/golden_v2_1_grid.f32";

// Spelled out in full, so that retuning a preset does not touch the frozen stream.
tdct::EncoderParams golden_params() {
  tdct::EncoderParams p;
  p.neighbourhood_rings = 1;
  p.refine_iterations = 4;
  p.robust_segmentation = true;
  p.auto_tune = false;
  p.affine_bits = 17;
  p.rounding = 0.4;
  p.clusters = 3;
  p.step_mode = tdct::StepMode::Fixed;
  p.step_relative = 1e-3;
  p.range_starts = {12, 24};
  return p;
}

void expect_decodes_to_frozen_output(const std::string& stream_path, const std::string& decoded_path,
                                     uint32_t version_major) {
  auto stream = read_file(stream_path);
  auto expected = read_file(decoded_path);
  ASSERT_FALSE(stream.empty()) << "missing " << stream_path;
  tdct_stream_info info;
  ASSERT_EQ(tdct_read_info(stream.data(), stream.size(), &info), TDCT_OK);
  EXPECT_EQ(info.version_major, version_major);
  auto seq = golden_sequence();
  std::vector<float> out;
  ASSERT_EQ(tdct_test::decode_positions(stream, stream.size(), seq.frame(0), seq.vertex_count, seq.frame_count, out),
            TDCT_OK);
  ASSERT_EQ(expected.size(), out.size() * sizeof(float));
  EXPECT_EQ(0, std::memcmp(expected.data(), out.data(), expected.size()));
}

TEST(GoldenStream, Version1StreamDecodesToTheFrozenOutput) {
  expect_decodes_to_frozen_output(kGolden1Stream, kGolden1Decoded, 1);
}

TEST(GoldenStream, Version2StreamDecodesToTheFrozenOutput) {
  expect_decodes_to_frozen_output(kGolden2Stream, kGolden2Decoded, 2);
  auto stream = read_file(kGolden2Stream);
  ASSERT_GE(stream.size(), 42u);
  EXPECT_EQ(stream[40], 3);  // three vertex ranges
}

// The golden sequence encoded with `params`; with TDCT_WRITE_GOLDEN=DIR set, also writes DIR/NAME.tdct and its
// decoded positions DIR/NAME.f32 (freezing new golden files is a deliberate act, done once per format version).
std::vector<uint8_t> encode_golden(const tdct::EncoderParams& params, const std::string& name) {
  auto seq = golden_sequence();
  tdct::EncoderInput input;
  input.positions = &seq;
  auto r = tdct::encode(input, params);
  if (const char* dir = std::getenv("TDCT_WRITE_GOLDEN")) {
    std::ofstream(std::string(dir) + "/" + name + ".tdct", std::ios::binary)
        .write(reinterpret_cast<const char*>(r.stream.data()), std::streamsize(r.stream.size()));
    std::ofstream(std::string(dir) + "/" + name + ".f32", std::ios::binary)
        .write(reinterpret_cast<const char*>(r.decoded[0].data()), std::streamsize(r.decoded[0].size() * 4));
  }
  return r.stream;
}

TEST(GoldenStream, EncoderStillWritesTheFrozenStream) {
  // A change here is a format change: bump the version and freeze new golden files on purpose.
  EXPECT_EQ(encode_golden(golden_params(), "golden_v2_0_grid"), read_file(kGolden2Stream));
}

TEST(GoldenStream, Version21StreamDecodesToTheFrozenOutput) {
  expect_decodes_to_frozen_output(kGolden21Stream, kGolden21Decoded, 2);
  auto stream = read_file(kGolden21Stream);
  ASSERT_GE(stream.size(), 56u);
  EXPECT_EQ(stream[5], tdct::format::kVersionMinorCodedBasis);
  EXPECT_EQ(stream[55], tdct::format::kTransformCodedBasis);  // byte 3 of the channel record, after 3 ranges: 40 + 12
}

TEST(GoldenStream, EncoderStillWritesTheFrozenCodedBasisStream) {
  tdct::EncoderParams p = golden_params();
  p.transform = tdct::Transform::CodedBasis;
  EXPECT_EQ(encode_golden(p, "golden_v2_1_grid"), read_file(kGolden21Stream));
}

}  // namespace
