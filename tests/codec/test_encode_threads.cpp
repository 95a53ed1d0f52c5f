// The multi-threaded encoder (parallel.h: candidate search, segmentation, quantisation, rate control, the track
// encoder's block-length search) gives the same bytes whatever the thread count. .ci/run also runs this program
// under ThreadSanitizer, so a data race in those paths fails CI even when it happens not to change the bytes.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "common/parallel.h"
#include "tdct_encoder.h"
#include "testgen/animation_generator.h"
#include "track_encoder.h"

namespace {

tdct::EncodeResult encode_with_threads(const tdct::MeshSequence& sequence, const tdct::EncoderParams& params,
                                       unsigned threads) {
  tdct::ScopedThreadCount scope(threads);
  tdct::EncoderInput input;
  input.positions = &sequence;
  return tdct::encode(input, params);
}

TEST(EncodeThreads, MotionStreamBytesDoNotDependOnTheThreadCount) {
  tdct::testgen::GeneratorOptions g;
  g.target_vertices = 400;
  g.frames = 24;
  for (tdct::testgen::Kind kind : {tdct::testgen::Kind::ArticulatedLimbs, tdct::testgen::Kind::ClothWave}) {
    g.kind = kind;
    const tdct::MeshSequence sequence = tdct::testgen::generate(g);
    for (const bool paper : {false, true}) {
      const tdct::EncoderParams params = paper ? tdct::paper_preset() : tdct::default_preset();
      const tdct::EncodeResult one = encode_with_threads(sequence, params, 1);
      ASSERT_FALSE(one.stream.empty());
      for (unsigned threads : {2u, 4u}) {
        const tdct::EncodeResult many = encode_with_threads(sequence, params, threads);
        EXPECT_EQ(many.stream, one.stream) << tdct::testgen::kind_name(kind) << (paper ? " paper" : " default")
                                           << ", " << threads << " threads";
      }
    }
  }
}

TEST(EncodeThreads, TrackStreamBytesDoNotDependOnTheThreadCount) {
  // A translation track (smooth, 300 keys: several block lengths are tried) and a rotation track.
  std::vector<tdct::TrackInput> tracks(2);
  tracks[0].kind = tdct::format::kTrackValues;
  tracks[0].components = 3;
  tracks[0].step = 1e-4f;
  tracks[1].kind = tdct::format::kTrackQuaternions;
  tracks[1].components = 4;
  tracks[1].step = 1e-4f;
  for (int k = 0; k < 300; ++k) {
    const double t = k / 30.0;
    for (double v : {std::sin(t), std::cos(0.7 * t), 0.1 * t}) tracks[0].values.push_back(float(v));
    const double half = 0.5 * std::sin(0.5 * t);
    for (double v : {std::sin(half), 0.0, 0.0, std::cos(half)}) tracks[1].values.push_back(float(v));
  }
  std::vector<uint8_t> one;
  {
    tdct::ScopedThreadCount scope(1);
    one = tdct::encode_tracks(tracks).stream;
  }
  ASSERT_FALSE(one.empty());
  for (unsigned threads : {2u, 4u}) {
    tdct::ScopedThreadCount scope(threads);
    EXPECT_EQ(tdct::encode_tracks(tracks).stream, one) << threads << " threads";
  }
}

}  // namespace
