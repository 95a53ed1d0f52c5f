// The keyed-track encoder (stream_type 1): animation sampler key times and values, coded with a blockwise
// temporal DCT (values) or exactly (times). The caller chooses each value track's quantisation step; the
// encoder chooses per track the coding (constant or DCT), the DCT block length (the smallest stream) and the
// key-time coding (uniform start + interval when it reproduces the times, else lossless).
#pragma once
#include <cstdint>
#include <vector>

#include "tdct_track_format.h"

namespace tdct {

struct TrackInput {
  format::TrackKind kind = format::kTrackValues;
  uint32_t groups = 1;      // 3 for a CUBICSPLINE output: in-tangent, value, out-tangent per key
  uint32_t components = 1;  // floats per element
  std::vector<float> values;  // key_count * groups * components floats, as the glTF accessor stores them
  // Values: the DCT quantisation step (> 0; the encoder uses the largest step of the format's grid not above it,
  // see format::step_of_code). A track whose values all lie within step / 2 of one value per component is coded
  // as a constant.
  float step = 0;
  // Values: after rounding, adjust coefficients so that no key's error exceeds 0.6 step (rotations: 0.45 step
  // perpendicular to the unit quaternion) where a few adjustments can. Off: plain rounding (the golden stream's).
  bool limit_key_errors = true;
  uint32_t key_count() const { return uint32_t(values.size() / (size_t(groups) * components)); }
};

struct EncodedTracks {
  std::vector<uint8_t> stream;
  std::vector<format::TrackHeader::Track> records;  // the coding chosen per track
  std::vector<std::vector<float>> decoded;           // what the runtime decoder reconstructs, per track
  std::vector<uint64_t> track_bits;                  // payload bits spent per track (estimated when alone)
};

// Throws std::invalid_argument for inputs the format cannot carry (times not strictly increasing or not
// finite, values not finite, counts outside the format's limits, a step that is not positive).
EncodedTracks encode_tracks(const std::vector<TrackInput>& tracks);

// Codes one value track alone with step `step` and returns what the decoder reconstructs: the converter's
// step search uses it to measure the error before it writes the stream.
std::vector<float> reconstruct_track(const TrackInput& track, uint64_t* bits = nullptr);

// The step code (format::step_of_code) the encoder uses for a requested step: the largest whose step is not
// above `step`. Two steps of one code give the same stream. Throws std::invalid_argument below the finest code.
int32_t track_step_code(float step);

// Rotation key values made sign-continuous: q_k is negated when dot(q_k, q_{k-1}) < 0, which leaves every
// rotation (and the shortest-path interpolation of LINEAR and STEP samplers) unchanged and keeps the signal
// smooth for the transform. Not for CUBICSPLINE, whose tangents interpolate the stored signs.
void make_quaternions_continuous(std::vector<float>& xyzw);

}  // namespace tdct
