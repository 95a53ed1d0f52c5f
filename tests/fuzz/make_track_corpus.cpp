// Writes the keyed-track fuzzer's seeds and the track must-fail streams whose payload breaks the format:
//   make_track_corpus tests/fuzz/corpus/tracks tests/fuzz/must_fail
// Seeds are encoder output (tdct::encode_tracks) covering every coding: uniform, delta and raw key times, constant
// and DCT values, rotations, CUBICSPLINE groups, many-component weights, one-key tracks and block lengths up to
// 256 with a partial last block. (The golden track stream tests/codec/golden/golden_v1_0_tracks.tdct is copied
// next to them by hand.) The must-fail streams are written with the shared syntax (code_track_descriptor) and a
// valid CRC, so that a decoder has to reject them on their contents; each breaks one rule of the spec's
// "Appendix: Keyed-track stream". Header-level damage (truncation, CRC, fixed fields) is in make_must_fail.py.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "crc32.h"
#include "tdct_decoder.h"
#include "track_encoder.h"

namespace {

using tdct::TrackInput;
namespace format = tdct::format;
using Track = format::TrackHeader::Track;

void write(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  std::printf("%s: %zu bytes\n", path.c_str(), bytes.size());
}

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

std::vector<float> uniform_times(uint32_t keys, float rate) {
  std::vector<float> t;
  for (uint32_t k = 0; k < keys; ++k) t.push_back(float(k) / rate);
  return t;
}

// keys x components smooth values, with an optional jump (a cut) halfway.
std::vector<float> smooth(uint32_t keys, uint32_t components, double amplitude, bool jump = false) {
  std::vector<float> v;
  for (uint32_t k = 0; k < keys; ++k)
    for (uint32_t c = 0; c < components; ++c) {
      const double t = k / 24.0;
      v.push_back(float(amplitude * std::sin(t * (1 + 0.3 * c) + c) + (jump && k >= keys / 2 ? 2.0 : 0.0)));
    }
  return v;
}

std::vector<float> rotations(uint32_t keys, uint32_t groups = 1) {
  std::vector<float> q;
  for (uint32_t k = 0; k < keys; ++k) {
    const double a = 0.05 * k, s = std::sin(a / 2), c = std::cos(a / 2);
    for (uint32_t g = 0; g < groups; ++g) {
      if (groups == 3 && g != 1)
        q.insert(q.end(), {float(0.01 * c), float(0.02 * s), 0.0f, float(-0.01 * s)});  // tangents
      else
        q.insert(q.end(), {float(s * 0.6), float(s * 0.8), 0.0f, float(c)});
    }
  }
  return q;
}

// A payload written with the shared descriptor syntax, then `data` (track data coded by hand), with a valid
// CRC: the decoder's header and CRC checks pass and the contents decide.
std::vector<uint8_t> hand_written(const std::vector<Track>& tracks,
                                  const std::function<void(tdct::EncodeIO&, tdct::TrackModels&)>& data,
                                  size_t cut_payload = 0) {
  std::vector<uint8_t> payload;
  tdct::RangeEncoder rc(&payload);
  tdct::EncodeIO io{rc};
  auto models = std::make_unique<tdct::TrackModels>();
  tdct::DescriptorContext ctx;
  for (Track t : tracks) tdct::code_track_descriptor(io, *models, ctx, t);
  if (data) data(io, *models);
  rc.finish();
  if (cut_payload) payload.resize(cut_payload);
  format::TrackHeader h;
  h.track_count = uint32_t(tracks.size());
  h.payload_size = uint32_t(payload.size());
  h.payload_crc32 = tdct::crc32(payload.data(), payload.size());
  std::vector<uint8_t> stream(format::kTrackHeaderBytes);
  tdct::write_track_header(h, stream.data());
  stream.insert(stream.end(), payload.begin(), payload.end());
  return stream;
}

Track times_track(uint8_t coding, uint32_t keys) {
  Track t;
  t.kind = format::kTrackTimes;
  t.coding = coding;
  t.key_count = keys;
  return t;
}

Track value_track(uint8_t coding, uint32_t components, uint32_t keys, uint32_t block = 0, int32_t step_code = 0,
                  uint8_t groups = 1) {
  Track t;
  t.kind = format::kTrackValues;
  t.coding = coding;
  t.groups = groups;
  t.component_count = components;
  t.key_count = keys;
  t.block_length = block;
  t.step_code = step_code;
  return t;
}

uint32_t bits_of(float f) {
  uint32_t b;
  std::memcpy(&b, &f, 4);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s SEED_DIR MUST_FAIL_DIR\n", argv[0]);
    return 1;
  }
  const std::string seeds = argv[1], must_fail = argv[2];
  auto seed = [&](const std::string& name, const std::vector<TrackInput>& tracks) {
    write(seeds + "/" + name + ".tdct", tdct::encode_tracks(tracks).stream);
  };
  // A LINEAR translation / rotation / scale channel set on uniform times (the common case).
  seed("trs-linear", {times(uniform_times(48, 24)), values(3, smooth(48, 3, 0.8), 1e-3f),
                      values(4, rotations(48), 2e-4f, 1, format::kTrackQuaternions), values(3, smooth(48, 3, 0.0), 1e-3f)});
  // Irregular key times (delta coding), times with a negative start and huge gaps, times whose order-key gaps
  // exceed the delta code (raw coding), and a STEP-like track with a cut (short blocks).
  std::vector<float> irregular, wild = {-3.5f, -1e-3f, 0.0f, 1e-30f, 7.0f, 1e6f, 3e9f};
  for (int k = 0; k < 40; ++k) irregular.push_back(float(k * k) * 0.01f + float(k) * 0.02f);
  seed("irregular-times-cut", {times(irregular), values(3, smooth(40, 3, 1.5, true), 1e-2f), times(wild),
                               values(1, smooth(7, 1, 3.0), 0.05f), times({-1e30f, 1.0f, 3e30f})});
  // CUBICSPLINE outputs (in-tangent, value, out-tangent per key): translation and rotation.
  seed("cubicspline", {times(uniform_times(30, 30)), values(3, smooth(30 * 3, 3, 0.5), 1e-3f, 3),
                       values(4, rotations(30, 3), 2e-4f, 3, format::kTrackQuaternions)});
  // Morph target weights: 40 targets, a constant track, one-key tracks.
  std::vector<float> weights;
  for (uint32_t k = 0; k < 60; ++k)
    for (uint32_t c = 0; c < 40; ++c) weights.push_back(float(0.5 + 0.5 * std::sin(0.1 * k + c)));
  seed("weights-constant-onekey", {times(uniform_times(60, 30)), values(40, weights, 1.0f / 256),
                                   values(2, std::vector<float>(120, 0.25f), 1e-3f), times({0.5f}),
                                   values(3, {1.0f, 2.0f, 3.0f}, 1e-3f), values(4, {0, 0, 0, 1}, 1e-4f, 1, format::kTrackQuaternions)});
  // A long track: 256-key blocks and a partial last one; coarse steps (few nonzero bands).
  seed("long", {times(uniform_times(700, 60)), values(3, smooth(700, 3, 4.0), 0.02f),
                values(4, rotations(700), 1e-3f, 1, format::kTrackQuaternions)});

  // ---- Must fail: the payload breaks the format (valid CRC) ----
  auto fail = [&](const std::string& name, const std::vector<uint8_t>& stream) {
    write(must_fail + "/tracks_" + name + ".tdct", stream);
  };
  auto constants = [](uint32_t n, float v) {
    return [n, v](tdct::EncodeIO& io, tdct::TrackModels&) {
      for (uint32_t i = 0; i < n; ++i) io.direct(bits_of(v), 32);
    };
  };
  fail("components_over_limit", hand_written({value_track(format::kValuesConstant, format::kMaxTrackComponents + 1, 2)},
                                             constants(format::kMaxTrackComponents + 1, 1.0f)));
  fail("keys_over_limit", hand_written({value_track(format::kValuesConstant, 1, format::kMaxTrackKeys + 1)}, constants(1, 1.0f)));
  fail("block_over_limit",
       hand_written({value_track(format::kValuesDct, 1, 300, format::kMaxTrackBlockLength + 1, -40)}, nullptr));
  fail("step_code_over_limit", hand_written({value_track(format::kValuesDct, 1, 8, 8, format::kMaxStepCode + 1)}, nullptr));
  fail("step_code_under_limit", hand_written({value_track(format::kValuesDct, 1, 8, 8, format::kMinStepCode - 1)}, nullptr));
  // 1024 components x 3 groups x 2^20 keys: every field within its limit, the total past kMaxTrackValues.
  fail("values_over_limit", hand_written({value_track(format::kValuesConstant, format::kMaxTrackComponents,
                                                      format::kMaxTrackKeys, 0, 0, 3)}, nullptr));
  // Three descriptors announced by the header, the payload ends inside the second.
  {
    std::vector<Track> three = {times_track(format::kTimesRaw, 5), value_track(format::kValuesConstant, 17, 9),
                                value_track(format::kValuesConstant, 5, 3)};
    fail("descriptors_cut", hand_written(three, nullptr, 1));
  }
  // Raw key times that decrease; a NaN constant; an infinite raw time.
  fail("times_not_increasing", hand_written({times_track(format::kTimesRaw, 3)}, [](tdct::EncodeIO& io, tdct::TrackModels&) {
         for (float t : {0.0f, 1.0f, 0.5f}) io.direct(bits_of(t), 32);
       }));
  fail("times_repeated", hand_written({times_track(format::kTimesRaw, 2)}, [](tdct::EncodeIO& io, tdct::TrackModels&) {
         for (float t : {1.0f, 1.0f}) io.direct(bits_of(t), 32);
       }));
  fail("times_infinite", hand_written({times_track(format::kTimesRaw, 2)}, [](tdct::EncodeIO& io, tdct::TrackModels&) {
         for (float t : {0.0f, INFINITY}) io.direct(bits_of(t), 32);
       }));
  fail("constant_nan", hand_written({value_track(format::kValuesConstant, 3, 4)}, constants(3, NAN)));
  // The track data ends early: a constant track of 8 components with 2 values coded.
  fail("data_cut", hand_written({value_track(format::kValuesConstant, 8, 4)}, constants(2, 1.0f)));
  return 0;
}
