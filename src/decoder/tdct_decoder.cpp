// The stream decoder behind the C API of tdct_decoder.h.
#include "tdct_decoder.h"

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

constexpr uint32_t kChunkVertices = 256;  // vertices reconstructed together (keeps the spectra in L2)
constexpr uint64_t kAlign = 64;
constexpr uint64_t kMaxScratch = uint64_t(1) << 38;

struct Models {
  LabelModels labels;
  AffineModels affine;
  EndOfBlockModels end_of_block[format::kMaxChannels];
  CoefficientModels coefficients[format::kMaxChannels];
};

uint64_t align_up(uint64_t x) { return (x + kAlign - 1) & ~(kAlign - 1); }

// Byte offsets of every scratch array, from the header alone.
struct ScratchLayout {
  uint64_t models, labels, affine_q, maps, eob, coefficients, basis, accumulator, total;

  explicit ScratchLayout(const format::Header& h) {
    const uint64_t v = h.vertex_count, t = h.coded_frames(), k = h.cluster_count, c = h.channel_count;
    uint64_t at = 0;
    models = at;
    at = align_up(at + sizeof(Models));
    labels = at;
    at = align_up(at + v * sizeof(uint16_t));
    affine_q = at;
    at = align_up(at + k * t * 12 * sizeof(int32_t));
    maps = at;
    at = align_up(at + k * t * sizeof(AffineMap));
    eob = at;
    at = align_up(at + c * h.block_count() * v * 3 * sizeof(uint16_t));
    coefficients = at;
    at = align_up(at + c * t * v * 3 * sizeof(float));
    basis = at;
    at = align_up(at + uint64_t(h.block_length) * h.block_length * sizeof(float));
    accumulator = at;
    at = align_up(at + kChunkVertices * 3 * sizeof(float));
    total = at + kAlign;  // room to align the caller's pointer
  }
};

struct LayerView {
  const uint8_t* data;
  uint32_t size;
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

class Decoder {
 public:
  Decoder(const format::Header& h, uint8_t* scratch) : h_(h), layout_(h) {
    models_ = new (scratch + layout_.models) Models();
    labels_ = reinterpret_cast<uint16_t*>(scratch + layout_.labels);
    affine_q_ = reinterpret_cast<int32_t*>(scratch + layout_.affine_q);
    maps_ = reinterpret_cast<AffineMap*>(scratch + layout_.maps);
    eob_ = reinterpret_cast<uint16_t*>(scratch + layout_.eob);
    coefficients_ = reinterpret_cast<float*>(scratch + layout_.coefficients);
    basis_ = reinterpret_cast<float*>(scratch + layout_.basis);
    accumulator_ = reinterpret_cast<float*>(scratch + layout_.accumulator);
  }

  int decode_layers(const uint8_t* payload, const LayerView* views, uint32_t layer_count) {
    for (uint32_t j = 0; j < layer_count; ++j) {
      const uint8_t* data = payload;
      payload += views[j].size;
      if (crc32(data, views[j].size) != h_.layers[j].crc32) return TDCT_ERROR_CORRUPT;
      RangeDecoder rc(data, views[j].size);
      DecodeIO io{rc};
      if (j == 0) decode_side_information(io);
      for (uint32_t band = h_.layers[j].first_band; band < h_.layer_end_band(j) && !io.failed; ++band)
        decode_band(io, band);
      if (io.failed || rc.overrun()) return TDCT_ERROR_CORRUPT;
      bands_decoded_ = h_.layer_end_band(j);
    }
    return TDCT_OK;
  }

  void reconstruct(const tdct_channel_buffers* channels, uint32_t first_frame, uint32_t frame_count,
                   uint32_t vertices, bool deltas) {
    vertices_ = vertices;
    prepare_maps();
    for (uint32_t ch = 0; ch < h_.channel_count; ++ch) {
      const tdct_channel_buffers& io = channels[ch];
      Strides s{io.base_stride ? io.base_stride : 12, io.output_vertex_stride ? io.output_vertex_stride : 12, 0};
      s.frame = io.output_frame_stride ? io.output_frame_stride : s.vertex * vertices_;
      if (first_frame == 0) write_base_frame(io, s, deltas);
      for (uint32_t b = 0; b < h_.block_count(); ++b) {
        uint32_t begin = 1 + b * h_.block_length, end = begin + h_.block_frames(b);
        uint32_t lo = begin > first_frame ? begin : first_frame;
        uint32_t hi = end < first_frame + frame_count ? end : first_frame + frame_count;
        if (lo < hi) reconstruct_block(ch, b, io, s, lo, hi, first_frame, deltas);
      }
    }
  }

 private:
  struct Strides {
    size_t base, vertex, frame;
  };

  uint16_t* eob_of(uint32_t ch, uint32_t b) const {
    return eob_ + (size_t(ch) * h_.block_count() + b) * h_.vertex_count * 3;
  }
  float* row_of(uint32_t ch, uint32_t b, uint32_t band) const {
    return coefficients_ + (size_t(ch) * h_.coded_frames() + size_t(b) * h_.block_length + band) *
                               h_.vertex_count * 3;
  }

  void decode_side_information(DecodeIO& io) {
    code_labels(io, models_->labels, h_.cluster_count, h_.vertex_count, labels_);
    int32_t identity[12];
    identity_quantized(h_.affine_step_log2, identity);
    if (!io.failed)
      code_affine_maps(io, models_->affine, h_.affine_predictor, h_.cluster_count, h_.coded_frames(), identity,
                       affine_q_);
    for (uint32_t ch = 0; ch < h_.channel_count && !io.failed; ++ch)
      for (uint32_t b = 0; b < h_.block_count() && !io.failed; ++b)
        code_end_of_block(io, models_->end_of_block[ch], h_.vertex_count, h_.block_frames(b), eob_of(ch, b));
  }

  void decode_band(DecodeIO& io, uint32_t band) {
    for (uint32_t ch = 0; ch < h_.channel_count; ++ch) {
      for (uint32_t b = 0; b < h_.block_count(); ++b) {
        if (band >= h_.block_frames(b)) continue;
        float* row = row_of(ch, b, band);
        std::memset(row, 0, size_t(h_.vertex_count) * 3 * sizeof(float));
        code_band(io, models_->coefficients[ch], band, h_.vertex_count, eob_of(ch, b),
                  band ? row_of(ch, b, band - 1) : static_cast<const float*>(nullptr), row,
                  static_cast<const int32_t*>(nullptr),
                  h_.channels[ch].coefficient_prediction == format::kCoefficientsFromPrevious);
        if (io.failed) return;
      }
    }
  }

  void prepare_maps() {
    const size_t count = size_t(h_.cluster_count) * h_.coded_frames();
    for (size_t i = 0; i < count; ++i)
      maps_[i] = dequantize_affine(affine_q_ + i * 12, h_.affine_step_log2, h_.center, h_.scale);
  }

  void write_base_frame(const tdct_channel_buffers& io, const Strides& s, bool deltas) {
    const uint8_t* base = reinterpret_cast<const uint8_t*>(io.base);
    uint8_t* out = reinterpret_cast<uint8_t*>(io.output);
    for (uint32_t v = 0; v < vertices_; ++v) {
      float* o = reinterpret_cast<float*>(out + v * s.vertex);
      if (deltas)
        o[0] = o[1] = o[2] = 0.0f;
      else
        std::memcpy(o, base + v * s.base, 12);
    }
  }

  // Bands of (ch, b) that can be non-zero: min(decoded bands, largest end of block).
  uint32_t active_bands(uint32_t ch, uint32_t b) const {
    const uint16_t* eob = eob_of(ch, b);
    uint32_t n = 0;
    for (size_t i = 0; i < size_t(vertices_) * 3; ++i) n = eob[i] > n ? eob[i] : n;
    return n < bands_decoded_ ? n : bands_decoded_;
  }

  void reconstruct_block(uint32_t ch, uint32_t b, const tdct_channel_buffers& io, const Strides& s, uint32_t lo,
                         uint32_t hi, uint32_t first_frame, bool deltas) {
    const uint32_t n = h_.block_frames(b), bands = active_bands(ch, b);
    const float step = h_.channels[ch].step;
    const uint32_t predictor = h_.channels[ch].predictor;
    for (uint32_t c = 0; c < bands; ++c) {
      float* row = row_of(ch, b, c);
      for (size_t i = 0; i < size_t(vertices_) * 3; ++i) row[i] = row[i] * step;
    }
    if (bands) dct_basis(n, bands, basis_);
    const uint32_t block_start = 1 + b * h_.block_length;
    const uint8_t* base = reinterpret_cast<const uint8_t*>(io.base);
    uint8_t* out = reinterpret_cast<uint8_t*>(io.output);
    for (uint32_t v0 = 0; v0 < vertices_; v0 += kChunkVertices) {
      const uint32_t v1 = v0 + kChunkVertices < vertices_ ? v0 + kChunkVertices : vertices_;
      const size_t width = size_t(v1 - v0) * 3;
      for (uint32_t f = lo; f < hi; ++f) {
        const uint32_t local = f - block_start;
        float* acc = accumulator_;
        for (size_t j = 0; j < width; ++j) acc[j] = 0.0f;
        for (uint32_t c = 0; c < bands; ++c) {
          const float w = basis_[size_t(local) * bands + c];
          const float* row = row_of(ch, b, c) + size_t(v0) * 3;
          for (size_t j = 0; j < width; ++j) acc[j] = acc[j] + w * row[j];
        }
        const AffineMap* frame_maps = maps_ + (f - 1);
        for (uint32_t v = v0; v < v1; ++v) {
          const float* x0 = reinterpret_cast<const float*>(base + v * s.base);
          const AffineMap& m = frame_maps[size_t(labels_[v]) * h_.coded_frames()];
          float p[3];
          predict(predictor, m, h_.center, x0, p);
          float* o = reinterpret_cast<float*>(out + (f - first_frame) * s.frame + v * s.vertex);
          const float* r = acc + size_t(v - v0) * 3;
          for (int a = 0; a < 3; ++a) {
            float value = p[a] + r[a];
            o[a] = deltas ? value - x0[a] : value;
          }
        }
      }
    }
  }

  const format::Header& h_;
  ScratchLayout layout_;
  Models* models_;
  uint16_t* labels_;
  int32_t* affine_q_;
  AffineMap* maps_;
  uint16_t* eob_;
  float* coefficients_;
  float* basis_;
  float* accumulator_;
  uint32_t bands_decoded_ = 0;
  uint32_t vertices_ = 0;  // vertices reconstructed (a level-of-detail prefix, or all)
};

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
  ScratchLayout layout(h);
  if (layout.total > kMaxScratch) return TDCT_ERROR_LIMITS;
  info->scratch_size = layout.total;
  return TDCT_OK;
}

extern "C" int tdct_decode(const void* stream, size_t stream_size, const tdct_decode_options* options,
                           const tdct_channel_buffers* channels, uint32_t channel_count, void* scratch,
                           size_t scratch_size) {
  using namespace tdct;
  if (!stream || !channels || !scratch) return TDCT_ERROR_INVALID_ARGUMENT;
  const uint8_t* bytes = static_cast<const uint8_t*>(stream);
  format::Header h;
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
  }

  LayerView views[format::kMaxLayers];
  uint32_t available = uint32_t(count_available_layers(h, stream_size, views, nullptr));
  if (available == 0) return TDCT_ERROR_TRUNCATED;
  if (opt.max_layers && opt.max_layers < available) available = opt.max_layers;

  ScratchLayout layout(h);
  if (layout.total > kMaxScratch) return TDCT_ERROR_LIMITS;
  if (scratch_size < layout.total) return TDCT_ERROR_BUFFER_TOO_SMALL;
  uint8_t* aligned = reinterpret_cast<uint8_t*>((reinterpret_cast<uintptr_t>(scratch) + kAlign - 1) & ~uintptr_t(kAlign - 1));

  Decoder decoder(h, aligned);
  result = decoder.decode_layers(bytes + h.payload_offset(), views, available);
  if (result != TDCT_OK) return result;
  decoder.reconstruct(channels, opt.first_frame, opt.frame_count, vertices, opt.output_deltas != 0);
  return TDCT_OK;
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
