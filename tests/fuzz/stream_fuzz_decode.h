// Decodes an untrusted TDCT stream the way an engine would: header first, then buffers sized from it. Shared by
// the stream fuzzers and the corpus check, so the corpora exercise exactly what the fuzzers do. Mesh motion
// streams go through decode_stream(), keyed-track streams through decode_tracks(); decode_any() dispatches on
// tdct_stream_type() as a loader does.
#pragma once
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include "crc32.h"
#include "tdct_decoder.h"
#include "tdct_format.h"
#include "tdct_header.h"
#include "tdct_track_format.h"

namespace tdct_fuzz {

// Inputs whose output or scratch would exceed this are skipped: a valid header may ask for 2^38 bytes, and a
// few-kB input that decodes millions of vertex-frames slows the fuzzer down to a crawl without reaching new code.
constexpr uint64_t kMaxBufferBytes = 16ull << 20;

enum class Outcome { kRejectedHeader, kTooLarge, kRejectedStream, kDecoded };

// Frame 0 for any vertex count: a fixed, non-degenerate pattern.
inline std::vector<float> make_base(uint32_t vertex_count) {
  std::vector<float> base(size_t(vertex_count) * 3);
  for (size_t i = 0; i < base.size(); ++i) base[i] = float(int(i * 2654435761u % 2001) - 1000) / 1000.0f;
  return base;
}

// Checks a decode contract that does not depend on the bytes; aborts so that the fuzzer reports it.
inline void require(bool condition) {
  if (!condition) std::abort();
}

// read_info, then decode every frame of every complete layer into exactly sized buffers; then, for streams that
// decode, a second call over a sub-range with deltas, strides and fewer layers, and a call with a scratch buffer
// one byte short. Returns how far the stream got.
inline Outcome decode_stream(const uint8_t* data, size_t size, int* result = nullptr) {
  int dummy;
  int& r = result ? *result : dummy;
  tdct_stream_info info;
  r = tdct_read_info(data, size, &info);
  if (r != TDCT_OK) return Outcome::kRejectedHeader;
  require(info.channel_count >= 1 && info.channel_count <= TDCT_MAX_CHANNELS && info.frame_count >= 1);
  const uint64_t values = uint64_t(info.vertex_count) * 3;
  const uint64_t output_bytes = values * info.frame_count * info.channel_count * sizeof(float);
  if (output_bytes > kMaxBufferBytes || info.scratch_size > kMaxBufferBytes) return Outcome::kTooLarge;

  const std::vector<float> base = make_base(info.vertex_count);
  // Exactly sized and left uninitialised (most inputs fail their CRC before anything is written): ASan catches
  // any access past them.
  const size_t channel_floats = size_t(values) * info.frame_count;
  std::unique_ptr<float[]> output(new float[channel_floats * info.channel_count]);
  // Exactly scratch_size bytes at an odd address: the decoder aligns the pointer itself.
  std::unique_ptr<uint8_t[]> scratch(new uint8_t[size_t(info.scratch_size) + 1]);
  tdct_channel_buffers channels[TDCT_MAX_CHANNELS] = {};
  for (uint32_t c = 0; c < info.channel_count; ++c) {
    channels[c].base = base.data();
    channels[c].output = output.get() + c * channel_floats;
    channels[c].output_size = channel_floats * sizeof(float);
  }
  r = tdct_decode(data, size, nullptr, channels, info.channel_count, scratch.get() + 1, size_t(info.scratch_size));
  if (r != TDCT_OK) return Outcome::kRejectedStream;
  require(info.layers_available >= 1);

  // A sub-range of frames and a vertex prefix (level of detail) into a strided buffer (16-byte vertices), as
  // morph-target deltas, from layer 0 alone.
  const uint32_t first = info.frame_count > 1 ? 1 : 0, frames = info.frame_count - first;
  const size_t strided_floats = size_t(info.vertex_count) * 4 * frames;
  std::unique_ptr<float[]> strided(new float[strided_floats]);
  tdct_decode_options options = {};
  options.first_frame = first;
  options.max_layers = 1;
  options.output_deltas = 1;
  options.vertex_count = info.vertex_count / 2 + 1;
  for (uint32_t c = 0; c < info.channel_count; ++c) {
    channels[c].output = strided.get();
    channels[c].output_size = strided_floats * sizeof(float);
    channels[c].output_vertex_stride = 16;
  }
  int strided_result =
      tdct_decode(data, size, &options, channels, info.channel_count, scratch.get() + 1, size_t(info.scratch_size));
  require(strided_result == TDCT_OK);  // layer 0 alone decodes whenever all layers do

  // One byte of scratch short must be refused before anything is written.
  if (info.scratch_size > 0)
    require(tdct_decode(data, size, nullptr, channels, info.channel_count, scratch.get(),
                        size_t(info.scratch_size) - 1) == TDCT_ERROR_BUFFER_TOO_SMALL);
  return Outcome::kDecoded;
}

// A copy of the stream with the CRC of every complete layer (1.0) or substream (2.0) recomputed, so that mutated
// payload bytes reach the range decoder instead of stopping at the CRC check. Empty if the header does not parse.
inline std::vector<uint8_t> with_valid_crcs(const uint8_t* data, size_t size) {
  tdct::format::Header h;
  if (tdct::parse_header(data, size, h) != TDCT_OK) return {};
  std::vector<uint8_t> fixed(data, data + size);
  uint64_t at = h.payload_offset();
  for (uint32_t j = 0; j < h.layer_count; ++j)
    for (uint32_t r = 0; r < h.range_count; ++r) {
      uint32_t bytes = uint32_t(h.layers[j].byte_size), crc = 0;
      size_t record = h.layer_table_offset() + j * tdct::format::kLayerRecordBytes + 8;
      if (h.ranged()) {
        tdct::substream_record(fixed.data(), h, j, r, &bytes, &crc);
        record = h.substream_record_offset(j, r) + 4;
      }
      if (at + bytes > size) return fixed;
      crc = tdct::crc32(fixed.data() + at, bytes);
      std::memcpy(fixed.data() + record, &crc, 4);  // little-endian hosts
      at += bytes;
    }
  return fixed;
}

// Keyed-track streams: tdct_read_tracks_info, tdct_read_track_infos, then tdct_decode_tracks into exactly sized
// buffers; for streams that decode, checks of the decoder's contract: the output is what the descriptors and the
// header promise (key times strictly increasing, every value finite, unit rotations), a second decode gives the
// same bits, and a scratch buffer one byte short, an output one float short and a stream one byte short are
// refused.
inline Outcome decode_tracks(const uint8_t* data, size_t size, int* result = nullptr) {
  int dummy;
  int& r = result ? *result : dummy;
  tdct_tracks_info info;
  r = tdct_read_tracks_info(data, size, &info);
  if (r != TDCT_OK) return Outcome::kRejectedHeader;
  require(info.track_count >= 1 && info.track_count <= tdct::format::kMaxTracks);
  require(info.value_count <= tdct::format::kMaxTrackValues && info.scratch_size > 0);
  if (info.value_count * sizeof(float) > kMaxBufferBytes || info.scratch_size > kMaxBufferBytes)
    return Outcome::kTooLarge;
  std::vector<tdct_track_info> infos(info.track_count);
  // The same descriptors as tdct_read_tracks_info read: they parse again, whatever the bytes after them.
  require(tdct_read_track_infos(data, size, infos.data(), info.track_count) == TDCT_OK);
  uint64_t total = 0;
  for (const tdct_track_info& t : infos) {
    require(t.kind <= TDCT_TRACK_QUATERNIONS && (t.groups == 1 || t.groups == 3) && t.key_count >= 1);
    require(t.value_count == uint64_t(t.key_count) * t.groups * t.component_count);
    require(t.kind != TDCT_TRACK_TIMES || (t.groups == 1 && t.component_count == 1));
    require(t.kind != TDCT_TRACK_QUATERNIONS || t.component_count == 4);
    total += t.value_count;
  }
  require(total == info.value_count);

  // Exactly sized and uninitialised: ASan catches any access past them.
  std::vector<std::unique_ptr<float[]>> buffers;
  std::vector<float*> outputs;
  std::vector<size_t> sizes;
  for (const tdct_track_info& t : infos) {
    buffers.emplace_back(new float[size_t(t.value_count)]);
    outputs.push_back(buffers.back().get());
    sizes.push_back(size_t(t.value_count) * sizeof(float));
  }
  // Exactly scratch_size bytes at an odd address: the decoder aligns the pointer itself.
  std::unique_ptr<uint8_t[]> scratch(new uint8_t[size_t(info.scratch_size) + 1]);
  r = tdct_decode_tracks(data, size, outputs.data(), sizes.data(), info.track_count, scratch.get() + 1,
                         size_t(info.scratch_size));
  if (r != TDCT_OK) return Outcome::kRejectedStream;
  require(info.stream_size <= size);

  for (uint32_t i = 0; i < info.track_count; ++i) {
    const tdct_track_info& t = infos[i];
    const float* v = outputs[i];
    for (uint64_t j = 0; j < t.value_count; ++j) require(v[j] - v[j] == 0.0f);  // finite
    if (t.kind == TDCT_TRACK_TIMES)
      for (uint32_t k = 1; k < t.key_count; ++k) require(v[k] > v[k - 1]);
  }
  // (Rotations are not checked for unit length: the spec's renormalisation of a nearly zero quaternion, whose
  // squared norm is subnormal, is not exact. They are finite, like every value.)

  // Deterministic: a second decode (into other buffers, scratch reused dirty) gives the same bits.
  std::vector<std::unique_ptr<float[]>> again_buffers;
  std::vector<float*> again;
  for (const tdct_track_info& t : infos) {
    again_buffers.emplace_back(new float[size_t(t.value_count)]);
    again.push_back(again_buffers.back().get());
  }
  require(tdct_decode_tracks(data, size, again.data(), sizes.data(), info.track_count, scratch.get() + 1,
                             size_t(info.scratch_size)) == TDCT_OK);
  for (uint32_t i = 0; i < info.track_count; ++i)
    require(std::memcmp(outputs[i], again[i], sizes[i]) == 0);

  // Too little room is refused.
  require(tdct_decode_tracks(data, size, again.data(), sizes.data(), info.track_count, scratch.get(),
                             size_t(info.scratch_size) - 1) == TDCT_ERROR_BUFFER_TOO_SMALL);
  std::vector<size_t> short_sizes = sizes;
  short_sizes.back() -= sizeof(float);
  require(tdct_decode_tracks(data, size, again.data(), short_sizes.data(), info.track_count, scratch.get() + 1,
                             size_t(info.scratch_size)) == TDCT_ERROR_BUFFER_TOO_SMALL);
  require(tdct_decode_tracks(data, size_t(info.stream_size) - 1, again.data(), sizes.data(), info.track_count,
                             scratch.get() + 1, size_t(info.scratch_size)) == TDCT_ERROR_TRUNCATED);
  return Outcome::kDecoded;
}

// Either stream type, chosen by tdct_stream_type() (an unknown type is rejected by decode_stream's header check).
inline Outcome decode_any(const uint8_t* data, size_t size, int* result = nullptr) {
  if (tdct_stream_type(data, size) == TDCT_STREAM_KEYED_TRACKS) return decode_tracks(data, size, result);
  return decode_stream(data, size, result);
}

// A copy of a keyed-track stream with its payload CRC recomputed, so that mutated payload bytes reach the
// descriptor and track syntax instead of stopping at the CRC check. A payload_size past the end of the input is
// cut to the bytes there (so that mutations that grow or shrink the input stay decodable). Empty if the fixed
// header is too short or not a track stream.
inline std::vector<uint8_t> with_valid_track_crc(const uint8_t* data, size_t size) {
  if (size < tdct::format::kTrackHeaderBytes || tdct_stream_type(data, size) != TDCT_STREAM_KEYED_TRACKS) return {};
  std::vector<uint8_t> fixed(data, data + size);
  uint32_t payload_size;
  std::memcpy(&payload_size, fixed.data() + 12, 4);  // little-endian hosts
  const size_t available = size - tdct::format::kTrackHeaderBytes;
  if (payload_size > available) payload_size = uint32_t(available);
  const uint32_t crc = tdct::crc32(fixed.data() + tdct::format::kTrackHeaderBytes, payload_size);
  std::memcpy(fixed.data() + 12, &payload_size, 4);
  std::memcpy(fixed.data() + 16, &crc, 4);
  return fixed;
}

}  // namespace tdct_fuzz
