// Helpers shared by the codec tests: decoding through the public C API and error measurement.
#pragma once
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <utility>
#include <map>
#include <string>
#include <vector>

#include "common/mesh_sequence.h"
#include "crc32.h"
#include "tdct_decoder.h"
#include "tdct_header.h"

namespace tdct_test {

// Decodes every frame of a single-channel stream (positions) of `vertices` vertices and `frames` frames; returns the
// tdct_result. level_vertices: decode only the first that many vertices (a level of detail; 0: all). parallel:
// through tdct_decode_parallel with its jobs (the scratch gets TDCT_JOB_SCRATCH_BYTES for each), else tdct_decode.
inline int decode_positions(const std::vector<uint8_t>& stream, size_t size, const float* base, uint32_t vertices,
                            uint32_t frames, std::vector<float>& out, uint32_t max_layers = 0,
                            uint32_t level_vertices = 0, const tdct_parallel_options* parallel = nullptr) {
  tdct_stream_info info;
  int r = tdct_read_info(stream.data(), size, &info);
  if (r != TDCT_OK) return r;
  if (info.vertex_count != vertices || info.frame_count != frames || info.channel_count != 1) return -100;
  const uint64_t job_scratch = parallel ? parallel->job_count * TDCT_JOB_SCRATCH_BYTES(info.block_length) : 0;
  std::vector<uint8_t> scratch(size_t(info.scratch_size + job_scratch));
  out.assign(size_t(level_vertices ? level_vertices : vertices) * frames * 3, 0.0f);
  tdct_channel_buffers io = {};
  io.base = base;
  io.output = out.data();
  io.output_size = out.size() * sizeof(float);
  tdct_decode_options options = {};
  options.max_layers = max_layers;
  options.vertex_count = level_vertices;
  if (parallel)
    return tdct_decode_parallel(stream.data(), size, &options, &io, 1, scratch.data(), scratch.size(), parallel);
  return tdct_decode(stream.data(), size, &options, &io, 1, scratch.data(), scratch.size());
}

// Where substream (layer j, range r) of a 2.0 stream lies: {offset, size}.
inline std::pair<size_t, size_t> substream_bytes(const std::vector<uint8_t>& stream, uint32_t j, uint32_t r) {
  tdct::format::Header h;
  if (tdct::parse_header(stream.data(), stream.size(), h) != TDCT_OK || !h.ranged()) return {0, 0};
  uint64_t at = h.payload_offset();
  for (uint32_t jj = 0; jj <= j; ++jj)
    for (uint32_t rr = 0; rr < h.range_count; ++rr) {
      uint32_t size, crc;
      tdct::substream_record(stream.data(), h, jj, rr, &size, &crc);
      if (jj == j && rr == r) return {size_t(at), size_t(size)};
      at += size;
    }
  return {0, 0};
}

// Recomputes, in place, the CRC of every complete layer (1.0) or substream (2.0), so that changed payload bytes
// reach the range decoder instead of stopping at the CRC check.
inline void fix_crcs(std::vector<uint8_t>& stream) {
  tdct::format::Header h;
  if (tdct::parse_header(stream.data(), stream.size(), h) != TDCT_OK) return;
  uint64_t at = h.payload_offset();
  for (uint32_t j = 0; j < h.layer_count; ++j)
    for (uint32_t r = 0; r < h.range_count; ++r) {
      uint32_t size = uint32_t(h.layers[j].byte_size), crc = 0;
      size_t record = h.layer_table_offset() + j * tdct::format::kLayerRecordBytes + 8;
      if (h.ranged()) {
        tdct::substream_record(stream.data(), h, j, r, &size, &crc);
        record = h.substream_record_offset(j, r) + 4;
      }
      if (at + size > stream.size()) return;
      crc = tdct::crc32(stream.data() + at, size);
      std::memcpy(stream.data() + record, &crc, 4);  // little-endian hosts
      at += size;
    }
}

// Mean over frames of the per-frame vertex rmse (METRICS.md), model units.
inline double mean_rmse(const tdct::MeshSequence& a, const std::vector<float>& b) {
  double total = 0;
  const size_t width = size_t(a.vertex_count) * 3;
  for (uint32_t f = 0; f < a.frame_count; ++f) {
    double sum = 0;
    for (size_t i = 0; i < width; ++i) {
      double e = double(a.positions[f * width + i]) - double(b[f * width + i]);
      sum += e * e;
    }
    total += std::sqrt(sum / a.vertex_count);
  }
  return total / a.frame_count;
}

// Progressive transmission: decodes every layer prefix (1, 2, ... layers) of a single-channel stream and expects
// the error rmse_of(decoded frames) never to grow from one prefix to the next. `what` names the case in failures.
template <class RmseOf>
void expect_rmse_falls_at_every_layer(const std::vector<uint8_t>& stream, const tdct::MeshSequence& seq,
                                      RmseOf rmse_of, const std::string& what) {
  tdct_stream_info info;
  ASSERT_EQ(tdct_read_info(stream.data(), stream.size(), &info), TDCT_OK) << what;
  double previous = INFINITY;
  for (uint32_t layers = 1; layers <= info.layer_count; ++layers) {
    std::vector<float> out;
    ASSERT_EQ(decode_positions(stream, stream.size(), seq.frame(0), seq.vertex_count, seq.frame_count, out, layers),
              TDCT_OK)
        << what << ", " << layers << " layers";
    const double rmse = rmse_of(out);
    EXPECT_LE(rmse, previous) << what << ", " << layers << " layers";
    previous = rmse;
  }
}

// Two partitions are equal up to renaming of the labels.
inline bool same_partition(const std::vector<uint32_t>& a, const std::vector<uint32_t>& b) {
  if (a.size() != b.size()) return false;
  std::map<uint32_t, uint32_t> ab, ba;
  for (size_t i = 0; i < a.size(); ++i) {
    auto x = ab.emplace(a[i], b[i]);
    auto y = ba.emplace(b[i], a[i]);
    if (x.first->second != b[i] || y.first->second != a[i]) return false;
  }
  return true;
}

}  // namespace tdct_test
