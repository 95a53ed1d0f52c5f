// The stream decoder behind the C API of tdct_decoder.h.
#include "tdct_decoder.h"

#include <cmath>
#include <cstring>
#include <new>

#include "crc32.h"
#include "dct_basis.h"
#include "tdct_format.h"
#include "tdct_header.h"
#include "tdct_prediction.h"
#include "tdct_syntax.h"

namespace tdct {
namespace {

// Reconstruction works on chunks of kChunkVertices vertices: their coefficients (kLanes = 3 per vertex, the
// same band side by side) are gathered, dequantised and stripped of all-zero bands once, then every frame of the
// block is one accumulation over the remaining bands, kLanes lanes wide. Each lane's arithmetic is exactly the
// spec's (acc starts at +0, bands in increasing order, one rounding per operation), so any chunking, lane width
// or vectorisation gives the same floats. Skipping a band whose coefficients are all zero in the chunk is exact:
// the skipped terms are basis * (0 * step) = +-0, and acc, which starts at +0 and can never become -0 (a sum is
// -0 only if both operands are), is unchanged by adding +-0.
constexpr uint32_t kChunkVertices = 16;
constexpr uint32_t kLanes = kChunkVertices * 3;
constexpr uint64_t kAlign = 64;
constexpr uint64_t kMaxScratch = uint64_t(1) << 38;
constexpr uint32_t kMaxJobs = 1024;
// A job's workspace (at most TDCT_JOB_SCRATCH_BYTES(N) bytes) holds, for each chunk of a group of up to kMaxGroup chunks,
// its dequantised bands (N x kLanes floats) and their band numbers (N). A group's frames are written frame by
// frame, so each frame's writes are one contiguous run of group x 192 bytes (few pages and write streams at once).
constexpr uint64_t kChunkSpectrumBytes = kLanes * sizeof(float) + sizeof(uint32_t);  // per band
constexpr uint32_t kMaxGroup = 16;

uint32_t group_chunks(uint64_t job_bytes, uint32_t block_length) {
  const uint64_t fit = job_bytes / (kChunkSpectrumBytes * block_length);
  return fit < 1 ? 1 : fit > kMaxGroup ? kMaxGroup : uint32_t(fit);
}

struct Models {
  LabelModels labels;
  AffineModels affine;
  EndOfBlockModels end_of_block[format::kMaxChannels];
  CoefficientModels coefficients[format::kMaxChannels];
  BasisModels basis;
};
// A dequantised map laid out for prediction one vertex at a time: column t of L (rows 0..2), then the offset, 12
// floats packed (the size of its 12 quantised coefficients, dequantised in their place). Row r of
// p = L (x0 - c) + offset is lane r of ((col0 d0 + col1 d1) + col2 d2) + offset: the spec's operations in the spec's
// order, three rows at once. A 4-float load of a column or of the offset takes one float of what follows as lane 3,
// which is spare (never stored); the maps array ends with kMapPadFloats zeros so the last load stays inside it.
struct ColumnMap {
  float column[3][3];
  float offset[3];
};
static_assert(sizeof(ColumnMap) == 12 * sizeof(int32_t), "maps are dequantised in place of their coefficients");
constexpr uint64_t kMapPadFloats = 1;

#if defined(__GNUC__) || defined(__clang__)
typedef float Float4 __attribute__((vector_size(16)));
#define TDCT_HAVE_FLOAT4 1
#endif

uint64_t align_up(uint64_t x) { return (x + kAlign - 1) & ~(kAlign - 1); }

// Where the decoded coefficient rows live: in the scratch (the output is written only by a successful decode),
// or in the output buffers, band c of block b in the slot of the block's frame c (the coefficients of a block fit
// exactly in its frames; each vertex chunk is gathered before its frames are written).
enum class Storage { kScratch, kOutput };

// Byte offsets of every scratch array, from the header alone.
struct ScratchLayout {
  uint64_t models, labels, maps, eob, coded, active, coefficients, basis, basis_last, cosines, jobs, job_bytes, total;
  // 2.1's coded bases: per (channel, block) its component count and its table (frames x basis_columns floats,
  // only for the channels that code one), and the quantised values of one block while it is decoded.
  uint64_t basis_components, coded_bases, basis_values, coded_basis_channel_floats;
  uint32_t group;  // vertex chunks a job reconstructs at once

  ScratchLayout(const format::Header& h, Storage storage, uint32_t job_count) {
    const uint64_t v = h.vertex_count, t = h.coded_frames(), k = h.cluster_count, c = h.channel_count;
    const uint64_t n = h.block_length, n_last = h.block_count() ? h.block_frames(h.block_count() - 1) : 0;
    uint64_t at = 0;
    models = at;
    at = align_up(at + sizeof(Models));
    labels = at;
    at = align_up(at + v * sizeof(uint16_t));
    maps = at;  // the quantised maps, then (in place) the dequantised ones
    at = align_up(at + k * t * sizeof(ColumnMap) + kMapPadFloats * sizeof(float));
    eob = at;
    at = align_up(at + c * h.block_count() * v * 3 * sizeof(uint16_t));
    coded = at;  // per (range, channel, block)
    at = align_up(at + uint64_t(h.range_count) * c * h.block_count() * sizeof(uint32_t));
    active = at;
    at = align_up(at + c * h.block_count() * sizeof(uint32_t));
    coefficients = at;
    if (storage == Storage::kScratch) at = align_up(at + c * t * v * 3 * sizeof(float));
    basis = at;
    at = align_up(at + n * n * sizeof(float));
    basis_last = at;
    if (n_last != n) at = align_up(at + n_last * n_last * sizeof(float));
    cosines = at;
    at = align_up(at + 4 * n * sizeof(double));
    uint32_t coded_channels = 0;
    for (uint32_t ch = 0; ch < c; ++ch) coded_channels += h.coded_basis(ch);
    basis_components = at;
    at = align_up(at + c * h.block_count() * sizeof(uint32_t));
    coded_basis_channel_floats =
        h.block_count() ? (h.block_count() - 1) * n * h.basis_columns(uint32_t(n)) + n_last * h.basis_columns(uint32_t(n_last)) : 0;
    coded_bases = at;
    at = align_up(at + coded_channels * coded_basis_channel_floats * sizeof(float));
    basis_values = at;
    if (coded_channels) at = align_up(at + n * h.basis_columns(uint32_t(n)) * (sizeof(int32_t) + 1));
    // A job's workspace: its contexts while it entropy-decodes, then its group of chunk spectra. The group is sized
    // as if the job had TDCT_JOB_SCRATCH_BYTES(N) (the documented bound), and only what it uses is reserved.
    group = group_chunks(TDCT_JOB_SCRATCH_BYTES(n), uint32_t(n ? n : 1));
    const uint64_t spectra = uint64_t(group) * n * kChunkSpectrumBytes;
    job_bytes = align_up(spectra > sizeof(Models) ? spectra : sizeof(Models));
    jobs = at;
    at += job_count * job_bytes;
    total = at + kAlign;  // room to align the caller's pointer
  }
};

struct LayerView {
  const uint8_t* data;
  uint64_t size;
};

int count_available_layers(const format::Header& h, size_t stream_size, LayerView* views, uint64_t* ends) {
  uint64_t offset = h.payload_offset();
  int available = 0;
  bool complete = true;
  for (uint32_t j = 0; j < h.layer_count; ++j) {
    offset += h.layers[j].byte_size;
    if (ends) ends[j] = offset;
    if (complete && offset <= stream_size) {
      if (views) views[j].size = h.layers[j].byte_size;
      ++available;
    } else {
      complete = false;
    }
  }
  return available;
}

bool check_buffer(const float* data, size_t size, size_t vertex_stride, size_t frame_stride, uint64_t vertices,
                  uint64_t frames) {
  if (!data || vertex_stride % 4 || frame_stride % 4 || vertex_stride < 12) return false;
  if (frames == 0) return true;
  uint64_t last = (frames - 1) * uint64_t(frame_stride) + (vertices - 1) * uint64_t(vertex_stride) + 12;
  return last <= size;
}

// A channel's buffers with the defaults resolved.
struct ChannelIO {
  const uint8_t* base;
  size_t base_stride;
  uint8_t* out;
  size_t vertex_stride, frame_stride;
};

// The validated arguments of one decode.
struct Request {
  uint32_t first_frame, frame_count, vertices, layers;
  bool deltas;
  ChannelIO io[format::kMaxChannels];
};

struct Range {
  uint64_t begin, end;  // 64-bit even on 32-bit targets, so that no end wraps
  bool overlaps(const Range& o) const { return begin < o.end && o.begin < end; }
};

// The coefficients can live in the outputs when the call writes every coded frame of every vertex, packed
// vertices (so a frame slot holds one 3V row), and no channel's coefficient frames overlap another output or any
// base (which reconstruction still reads).
bool output_storage_possible(const format::Header& h, const Request& r) {
  if (r.vertices != h.vertex_count || r.first_frame > 1 || r.first_frame + r.frame_count != h.frame_count)
    return false;
  const uint64_t row = uint64_t(h.vertex_count) * 12;
  Range coefficients[format::kMaxChannels], outputs[format::kMaxChannels], bases[format::kMaxChannels];
  for (uint32_t c = 0; c < h.channel_count; ++c) {
    const ChannelIO& io = r.io[c];
    if (io.vertex_stride != 12 || io.frame_stride < row) return false;
    const uint64_t out = reinterpret_cast<uintptr_t>(io.out);
    outputs[c] = {out, out + (r.frame_count - 1) * uint64_t(io.frame_stride) + row};
    coefficients[c] = {out + (1 - r.first_frame) * uint64_t(io.frame_stride), outputs[c].end};
    const uint64_t base = reinterpret_cast<uintptr_t>(io.base);
    bases[c] = {base, base + (h.vertex_count - 1) * uint64_t(io.base_stride) + 12};
  }
  for (uint32_t c = 0; c < h.channel_count; ++c)
    for (uint32_t d = 0; d < h.channel_count; ++d) {
      if (coefficients[c].overlaps(bases[d])) return false;
      if (c != d && coefficients[c].overlaps(outputs[d])) return false;
    }
  return true;
}

uint32_t chunk_count(uint32_t vertices) { return (vertices + kChunkVertices - 1) / kChunkVertices; }

uint32_t effective_jobs(uint32_t requested, uint32_t vertices) {
  uint32_t jobs = requested ? requested : 1;
  if (jobs > kMaxJobs) jobs = kMaxJobs;
  const uint32_t chunks = chunk_count(vertices);
  return jobs < chunks ? jobs : (chunks ? chunks : 1);
}

// A gathered vertex chunk: its non-zero dequantised bands and the frame-independent prediction inputs.
struct Chunk {
  uint32_t v0, v1, count;
  float* x;          // count x kLanes dequantised coefficients
  uint32_t* active;  // their bands
  float x0[kLanes + 1], centered[kLanes + 1];  // + 1: the spare lane of the last vertex's 4-float word
  float dl[3][kLanes];                         // with one_label: dl[t][3 v + a] = centered[3 v + t]
  uint16_t labels[kChunkVertices];
  bool one_label;
};

class Decoder {
 public:
  Decoder(const format::Header& h, uint8_t* scratch, const ScratchLayout& layout, Storage storage, const Request& r)
      : h_(h), r_(r), storage_(storage), layout_(layout), scratch_(scratch) {
    models_ = new (scratch + layout_.models) Models();
    labels_ = reinterpret_cast<uint16_t*>(scratch + layout_.labels);
    maps_ = reinterpret_cast<ColumnMap*>(scratch + layout_.maps);
    eob_ = reinterpret_cast<uint16_t*>(scratch + layout_.eob);
    coefficients_ = reinterpret_cast<float*>(scratch + layout_.coefficients);
    active_ = reinterpret_cast<uint32_t*>(scratch + layout_.active);
    coded_ = reinterpret_cast<uint32_t*>(scratch + layout_.coded);
    std::memset(scratch + layout_.basis_components, 0, size_t(h.channel_count) * h.block_count() * sizeof(uint32_t));
  }

  // Version 1.0: the layers one after another, contexts continuing from layer to layer.
  int decode_layers(const uint8_t* payload, const LayerView* views, uint32_t layer_count) {
    for (uint32_t j = 0; j < layer_count; ++j) {
      const uint8_t* data = payload;
      payload += views[j].size;
      if (crc32(data, size_t(views[j].size)) != h_.layers[j].crc32) return TDCT_ERROR_CORRUPT;
      RangeDecoder rc(data, size_t(views[j].size));
      DecodeIO io{rc};
      if (j == 0) decode_side_information(io);
      for (uint32_t band = h_.layers[j].first_band; band < h_.layer_end_band(j) && !io.failed; ++band)
        decode_band(io, band, 0);
      if (io.failed || rc.overrun()) return TDCT_ERROR_CORRUPT;
    }
    bands_decoded_ = layer_count ? h_.layer_end_band(layer_count - 1) : 0;
    return TDCT_OK;
  }

  // Version 2.0: range r's substreams of layers [0, layer_count), each with fresh contexts (`models`, the
  // calling job's). With `maps_only`, only the affine map share at the start of its layer-0 substream (a range
  // past the decoded vertices). Ranges write disjoint memory, so they decode on any jobs in any order.
  int decode_range(const uint8_t* stream, uint32_t r, uint32_t layer_count, bool maps_only, Models* models) {
    const uint32_t v0 = h_.range_begin(r), v1 = h_.range_end(r);
    uint64_t layer_start = h_.payload_offset();
    for (uint32_t j = 0; j < layer_count; ++j) {
      uint64_t offset = layer_start;
      uint32_t size = 0, crc = 0;
      for (uint32_t s = 0; s <= r; ++s) {
        substream_record(stream, h_, j, s, &size, &crc);
        if (s < r) offset += size;
      }
      layer_start += h_.layers[j].byte_size;
      const uint8_t* data = stream + offset;
      if (crc32(data, size) != crc) return TDCT_ERROR_CORRUPT;
      new (models) Models();
      RangeDecoder rc(data, size);
      DecodeIO io{rc};
      if (j == 0) {
        decode_map_share(io, models->affine, r);
        if (maps_only) return io.failed || rc.overrun() ? TDCT_ERROR_CORRUPT : TDCT_OK;
        if (!io.failed) code_labels(io, models->labels, h_.cluster_count, v1 - v0, labels_ + v0);
        if (!io.failed) decode_end_of_block(io, models->end_of_block, r);
        if (!io.failed && r == 0) decode_bases(io, models->basis);
      }
      for (uint32_t band = h_.layers[j].first_band; band < h_.layer_end_band(j) && !io.failed; ++band)
        decode_band(io, band, r, models->coefficients);
      if (io.failed || rc.overrun()) return TDCT_ERROR_CORRUPT;
    }
    return TDCT_OK;
  }
  void set_bands_decoded(uint32_t layer_count) {
    bands_decoded_ = layer_count ? h_.layer_end_band(layer_count - 1) : 0;
  }

  // Serial work between entropy decoding and the reconstruction jobs: the maps, the active band counts, the bases.
  void prepare() {
    prepare_maps();
    uint32_t columns_full = 0, columns_last = 0;
    const uint32_t blocks = h_.block_count();
    for (uint32_t ch = 0; ch < h_.channel_count; ++ch)
      for (uint32_t b = 0; b < blocks; ++b) {
        uint32_t& columns = b + 1 == blocks && h_.block_frames(b) != h_.block_length ? columns_last : columns_full;
        const uint32_t n = active_bands(ch, b);
        active_[size_t(ch) * blocks + b] = n;
        columns = n > columns ? n : columns;
      }
    columns_full_ = columns_full;
    columns_last_ = columns_last;
    double* cosines = reinterpret_cast<double*>(scratch_ + layout_.cosines);
    if (columns_full) basis_table(h_.block_length, columns_full, cosines, basis_full());
    if (columns_last) basis_table(h_.block_frames(blocks - 1), columns_last, cosines, basis_last());
  }

  // Job `job` of `jobs`: every channel and block of one contiguous range of vertex chunks.
  void reconstruct(uint32_t job, uint32_t jobs) {
    const uint32_t chunks = chunk_count(r_.vertices);
    const uint32_t c0 = uint32_t(uint64_t(chunks) * job / jobs), c1 = uint32_t(uint64_t(chunks) * (job + 1) / jobs);
    if (c0 >= c1) return;
    const uint32_t v_begin = c0 * kChunkVertices;
    const uint32_t v_end = c1 * kChunkVertices < r_.vertices ? c1 * kChunkVertices : r_.vertices;
    uint8_t* workspace = scratch_ + layout_.jobs + uint64_t(job) * layout_.job_bytes;
    const uint32_t last = r_.first_frame + r_.frame_count;
    for (uint32_t ch = 0; ch < h_.channel_count; ++ch) {
      if (r_.first_frame == 0) write_base_frame(r_.io[ch], v_begin, v_end);
      for (uint32_t b = 0; b < h_.block_count(); ++b) {
        const uint32_t begin = 1 + b * h_.block_length, end = begin + h_.block_frames(b);
        const uint32_t lo = begin > r_.first_frame ? begin : r_.first_frame;
        const uint32_t hi = end < last ? end : last;
        if (lo >= hi) continue;
        const uint32_t group = layout_.group;
        const uint64_t spectrum_floats = uint64_t(h_.block_length) * kLanes;
        for (uint32_t g0 = v_begin; g0 < v_end; g0 += group * kChunkVertices) {
          Chunk gathered[kMaxGroup];
          uint32_t n = 0;
          for (uint32_t v0 = g0; v0 < v_end && n < group; v0 += kChunkVertices, ++n) {
            gathered[n].x = reinterpret_cast<float*>(workspace) + n * spectrum_floats;
            gathered[n].active = reinterpret_cast<uint32_t*>(workspace + group * spectrum_floats * sizeof(float)) +
                               size_t(n) * h_.block_length;
            gather_chunk(ch, b, v0, v0 + kChunkVertices < v_end ? v0 + kChunkVertices : v_end, gathered[n]);
          }
          for (uint32_t f = lo; f < hi; f += 2)
            for (uint32_t i = 0; i < n; ++i) emit_frames(ch, b, gathered[i], f, hi - f < 2 ? 1 : 2);
        }
      }
    }
  }

 private:
  uint16_t* eob_of(uint32_t ch, uint32_t b) const {
    return eob_ + (size_t(ch) * h_.block_count() + b) * h_.vertex_count * 3;
  }
  float* row_of(uint32_t ch, uint32_t b, uint32_t band) const {
    if (storage_ == Storage::kOutput) {
      const ChannelIO& io = r_.io[ch];
      return reinterpret_cast<float*>(io.out + (size_t(1) + size_t(b) * h_.block_length + band - r_.first_frame) *
                                                   io.frame_stride);
    }
    return coefficients_ + (size_t(ch) * h_.coded_frames() + size_t(b) * h_.block_length + band) *
                               h_.vertex_count * 3;
  }
  float* basis_full() const { return reinterpret_cast<float*>(scratch_ + layout_.basis); }
  float* basis_last() const { return reinterpret_cast<float*>(scratch_ + layout_.basis_last); }

  int32_t* quantized_maps() const { return reinterpret_cast<int32_t*>(scratch_ + layout_.maps); }
  uint32_t* coded_of(uint32_t r, uint32_t ch) const {
    return coded_ + (size_t(r) * h_.channel_count + ch) * h_.block_count();
  }

  uint32_t* basis_components_of(uint32_t ch) const {
    return reinterpret_cast<uint32_t*>(scratch_ + layout_.basis_components) + size_t(ch) * h_.block_count();
  }
  // Channel ch's coded basis of block b: frame f's entries at [f * basis_columns(n)] (n the block's frames).
  float* coded_basis_of(uint32_t ch, uint32_t b) const {
    uint32_t rank = 0;
    for (uint32_t c = 0; c < ch; ++c) rank += h_.coded_basis(c);
    const uint64_t n = h_.block_length;
    return reinterpret_cast<float*>(scratch_ + layout_.coded_bases) +
           rank * layout_.coded_basis_channel_floats + uint64_t(b) * n * h_.basis_columns(uint32_t(n));
  }

  // 2.1: the coded bases, at the end of range 0's layer-0 side information: per channel that codes one, per block,
  // its components (code_basis), dequantised into the block's table (columns past the components are zero).
  void decode_bases(DecodeIO& io, BasisModels& models) {
    int32_t* values = reinterpret_cast<int32_t*>(scratch_ + layout_.basis_values);
    const uint64_t max_values = uint64_t(h_.block_length) * h_.basis_columns(h_.block_length);
    uint8_t* exponents = reinterpret_cast<uint8_t*>(values + max_values);
    for (uint32_t ch = 0; ch < h_.channel_count; ++ch) {
      if (!h_.coded_basis(ch)) continue;
      for (uint32_t b = 0; b < h_.block_count() && !io.failed; ++b) {
        const uint32_t n = h_.block_frames(b), columns = h_.basis_columns(n);
        uint32_t components = 0;
        code_basis(io, models, n, columns, components, exponents, values);
        if (io.failed) return;
        basis_components_of(ch)[b] = components;
        float* table = coded_basis_of(ch, b);
        for (uint32_t f = 0; f < n; ++f)
          for (uint32_t k = 0; k < columns; ++k)
            table[size_t(f) * columns + k] = k < components ? basis_value(values[size_t(k) * n + f], exponents[k]) : 0.0f;
      }
    }
  }

  // Version 1.0's layer 0 side information: every label, every map, every end-of-block count.
  void decode_side_information(DecodeIO& io) {
    code_labels(io, models_->labels, h_.cluster_count, h_.vertex_count, labels_);
    int32_t identity[12];
    identity_quantized(h_.affine_step_log2, identity);
    if (!io.failed)
      code_affine_maps(io, models_->affine, h_.affine_predictor, h_.cluster_count, h_.coded_frames(), identity,
                       quantized_maps());
    if (!io.failed) decode_end_of_block(io, models_->end_of_block, 0);
  }

  // Range r's share of the affine maps (2.0).
  void decode_map_share(DecodeIO& io, AffineModels& models, uint32_t r) {
    const uint32_t k0 = h_.range_cluster_begin(r), k1 = h_.range_cluster_begin(r + 1);
    int32_t identity[12];
    identity_quantized(h_.affine_step_log2, identity);
    code_affine_maps(io, models, h_.affine_predictor, k1 - k0, h_.coded_frames(), identity,
                     quantized_maps() + size_t(k0) * h_.coded_frames() * 12);
  }

  // The end-of-block counts of range r's vertices (of every vertex in 1.0) and, per (channel, block), the bands
  // that hold a coded coefficient in the range (its largest count).
  void decode_end_of_block(DecodeIO& io, EndOfBlockModels* models, uint32_t r) {
    const uint32_t v0 = h_.range_begin(r), v1 = h_.range_end(r);
    for (uint32_t ch = 0; ch < h_.channel_count; ++ch)
      for (uint32_t b = 0; b < h_.block_count(); ++b) {
        uint32_t n = 0;
        if (!io.failed) {
          uint16_t* eob = eob_of(ch, b) + size_t(v0) * 3;
          code_end_of_block(io, models[ch], v1 - v0, h_.block_frames(b), eob);
          for (size_t i = 0; i < size_t(v1 - v0) * 3; ++i) n = eob[i] > n ? eob[i] : n;
        }
        coded_of(r, ch)[b] = n;
      }
  }

  // Band `band` of range r (of every vertex in 1.0) in every channel and block.
  void decode_band(DecodeIO& io, uint32_t band, uint32_t r, CoefficientModels* models = nullptr) {
    if (!models) models = models_->coefficients;
    const uint32_t v0 = h_.range_begin(r), v1 = h_.range_end(r);
    for (uint32_t ch = 0; ch < h_.channel_count; ++ch) {
      for (uint32_t b = 0; b < h_.block_count(); ++b) {
        // Past every trajectory's end of block a row codes nothing and is zero (with coefficient prediction too:
        // q(v) = q(v-1) + 0, q(-1) = 0); it is neither stored nor read (reconstruction stops at active_bands).
        if (band >= coded_of(r, ch)[b]) continue;
        float* row = row_of(ch, b, band) + size_t(v0) * 3;
        std::memset(row, 0, size_t(v1 - v0) * 3 * sizeof(float));
        code_band(io, models[ch], band, v1 - v0, eob_of(ch, b) + size_t(v0) * 3,
                  band ? row_of(ch, b, band - 1) + size_t(v0) * 3 : static_cast<const float*>(nullptr), row,
                  static_cast<const int32_t*>(nullptr),
                  h_.channels[ch].coefficient_prediction == format::kCoefficientsFromPrevious);
        if (io.failed) return;
      }
    }
  }

  // Dequantises every map in the place of its 12 quantised coefficients (the same 48 bytes), and zeroes the padding
  // after the last one.
  void prepare_maps() {
    uint8_t* maps = scratch_ + layout_.maps;
    const size_t count = size_t(h_.cluster_count) * h_.coded_frames();
    for (size_t i = 0; i < count; ++i) {
      int32_t q[12];
      std::memcpy(q, maps + i * sizeof(q), sizeof(q));
      const AffineMap m = dequantize_affine(q, h_.affine_step_log2, h_.center, h_.scale);
      ColumnMap c;
      for (int t = 0; t < 3; ++t)
        for (int r = 0; r < 3; ++r) c.column[t][r] = m.linear[r * 3 + t];
      for (int r = 0; r < 3; ++r) c.offset[r] = m.offset[r];
      std::memcpy(maps + i * sizeof(ColumnMap), &c, sizeof(c));
    }
    std::memset(maps + count * sizeof(ColumnMap), 0, kMapPadFloats * sizeof(float));
  }

  // dct_basis(n, columns) on the decoder's scratch (the cosine table lives there too).
  static void basis_table(uint32_t n, uint32_t columns, double* cosines, float* basis) {
    dct_basis_with_scratch(n, columns, cosines, basis);
  }

  void write_base_frame(const ChannelIO& io, uint32_t v0, uint32_t v1) {
    for (uint32_t v = v0; v < v1; ++v) {
      float* o = reinterpret_cast<float*>(io.out + v * io.vertex_stride);
      if (r_.deltas)
        o[0] = o[1] = o[2] = 0.0f;
      else
        std::memcpy(o, io.base + v * io.base_stride, 12);
    }
  }

  // Bands of (ch, b) that can be non-zero: min(decoded bands, largest end of block). With coefficient prediction
  // a row past every trajectory's end of block is zero too (each q(v) = q(v-1) + 0 and q(-1) = 0).
  uint32_t active_bands(uint32_t ch, uint32_t b) const {
    const uint16_t* eob = eob_of(ch, b);
    uint32_t n = 0;
    for (size_t i = 0; i < size_t(r_.vertices) * 3; ++i) n = eob[i] > n ? eob[i] : n;
    return n < bands_decoded_ ? n : bands_decoded_;
  }

  // acc[f][j] = sum over k of basis[f][active[k]] * x[k][j], k increasing, acc starting at +0: the spec's sum for
  // each lane. Two frames and 16 lanes at a time keep the partial sums in registers and load each x once per pair.
  static void synthesise(const float* x, const uint32_t* active, uint32_t count, const float* basis,
                         uint32_t columns, uint32_t frames, float* acc) {
    constexpr uint32_t kGroup = 16;
    uint32_t f = 0;
    for (; f + 2 <= frames; f += 2) {
      const float* w0 = basis + size_t(f) * columns;
      const float* w1 = w0 + columns;
      for (uint32_t g = 0; g < kLanes; g += kGroup) {
        float s0[kGroup], s1[kGroup];
        for (uint32_t j = 0; j < kGroup; ++j) s0[j] = s1[j] = 0.0f;
        for (uint32_t k = 0; k < count; ++k) {
          const float c0 = w0[active[k]], c1 = w1[active[k]];
          const float* xk = x + size_t(k) * kLanes + g;
          for (uint32_t j = 0; j < kGroup; ++j) {
            s0[j] = s0[j] + c0 * xk[j];
            s1[j] = s1[j] + c1 * xk[j];
          }
        }
        std::memcpy(acc + size_t(f) * kLanes + g, s0, sizeof(s0));
        std::memcpy(acc + size_t(f + 1) * kLanes + g, s1, sizeof(s1));
      }
    }
    if (f < frames) {
      const float* w0 = basis + size_t(f) * columns;
      for (uint32_t g = 0; g < kLanes; g += kGroup) {
        float s0[kGroup];
        for (uint32_t j = 0; j < kGroup; ++j) s0[j] = 0.0f;
        for (uint32_t k = 0; k < count; ++k) {
          const float c0 = w0[active[k]];
          const float* xk = x + size_t(k) * kLanes + g;
          for (uint32_t j = 0; j < kGroup; ++j) s0[j] = s0[j] + c0 * xk[j];
        }
        std::memcpy(acc + size_t(f) * kLanes + g, s0, sizeof(s0));
      }
    }
  }

  // Everything about a chunk of vertices [v0, v1) that does not depend on the frame.
  void gather_chunk(uint32_t ch, uint32_t b, uint32_t v0, uint32_t v1, Chunk& k) {
    k.v0 = v0;
    k.v1 = v1;
    const uint32_t lanes = (v1 - v0) * 3;
    // Bands to gather: without coefficient prediction a lane is zero from its end of block on.
    uint32_t bands = active_bands_cached(ch, b);
    if (h_.channels[ch].coefficient_prediction != format::kCoefficientsFromPrevious) {
      const uint16_t* eob = eob_of(ch, b) + size_t(v0) * 3;
      uint32_t n = 0;
      for (uint32_t j = 0; j < lanes; ++j) n = eob[j] > n ? eob[j] : n;
      bands = n < bands ? n : bands;
    }
    // A coded basis is zero past its components: those bands add nothing (basis * x = +-0 to a sum that is not -0).
    if (h_.coded_basis(ch)) {
      const uint32_t components = basis_components_of(ch)[b];
      bands = components < bands ? components : bands;
    }
    // A range's rows are stored only up to its own coded bands (decode_band()); past them its entries are zero.
    // A chunk inside one range stops there; one that spans ranges reads each lane up to its range's bands.
    const uint32_t r0 = range_of(v0), r1 = range_of(v1 - 1);
    uint32_t lane_bands[kLanes];
    if (r0 == r1) {
      const uint32_t coded = coded_of(r0, ch)[b];
      bands = coded < bands ? coded : bands;
    } else {
      for (uint32_t j = 0; j < lanes; ++j) lane_bands[j] = coded_of(range_of(v0 + j / 3), ch)[b];
    }
    float* x = k.x;
    uint32_t* active = k.active;
    const float step = h_.channels[ch].step;
    uint32_t count = 0;
    for (uint32_t c = 0; c < bands; ++c) {
      const float* row = row_of(ch, b, c) + size_t(v0) * 3;
      float* xc = x + size_t(count) * kLanes;
      uint32_t nonzero = 0;
      if (r0 == r1) {
        for (uint32_t j = 0; j < lanes; ++j) {
          const float q = row[j];
          xc[j] = q * step;
          nonzero |= q != 0.0f;
        }
      } else {
        for (uint32_t j = 0; j < lanes; ++j) {
          const float q = c < lane_bands[j] ? row[j] : 0.0f;
          xc[j] = q * step;
          nonzero |= q != 0.0f;
        }
      }
      if (!nonzero) continue;
      for (uint32_t j = lanes; j < kLanes; ++j) xc[j] = 0.0f;
      active[count++] = c;
    }
    k.count = count;

    const ChannelIO& io = r_.io[ch];
    const uint32_t predictor = h_.channels[ch].predictor;
    // Frame-independent per-lane inputs: the base and, for the affine predictor, x0 - center.
    float* x0 = k.x0;
    float* centered = k.centered;
    for (uint32_t j = 0; j <= kLanes; ++j) x0[j] = centered[j] = 0.0f;
    for (uint32_t v = v0; v < v1; ++v) std::memcpy(x0 + (v - v0) * 3, io.base + v * io.base_stride, 12);
    for (uint32_t j = 0; j < kLanes; ++j)
      centered[j] = predictor == format::kPredictAffine ? x0[j] - h_.center[j % 3] : x0[j];
    uint16_t* labels = k.labels;
    for (uint32_t v = 0; v < kChunkVertices; ++v) labels[v] = labels_[v0 + v < v1 ? v0 + v : v0];

    bool one_label = true;
    for (uint32_t v = 1; v < kChunkVertices; ++v) one_label = one_label && labels[v] == labels[0];
    k.one_label = one_label;
    float (&dl)[3][kLanes] = k.dl;
    if (one_label)
      for (uint32_t v = 0; v < kChunkVertices; ++v)
        for (uint32_t t = 0; t < 3; ++t)
          for (uint32_t a = 0; a < 3; ++a) dl[t][v * 3 + a] = centered[v * 3 + t];
  }

  // Frames [f, f + frames) (frames 1 or 2) of a gathered chunk.
  void emit_frames(uint32_t ch, uint32_t b, const Chunk& k, uint32_t f0, uint32_t frames) {
    const bool last_block = b + 1 == h_.block_count() && h_.block_frames(b) != h_.block_length;
    const bool coded = h_.coded_basis(ch);
    const uint32_t columns = coded ? h_.basis_columns(h_.block_frames(b)) : last_block ? columns_last_ : columns_full_;
    const float* basis = coded ? coded_basis_of(ch, b) : last_block ? basis_last() : basis_full();
    const ChannelIO& io = r_.io[ch];
    const uint32_t predictor = h_.channels[ch].predictor;
    const uint32_t v0 = k.v0, vertices = k.v1 - k.v0;
    const float* x0 = k.x0;
    const float* centered = k.centered;
    const uint16_t* labels = k.labels;
    const bool one_label = k.one_label;
    const float (&dl)[3][kLanes] = k.dl;
    const uint32_t block_start = 1 + b * h_.block_length;
    const uint32_t t_count = h_.coded_frames();
    float residuals[2 * kLanes + 1];  // + 1: the spare lane of the last vertex's 4-float word
    residuals[2 * kLanes] = 0.0f;
    synthesise(k.x, k.active, k.count, basis + size_t(f0 - block_start) * columns, columns, frames, residuals);
    for (uint32_t f = f0; f < f0 + frames; ++f) {
      const float* acc = residuals + size_t(f - f0) * kLanes;
      const ColumnMap* frame_maps = maps_ + (f - 1);
      // The prediction of every lane, in the spec's order of operations.
      float p[kLanes + 1];  // + 1: each vertex's 4-float word spills one lane into the next vertex's
      if (predictor == format::kPredictNone) {
        for (uint32_t j = 0; j < kLanes; ++j) p[j] = x0[j];
      } else if (one_label) {
        // One map for the chunk: its coefficients broadcast to every vertex's lanes, 48 lanes at once.
        const ColumnMap& m = frame_maps[size_t(labels[0]) * t_count];
        float l0[kLanes], l1[kLanes], l2[kLanes], off[kLanes];
        for (uint32_t v = 0; v < kChunkVertices; ++v)
          for (uint32_t a = 0; a < 3; ++a) {
            l0[v * 3 + a] = m.column[0][a];
            l1[v * 3 + a] = m.column[1][a];
            l2[v * 3 + a] = m.column[2][a];
            off[v * 3 + a] = m.offset[a];
          }
        if (predictor == format::kPredictAffine)
          for (uint32_t j = 0; j < kLanes; ++j)
            p[j] = ((l0[j] * dl[0][j] + l1[j] * dl[1][j]) + l2[j] * dl[2][j]) + off[j];
        else
          for (uint32_t j = 0; j < kLanes; ++j) p[j] = (l0[j] * dl[0][j] + l1[j] * dl[1][j]) + l2[j] * dl[2][j];
      } else {
#ifdef TDCT_HAVE_FLOAT4
        // A map per vertex: rows 0..2 at once in a 4-float word, finished and stored vertex by vertex (lane 3
        // is spare, whatever it holds; a packed vertex's 16-byte store is overwritten by the next vertex, the
        // last stores 12).
        uint8_t* out = io.out + size_t(f - r_.first_frame) * io.frame_stride + size_t(v0) * io.vertex_stride;
        for (uint32_t v = 0; v < vertices; ++v) {
          // The map's 12 floats: columns at 0, 3, 6, the offset at 9; each load's lane 3 is what follows.
          const float* m = reinterpret_cast<const float*>(frame_maps + size_t(labels[v]) * t_count);
          const float* dv = centered + v * 3;
          Float4 c0, c1, c2, o, a, base;
          std::memcpy(&c0, m + 0, 16);
          std::memcpy(&c1, m + 3, 16);
          std::memcpy(&c2, m + 6, 16);
          std::memcpy(&o, m + 9, 16);
          const Float4 d0 = {dv[0], dv[0], dv[0], dv[0]}, d1 = {dv[1], dv[1], dv[1], dv[1]},
                       d2 = {dv[2], dv[2], dv[2], dv[2]};
          Float4 value = (c0 * d0 + c1 * d1) + c2 * d2;
          if (predictor == format::kPredictAffine) value = value + o;
          std::memcpy(&a, acc + v * 3, 16);
          value = value + a;
          if (r_.deltas) {
            std::memcpy(&base, x0 + v * 3, 16);
            value = value - base;
          }
          if (io.vertex_stride == 12 && v + 1 < vertices)
            std::memcpy(out + v * 12, &value, 16);
          else
            std::memcpy(out + v * io.vertex_stride, &value, 12);
        }
        continue;
#endif
        for (uint32_t v = 0; v < kChunkVertices; ++v) {
          const ColumnMap& m = frame_maps[size_t(labels[v]) * t_count];
          const float* dv = centered + v * 3;
          for (int a = 0; a < 3; ++a) {
            const float r = (m.column[0][a] * dv[0] + m.column[1][a] * dv[1]) + m.column[2][a] * dv[2];
            p[v * 3 + a] = predictor == format::kPredictAffine ? r + m.offset[a] : r;
          }
        }
      }
      uint8_t* out = io.out + size_t(f - r_.first_frame) * io.frame_stride + size_t(v0) * io.vertex_stride;
      float value[kLanes];
      if (r_.deltas)
        for (uint32_t j = 0; j < kLanes; ++j) value[j] = (p[j] + acc[j]) - x0[j];
      else
        for (uint32_t j = 0; j < kLanes; ++j) value[j] = p[j] + acc[j];
      if (io.vertex_stride == 12 && vertices == kChunkVertices)
        std::memcpy(out, value, sizeof(value));  // a fixed size: inlined vector stores
      else if (io.vertex_stride == 12)
        std::memcpy(out, value, size_t(vertices) * 12);
      else
        for (uint32_t v = 0; v < vertices; ++v) std::memcpy(out + v * io.vertex_stride, value + v * 3, 12);
    }
  }

  // The range holding vertex v (ranges are few and sorted: a binary search).
 public:
  uint32_t range_of(uint32_t v) const {
    uint32_t lo = 0, hi = h_.range_count;  // range_first[lo] <= v < range_first[hi] (V past the end)
    while (hi - lo > 1) {
      const uint32_t mid = (lo + hi) / 2;
      if (h_.range_first[mid] <= v)
        lo = mid;
      else
        hi = mid;
    }
    return lo;
  }

 private:
  uint32_t active_bands_cached(uint32_t ch, uint32_t b) const {
    return active_[size_t(ch) * h_.block_count() + b];
  }

  const format::Header& h_;
  const Request& r_;
  Storage storage_;
  const ScratchLayout& layout_;
  uint8_t* scratch_;
  Models* models_;
  uint16_t* labels_;
  ColumnMap* maps_;
  uint16_t* eob_;
  float* coefficients_;
  uint32_t* active_ = nullptr;
  uint32_t* coded_ = nullptr;  // per (channel, block): bands that hold a coded coefficient (the largest end of block)
  uint32_t columns_full_ = 0, columns_last_ = 0;
  uint32_t bands_decoded_ = 0;
};

}  // namespace
}  // namespace tdct

namespace tdct {
namespace {

// Validates the arguments of a decode (the same checks, in the same order, for every entry point).
int validate(const uint8_t* bytes, size_t stream_size, const tdct_decode_options* options,
             const tdct_channel_buffers* channels, uint32_t channel_count, format::Header& h, Request& r,
             LayerView* views) {
  int result = parse_header(bytes, stream_size, h);
  if (result != TDCT_OK) return result;
  if (channel_count != h.channel_count) return TDCT_ERROR_INVALID_ARGUMENT;

  tdct_decode_options opt = {};
  if (options) opt = *options;
  if (opt.first_frame >= h.frame_count) return TDCT_ERROR_INVALID_ARGUMENT;
  if (opt.frame_count == 0) opt.frame_count = h.frame_count - opt.first_frame;
  if (opt.frame_count > h.frame_count - opt.first_frame) return TDCT_ERROR_INVALID_ARGUMENT;
  if (opt.vertex_count > h.vertex_count) return TDCT_ERROR_INVALID_ARGUMENT;
  const uint32_t vertices = opt.vertex_count ? opt.vertex_count : h.vertex_count;

  for (uint32_t c = 0; c < channel_count; ++c) {
    const tdct_channel_buffers& io = channels[c];
    size_t base_stride = io.base_stride ? io.base_stride : 12;
    size_t vertex_stride = io.output_vertex_stride ? io.output_vertex_stride : 12;
    size_t frame_stride = io.output_frame_stride ? io.output_frame_stride : vertex_stride * vertices;
    if (!io.base || base_stride % 4 || base_stride < 12) return TDCT_ERROR_INVALID_ARGUMENT;
    if (!check_buffer(io.output, io.output_size, vertex_stride, frame_stride, vertices, opt.frame_count))
      return io.output && vertex_stride % 4 == 0 && frame_stride % 4 == 0 && vertex_stride >= 12
                 ? TDCT_ERROR_BUFFER_TOO_SMALL
                 : TDCT_ERROR_INVALID_ARGUMENT;
    r.io[c] = {reinterpret_cast<const uint8_t*>(io.base), base_stride, reinterpret_cast<uint8_t*>(io.output),
               vertex_stride, frame_stride};
  }

  uint32_t available = uint32_t(count_available_layers(h, stream_size, views, nullptr));
  if (available == 0) return TDCT_ERROR_TRUNCATED;
  if (opt.max_layers && opt.max_layers < available) available = opt.max_layers;
  r.first_frame = opt.first_frame;
  r.frame_count = opt.frame_count;
  r.vertices = vertices;
  r.layers = available;
  r.deltas = opt.output_deltas != 0;
  return TDCT_OK;
}

struct JobContext {
  Decoder* decoder;
  uint32_t jobs;
};

void run_job(void* context, uint32_t job) {
  JobContext* c = static_cast<JobContext*>(context);
  if (job < c->jobs) c->decoder->reconstruct(job, c->jobs);
}

static_assert(sizeof(Models) <= TDCT_JOB_SCRATCH_BYTES(1), "a job's contexts fit in its workspace");

// Entropy decoding of a 2.0 stream: the ranges that hold the decoded vertices, in full, and the others' affine
// map shares, spread over the jobs. Each job's contexts live in its reconstruction workspace (not yet in use).
struct EntropyContext {
  Decoder* decoder;
  const format::Header* header;
  const uint8_t* stream;
  uint8_t* workspaces;
  uint64_t workspace_bytes;
  uint32_t jobs, layers, needed_ranges;  // ranges [0, needed_ranges) hold the decoded vertices
  // The work of the needed ranges before range r: their substream bytes in the decoded layers (+ 1 per range), the
  // measure of entropy-decoding work the jobs are balanced by.
  uint64_t work_before[format::kMaxRanges + 1];
  int result[format::kMaxRanges];
};

// The job that decodes range r: the needed ranges in contiguous runs of about equal work (by the midpoint of the
// range's work), the map-only ones round robin. Any assignment gives the same output.
uint32_t entropy_job_of(const EntropyContext& c, uint32_t r) {
  if (r >= c.needed_ranges) return r % c.jobs;
  const uint64_t mid = c.work_before[r] + (c.work_before[r + 1] - c.work_before[r]) / 2;
  const uint64_t job = mid * c.jobs / c.work_before[c.needed_ranges];
  return job < c.jobs ? uint32_t(job) : c.jobs - 1;
}

void run_entropy_job(void* context, uint32_t job) {
  EntropyContext* c = static_cast<EntropyContext*>(context);
  if (job >= c->jobs) return;
  const format::Header& h = *c->header;
  Models* models = reinterpret_cast<Models*>(c->workspaces + uint64_t(job) * c->workspace_bytes);
  for (uint32_t r = 0; r < h.range_count; ++r) {
    if (entropy_job_of(*c, r) != job) continue;
    const bool maps_only = r >= c->needed_ranges;
    if (maps_only && h.range_cluster_begin(r) == h.range_cluster_begin(r + 1)) {
      c->result[r] = TDCT_OK;  // nothing this decode needs
      continue;
    }
    c->result[r] = c->decoder->decode_range(c->stream, r, c->layers, maps_only, models);
  }
}

}  // namespace
}  // namespace tdct

extern "C" int tdct_read_info(const void* stream, size_t stream_size, tdct_stream_info* info) {
  using namespace tdct;
  if (!stream || !info) return TDCT_ERROR_INVALID_ARGUMENT;
  format::Header h;
  int result = parse_header(static_cast<const uint8_t*>(stream), stream_size, h);
  if (result != TDCT_OK) return result;
  std::memset(info, 0, sizeof(*info));
  info->version_major = h.version_major;
  info->version_minor = h.version_minor;
  info->vertex_count = h.vertex_count;
  info->frame_count = h.frame_count;
  info->block_length = h.block_length;
  info->cluster_count = h.cluster_count;
  info->channel_count = h.channel_count;
  for (uint32_t c = 0; c < h.channel_count; ++c) {
    info->channel_type[c] = h.channels[c].type;
    info->channel_step[c] = h.channels[c].step;
  }
  info->layer_count = h.layer_count;
  info->layers_available = uint32_t(count_available_layers(h, stream_size, nullptr, info->layer_end_offset));
  for (uint32_t j = 0; j < h.layer_count; ++j) info->layer_end_band[j] = h.layer_end_band(j);
  ScratchLayout layout(h, Storage::kScratch, 1);
  if (layout.total > kMaxScratch) return TDCT_ERROR_LIMITS;
  info->scratch_size = layout.total;
  return TDCT_OK;
}

extern "C" int tdct_decode_scratch_size(const void* stream, size_t stream_size, const tdct_decode_options* options,
                                        const tdct_channel_buffers* channels, uint32_t channel_count,
                                        uint32_t job_count, uint64_t* scratch_size) {
  using namespace tdct;
  if (!stream || !channels || !scratch_size) return TDCT_ERROR_INVALID_ARGUMENT;
  format::Header h;
  Request r;
  LayerView views[format::kMaxLayers];
  int result = validate(static_cast<const uint8_t*>(stream), stream_size, options, channels, channel_count, h, r,
                        views);
  if (result != TDCT_OK) return result;
  const uint32_t jobs = effective_jobs(job_count, r.vertices);
  // The smaller of the two layouts (keeping the coefficients in the scratch costs less on tiny streams).
  ScratchLayout layout(h, Storage::kScratch, jobs);
  if (output_storage_possible(h, r)) {
    const ScratchLayout in_output(h, Storage::kOutput, jobs);
    if (in_output.total < layout.total) layout = in_output;
  }
  if (layout.total > kMaxScratch) return TDCT_ERROR_LIMITS;
  *scratch_size = layout.total;
  return TDCT_OK;
}

extern "C" int tdct_decode_parallel(const void* stream, size_t stream_size, const tdct_decode_options* options,
                                    const tdct_channel_buffers* channels, uint32_t channel_count, void* scratch,
                                    size_t scratch_size, const tdct_parallel_options* parallel) {
  using namespace tdct;
  if (!stream || !channels || !scratch) return TDCT_ERROR_INVALID_ARGUMENT;
  const uint8_t* bytes = static_cast<const uint8_t*>(stream);
  format::Header h;
  Request r;
  LayerView views[format::kMaxLayers];
  int result = validate(bytes, stream_size, options, channels, channel_count, h, r, views);
  if (result != TDCT_OK) return result;

  const uint32_t jobs = effective_jobs(parallel ? parallel->job_count : 1, r.vertices);
  // The coefficients stay in the scratch when it is large enough for them, else in the outputs if they can be.
  Storage storage = Storage::kScratch;
  ScratchLayout layout(h, Storage::kScratch, jobs);
  if (scratch_size < layout.total && output_storage_possible(h, r)) {
    storage = Storage::kOutput;
    layout = ScratchLayout(h, storage, jobs);
  }
  if (layout.total > kMaxScratch) return TDCT_ERROR_LIMITS;
  if (scratch_size < layout.total) return TDCT_ERROR_BUFFER_TOO_SMALL;
  uint8_t* aligned = reinterpret_cast<uint8_t*>((reinterpret_cast<uintptr_t>(scratch) + kAlign - 1) & ~uintptr_t(kAlign - 1));

  Decoder decoder(h, aligned, layout, storage, r);
  if (!h.ranged()) {
    result = decoder.decode_layers(bytes + h.payload_offset(), views, r.layers);
    if (result != TDCT_OK) return result;
  } else {
    EntropyContext entropy;
    entropy.decoder = &decoder;
    entropy.header = &h;
    entropy.stream = bytes;
    entropy.workspaces = aligned + layout.jobs;
    entropy.workspace_bytes = layout.job_bytes;
    entropy.layers = r.layers;
    entropy.needed_ranges = decoder.range_of(r.vertices - 1) + 1;
    entropy.jobs = jobs < h.range_count ? jobs : h.range_count;
    entropy.work_before[0] = 0;
    for (uint32_t i = 0; i < entropy.needed_ranges; ++i) {
      uint64_t work = 1;
      for (uint32_t j = 0; j < r.layers; ++j) {
        uint32_t size, crc;
        substream_record(bytes, h, j, i, &size, &crc);
        work += size;
      }
      entropy.work_before[i + 1] = entropy.work_before[i] + work;
    }
    for (uint32_t i = 0; i < h.range_count; ++i) entropy.result[i] = TDCT_OK;
    if (entropy.jobs > 1 && parallel && parallel->run_jobs)
      parallel->run_jobs(parallel->user, run_entropy_job, &entropy, entropy.jobs);
    else
      for (uint32_t j = 0; j < entropy.jobs; ++j) run_entropy_job(&entropy, j);
    for (uint32_t i = 0; i < h.range_count; ++i)
      if (entropy.result[i] != TDCT_OK) return entropy.result[i];
    decoder.set_bands_decoded(r.layers);
  }
  decoder.prepare();
  JobContext context{&decoder, jobs};
  if (jobs > 1 && parallel && parallel->run_jobs)
    parallel->run_jobs(parallel->user, run_job, &context, jobs);
  else
    for (uint32_t j = 0; j < jobs; ++j) run_job(&context, j);
  return TDCT_OK;
}

extern "C" int tdct_decode(const void* stream, size_t stream_size, const tdct_decode_options* options,
                           const tdct_channel_buffers* channels, uint32_t channel_count, void* scratch,
                           size_t scratch_size) {
  return tdct_decode_parallel(stream, stream_size, options, channels, channel_count, scratch, scratch_size, nullptr);
}

extern "C" const char* tdct_result_string(int result) {
  switch (result) {
    case TDCT_OK: return "ok";
    case TDCT_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case TDCT_ERROR_TRUNCATED: return "stream truncated before its first layer is complete";
    case TDCT_ERROR_CORRUPT: return "stream corrupt (bad header field, CRC mismatch or invalid coded data)";
    case TDCT_ERROR_UNSUPPORTED: return "not a TDCT stream of a supported version";
    case TDCT_ERROR_BUFFER_TOO_SMALL: return "output or scratch buffer too small";
    case TDCT_ERROR_LIMITS: return "stream exceeds the decoder's size limits";
    default: return "unknown error";
  }
}
