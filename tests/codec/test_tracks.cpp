// The keyed-track stream (stream_type 1): key-time codings, value error bounds from the transform's
// orthonormality, constants, rotations, CUBICSPLINE groups, untrusted streams and the frozen golden stream.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <random>

#include "crc32.h"
#include "dct_basis.h"
#include "tdct_decoder.h"
#include "track_encoder.h"

namespace {

using tdct::TrackInput;
namespace format = tdct::format;

TrackInput times(std::vector<float> t) {
  TrackInput in;
  in.kind = format::kTrackTimes;
  in.values = std::move(t);
  return in;
}

TrackInput values(uint32_t components, std::vector<float> v, float step, uint32_t groups = 1,
                  format::TrackKind kind = format::kTrackValues) {
  TrackInput in;
  in.kind = kind;
  in.components = components;
  in.groups = groups;
  in.values = std::move(v);
  in.step = step;
  return in;
}

// Decodes through the public C API; returns the tdct_result and fills `out`.
int decode(const std::vector<uint8_t>& s, size_t size, std::vector<std::vector<float>>& out) {
  tdct_tracks_info info;
  int r = tdct_read_tracks_info(s.data(), size, &info);
  if (r != TDCT_OK) return r;
  out.assign(info.track_count, {});
  std::vector<float*> outputs;
  std::vector<size_t> sizes;
  std::vector<tdct_track_info> infos(info.track_count);
  r = tdct_read_track_infos(s.data(), size, infos.data(), info.track_count);
  if (r != TDCT_OK) return r;
  for (uint32_t i = 0; i < info.track_count; ++i) {
    out[i].resize(infos[i].value_count);
    outputs.push_back(out[i].data());
    sizes.push_back(out[i].size() * 4);
  }
  std::vector<uint8_t> scratch(info.scratch_size);
  return tdct_decode_tracks(s.data(), size, outputs.data(), sizes.data(), info.track_count, scratch.data(),
                            scratch.size());
}

double max_abs_error(const std::vector<float>& a, const std::vector<float>& b) {
  double e = 0;
  for (size_t i = 0; i < a.size(); ++i) e = std::max(e, std::fabs(double(a[i]) - double(b[i])));
  return e;
}

std::vector<float> smooth_vec3(uint32_t keys, double amplitude) {
  std::vector<float> v;
  for (uint32_t k = 0; k < keys; ++k) {
    double t = k / 30.0;
    v.insert(v.end(), {float(amplitude * std::sin(t)), float(amplitude * std::cos(2 * t) + 1.0), float(0.5 * t)});
  }
  return v;
}

TEST(TrackTimes, UniformTimesAreStartPlusInterval) {
  std::vector<float> t;
  for (int i = 0; i < 100; ++i) t.push_back(float(i) / 30.0f);
  auto e = tdct::encode_tracks({times(t)});
  EXPECT_EQ(e.records[0].coding, format::kTimesUniform);
  EXPECT_EQ(0, std::memcmp(e.decoded[0].data(), t.data(), t.size() * 4));  // lossless
  EXPECT_LT(e.stream.size(), 24u + 16u + 100u / 4);  // a start, an interval and about 2 bits per key
}

TEST(TrackTimes, NonUniformTimesAreLossless) {
  std::mt19937 rng(3);
  std::vector<float> t = {0.5f};
  for (int i = 1; i < 300; ++i) t.push_back(t.back() + 0.001f + float(rng() % 1000) * 1e-4f);
  auto e = tdct::encode_tracks({times(t)});
  EXPECT_EQ(e.records[0].coding, format::kTimesDelta);
  ASSERT_EQ(e.decoded[0].size(), t.size());
  EXPECT_EQ(0, std::memcmp(e.decoded[0].data(), t.data(), t.size() * 4));
}

TEST(TrackTimes, HugeGapsFallBackToRawBits) {
  // Order-key differences beyond the delta coding's range: from denormal-scale times to the float range.
  std::vector<float> t = {-1.0f, 0.0f, 1e-30f, 3e38f};
  auto e = tdct::encode_tracks({times(t)});
  EXPECT_EQ(e.records[0].coding, format::kTimesRaw);
  EXPECT_EQ(0, std::memcmp(e.decoded[0].data(), t.data(), t.size() * 4));
}

TEST(TrackTimes, SingleKeyAndRejectedInputs) {
  auto e = tdct::encode_tracks({times({0.25f})});
  EXPECT_EQ(e.decoded[0], std::vector<float>{0.25f});
  EXPECT_THROW(tdct::encode_tracks({times({0.0f, 0.0f})}), std::invalid_argument);
  EXPECT_THROW(tdct::encode_tracks({times({1.0f, 0.5f})}), std::invalid_argument);
  EXPECT_THROW(tdct::encode_tracks({times({0.0f, NAN})}), std::invalid_argument);
  EXPECT_THROW(tdct::encode_tracks({values(3, {0, 0, 0}, 0.0f)}), std::invalid_argument);
  EXPECT_THROW(tdct::encode_tracks({values(3, {0, 0}, 0.1f)}), std::invalid_argument);
}

// With an orthonormal transform the error vector of a block has the norm of its coefficients' rounding errors,
// each at most step / 2: rmse over a block <= step / 2 and any sample <= step / 2 * sqrt(n).
TEST(TrackValues, ErrorBoundedByTheStepThroughOrthonormality) {
  for (float step : {1e-2f, 1e-3f, 1e-4f}) {
    auto v = smooth_vec3(241, 2.0);
    auto e = tdct::encode_tracks({values(3, v, step)});
    ASSERT_EQ(e.records[0].coding, format::kValuesDct);
    const uint32_t n = e.records[0].block_length;
    double sum = 0;
    for (size_t i = 0; i < v.size(); ++i) sum += std::pow(double(v[i]) - e.decoded[0][i], 2);
    const double slack = 1e-5;  // float32 reconstruction
    EXPECT_LE(std::sqrt(sum / double(v.size())), step / 2 + slack) << step;
    EXPECT_LE(max_abs_error(v, e.decoded[0]), step / 2 * std::sqrt(double(n)) + slack) << step;
  }
}

TEST(TrackValues, FinerStepsCostMoreBitsAndGiveLessError) {
  auto v = smooth_vec3(120, 1.0);
  uint64_t previous_bits = 0;
  double previous_error = 1e9;
  for (float step : {1e-2f, 1e-3f, 1e-4f, 1e-5f}) {
    uint64_t bits = 0;
    auto d = tdct::reconstruct_track(values(3, v, step), &bits);
    double error = max_abs_error(v, d);
    EXPECT_GT(bits, previous_bits);
    EXPECT_LT(error, previous_error);
    previous_bits = bits;
    previous_error = error;
  }
}

TEST(TrackValues, StepGridIsExactAndMonotonic) {
  for (int32_t code = format::kMinStepCode; code < format::kMaxStepCode; ++code) {
    const float s = format::step_of_code(code), next = format::step_of_code(code + 1);
    ASSERT_LT(s, next) << code;
    const int32_t e = code >= 0 ? code / 4 : -((-code + 3) / 4);
    ASSERT_EQ(double(s), std::ldexp(1.0 + 0.25 * (code - 4 * e), e)) << code;  // the exact grid value
  }
  EXPECT_EQ(format::step_of_code(0), 1.0f);
  EXPECT_EQ(format::step_of_code(-1), 0.875f);
  EXPECT_EQ(format::step_of_code(5), 2.5f);
}

TEST(TrackValues, ConstantAndNearConstantTracks) {
  std::vector<float> v;
  for (int k = 0; k < 50; ++k) v.insert(v.end(), {1.5f, -2.0f, 0.25f});
  auto e = tdct::encode_tracks({values(3, v, 1e-4f)});
  EXPECT_EQ(e.records[0].coding, format::kValuesConstant);
  EXPECT_EQ(e.decoded[0], v);  // exact
  for (size_t i = 0; i < v.size(); i += 3) v[i] += (i % 2 ? 4e-5f : -4e-5f);
  auto near = tdct::encode_tracks({values(3, v, 1e-4f)});
  EXPECT_EQ(near.records[0].coding, format::kValuesConstant);
  EXPECT_LE(max_abs_error(v, near.decoded[0]), 0.5e-4 + 1e-7);
}

std::vector<float> rotation_keys(uint32_t keys) {
  std::vector<float> q;
  for (uint32_t k = 0; k < keys; ++k) {
    double a = 0.03 * k, b = 0.5 * std::sin(0.1 * k);
    double ax[3] = {std::cos(b), std::sin(b), 0.3};
    double n = std::sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
    double s = std::sin(a / 2) / n;
    q.insert(q.end(), {float(ax[0] * s), float(ax[1] * s), float(ax[2] * s), float(std::cos(a / 2))});
  }
  return q;
}

double max_angle_degrees(const std::vector<float>& a, const std::vector<float>& b) {
  double worst = 0;
  for (size_t k = 0; k + 4 <= a.size(); k += 4) {
    double dot = 0;
    for (int i = 0; i < 4; ++i) dot += double(a[k + i]) * b[k + i];
    worst = std::max(worst, 2 * std::acos(std::min(1.0, std::fabs(dot))) * 180 / M_PI);
  }
  return worst;
}

TEST(TrackRotations, DecodedQuaternionsAreUnitAndClose) {
  auto q = rotation_keys(200);
  // Random sign flips, as exporters produce: continuity makes them harmless.
  for (size_t k = 0; k < q.size(); k += 4)
    if ((k / 4) % 7 == 3)
      for (int i = 0; i < 4; ++i) q[k + i] = -q[k + i];
  auto continuous = q;
  tdct::make_quaternions_continuous(continuous);
  for (size_t i = 0; i < q.size(); ++i) EXPECT_EQ(std::fabs(q[i]), std::fabs(continuous[i]));
  for (size_t k = 4; k < q.size(); k += 4) {
    double dot = 0;
    for (int i = 0; i < 4; ++i) dot += double(continuous[k + i]) * continuous[k - 4 + i];
    EXPECT_GT(dot, 0.0) << k;
  }
  auto e = tdct::encode_tracks({values(4, continuous, 1e-4f, 1, format::kTrackQuaternions)});
  for (size_t k = 0; k < q.size(); k += 4) {
    double norm = 0;
    for (int i = 0; i < 4; ++i) norm += double(e.decoded[0][k + i]) * e.decoded[0][k + i];
    EXPECT_NEAR(norm, 1.0, 1e-6);
  }
  EXPECT_LT(max_angle_degrees(q, e.decoded[0]), 0.05);
}

// The key-error limit, against plain rounding at the same step: the largest error is at least 10 % lower (the
// adjustments are greedy, so not always down to the limit), and on tracks of a few dozen keys (most skeletal
// channels) within 30 % of the limit (0.6 step per value; rotations 0.45 step perpendicular to the unit
// quaternion, about 0.9 step in radians of angle); the rms stays within step / 2.
TEST(TrackValues, KeyErrorsAreLimitedAtTheSameStep) {
  auto plain_of = [](TrackInput t) {
    t.limit_key_errors = false;
    return t;
  };
  const double slack = 1e-5;
  for (uint32_t keys : {24u, 40u, 241u}) {
    SCOPED_TRACE(std::to_string(keys) + " keys");
    const float step = 2e-3f;
    const TrackInput value_track = values(3, smooth_vec3(keys, 2.0), step);
    const auto limited = tdct::encode_tracks({value_track});
    const auto plain = tdct::encode_tracks({plain_of(value_track)});
    const double limited_max = max_abs_error(value_track.values, limited.decoded[0]);
    const double plain_max = max_abs_error(value_track.values, plain.decoded[0]);
    EXPECT_LE(limited_max, 0.9 * plain_max);
    if (keys <= 40) EXPECT_LE(limited_max, 1.3 * 0.6 * step);
    double sum = 0;
    for (size_t i = 0; i < value_track.values.size(); ++i)
      sum += std::pow(double(value_track.values[i]) - limited.decoded[0][i], 2);
    EXPECT_LE(std::sqrt(sum / double(value_track.values.size())), step / 2 + slack);

    const float rotation_step = 4e-3f;  // angles well above the float32 floor of an acos-based measure (~0.03 deg)
    const TrackInput rotation_track = values(4, rotation_keys(keys), rotation_step, 1, format::kTrackQuaternions);
    const auto limited_rotation = tdct::encode_tracks({rotation_track});
    const auto plain_rotation = tdct::encode_tracks({plain_of(rotation_track)});
    const double limited_angle = max_angle_degrees(rotation_track.values, limited_rotation.decoded[0]);
    const double plain_angle = max_angle_degrees(rotation_track.values, plain_rotation.decoded[0]);
    const double limit_degrees = 2 * 0.45 * rotation_step * 180 / M_PI;  // the angle: twice the perpendicular error
    EXPECT_LE(limited_angle, 0.9 * plain_angle);
    if (keys <= 40) EXPECT_LE(limited_angle, 1.3 * limit_degrees);
  }
}

TEST(TrackRotations, CubicSplineTangentsAreNotRenormalised) {
  auto q = rotation_keys(40);
  std::vector<float> cubic;
  for (size_t k = 0; k < q.size(); k += 4) {
    for (int i = 0; i < 4; ++i) cubic.push_back(0.01f * float(i + 1));  // in-tangent
    for (int i = 0; i < 4; ++i) cubic.push_back(q[k + i]);
    for (int i = 0; i < 4; ++i) cubic.push_back(-0.02f * float(i + 1));  // out-tangent
  }
  auto e = tdct::encode_tracks({values(4, cubic, 1e-4f, 3, format::kTrackQuaternions)});
  ASSERT_EQ(e.decoded[0].size(), cubic.size());
  EXPECT_LT(max_abs_error(cubic, e.decoded[0]), 1e-3);
  EXPECT_NEAR(e.decoded[0][0], 0.01f, 1e-4);  // tangent kept at its scale
}

TEST(TrackStreams, ManyTracksShareModelsAndDecodeInOrder) {
  std::vector<TrackInput> tracks;
  std::vector<float> t;
  for (int i = 0; i < 60; ++i) t.push_back(float(i) / 24.0f);
  tracks.push_back(times(t));
  for (int j = 0; j < 5; ++j) tracks.push_back(values(3, smooth_vec3(60, 0.5 + j), 1e-3f));
  std::vector<float> weights;
  for (int k = 0; k < 60; ++k)
    for (int w = 0; w < 8; ++w) weights.push_back(float(0.5 + 0.5 * std::sin(0.1 * k + w)));
  tracks.push_back(values(8, weights, 1e-3f));
  auto e = tdct::encode_tracks(tracks);
  std::vector<std::vector<float>> out;
  ASSERT_EQ(decode(e.stream, e.stream.size(), out), TDCT_OK);
  ASSERT_EQ(out, e.decoded);
  for (size_t i = 1; i < tracks.size(); ++i) EXPECT_LT(max_abs_error(tracks[i].values, out[i]), 1e-2);
  // Deterministic.
  EXPECT_EQ(tdct::encode_tracks(tracks).stream, e.stream);
  EXPECT_EQ(tdct_stream_type(e.stream.data(), e.stream.size()), TDCT_STREAM_KEYED_TRACKS);
  // A track stream is not a mesh-motion stream, and the reverse.
  tdct_stream_info mesh_info;
  EXPECT_EQ(tdct_read_info(e.stream.data(), e.stream.size(), &mesh_info), TDCT_ERROR_UNSUPPORTED);
}

std::vector<TrackInput> safety_tracks() {
  std::vector<float> t;
  for (int i = 0; i < 40; ++i) t.push_back(float(i) * 0.05f);
  return {times(t), values(3, smooth_vec3(40, 1.0), 1e-3f), values(4, rotation_keys(40), 1e-4f, 1, format::kTrackQuaternions)};
}

TEST(TrackSafety, EveryTruncatedPrefixIsRejected) {
  auto e = tdct::encode_tracks(safety_tracks());
  std::vector<std::vector<float>> out;
  for (size_t size = 0; size < e.stream.size(); ++size) {
    std::vector<uint8_t> prefix(e.stream.begin(), e.stream.begin() + long(size));
    int r = decode(prefix, prefix.size(), out);
    EXPECT_NE(r, TDCT_OK) << size;
  }
  EXPECT_EQ(decode(e.stream, e.stream.size(), out), TDCT_OK);
}

TEST(TrackSafety, BitFlipsNeverCrashAndCorruptPayloadsFailTheCrc) {
  auto e = tdct::encode_tracks(safety_tracks());
  std::mt19937 rng(11);
  std::vector<std::vector<float>> out;
  int rejected = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    auto s = e.stream;
    s[rng() % s.size()] ^= uint8_t(1u << (rng() % 8));
    int r = decode(s, s.size(), out);
    if (r != TDCT_OK) {
      ++rejected;
      continue;
    }
    for (auto& track : out)
      for (float f : track) ASSERT_TRUE(std::isfinite(f));
  }
  EXPECT_GT(rejected, 1950);  // only flips in the header's reserved-free fields can pass
}

TEST(TrackSafety, GarbagePayloadsWithValidCrcDecodeSafely) {
  auto e = tdct::encode_tracks(safety_tracks());
  const size_t payload = 24;
  std::mt19937 rng(5);
  std::vector<std::vector<float>> out;
  for (int trial = 0; trial < 500; ++trial) {
    auto s = e.stream;
    for (size_t i = payload; i < s.size(); ++i) s[i] = uint8_t(rng());
    uint32_t crc = tdct::crc32(s.data() + payload, s.size() - payload);
    std::memcpy(s.data() + 16, &crc, 4);
    int r = decode(s, s.size(), out);
    if (r != TDCT_OK) continue;
    std::vector<tdct_track_info> infos(out.size());
    ASSERT_EQ(tdct_read_track_infos(s.data(), s.size(), infos.data(), uint32_t(out.size())), TDCT_OK);
    for (size_t t = 0; t < out.size(); ++t)
      for (size_t i = 0; i < out[t].size(); ++i) {
        ASSERT_TRUE(std::isfinite(out[t][i]));
        if (infos[t].kind == TDCT_TRACK_TIMES && i > 0) ASSERT_GT(out[t][i], out[t][i - 1]);
      }
  }
}

TEST(TrackSafety, HeaderFieldsOutOfRange) {
  auto good = tdct::encode_tracks(safety_tracks()).stream;
  auto with = [&](size_t offset, uint8_t value) {
    auto s = good;
    s[offset] = value;
    std::vector<std::vector<float>> out;
    return decode(s, s.size(), out);
  };
  EXPECT_EQ(with(4, 2), TDCT_ERROR_UNSUPPORTED);   // version_major
  EXPECT_EQ(with(6, 7), TDCT_ERROR_UNSUPPORTED);   // stream_type
  EXPECT_EQ(with(7, 1), TDCT_ERROR_UNSUPPORTED);   // flags
  EXPECT_EQ(with(8, 0), TDCT_ERROR_CORRUPT);       // track_count 0 (3 -> 0)
  EXPECT_NE(with(8, 200), TDCT_OK);                // more descriptors than the payload holds
  EXPECT_EQ(with(20, 1), TDCT_ERROR_CORRUPT);      // reserved
  EXPECT_EQ(with(16, 0x5A), TDCT_ERROR_CORRUPT);   // crc32
  // Buffers too small, wrong track count.
  tdct_tracks_info info;
  ASSERT_EQ(tdct_read_tracks_info(good.data(), good.size(), &info), TDCT_OK);
  std::vector<float> a(40), b(120), c(159);
  float* outputs[3] = {a.data(), b.data(), c.data()};
  size_t sizes[3] = {a.size() * 4, b.size() * 4, c.size() * 4};
  std::vector<uint8_t> scratch(info.scratch_size);
  EXPECT_EQ(tdct_decode_tracks(good.data(), good.size(), outputs, sizes, 3, scratch.data(), scratch.size()),
            TDCT_ERROR_BUFFER_TOO_SMALL);
  EXPECT_EQ(tdct_decode_tracks(good.data(), good.size(), outputs, sizes, 2, scratch.data(), scratch.size()),
            TDCT_ERROR_INVALID_ARGUMENT);
  tdct_track_info infos[3];
  EXPECT_EQ(tdct_read_track_infos(good.data(), good.size(), infos, 2), TDCT_ERROR_INVALID_ARGUMENT);
  ASSERT_EQ(tdct_read_track_infos(good.data(), good.size(), infos, 3), TDCT_OK);
  EXPECT_EQ(infos[0].kind, uint32_t(TDCT_TRACK_TIMES));
  EXPECT_EQ(infos[2].kind, uint32_t(TDCT_TRACK_QUATERNIONS));
  EXPECT_EQ(infos[2].component_count, 4u);
  EXPECT_EQ(infos[1].value_count, 120u);
  EXPECT_GT(infos[1].step, 0.0f);
  EXPECT_LE(infos[1].step, 1e-3f);
  EXPECT_EQ(tdct_decode_tracks(good.data(), good.size(), outputs, sizes, 3, scratch.data(), 16),
            TDCT_ERROR_BUFFER_TOO_SMALL);
}

// A one-track stream written with the shared syntax: a DCT-coded value track of `keys` keys, blocks of `block`,
// `sequences` components whose coefficients are `q` (sequence after sequence), step code `step_code`.
std::vector<uint8_t> dct_track_stream(uint32_t keys, uint32_t block, uint32_t components, int32_t step_code,
                                      std::vector<int32_t> q) {
  std::vector<uint8_t> payload;
  tdct::RangeEncoder rc(&payload);
  tdct::EncodeIO io{rc};
  auto m = std::make_unique<tdct::TrackModels>();
  tdct::DescriptorContext ctx;
  format::TrackHeader::Track t;
  t.kind = format::kTrackValues;
  t.coding = format::kValuesDct;
  t.component_count = components;
  t.key_count = keys;
  t.block_length = block;
  t.step_code = step_code;
  tdct::code_track_descriptor(io, *m, ctx, t);
  std::vector<uint16_t> ac(keys);
  for (uint32_t c = 0; c < components; ++c)
    tdct::code_track_sequence(io, m->coefficients[0], keys, block, q.data() + size_t(c) * keys, ac.data());
  rc.finish();
  format::TrackHeader h;
  h.track_count = 1;
  h.payload_size = uint32_t(payload.size());
  h.payload_crc32 = tdct::crc32(payload.data(), payload.size());
  std::vector<uint8_t> stream(format::kTrackHeaderBytes);
  tdct::write_track_header(h, stream.data());
  stream.insert(stream.end(), payload.begin(), payload.end());
  return stream;
}

// The decoder builds its bases from a table of the 4n cosines and keeps the full and the last block's basis
// across sequences: every block length 1..256, with a shorter last block, decodes to exactly what
// dct_basis() + reconstruct_track_block() (the spec's definition, as the encoder runs it) give.
TEST(TrackValues, EveryBlockLengthDecodesLikeTheReferenceBasis) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int32_t> coefficient(-40, 40);
  for (uint32_t block = 1; block <= format::kMaxTrackBlockLength; ++block) {
    const uint32_t keys = block + block / 3 + 1, components = 2;
    std::vector<int32_t> q(size_t(keys) * components);
    for (int32_t& v : q) v = coefficient(rng);
    for (uint32_t start = 0; start < keys; start += block)  // the last band of each block nonzero
      for (uint32_t c = 0; c < components; ++c) {
        const uint32_t n = std::min(block, keys - start);
        if (q[size_t(c) * keys + start + n - 1] == 0) q[size_t(c) * keys + start + n - 1] = 1;
      }
    const int32_t step_code = -30;
    std::vector<uint8_t> stream = dct_track_stream(keys, block, components, step_code, q);
    std::vector<std::vector<float>> out;
    ASSERT_EQ(decode(stream, stream.size(), out), TDCT_OK) << "block " << block;
    std::vector<float> expected(size_t(keys) * components);
    for (uint32_t c = 0; c < components; ++c)
      for (uint32_t start = 0; start < keys; start += block) {
        const uint32_t n = std::min(block, keys - start);
        std::vector<float> basis(size_t(n) * n);
        tdct::dct_basis(n, n, basis.data());
        tdct::reconstruct_track_block(q.data() + size_t(c) * keys + start, n, n - 1, format::step_of_code(step_code),
                                      basis.data(), expected.data() + size_t(start) * components + c, components);
      }
    ASSERT_EQ(out[0].size(), expected.size());
    EXPECT_EQ(std::memcmp(out[0].data(), expected.data(), expected.size() * 4), 0) << "block " << block;
  }
}

// A 61-byte stream of 3 x 1024 sequences of 257 keys in blocks of 256 (all coefficients zero) once rebuilt the
// 256-point basis twice per sequence (5.8 s in a Release build); with the bases kept it takes milliseconds.
TEST(TrackSafety, ShortLastBlocksDoNotRebuildTheBasisPerSequence) {
  const uint32_t keys = 257, components = 1024;
  std::vector<uint8_t> payload;
  tdct::RangeEncoder rc(&payload);
  tdct::EncodeIO io{rc};
  auto m = std::make_unique<tdct::TrackModels>();
  tdct::DescriptorContext ctx;
  format::TrackHeader::Track t;
  t.kind = format::kTrackValues;
  t.coding = format::kValuesDct;
  t.groups = 3;
  t.component_count = components;
  t.key_count = keys;
  t.block_length = 256;
  t.step_code = -40;
  tdct::code_track_descriptor(io, *m, ctx, t);
  std::vector<int32_t> q(keys, 0);
  std::vector<uint16_t> ac(keys);
  for (uint32_t i = 0; i < 3 * components; ++i)
    tdct::code_track_sequence(io, m->coefficients[0], keys, 256, q.data(), ac.data());
  rc.finish();
  format::TrackHeader h;
  h.track_count = 1;
  h.payload_size = uint32_t(payload.size());
  h.payload_crc32 = tdct::crc32(payload.data(), payload.size());
  std::vector<uint8_t> stream(format::kTrackHeaderBytes);
  tdct::write_track_header(h, stream.data());
  stream.insert(stream.end(), payload.begin(), payload.end());
  EXPECT_LT(stream.size(), 100u);
  std::vector<std::vector<float>> out;
  const auto start = std::chrono::steady_clock::now();
  ASSERT_EQ(decode(stream, stream.size(), out), TDCT_OK);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(out[0].size(), size_t(3) * components * keys);
  EXPECT_LT(seconds, 2.0);  // generous: sanitizer builds and busy machines; it was 5.8 s before (Release)
}

// The golden input avoids libm: polynomials and fixed rotations only.
std::vector<TrackInput> golden_tracks() {
  std::vector<float> uniform, irregular, translation, quaternion, weights;
  for (int k = 0; k < 70; ++k) {
    uniform.push_back(float(k) * 0.0416666679f);
    irregular.push_back(float(k * k) * 0.01f + float(k) * 0.02f);
    const float t = float(k) / 69.0f;
    translation.insert(translation.end(), {t * t - t, 2.0f * t * t * t, 0.5f - t});
    const float x = 0.4f * t * (1.0f - t), w = 1.0f - 0.5f * x * x;
    quaternion.insert(quaternion.end(), {x, 0.1f * x, 0.0f, w});  // renormalised by the decoder
    weights.insert(weights.end(), {t, 1.0f - t, t * (1.0f - t) * 4.0f});
  }
  std::vector<float> constant(70 * 3, 1.0f);
  return {times(uniform), times(irregular), values(3, translation, 1e-3f),
          values(4, quaternion, 2e-4f, 1, format::kTrackQuaternions), values(3, weights, 1.0f / 512), values(3, constant, 1e-3f)};
}

std::vector<uint8_t> read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}
const std::string kGoldenTracks = std::string(TDCT_TEST_DATA_DIR) + "/golden_v1_0_tracks.tdct";
const std::string kGoldenTracksDecoded = std::string(TDCT_TEST_DATA_DIR) + "/golden_v1_0_tracks.f32";

TEST(TrackGolden, EncoderStillWritesTheFrozenStream) {
  // With plain rounding: the key-error limit is an encoder choice on top of the format, tested apart.
  std::vector<TrackInput> tracks = golden_tracks();
  for (TrackInput& t : tracks) t.limit_key_errors = false;
  auto e = tdct::encode_tracks(tracks);
  if (const char* dir = std::getenv("TDCT_WRITE_GOLDEN")) {
    std::ofstream(std::string(dir) + "/golden_v1_0_tracks.tdct", std::ios::binary)
        .write(reinterpret_cast<const char*>(e.stream.data()), std::streamsize(e.stream.size()));
    std::ofstream f(std::string(dir) + "/golden_v1_0_tracks.f32", std::ios::binary);
    for (auto& track : e.decoded)
      f.write(reinterpret_cast<const char*>(track.data()), std::streamsize(track.size() * 4));
  }
  // A change here is a format change: bump the version and freeze new golden files on purpose.
  EXPECT_EQ(e.stream, read_file(kGoldenTracks));
}

TEST(TrackGolden, FrozenStreamDecodesToTheFrozenOutput) {
  auto stream = read_file(kGoldenTracks);
  auto expected = read_file(kGoldenTracksDecoded);
  ASSERT_FALSE(stream.empty()) << "missing " << kGoldenTracks;
  std::vector<std::vector<float>> out;
  ASSERT_EQ(decode(stream, stream.size(), out), TDCT_OK);
  std::vector<uint8_t> bytes;
  for (auto& track : out)
    bytes.insert(bytes.end(), reinterpret_cast<uint8_t*>(track.data()), reinterpret_cast<uint8_t*>(track.data() + track.size()));
  EXPECT_EQ(bytes, expected);
}

}  // namespace
