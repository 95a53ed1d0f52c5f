// The keyed-track stream decoder (stream_type 1) behind the tdct_*tracks* functions of tdct_decoder.h.
#include <cmath>
#include <cstring>
#include <new>

#include "crc32.h"
#include "dct_basis.h"
#include "tdct_decoder.h"
#include "tdct_track_format.h"

namespace tdct {
namespace {

using format::TrackHeader;

uint32_t read_u32(const uint8_t* p) {
  return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24);
}
float float_of_bits(uint32_t bits) {
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}
bool is_finite(float f) { return f - f == 0.0f; }

void put_u32(uint8_t*& p, uint32_t v) {
  for (int i = 0; i < 4; ++i) *p++ = uint8_t(v >> (8 * i));
}

constexpr uint64_t kAlign = 64;
uint64_t align_up(uint64_t x) { return (x + kAlign - 1) & ~(kAlign - 1); }

// Scratch: the models, the descriptors, one sequence's coefficients and block counts, and two DCT bases of up
// to the largest block length (the full blocks' and the last, shorter block's, so that a track's sequences do not
// recompute them block after block) with the 4n cosines they are built from.
struct TrackScratch {
  uint64_t models, tracks, coefficients, ac_counts, basis, tail_basis, cosines, total;
  TrackScratch(uint64_t track_count, uint64_t max_keys, uint64_t max_block) {
    uint64_t at = 0;
    models = at;
    at = align_up(at + sizeof(TrackModels));
    tracks = at;
    at = align_up(at + track_count * sizeof(TrackHeader::Track));
    coefficients = at;
    at = align_up(at + max_keys * sizeof(int32_t));
    ac_counts = at;
    at = align_up(at + max_keys * sizeof(uint16_t));
    basis = at;
    at = align_up(at + max_block * max_block * sizeof(float));
    tail_basis = at;
    at = align_up(at + max_block * max_block * sizeof(float));
    cosines = at;
    at = align_up(at + 4 * max_block * sizeof(double));
    total = at + kAlign;
  }
};

// dct_basis(n, n) on the decoder's scratch (the cosine table lives there too).
void track_basis(uint32_t n, double* cosines, float* basis) { dct_basis_with_scratch(n, n, cosines, basis); }

int parse_fixed_header(const uint8_t* p, size_t size, TrackHeader& h) {
  if (!p) return TDCT_ERROR_INVALID_ARGUMENT;
  if (size < 8) return TDCT_ERROR_TRUNCATED;
  if (std::memcmp(p, format::kMagic, 4) != 0) return TDCT_ERROR_UNSUPPORTED;
  h.version_major = p[4];
  h.version_minor = p[5];
  if (h.version_major != format::kTrackVersionMajor || p[6] != format::kStreamKeyedTracks) return TDCT_ERROR_UNSUPPORTED;
  if (p[7] != 0) return TDCT_ERROR_UNSUPPORTED;
  if (size < format::kTrackHeaderBytes) return TDCT_ERROR_TRUNCATED;
  h.track_count = read_u32(p + 8);
  h.payload_size = read_u32(p + 12);
  h.payload_crc32 = read_u32(p + 16);
  if (read_u32(p + 20) != 0) return TDCT_ERROR_CORRUPT;
  if (h.track_count == 0) return TDCT_ERROR_CORRUPT;
  if (h.track_count > format::kMaxTracks) return TDCT_ERROR_LIMITS;
  return TDCT_OK;
}

// What the descriptors say about the whole stream.
struct DescriptorSummary {
  uint64_t max_keys = 1, max_block = 1, values = 0;
};

// Reads the T descriptors at the start of the payload (within the bytes given) with `rc`, into `tracks` when
// not null. Returns a tdct_result code.
int read_descriptors(RangeDecoder& rc, TrackModels& models, const TrackHeader& h, TrackHeader::Track* tracks,
                     DescriptorSummary& summary) {
  DecodeIO io{rc};
  DescriptorContext ctx;
  for (uint32_t i = 0; i < h.track_count; ++i) {
    TrackHeader::Track t;
    code_track_descriptor(io, models, ctx, t);
    if (rc.overrun()) return TDCT_ERROR_TRUNCATED;
    if (io.failed) return TDCT_ERROR_CORRUPT;
    summary.values += t.value_count();
    if (summary.values > format::kMaxTrackValues) return TDCT_ERROR_LIMITS;
    if (t.key_count > summary.max_keys) summary.max_keys = t.key_count;
    if (t.block_length > summary.max_block) summary.max_block = t.block_length;
    if (tracks) tracks[i] = t;
  }
  return TDCT_OK;
}

// Parses the header and the descriptors of a stream prefix that holds them (no scratch memory needed).
int read_summary(const uint8_t* p, size_t size, TrackHeader& h, DescriptorSummary& summary) {
  int r = parse_fixed_header(p, size, h);
  if (r != TDCT_OK) return r;
  const uint64_t available = size - format::kTrackHeaderBytes;
  RangeDecoder rc(p + format::kTrackHeaderBytes, size_t(available < h.payload_size ? available : h.payload_size));
  TrackModels models;
  r = read_descriptors(rc, models, h, nullptr, summary);
  if (r == TDCT_ERROR_TRUNCATED && available >= h.payload_size) r = TDCT_ERROR_CORRUPT;
  return r;
}

class TrackDecoder {
 public:
  TrackDecoder(const uint8_t* payload, size_t size, uint8_t* scratch, const TrackScratch& layout)
      : rc_(payload, size), io_{rc_},
        models_(new (scratch + layout.models) TrackModels()),
        tracks_(reinterpret_cast<TrackHeader::Track*>(scratch + layout.tracks)),
        q_(reinterpret_cast<int32_t*>(scratch + layout.coefficients)),
        ac_counts_(reinterpret_cast<uint16_t*>(scratch + layout.ac_counts)),
        basis_{reinterpret_cast<float*>(scratch + layout.basis), reinterpret_cast<float*>(scratch + layout.tail_basis)},
        cosines_(reinterpret_cast<double*>(scratch + layout.cosines)) {}

  int read_descriptors(const TrackHeader& h, DescriptorSummary& summary) {
    int r = tdct::read_descriptors(rc_, *models_, h, tracks_, summary);
    return r == TDCT_ERROR_TRUNCATED ? TDCT_ERROR_CORRUPT : r;  // the payload is complete (its CRC matched)
  }
  const TrackHeader::Track& track(uint32_t i) const { return tracks_[i]; }

  int decode(const TrackHeader::Track& t, float* out) {
    if (t.kind == format::kTrackTimes) return decode_times(t, out);
    const uint32_t width = uint32_t(t.groups) * t.component_count;  // floats per key
    if (t.coding == format::kValuesConstant) {
      for (uint32_t j = 0; j < width; ++j) {
        float v = float_of_bits(io_.direct(0, 32));
        if (!is_finite(v)) return TDCT_ERROR_CORRUPT;
        for (uint32_t k = 0; k < t.key_count; ++k) out[size_t(k) * width + j] = v;
      }
      return check_end();
    }
    TrackModels::Coefficients& m = models_->coefficients[t.kind == format::kTrackQuaternions ? 1 : 0];
    for (uint32_t g = 0; g < t.groups; ++g) {
      for (uint32_t c = 0; c < t.component_count; ++c) {
        code_track_sequence(io_, m, t.key_count, t.block_length, q_, ac_counts_);
        if (io_.failed || rc_.overrun()) return TDCT_ERROR_CORRUPT;
        float* sequence = out + size_t(g) * t.component_count + c;
        for (uint32_t start = 0, block = 0; start < t.key_count; start += t.block_length, ++block) {
          const uint32_t n = t.key_count - start < t.block_length ? t.key_count - start : t.block_length;
          // Slot 0 holds the full blocks' basis, slot 1 the last block's when it is shorter; each is rebuilt only
          // when its length changes (a few times per track, not per block).
          const int slot = n == t.block_length ? 0 : 1;
          if (n != basis_length_[slot]) {
            track_basis(n, cosines_, basis_[slot]);
            basis_length_[slot] = n;
          }
          reconstruct_track_block(q_ + start, n, ac_counts_[block], format::step_of_code(t.step_code), basis_[slot],
                                  sequence + size_t(start) * width, width);
        }
      }
    }
    if (t.kind == format::kTrackQuaternions) {
      const uint32_t value_group = t.groups == 3 ? 1 : 0;  // CUBICSPLINE tangents are not unit quaternions
      for (uint32_t k = 0; k < t.key_count; ++k) renormalise_quaternion(out + size_t(k) * width + value_group * 4);
    }
    for (uint64_t i = 0; i < t.value_count(); ++i)
      if (!is_finite(out[i])) return TDCT_ERROR_CORRUPT;
    return check_end();
  }

 private:
  int decode_times(const TrackHeader::Track& t, float* out) {
    if (t.coding == format::kTimesUniform) {
      if (!have_uniform_ || !io_.bit(models_->same_uniform_times, 1)) {
        uniform_start_ = float_of_bits(io_.direct(0, 32));
        uniform_interval_ = float_of_bits(io_.direct(0, 32));
        have_uniform_ = true;
      }
      const float start = uniform_start_, interval = uniform_interval_;
      for (uint32_t k = 0; k < t.key_count; ++k) {
        const float predicted = start + float(k) * interval;
        int32_t residual = 0;
        code_signed(io_, models_->uniform_residual, residual);
        if (io_.failed || !is_finite(predicted)) return TDCT_ERROR_CORRUPT;
        uint32_t bits;
        std::memcpy(&bits, &predicted, 4);
        const int64_t key = int64_t(float_order_key(bits)) + residual;
        if (key < 0 || key > int64_t(0xFFFFFFFFu)) return TDCT_ERROR_CORRUPT;
        out[k] = float_of_bits(float_from_order_key(uint32_t(key)));
      }
    } else if (t.coding == format::kTimesDelta) {
      uint32_t key = io_.direct(0, 32);
      out[0] = float_of_bits(float_from_order_key(key));
      int64_t delta = 0;
      for (uint32_t k = 1; k < t.key_count; ++k) {
        if (k == 1) {
          uint32_t first = 0;
          code_uint(io_, models_->first_delta, first);
          delta = int64_t(first) + 1;
        } else {
          int32_t change = 0;
          code_signed(io_, models_->delta_step, change);
          delta += change;
        }
        if (io_.failed || delta < 1 || int64_t(key) + delta > int64_t(0xFFFFFFFFu)) return TDCT_ERROR_CORRUPT;
        key = uint32_t(key + delta);
        out[k] = float_of_bits(float_from_order_key(key));
      }
    } else {
      for (uint32_t k = 0; k < t.key_count; ++k) out[k] = float_of_bits(io_.direct(0, 32));
    }
    for (uint32_t k = 0; k < t.key_count; ++k) {
      if (!is_finite(out[k])) return TDCT_ERROR_CORRUPT;
      if (k > 0 && !(out[k] > out[k - 1])) return TDCT_ERROR_CORRUPT;  // glTF inputs strictly increase
    }
    return check_end();
  }
  int check_end() { return io_.failed || rc_.overrun() ? TDCT_ERROR_CORRUPT : TDCT_OK; }

  RangeDecoder rc_;
  DecodeIO io_;
  TrackModels* models_;
  TrackHeader::Track* tracks_;
  bool have_uniform_ = false;
  float uniform_start_ = 0, uniform_interval_ = 0;
  int32_t* q_;
  uint16_t* ac_counts_;
  float* basis_[2];
  double* cosines_;
  uint32_t basis_length_[2] = {0, 0};
};

}  // namespace

int parse_track_header(const uint8_t* p, size_t size, TrackHeader& h) { return parse_fixed_header(p, size, h); }

void write_track_header(const TrackHeader& h, uint8_t* out) {
  uint8_t* p = out;
  std::memcpy(p, format::kMagic, 4);
  p += 4;
  *p++ = h.version_major;
  *p++ = h.version_minor;
  *p++ = format::kStreamKeyedTracks;
  *p++ = 0;
  put_u32(p, h.track_count);
  put_u32(p, h.payload_size);
  put_u32(p, h.payload_crc32);
  put_u32(p, 0);
}

}  // namespace tdct

using tdct::format::TrackHeader;

extern "C" {

int tdct_stream_type(const void* stream, size_t stream_size) {
  const uint8_t* p = static_cast<const uint8_t*>(stream);
  if (!p) return TDCT_ERROR_INVALID_ARGUMENT;
  if (stream_size < 8) return TDCT_ERROR_TRUNCATED;
  if (std::memcmp(p, tdct::format::kMagic, 4) != 0) return TDCT_ERROR_UNSUPPORTED;
  // Mesh motion: versions 1.0 and 2.0; keyed tracks: 1.0.
  const bool motion = p[6] == tdct::format::kStreamMeshMotion &&
                      (p[4] == tdct::format::kVersionMajor || p[4] == tdct::format::kVersion1Major);
  const bool tracks = p[6] == tdct::format::kStreamKeyedTracks && p[4] == tdct::format::kTrackVersionMajor;
  if (!motion && !tracks) return TDCT_ERROR_UNSUPPORTED;
  return p[6];
}

int tdct_read_tracks_info(const void* stream, size_t stream_size, tdct_tracks_info* info) {
  if (!info) return TDCT_ERROR_INVALID_ARGUMENT;
  std::memset(info, 0, sizeof(*info));
  TrackHeader h;
  tdct::DescriptorSummary summary;
  int r = tdct::read_summary(static_cast<const uint8_t*>(stream), stream_size, h, summary);
  if (r != TDCT_OK) return r;
  info->version_major = h.version_major;
  info->version_minor = h.version_minor;
  info->track_count = h.track_count;
  info->stream_size = h.payload_offset() + h.payload_size;
  info->value_count = summary.values;
  info->scratch_size = tdct::TrackScratch(h.track_count, summary.max_keys, summary.max_block).total;
  return TDCT_OK;
}

int tdct_read_track_infos(const void* stream, size_t stream_size, tdct_track_info* infos, uint32_t count) {
  const uint8_t* p = static_cast<const uint8_t*>(stream);
  TrackHeader h;
  int r = tdct::parse_fixed_header(p, stream_size, h);
  if (r != TDCT_OK) return r;
  if (!infos || count != h.track_count) return TDCT_ERROR_INVALID_ARGUMENT;
  const uint64_t available = stream_size - tdct::format::kTrackHeaderBytes;
  tdct::RangeDecoder rc(p + tdct::format::kTrackHeaderBytes, size_t(available < h.payload_size ? available : h.payload_size));
  tdct::TrackModels models;
  tdct::DecodeIO io{rc};
  tdct::DescriptorContext ctx;
  for (uint32_t i = 0; i < count; ++i) {
    TrackHeader::Track t;
    tdct::code_track_descriptor(io, models, ctx, t);
    if (rc.overrun()) return available >= h.payload_size ? TDCT_ERROR_CORRUPT : TDCT_ERROR_TRUNCATED;
    if (io.failed) return TDCT_ERROR_CORRUPT;
    tdct_track_info& info = infos[i];
    std::memset(&info, 0, sizeof(info));
    info.kind = t.kind;
    info.coding = t.coding;
    info.groups = t.groups;
    info.component_count = t.component_count;
    info.block_length = t.block_length;
    info.key_count = t.key_count;
    info.step = t.kind != tdct::format::kTrackTimes && t.coding == tdct::format::kValuesDct
                    ? tdct::format::step_of_code(t.step_code)
                    : 0.0f;
    info.value_count = t.value_count();
  }
  return TDCT_OK;
}

int tdct_decode_tracks(const void* stream, size_t stream_size, float* const* outputs, const size_t* output_sizes,
                       uint32_t track_count, void* scratch, size_t scratch_size) {
  const uint8_t* p = static_cast<const uint8_t*>(stream);
  if (!outputs || !output_sizes || !scratch) return TDCT_ERROR_INVALID_ARGUMENT;
  TrackHeader h;
  tdct::DescriptorSummary summary;
  int r = tdct::read_summary(p, stream_size, h, summary);
  if (r != TDCT_OK) return r;
  if (track_count != h.track_count) return TDCT_ERROR_INVALID_ARGUMENT;
  const tdct::TrackScratch layout(h.track_count, summary.max_keys, summary.max_block);
  if (scratch_size < layout.total) return TDCT_ERROR_BUFFER_TOO_SMALL;
  const uint64_t payload = h.payload_offset();
  if (payload + h.payload_size > stream_size) return TDCT_ERROR_TRUNCATED;
  if (tdct::crc32(p + payload, h.payload_size) != h.payload_crc32) return TDCT_ERROR_CORRUPT;
  uint8_t* aligned = reinterpret_cast<uint8_t*>(
      (reinterpret_cast<uintptr_t>(scratch) + tdct::kAlign - 1) & ~uintptr_t(tdct::kAlign - 1));
  tdct::TrackDecoder decoder(p + payload, h.payload_size, aligned, layout);
  tdct::DescriptorSummary again;
  r = decoder.read_descriptors(h, again);
  if (r != TDCT_OK) return r;
  for (uint32_t i = 0; i < h.track_count; ++i) {
    if (!outputs[i]) return TDCT_ERROR_INVALID_ARGUMENT;
    if (output_sizes[i] / sizeof(float) < decoder.track(i).value_count()) return TDCT_ERROR_BUFFER_TOO_SMALL;
  }
  for (uint32_t i = 0; i < h.track_count; ++i) {
    r = decoder.decode(decoder.track(i), outputs[i]);
    if (r != TDCT_OK) return r;
  }
  return TDCT_OK;
}

}  // extern "C"
