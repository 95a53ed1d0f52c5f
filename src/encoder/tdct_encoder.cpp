#include "tdct_encoder.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <mutex>
#include <stdexcept>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "coded_basis.h"
#include "common/parallel.h"
#include "crc32.h"
#include "common/metrics.h"
#include "dct_basis.h"
#include "quantisation_error.h"
#include "segmentation.h"
#include "tdct_decoder.h"
#include "tdct_format.h"
#include "tdct_header.h"
#include "tdct_prediction.h"
#include "tdct_syntax.h"

namespace tdct {

EncoderParams paper_preset() {
  EncoderParams p;
  p.clusters = 20;
  p.neighbourhood_rings = 3;
  p.refine_iterations = 0;
  p.affine_bits = 17;
  p.block_length = 0;
  p.step_mode = StepMode::PaperEightBit;
  p.rounding = 0.5;
  return p;
}

EncoderParams default_preset() {
  EncoderParams p;
  p.clusters = 32;
  p.neighbourhood_rings = 1;  // fewer neighbourhoods straddle two motions; 3x faster than 3 rings
  p.refine_iterations = 4;
  p.robust_segmentation = true;
  p.auto_tune = true;
  p.feature_frames = 32;
  p.coefficient_prediction = true;  // the clusters are found as well on a few frames, at a fraction of the k-means cost
  p.affine_bits = 15;
  p.search_affine_bits = true;
  p.labels_in_runs = true;
  p.transform = Transform::Search;
  p.block_length = 0;
  p.step_mode = StepMode::TargetRmse;
  p.target_rmse_percent = 0.05;
  p.rounding = 0.4;
  p.rdo_lambda = 0.12;  // Horse gallop 2.1 %, Cow 1.9 % smaller at equal rmse (0.1, 0.13: within 0.1 %; 0.2: 1 % less)
  p.max_error_ratio = 3.8;  // issue 11: the largest error within 4x the rmse on every corpus asset
  return p;
}

bool preset_by_name(const std::string& name, EncoderParams* params) {
  if (name == "paper") {
    *params = paper_preset();
    return true;
  }
  if (name == "default") {
    *params = default_preset();
    return true;
  }
  return false;
}

namespace {

// The n x n DCT bases (dct_basis_with_scratch) by block length, each built on first use: a stream has at most two
// block lengths (the full blocks and a shorter last one). Pointers stay valid as more are added.
class DctBases {
 public:
  const float* of(uint32_t n) {
    if (const float* basis = find(n)) return basis;
    std::vector<float> basis(size_t(n) * n);
    std::vector<double> cosines(4 * size_t(n));
    dct_basis_with_scratch(n, n, cosines.data(), basis.data());
    bases_.emplace_back(n, std::move(basis));
    return bases_.back().second.data();
  }
  const float* find(uint32_t n) const {
    for (const auto& [length, basis] : bases_)
      if (length == n) return basis.data();
    return nullptr;
  }

 private:
  std::vector<std::pair<uint32_t, std::vector<float>>> bases_;
};

using Clock = std::chrono::steady_clock;

// Adds the wall time of its scope to a stage counter.
class StageTimer {
 public:
  explicit StageTimer(double& seconds) : seconds_(seconds), start_(Clock::now()) {}
  ~StageTimer() {
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    static std::mutex mutex;  // stages timed on several threads add up
    std::lock_guard<std::mutex> lock(mutex);
    seconds_ += elapsed;
  }
  StageTimer(const StageTimer&) = delete;
  StageTimer& operator=(const StageTimer&) = delete;

 private:
  double& seconds_;
  Clock::time_point start_;
};

// A literal message: no std::string is built unless the check fails (validate() checks every coordinate).
void require(bool condition, const char* message) {
  if (!condition) throw std::invalid_argument(message);
}

void validate(const EncoderInput& input, const EncoderParams& params) {
  require(input.positions != nullptr, "encoder input has no positions");
  const MeshSequence& s = *input.positions;
  require(s.vertex_count >= 1, "the mesh has no vertices");
  require(s.frame_count >= 1, "the sequence has no frames");
  require(s.vertex_count <= format::kMaxVertices, "too many vertices for the TDCT format (limit 16777216)");
  require(s.frame_count <= format::kMaxFrames, "too many frames for the TDCT format (limit 65536)");
  require(s.positions.size() == size_t(s.vertex_count) * s.frame_count * 3,
          "positions array size does not match vertex_count x frame_count x 3");
  require(s.triangles.size() % 3 == 0, "triangle list length is not a multiple of 3");
  for (uint32_t i : s.triangles) require(i < s.vertex_count, "triangle index out of range");
  for (float x : s.positions) require(std::isfinite(x), "positions contain NaN or infinite values");
  require(input.directions.size() + 1 <= format::kMaxChannels, "at most two direction channels are supported");
  for (const DirectionSequence* d : input.directions) {
    require(d != nullptr && d->values.size() == s.positions.size(), "direction channel size mismatch");
    require(d->channel_type == format::kChannelNormal || d->channel_type == format::kChannelTangent,
            "direction channel must be NORMAL or TANGENT");
    for (float x : d->values) require(std::isfinite(x), "direction values contain NaN or infinite values");
  }
  require(params.clusters >= 1 && params.clusters <= format::kMaxClusters, "clusters must be in [1, 1024]");
  require(params.affine_bits >= format::kMinAffineStepLog2 + 2 && params.affine_bits <= format::kMaxAffineStepLog2 + 2,
          "affine bits must be in [6, 26]");
  require(params.block_length <= format::kMaxBlockLength, "block length must be at most 4096");
  require(params.max_layers >= 1 && params.max_layers <= format::kMaxLayers, "layers must be in [1, 64]");
  {
    uint32_t previous = 0, kept = 0;
    for (uint32_t v : params.range_starts) {
      if (v == 0 || v >= s.vertex_count) continue;
      require(v > previous, "range starts must increase strictly");
      previous = v;
      ++kept;
    }
    require(kept < format::kMaxRanges, "at most 64 vertex ranges");
  }
  require(params.rounding >= 0 && params.rounding <= 0.5, "rounding must be in [0, 0.5]");
  require(params.neighbourhood_rings >= 1 && params.neighbourhood_rings <= 8, "neighbourhood rings must be in [1, 8]");
  require(std::isfinite(params.normal_step) && params.normal_step > 0, "normal step must be positive");
  if (params.step_mode == StepMode::Fixed)
    require(std::isfinite(params.step_relative) && params.step_relative > 0, "step must be positive");
  if (params.step_mode == StepMode::TargetRmse)
    require(std::isfinite(params.target_rmse_percent) && params.target_rmse_percent > 0, "target error must be positive");
  if (params.step_mode == StepMode::TargetBpfv)
    require(std::isfinite(params.target_bpfv) && params.target_bpfv > 0, "target bpfv must be positive");
  require(std::isfinite(params.max_error_percent) && params.max_error_percent >= 0, "max error must be >= 0");
  require(std::isfinite(params.max_error_ratio) && params.max_error_ratio >= 0, "max error ratio must be >= 0");
  if (input.shown) {
    const size_t T = s.frame_count - 1;
    require(T == 0 ? input.shown->weights.empty() : !input.shown->weights.empty() && input.shown->weights.size() % T == 0,
            "shown-frame weights must hold a whole number of rows of frame_count - 1 weights");
    for (float w : input.shown->weights) require(std::isfinite(w), "shown-frame weights contain NaN or infinite values");
    if (input.shown->original_base)
      for (size_t i = 0; i < size_t(s.vertex_count) * 3; ++i)
        require(std::isfinite(input.shown->original_base[i]), "the original base contains NaN or infinite values");
  }
}

// One channel's residual spectra, band-major like the decoder: row (block start + band) holds 3V values.
struct Spectra {
  uint32_t type = format::kChannelPosition;
  uint32_t predictor = format::kPredictAffine;
  std::vector<double> coefficients;  // T x 3V
  std::vector<CodedBlockBasis> coded;  // per block, the coded basis the coefficients are on (empty: the DCT)
};

struct Quantized {
  std::vector<int32_t> rows;      // T x 3V
  std::vector<int32_t> residual;  // with coefficient prediction: q(v) - q(v-1), the values coded; else empty
  std::vector<uint16_t> eob;      // blocks x 3V, of the coded values
  const std::vector<CodedBlockBasis>* coded = nullptr;  // the channel's coded bases (Spectra::coded), if any
};

// A block's coded basis is written up to its largest end of block: later components carry no coefficient.
uint32_t coded_components(const Quantized& q, size_t width, uint32_t b) {
  uint32_t m = 0;
  for (size_t i = 0; i < width; ++i) m = std::max<uint32_t>(m, q.eob[b * width + i]);
  return m;
}

// Each range's layer-0 substream starts with its share of the affine maps and its labels, which do not change
// while a candidate's step and coefficient coding are tried: their coded bytes and the range coder's state after
// them, per range, reused by each build. Valid with no ranges' entries: every layer-0 substream starts from a fresh
// coder (the coefficient data alone).
struct LayerZeroPrefix {
  bool valid = false;
  std::vector<std::vector<uint8_t>> bytes;  // per range
  std::vector<RangeEncoder> coders;
};

// Writes format 2.0 streams: every (layer, range) substream coded alone with fresh contexts (tdct_syntax.h on the
// range's slice of each array, so vertex-to-vertex prediction and contexts restart at the range's first vertex).
class StreamBuilder {
 public:
  StreamBuilder(const format::Header& header, const std::vector<uint16_t>& labels, const std::vector<int32_t>& affine_q)
      : h_(header), labels_(labels), affine_q_(affine_q) {}

  // Writes the whole stream; `channels` holds the quantised spectra of every channel.
  std::vector<uint8_t> build(format::Header& header, const std::vector<Quantized>& channels,
                             LayerZeroPrefix* prefix = nullptr) const {
    const uint32_t R = h_.range_count;
    std::vector<std::vector<uint8_t>> substreams(size_t(h_.layer_count) * R);
    const size_t width = size_t(h_.vertex_count) * 3;
    LayerZeroPrefix local;
    if (prefix && !prefix->valid) make_prefix(*prefix);
    if (!prefix) make_prefix(local);
    const LayerZeroPrefix& start = prefix ? *prefix : local;
    // The substreams on the threads (each is coded alone, from its own coder and contexts), the last layers (the
    // most bands) first.
    std::vector<std::function<void()>> tasks;
    for (uint32_t j = h_.layer_count; j-- > 0;)
      for (uint32_t r = 0; r < R; ++r) tasks.emplace_back([&, j, r] {
        const uint32_t v0 = h_.range_begin(r), v1 = h_.range_end(r);
        std::vector<uint8_t>& bytes = substreams[size_t(j) * R + r];
        RangeEncoder rc(&bytes);
        EncodeIO io{rc};
        EndOfBlockModels eob_models[format::kMaxChannels];
        CoefficientModels coefficient_models[format::kMaxChannels];
        if (j == 0) {
          if (!start.coders.empty()) {
            bytes = start.bytes[r];
            rc = start.coders[r];
            rc.rebind(&bytes);
          }
          for (uint32_t ch = 0; ch < h_.channel_count; ++ch)
            for (uint32_t b = 0; b < h_.block_count(); ++b) {
              const auto first = channels[ch].eob.begin() + b * width;
              std::vector<uint16_t> eob(first + size_t(v0) * 3, first + size_t(v1) * 3);
              code_end_of_block(io, eob_models[ch], v1 - v0, h_.block_frames(b), eob.data());
            }
          if (r == 0) code_bases(io, channels);
        }
        for (uint32_t band = h_.layers[j].first_band; band < h_.layer_end_band(j); ++band)
          for (uint32_t ch = 0; ch < h_.channel_count; ++ch)
            for (uint32_t b = 0; b < h_.block_count(); ++b) {
              if (band >= h_.block_frames(b)) continue;
              const size_t offset = (size_t(b) * h_.block_length + band) * width + size_t(v0) * 3;
              const int32_t* row = &channels[ch].rows[offset];
              const int32_t* residual = channels[ch].residual.empty() ? nullptr : &channels[ch].residual[offset];
              code_band(io, coefficient_models[ch], band, v1 - v0, &channels[ch].eob[b * width + size_t(v0) * 3],
                        band ? row - width : static_cast<const int32_t*>(nullptr), const_cast<int32_t*>(row),
                        residual, residual != nullptr);
            }
        rc.finish();
      });
    parallel_invoke(tasks);
    header = h_;
    std::vector<uint32_t> sizes(substreams.size()), crcs(substreams.size());
    for (uint32_t j = 0; j < h_.layer_count; ++j) {
      header.layers[j].byte_size = 0;
      header.layers[j].crc32 = 0;
      for (uint32_t r = 0; r < R; ++r) {
        const std::vector<uint8_t>& bytes = substreams[size_t(j) * R + r];
        sizes[size_t(j) * R + r] = uint32_t(bytes.size());
        crcs[size_t(j) * R + r] = crc32(bytes.data(), bytes.size());
        header.layers[j].byte_size += bytes.size();
      }
    }
    std::vector<uint8_t> stream(header.payload_offset());
    write_header(header, stream.data(), sizes.data(), crcs.data());
    for (auto& l : substreams) stream.insert(stream.end(), l.begin(), l.end());
    return stream;
  }

  // Each range's layer-0 affine map share and labels, coded, and the coder's state after them.
  void make_prefix(LayerZeroPrefix& prefix) const {
    prefix.bytes.assign(h_.range_count, {});
    prefix.coders.clear();
    for (uint32_t r = 0; r < h_.range_count; ++r) {
      RangeEncoder rc(&prefix.bytes[r]);
      EncodeIO io{rc};
      AffineModels affine_models;
      code_affine(io, affine_models, r);
      LabelModels label_models;
      code_range_labels(io, label_models, r);
      prefix.coders.push_back(rc);
      prefix.coders.back().rebind(nullptr);
    }
    prefix.valid = true;
  }

  // 2.1: the coded bases of the channels that have one (range 0's layer 0, after its end-of-block counts).
  void code_bases(EncodeIO& io, const std::vector<Quantized>& channels) const {
    BasisModels models;
    const size_t width = size_t(h_.vertex_count) * 3;
    for (uint32_t ch = 0; ch < h_.channel_count; ++ch) {
      if (!h_.coded_basis(ch) || !channels[ch].coded) continue;
      for (uint32_t b = 0; b < h_.block_count(); ++b) {
        const CodedBlockBasis& basis = (*channels[ch].coded)[b];
        uint32_t m = coded_components(channels[ch], width, b);
        std::vector<uint8_t> exponents = basis.exponents;
        code_basis(io, models, basis.n, basis.n, m, exponents.data(), const_cast<int32_t*>(basis.q.data()));
      }
    }
  }
  size_t basis_bytes(const std::vector<Quantized>& channels) const {
    std::vector<uint8_t> bytes;
    RangeEncoder rc(&bytes);
    EncodeIO io{rc};
    code_bases(io, channels);
    rc.finish();
    for (uint32_t ch = 0; ch < h_.channel_count; ++ch)
      if (h_.coded_basis(ch)) return bytes.size();
    return 0;
  }

  // The parts coded alone (each range's share with fresh contexts, one coder): an estimate of their share.
  size_t affine_bytes(uint32_t predictor) const {
    std::vector<uint8_t> bytes;
    RangeEncoder rc(&bytes);
    EncodeIO io{rc};
    for (uint32_t r = 0; r < h_.range_count; ++r) {
      AffineModels models;
      code_affine(io, models, r, predictor);
    }
    rc.finish();
    return bytes.size();
  }
  size_t label_bytes() const {
    std::vector<uint8_t> bytes;
    RangeEncoder rc(&bytes);
    EncodeIO io{rc};
    for (uint32_t r = 0; r < h_.range_count; ++r) {
      LabelModels models;
      code_range_labels(io, models, r);
    }
    rc.finish();
    return bytes.size();
  }
  size_t end_of_block_bytes(const std::vector<Quantized>& channels) const {
    std::vector<uint8_t> bytes;
    RangeEncoder rc(&bytes);
    EncodeIO io{rc};
    const size_t width = size_t(h_.vertex_count) * 3;
    for (uint32_t r = 0; r < h_.range_count; ++r) {
      const uint32_t v0 = h_.range_begin(r), v1 = h_.range_end(r);
      for (uint32_t ch = 0; ch < h_.channel_count; ++ch) {
        EndOfBlockModels models;
        for (uint32_t b = 0; b < h_.block_count(); ++b) {
          const auto first = channels[ch].eob.begin() + b * width;
          std::vector<uint16_t> eob(first + size_t(v0) * 3, first + size_t(v1) * 3);
          code_end_of_block(io, models, v1 - v0, h_.block_frames(b), eob.data());
        }
      }
    }
    rc.finish();
    return bytes.size();
  }

 private:
  // Range r's share of the maps: clusters [range_cluster_begin(r), range_cluster_begin(r + 1)).
  void code_affine(EncodeIO& io, AffineModels& models, uint32_t r, int predictor = -1) const {
    int32_t identity[12];
    identity_quantized(h_.affine_step_log2, identity);
    const uint32_t k0 = h_.range_cluster_begin(r), k1 = h_.range_cluster_begin(r + 1);
    // The syntax takes a mutable array (it writes only when decoding): no copy for encoding.
    code_affine_maps(io, models, predictor < 0 ? h_.affine_predictor : uint32_t(predictor), k1 - k0,
                     h_.coded_frames(), identity,
                     const_cast<int32_t*>(affine_q_.data()) + size_t(k0) * h_.coded_frames() * 12);
  }
  void code_range_labels(EncodeIO& io, LabelModels& models, uint32_t r) const {
    const uint32_t v0 = h_.range_begin(r), v1 = h_.range_end(r);
    std::vector<uint16_t> labels(labels_.begin() + v0, labels_.begin() + v1);
    code_labels(io, models, h_.cluster_count, v1 - v0, labels.data());
  }

  const format::Header& h_;
  const std::vector<uint16_t>& labels_;
  const std::vector<int32_t>& affine_q_;
};

std::vector<uint32_t> layer_first_bands(uint32_t block_length, uint32_t max_layers) {
  std::vector<uint32_t> first{0};
  for (uint32_t b = 1; b < block_length && first.size() < max_layers; b *= 2) first.push_back(b);
  return first;
}

// Quantises one channel's spectra; with `predict`, also forms the differences to the previous vertex. Returns
// false (and codes nothing predicted) if a difference would leave the codable range.
// Quantised values set by the max-error refinement (refine_outliers()): (index in the T x 3V rows, value).
using Overrides = std::vector<std::pair<size_t, int32_t>>;

// q = sign(x) * trunc(min(|x| + rounding, kMaxQuantized)), x = c * inverse, for n coefficients.
void quantize_values_portable(const double* c, size_t n, double inverse, double rounding, int32_t* q) {
  for (size_t i = 0; i < n; ++i) {
    double x = c[i] * inverse;
    // floor() of a non-negative value below 2^62 by truncation: inline, where std::floor is a libm call
    // on baseline x86-64.
    double magnitude = std::min(std::fabs(x) + rounding, double(format::kMaxQuantized));
    magnitude = double(int64_t(magnitude));
    q[i] = int32_t(x < 0 ? -magnitude : magnitude);
  }
}

#if defined(__x86_64__)
// The same IEEE operations four at a time: |x| by clearing the sign bit, min_pd(v, limit) = std::min(v, limit)
// for finite v, truncation to an integer (below 2^30, so exact in int32), the sign put back on the integer.
__attribute__((target("avx2"))) void quantize_values_avx2(const double* c, size_t n, double inverse, double rounding,
                                                           int32_t* q) {
  const __m256d inv = _mm256_set1_pd(inverse), r = _mm256_set1_pd(rounding);
  const __m256d limit = _mm256_set1_pd(double(format::kMaxQuantized));
  const __m256d sign_mask = _mm256_set1_pd(-0.0);
  const __m256d zero = _mm256_setzero_pd();
  size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    const __m256d x = _mm256_mul_pd(_mm256_loadu_pd(c + i), inv);
    const __m256d magnitude = _mm256_min_pd(_mm256_add_pd(_mm256_andnot_pd(sign_mask, x), r), limit);
    const __m128i m = _mm256_cvttpd_epi32(magnitude);
    // x < 0 as four 64-bit masks, narrowed to 32 bits (the low words of each 128-bit half, in order).
    const __m256i wide = _mm256_castpd_si256(_mm256_cmp_pd(x, zero, _CMP_LT_OQ));
    const __m128i mask = _mm_castps_si128(_mm_shuffle_ps(_mm_castsi128_ps(_mm256_castsi256_si128(wide)),
                                                         _mm_castsi128_ps(_mm256_extracti128_si256(wide, 1)),
                                                         _MM_SHUFFLE(2, 0, 2, 0)));
    // -m where negative: (m ^ mask) - mask.
    const __m128i signed_m = _mm_sub_epi32(_mm_xor_si128(m, mask), mask);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(q + i), signed_m);
  }
  quantize_values_portable(c + i, n - i, inverse, rounding, q + i);
}
#endif

// Rate-distortion optimised quantisation (EncoderParams::rdo_lambda): each coefficient takes the level of the two
// nearest to x = c / step, |x| rounded half up or one less, that minimises (x - level)^2 + lambda * bits, and each
// trajectory's last coefficients are dropped while the bits that saves (the coefficient, the zeros' significance
// flags before it, a shorter end-of-block count) outweigh the error it adds. Bits are -log2 of the probabilities
// the coefficient syntax (code_band, code_end_of_block) would learn from the dead-zone levels `rows` arrives with,
// under today's contexts; the levels are those of unpredicted coding (with coefficient prediction the decisions
// are the same, so that the error measured on one quantisation is the one coded). On a coded basis no level goes
// past the dead-zone levels' last component (each component costs its basis column). Trajectories are decided in
// coding order within fixed chunks of vertices (the contexts across a chunk's first vertex read the dead-zone
// levels), chunks on threads: the result does not depend on the thread count.
class RdoQuantizer {
 public:
  RdoQuantizer(const Spectra& s, const format::Header& h, double inverse, double lambda, std::vector<int32_t>& rows)
      : s_(s), h_(h), inverse_(inverse), lambda_(lambda), rows_(rows), width_(size_t(h.vertex_count) * 3) {}

  void run() {
    initial_eob_ = end_of_blocks(rows_);
    components_.assign(h_.block_count(), 0);
    for (uint32_t b = 0; b < h_.block_count(); ++b)
      for (size_t i = 0; i < width_; ++i) components_[b] = std::max<uint32_t>(components_[b], initial_eob_[b * width_ + i]);
    count_statistics();
    std::vector<int32_t> out(rows_.size());
    std::vector<uint16_t> eob(size_t(h_.block_count()) * width_);
    const size_t chunks = (width_ + kChunkLanes - 1) / kChunkLanes;
    parallel_for(size_t(h_.block_count()) * chunks, 1, [&](size_t begin, size_t end) {
      for (size_t task = begin; task < end; ++task) decide(uint32_t(task / chunks), (task % chunks) * kChunkLanes, out, eob);
    });
    rows_.swap(out);
  }

 private:
  static constexpr size_t kChunkLanes = 3 * 1024;
  struct Binary {
    double count[2] = {0.5, 0.5};  // + half a decision each way: no certain outcome
    double bits[2] = {1, 1};
    void add(int b) { count[b] += 1; }
    void merge(const Binary& o) {
      count[0] += o.count[0] - 0.5;
      count[1] += o.count[1] - 0.5;
    }
    void finish() {
      const double total = count[0] + count[1];
      for (int b = 0; b < 2; ++b) bits[b] = -std::log2(count[b] / total);
    }
  };
  struct UInt {  // Exp-Golomb: adaptive prefix decisions, direct suffix bits
    Binary prefix[kMaxExpGolombPrefix + 1];
    void add(uint32_t value) {
      const int n = prefix_length(value);
      for (int length = 0; length <= n && length < kMaxExpGolombPrefix; ++length) prefix[length].add(length < n);
    }
    void merge(const UInt& o) {
      for (int i = 0; i <= kMaxExpGolombPrefix; ++i) prefix[i].merge(o.prefix[i]);
    }
    void finish() {
      for (Binary& b : prefix) b.finish();
    }
    double bits(uint32_t value) const {
      const int n = prefix_length(value);
      double sum = n;
      for (int length = 0; length <= n && length < kMaxExpGolombPrefix; ++length) sum += prefix[length].bits[length < n];
      return sum;
    }
    static int prefix_length(uint32_t value) {
      const uint32_t v1 = value + 1u;
      int n = 0;
      while ((v1 >> (n + 1)) != 0) ++n;
      return n;
    }
  };
  // The bits of level m (significance flag included) in one (band class, context), levels 0-2 tabulated.
  struct LevelCosts {
    double small_levels[3] = {0, 0, 0};
    double above_two = 0;  // a level > 2 before its remainder
    double bits(uint32_t m, const UInt& remainder) const {
      return m < 3 ? small_levels[m] : above_two + remainder.bits(m - 3);
    }
  };
  static uint32_t small(int32_t q) { return q >= 2 || q <= -2 ? 2u : (q != 0 ? 1u : 0u); }
  static uint32_t magnitude(int32_t q) { return uint32_t(q < 0 ? -int64_t(q) : q); }

  size_t index(uint32_t b, uint32_t band, size_t i) const { return (size_t(b) * h_.block_length + band) * width_ + i; }

  std::vector<uint16_t> end_of_blocks(const std::vector<int32_t>& rows) const {
    std::vector<uint16_t> eob(size_t(h_.block_count()) * width_, 0);
    parallel_for(h_.block_count(), 1, [&](size_t b_begin, size_t b_end) {
      for (uint32_t b = uint32_t(b_begin); b < b_end; ++b)
        for (uint32_t band = 0; band < h_.block_frames(b); ++band)
          for (size_t i = 0; i < width_; ++i)
            if (rows[index(b, band, i)]) eob[b * width_ + i] = uint16_t(band + 1);
    });
    return eob;
  }

  struct Statistics {
    Binary significant[8][9], greater_than_1[8][9], greater_than_2[8][9];
    UInt remainder[8], end_of_block[8];
  };
  // The counts of block b's decisions (whole numbers: their sums do not depend on the order they are added in).
  void count_block(uint32_t b, Statistics& st) const {
    const uint16_t* e = &initial_eob_[b * width_];
    for (size_t i = 0; i < width_; ++i) st.end_of_block[i >= 3 ? magnitude_class(e[i - 3]) : 0].add(e[i]);
    for (uint32_t band = 0; band < h_.block_frames(b); ++band) {
      const int bc = band_class(band);
      for (size_t i = 0; i < width_; ++i) {
        if (e[i] <= band) continue;
        const int32_t q = rows_[index(b, band, i)];
        const uint32_t ctx = context(b, band, i, rows_, rows_, 0);
        if (band + 1 != e[i]) st.significant[bc][ctx].add(q != 0);
        if (!q) continue;
        const uint32_t m = magnitude(q);
        st.greater_than_1[bc][ctx].add(m > 1);
        if (m > 1) st.greater_than_2[bc][ctx].add(m > 2);
        if (m > 2) st.remainder[bc].add(m - 3);
      }
    }
  }
  void count_statistics() {
    std::vector<Statistics> per_block(h_.block_count());
    parallel_for(h_.block_count(), 1, [&](size_t b_begin, size_t b_end) {
      for (size_t b = b_begin; b < b_end; ++b) count_block(uint32_t(b), per_block[b]);
    });
    for (const Statistics& st : per_block)
      for (int c = 0; c < 8; ++c) {
        for (int x = 0; x < 9; ++x) {
          significant_[c][x].merge(st.significant[c][x]);
          greater_than_1_[c][x].merge(st.greater_than_1[c][x]);
          greater_than_2_[c][x].merge(st.greater_than_2[c][x]);
        }
        remainder_[c].merge(st.remainder[c]);
        eob_[c].merge(st.end_of_block[c]);
      }
    for (auto& by_context : significant_)
      for (Binary& m : by_context) m.finish();
    for (auto& by_context : greater_than_1_)
      for (Binary& m : by_context) m.finish();
    for (auto& by_context : greater_than_2_)
      for (Binary& m : by_context) m.finish();
    for (UInt& m : remainder_) m.finish();
    for (UInt& m : eob_) m.finish();
    for (int c = 0; c < 8; ++c)
      for (int x = 0; x < 9; ++x) {
        LevelCosts& l = level_costs_[c][x];
        const double nonzero = significant_[c][x].bits[1] + 1;  // + the sign
        l.small_levels[0] = significant_[c][x].bits[0];
        l.small_levels[1] = nonzero + greater_than_1_[c][x].bits[0];
        l.small_levels[2] = nonzero + greater_than_1_[c][x].bits[1] + greater_than_2_[c][x].bits[0];
        l.above_two = nonzero + greater_than_1_[c][x].bits[1] + greater_than_2_[c][x].bits[1];
      }
  }

  // The context of (block b, band, lane i): the previous band's level and the previous vertex's, read from `own`
  // at or after lane `first` and from `before` earlier.
  uint32_t context(uint32_t b, uint32_t band, size_t i, const std::vector<int32_t>& own,
                   const std::vector<int32_t>& before, size_t first) const {
    const uint32_t previous_band = band ? small(own[index(b, band - 1, i)]) * 3 : 0;
    const uint32_t previous_vertex = i >= 3 ? small((i - 3 >= first ? own : before)[index(b, band, i - 3)]) : 0;
    return previous_band + previous_vertex;
  }

  // Block b, lanes [first, first + kChunkLanes): the levels band by band (the coding order of each lane's
  // contexts), then each lane's last levels.
  void decide(uint32_t b, size_t first, std::vector<int32_t>& out, std::vector<uint16_t>& eob) const {
    // On a coded basis every component up to the largest end of block is coded too (n values each, a cost the
    // model leaves out): no level past the dead-zone quantiser's last component.
    const uint32_t n = s_.coded.empty() ? h_.block_frames(b) : components_[b];
    const size_t last = std::min(width_, first + kChunkLanes);
    uint16_t* e = &eob[b * width_];
    for (size_t i = first; i < last; ++i) e[i] = 0;
    for (uint32_t band = n; band < h_.block_frames(b); ++band)
      std::fill(out.begin() + long(index(b, band, first)), out.begin() + long(index(b, band, last)), 0);
    for (uint32_t band = 0; band < n; ++band) {
      const int bc = band_class(band);
      const size_t row = index(b, band, 0);
      const double* c = &s_.coefficients[row];
      int32_t* o = &out[row];
      const int32_t* above = band ? &out[row - width_] : nullptr;  // the previous band's levels
      for (size_t i = first; i < last; ++i) {
        const double x = c[i] * inverse_, ax = std::fabs(x);
        // Rounded half up by truncation (std::floor is a libm call on baseline x86-64).
        uint32_t level = uint32_t(int64_t(std::min(ax + 0.5, double(format::kMaxQuantized))));
        if (level >= 1) {
          const uint32_t ctx = (above ? small(above[i]) * 3 : 0) +
                               (i >= 3 ? small(i - 3 >= first ? o[i - 3] : rows_[row + i - 3]) : 0);
          const LevelCosts& costs = level_costs_[bc][ctx];
          const double d_high = ax - double(level), d_low = d_high + 1;
          const double high = d_high * d_high + lambda_ * costs.bits(level, remainder_[bc]);
          const double low = d_low * d_low + lambda_ * costs.bits(level - 1, remainder_[bc]);
          if (low < high) --level;
        }
        o[i] = x < 0 ? -int32_t(level) : int32_t(level);
        if (level) e[i] = uint16_t(band + 1);
      }
    }
    for (size_t i = first; i < last; ++i) trim(b, i, first, out, eob);
  }

  // Lane i of block b: drops its last level while the bits that saves outweigh the error it adds.
  void trim(uint32_t b, size_t i, size_t first, std::vector<int32_t>& out, std::vector<uint16_t>& eob) const {
    uint32_t e = eob[b * width_ + i];
    const uint32_t eob_context = i >= 3 ? magnitude_class((i - 3 >= first ? eob : initial_eob_)[b * width_ + i - 3]) : 0;
    while (e > 0) {
      const uint32_t band = e - 1;
      const size_t k = index(b, band, i);
      const uint32_t m = magnitude(out[k]);
      uint32_t p = band;  // one past the previous nonzero level
      while (p > 0 && !out[index(b, p - 1, i)]) --p;
      const int bc = band_class(band);
      const uint32_t ctx = context(b, band, i, out, rows_, first);
      // The last level's significance is implied by the end of block: its other bits, and the count's.
      double saved = level_costs_[bc][ctx].bits(m, remainder_[bc]) - significant_[bc][ctx].bits[1] +
                     eob_[eob_context].bits(e) - eob_[eob_context].bits(p);
      for (uint32_t z = p; z < band; ++z) saved += significant_[band_class(z)][context(b, z, i, out, rows_, first)].bits[0];
      if (p > 0) saved += significant_[band_class(p - 1)][context(b, p - 1, i, out, rows_, first)].bits[1];  // now implied
      const double ax = std::fabs(s_.coefficients[k] * inverse_);
      const double added = ax * ax - (ax - double(m)) * (ax - double(m));
      if (added >= lambda_ * saved) break;
      out[k] = 0;
      e = p;
    }
    eob[b * width_ + i] = uint16_t(e);
  }

  const Spectra& s_;
  const format::Header& h_;
  const double inverse_, lambda_;
  std::vector<int32_t>& rows_;
  const size_t width_;
  std::vector<uint16_t> initial_eob_;
  std::vector<uint32_t> components_;  // per block, the dead-zone levels' largest end of block
  Binary significant_[8][9], greater_than_1_[8][9], greater_than_2_[8][9];
  UInt remainder_[8], eob_[8];
  LevelCosts level_costs_[8][9];
};

// The levels of one rate-distortion optimised quantisation, kept for the next at the same step (a trial measures
// the values, then codes them with or without coefficient prediction: the same levels).
struct RdoLevels {
  float step = -1;
  std::vector<int32_t> rows;
};

bool quantize(const Spectra& s, const format::Header& h, float step, double rounding, double rdo_lambda, bool predict, Quantized& q,
              const Overrides* overrides = nullptr, RdoLevels* rdo_levels = nullptr) {
  const size_t width = size_t(h.vertex_count) * 3;
  q.rows.resize(s.coefficients.size());  // every element is written below
  q.coded = s.coded.empty() ? nullptr : &s.coded;
  q.residual.clear();
  q.eob.assign(size_t(h.block_count()) * width, 0);
  const double inverse = 1.0 / double(step);
#if defined(__x86_64__)
  const bool avx2 = __builtin_cpu_supports("avx2");
#else
  const bool avx2 = false;
#endif
  const bool rdo = rdo_lambda > 0 && h.block_length > 0;
  if (rdo && rdo_levels && rdo_levels->step == step) {
    q.rows = rdo_levels->rows;
  } else {
    parallel_for(s.coefficients.size(), 1 << 14, [&](size_t begin, size_t end) {
#if defined(__x86_64__)
      if (avx2) return quantize_values_avx2(&s.coefficients[begin], end - begin, inverse, rounding, &q.rows[begin]);
#endif
      (void)avx2;
      quantize_values_portable(&s.coefficients[begin], end - begin, inverse, rounding, &q.rows[begin]);
    });
    if (rdo) {
      RdoQuantizer(s, h, inverse, rdo_lambda, q.rows).run();
      if (rdo_levels) *rdo_levels = {step, q.rows};
    }
  }
  if (overrides)
    for (const auto& [index, value] : *overrides) q.rows[index] = value;
  bool predicted = false;
  if (predict) {
    q.residual.resize(q.rows.size());
    std::atomic<bool> in_range{true};
    parallel_for(q.rows.size() / width, 8, [&](size_t r_begin, size_t r_end) {
      for (size_t r = r_begin; r < r_end && in_range; ++r) {
        // Each vertex range restarts the prediction (q(v0 - 1) = 0 at its first vertex v0), as it is coded alone.
        for (uint32_t vr = 0; vr < h.range_count && in_range; ++vr) {
          const size_t i0 = size_t(h.range_begin(vr)) * 3, i1 = size_t(h.range_end(vr)) * 3;
          const int32_t* row = &q.rows[r * width];
          int32_t* out = &q.residual[r * width];
          for (size_t i = i0; i < i0 + 3; ++i) out[i] = row[i];
          for (size_t i = i0 + 3; i < i1; ++i) {
            int64_t d = int64_t(row[i]) - row[i - 3];
            if (d > format::kMaxQuantized || d < -format::kMaxQuantized) {
              in_range = false;
              break;
            }
            out[i] = int32_t(d);
          }
        }
      }
    });
    predicted = in_range;
    if (!predicted) q.residual.clear();
  }
  const std::vector<int32_t>& coded = predicted ? q.residual : q.rows;
  // Columns of lanes on threads (each lane's end of block depends on its own column).
  parallel_for(width, 4096, [&](size_t i_begin, size_t i_end) {
    for (uint32_t b = 0; b < h.block_count(); ++b)
      for (uint32_t band = 0; band < h.block_frames(b); ++band) {
        const int32_t* row = &coded[(size_t(b) * h.block_length + band) * width];
        uint16_t* eob = &q.eob[b * width];
        for (size_t i = i_begin; i < i_end; ++i)
          if (row[i]) eob[i] = uint16_t(band + 1);
      }
  });
  return predicted == predict;
}

struct Measured {
  std::vector<std::vector<float>> decoded;
  double rmse = 0, max_error = 0;
  std::vector<float> vertex_max;  // per vertex, its largest error over the frames measured
};

// The position error of `decoded` (F x 3V, frame 0 unused) against the input: m's rmse, max_error, vertex_max;
// with `rmse_only`, m.rmse alone (the same value; the per-vertex largest errors are not tracked).
void measure_positions(const float* decoded, const MeshSequence& seq, const ShownFrames* shown, Measured& m,
                       bool rmse_only = false) {
  const size_t width = size_t(seq.vertex_count) * 3;
  // Per frame on threads (each frame's sum in vertex order), then the mean over frames in frame order. Without
  // `shown` the frames are the coded ones (frame 0 exact). With it, two sets are measured and the larger rmse
  // counts: the shown frames, blends (1 - sum w) e_0 + sum_t w_t e_t of the coded frames' errors e_t (e_0 the
  // base's error against the original base), and the key-frame form, each target alone at weight 1 (e_0, e_1, ...),
  // which an application that drives the weights itself shows.
  const uint32_t T = seq.frame_count - 1;
  auto measure_set = [&](bool blends, std::vector<float>& vertex_max) {
    const uint32_t frames = blends ? uint32_t(shown->weights.size() / std::max(1u, T)) : seq.frame_count;
    std::vector<double> frame_rmse(frames), frame_max(frames);
    // Four slices per thread: on a busy machine a thread that starts late leaves its share to the others.
    const uint32_t slices = std::max(1u, std::min(4 * thread_count(), frames));
    std::vector<std::vector<float>> slice_vertex_max(slices, std::vector<float>(rmse_only ? 0 : seq.vertex_count, 0.0f));
    parallel_for(slices, 1, [&](size_t slice_begin, size_t slice_end) {
      std::vector<std::pair<uint32_t, double>> terms;
      for (size_t slice = slice_begin; slice < slice_end; ++slice) {
        std::vector<float>& slice_max = slice_vertex_max[slice];
        for (size_t f = slice * frames / slices; f < (slice + 1) * frames / slices; ++f) {
          terms.clear();
          double base_weight = 1.0;
          if (blends) {
            for (uint32_t t = 0; t < T; ++t) {
              const double w = shown->weights[f * T + t];
              if (w != 0) terms.push_back({t + 1, w});
              base_weight -= w;
            }
          } else if (f > 0) {
            terms.push_back({uint32_t(f), 1.0});
            base_weight = 0;
          }
          const bool base_error = shown && shown->original_base && base_weight != 0;
          double sum = 0, worst = 0;
          auto add_vertex = [&](size_t i, double e2) {  // vertex i / 3's squared error into the frame's figures
            sum += e2;
            if (rmse_only) return;
            const double error = std::sqrt(e2);
            worst = std::max(worst, error);
            slice_max[i / 3] = std::max(slice_max[i / 3], float(error));
          };
          if (!base_error && terms.size() == 1 && terms[0].second == 1.0) {
            // One coded frame at weight 1 (every key frame): e = 0 + 1 * (decoded - input) is the difference
            // itself (up to the sign of a zero, which its square drops), so the same sums without the blend loop.
            const float* d = decoded + size_t(terms[0].first) * width;
            const float* x = seq.positions.data() + size_t(terms[0].first) * width;
            for (size_t i = 0; i < width; i += 3) {
              const double ex = double(d[i]) - double(x[i]), ey = double(d[i + 1]) - double(x[i + 1]),
                           ez = double(d[i + 2]) - double(x[i + 2]);
              add_vertex(i, (ex * ex + ey * ey) + ez * ez);
            }
            frame_rmse[f] = std::sqrt(sum / seq.vertex_count);
            frame_max[f] = worst;
            continue;
          }
          for (size_t i = 0; i < width; i += 3) {
            double e2 = 0;
            for (int a = 0; a < 3; ++a) {
              double e = base_error ? base_weight * (double(seq.positions[i + a]) - double(shown->original_base[i + a])) : 0.0;
              for (const auto& [t, w] : terms)
                e += w * (double(decoded[t * width + i + a]) - double(seq.positions[t * width + i + a]));
              e2 += e * e;
            }
            add_vertex(i, e2);
          }
          frame_rmse[f] = std::sqrt(sum / seq.vertex_count);
          frame_max[f] = worst;
        }
      }
    });
    if (!rmse_only)
      for (uint32_t slice = 0; slice < slices; ++slice)
        for (uint32_t v = 0; v < seq.vertex_count; ++v)
          vertex_max[v] = std::max(vertex_max[v], slice_vertex_max[slice][v]);
    double rmse_sum = 0;
    for (uint32_t f = 0; f < frames; ++f) {
      rmse_sum += frame_rmse[f];
      m.max_error = std::max(m.max_error, frame_max[f]);
    }
    return frames ? rmse_sum / frames : 0.0;
  };
  m.max_error = 0;
  m.vertex_max.assign(rmse_only ? 0 : seq.vertex_count, 0.0f);
  m.rmse = measure_set(false, m.vertex_max);
  if (shown) m.rmse = std::max(m.rmse, measure_set(true, m.vertex_max));
}

// Decodes the stream with the runtime decoder, as a loader would, and measures the position error.
// Decodes (the first max_layers layers of, 0 = all) the stream and measures the positions against the input.
Measured decode_and_measure(const std::vector<uint8_t>& stream, const std::vector<const float*>& base_values,
                            const MeshSequence& seq, const ShownFrames* shown, uint32_t max_layers = 0) {
  const size_t width = size_t(seq.vertex_count) * 3;
  const uint32_t channels = uint32_t(base_values.size());
  Measured m;
  m.decoded.assign(channels, std::vector<float>(size_t(seq.frame_count) * width));
  tdct_stream_info info;
  int status = tdct_read_info(stream.data(), stream.size(), &info);
  // Reconstruction split into jobs on the threads (the decoder's output is the same for any job count).
  const uint32_t jobs = std::max(1u, std::min(thread_count(), seq.vertex_count / 1024));
  const size_t scratch_size =
      status == TDCT_OK ? size_t(info.scratch_size + (jobs - 1) * TDCT_JOB_SCRATCH_BYTES(info.block_length)) : 0;
  std::vector<uint8_t> scratch(scratch_size);
  std::vector<tdct_channel_buffers> buffers(channels);
  for (uint32_t ch = 0; ch < channels; ++ch) {
    buffers[ch] = {};
    buffers[ch].base = base_values[ch];
    buffers[ch].output = m.decoded[ch].data();
    buffers[ch].output_size = m.decoded[ch].size() * sizeof(float);
  }
  tdct_decode_options options = {};
  options.max_layers = max_layers;
  tdct_parallel_options parallel = {};
  parallel.job_count = jobs;
  parallel.run_jobs = [](void*, tdct_job_function job, void* context, uint32_t count) {
    std::vector<std::function<void()>> tasks;
    for (uint32_t i = 0; i < count; ++i) tasks.emplace_back([=] { job(context, i); });
    parallel_invoke(tasks);
  };
  if (status == TDCT_OK)
    status = tdct_decode_parallel(stream.data(), stream.size(), &options, buffers.data(), channels, scratch.data(),
                                  scratch.size(), &parallel);
  if (status != TDCT_OK)
    throw std::logic_error(std::string("internal error: the encoder's stream does not decode: ") +
                           tdct_result_string(status));
  measure_positions(m.decoded[0].data(), seq, shown, m);
  return m;
}




// Everything about the input that does not depend on the codec choices (K, block length).
struct Setup {
  const MeshSequence* seq = nullptr;
  uint32_t V = 0, F = 0, T = 0;
  size_t width = 0;
  double diagonal = 0;
  float center[3] = {0, 0, 0};
  float scale = 1;
  Normalisation norm;
  NormalisedFrames normalised;  // the sequence in normalised coordinates, for the cluster fits
  Adjacency adjacency;
  std::vector<const float*> channel_values;  // per channel, F x V x 3
  std::vector<uint8_t> channel_types;
  // Segmentation features (computed once, shared by every K tried); empty with robust segmentation, which keeps
  // only the reliable vertices' rows.
  std::vector<float> features;
  std::vector<double> fit_error;
  size_t dimension = 0;
  // Robust segmentation: the fit error bound and the features of the vertices within it, in vertex order.
  double reliable_threshold = 0;
  std::vector<float> reliable_features;
};

Setup make_setup(const EncoderInput& input, const EncoderParams& params) {
  Setup s;
  const MeshSequence& seq = *input.positions;
  s.seq = &seq;
  s.V = seq.vertex_count;
  s.F = seq.frame_count;
  s.T = s.F - 1;
  s.width = size_t(s.V) * 3;
  // Normalisation: the frame-0 bounding box. Stored as float32, and used as stored.
  const metrics::BoundingBox<float> box = metrics::bounding_box(seq.positions.data(), s.V);
  const float* lo = box.lo;
  const float* hi = box.hi;
  s.diagonal = box.diagonal();
  for (int a = 0; a < 3; ++a) s.center[a] = float(0.5 * (double(lo[a]) + double(hi[a])));
  s.scale = float(s.diagonal > 0 ? s.diagonal : 1.0);
  if (!(s.scale > 0) || !std::isfinite(s.scale)) s.scale = 1.0f;
  for (int a = 0; a < 3; ++a) s.norm.center[a] = s.center[a];
  s.norm.scale = s.scale;
  s.adjacency = Adjacency::from_triangles(s.V, seq.triangles);
  s.normalised = NormalisedFrames::of(seq, s.norm);
  s.channel_values.push_back(seq.positions.data());
  s.channel_types.push_back(format::kChannelPosition);
  for (const DirectionSequence* d : input.directions) {
    s.channel_values.push_back(d->values.data());
    s.channel_types.push_back(d->channel_type);
  }
  if (s.T > 0 && std::min(params.clusters, s.V) > 1) {
    // Bound the feature matrix (V x 12 per frame) to 256 MB by sampling frames evenly.
    const uint64_t budget = (uint64_t(256) << 20) / (uint64_t(s.V) * 12 * sizeof(float));
    uint64_t wanted = params.feature_frames ? std::min<uint64_t>(params.feature_frames, s.T) : s.T;
    const uint32_t sampled = uint32_t(std::max<uint64_t>(1, std::min<uint64_t>(wanted, budget)));
    std::vector<uint32_t> frames(sampled);
    for (uint32_t i = 0; i < sampled; ++i) frames[i] = 1 + uint32_t(uint64_t(i) * s.T / sampled);
    s.features = vertex_motion_features(seq, s.adjacency, params.neighbourhood_rings, s.norm, frames,
                                        params.robust_segmentation ? &s.fit_error : nullptr);
    s.dimension = size_t(12) * sampled;
    if (params.robust_segmentation) {
      // The vertices whose neighbourhood moves affinely (fit error within twice the median): what every K's
      // k-means clusters.
      std::vector<double> sorted = s.fit_error;
      std::nth_element(sorted.begin(), sorted.begin() + long(s.V / 2), sorted.end());
      s.reliable_threshold = 2.0 * sorted[s.V / 2];
      // Compacted in place (rows only move forwards): k-means reads these alone, the full matrix is not kept.
      size_t kept = 0;
      for (uint32_t v = 0; v < s.V; ++v)
        if (s.fit_error[v] <= s.reliable_threshold) {
          if (kept != v)
            std::copy(s.features.begin() + long(size_t(v) * s.dimension),
                      s.features.begin() + long(size_t(v + 1) * s.dimension),
                      s.features.begin() + long(kept * s.dimension));
          ++kept;
        }
      s.features.resize(kept * s.dimension);
      s.reliable_features = std::move(s.features);
      s.features.clear();
    }
  }
  return s;
}

// Motion segmentation into K clusters (section 2.1), optionally robust, then refined.
std::vector<uint32_t> segment(const Setup& s, const EncoderParams& params, uint32_t K) {
  const uint32_t V = s.V;
  std::vector<uint32_t> labels(V, 0);
  if (K <= 1) return labels;
  const size_t dimension = s.dimension;
  if (params.robust_segmentation) {
    const double threshold = s.reliable_threshold;
    const size_t count = s.reliable_features.size() / dimension;
    std::vector<uint32_t> reliable_labels =
        kmeans(s.reliable_features.data(), count, dimension, K, params.kmeans_iterations, params.seed);
    // Unreliable vertices take the label of the nearest reliable vertex along the mesh (multi-source BFS);
    // the refinement below then settles them by prediction error.
    std::vector<uint32_t> queue;
    std::vector<char> labelled(V, 0);
    for (uint32_t v = 0, i = 0; v < V; ++v)
      if (s.fit_error[v] <= threshold) {
        labels[v] = reliable_labels[i++];
        labelled[v] = 1;
        queue.push_back(v);
      }
    for (size_t head = 0; head < queue.size(); ++head)
      for (uint32_t e = s.adjacency.offsets[queue[head]]; e < s.adjacency.offsets[queue[head] + 1]; ++e) {
        uint32_t w = s.adjacency.neighbours[e];
        if (!labelled[w]) {
          labelled[w] = 1;
          labels[w] = labels[queue[head]];
          queue.push_back(w);
        }
      }
  } else {
    labels = kmeans(s.features.data(), V, dimension, K, params.kmeans_iterations, params.seed);
  }
  refine_clusters(s.normalised, s.adjacency, K, params.refine_iterations, params.robust_segmentation, labels);
  return labels;
}

// One complete set of codec choices, ready to be quantised and coded at any step.
struct Candidate {
  format::Header h;
  std::vector<uint32_t> labels;
  std::vector<uint16_t> labels16;
  std::vector<int32_t> affine_q;
  std::vector<Spectra> spectra;
  size_t affine_bytes = 0;
  bool affine = true;      // false: kPredictNone on every channel (make_candidate())
  double bound_step = -1;  // step_for_error() at the target, once computed (< 0: not yet)
  size_t bound_size = 0;   // the stream size there (the search's measure)
  // The search chose coefficient prediction per channel at bound_step (h.channels[].coefficient_prediction
  // hold the choice, which CandidateCoder then keeps).
  bool coefficient_prediction_chosen = false;
  // The decoder's prediction of the positions (channel 0), float32 as the spec computes it, T x 3V: what
  // position_errors() adds the synthesised residuals to (whole candidates only, not samples).
  std::vector<float> prediction;
};

// One tile of columns of the forward DCT of a block: out[band * stride + i] = sum over l < n, in order from +0,
// of basis[l * n + band] * in[l * in_stride + i], for i < count <= kDctTile. The AVX2 path performs the same
// IEEE operations four columns per register (no contraction: TDCT_FP_FLAGS), so both give the same doubles.
constexpr size_t kDctTile = 64;
#if defined(__x86_64__)
// Sixteen columns of two bands at a time in eight registers (mul, then add: the same operations per element;
// eight independent sums keep both FP ports busy).
__attribute__((target("avx2"))) void dct_tile_avx2(const float* basis, uint32_t n, const double* in, size_t in_stride,
                                                    size_t stride, size_t count, double* out) {
  size_t i0 = 0;
  for (; i0 + 16 <= count; i0 += 16) {
    uint32_t band = 0;
    for (; band + 2 <= n; band += 2) {
      __m256d a0 = _mm256_setzero_pd(), a1 = _mm256_setzero_pd(), a2 = _mm256_setzero_pd(), a3 = _mm256_setzero_pd();
      __m256d b0 = _mm256_setzero_pd(), b1 = _mm256_setzero_pd(), b2 = _mm256_setzero_pd(), b3 = _mm256_setzero_pd();
      for (uint32_t l = 0; l < n; ++l) {
        const __m256d wa = _mm256_set1_pd(double(basis[size_t(l) * n + band]));
        const __m256d wb = _mm256_set1_pd(double(basis[size_t(l) * n + band + 1]));
        const double* e = in + size_t(l) * in_stride + i0;
        const __m256d e0 = _mm256_loadu_pd(e), e1 = _mm256_loadu_pd(e + 4), e2 = _mm256_loadu_pd(e + 8),
                      e3 = _mm256_loadu_pd(e + 12);
        a0 = _mm256_add_pd(a0, _mm256_mul_pd(wa, e0));
        a1 = _mm256_add_pd(a1, _mm256_mul_pd(wa, e1));
        a2 = _mm256_add_pd(a2, _mm256_mul_pd(wa, e2));
        a3 = _mm256_add_pd(a3, _mm256_mul_pd(wa, e3));
        b0 = _mm256_add_pd(b0, _mm256_mul_pd(wb, e0));
        b1 = _mm256_add_pd(b1, _mm256_mul_pd(wb, e1));
        b2 = _mm256_add_pd(b2, _mm256_mul_pd(wb, e2));
        b3 = _mm256_add_pd(b3, _mm256_mul_pd(wb, e3));
      }
      double* o = out + size_t(band) * stride + i0;
      _mm256_storeu_pd(o, a0);
      _mm256_storeu_pd(o + 4, a1);
      _mm256_storeu_pd(o + 8, a2);
      _mm256_storeu_pd(o + 12, a3);
      o += stride;
      _mm256_storeu_pd(o, b0);
      _mm256_storeu_pd(o + 4, b1);
      _mm256_storeu_pd(o + 8, b2);
      _mm256_storeu_pd(o + 12, b3);
    }
    for (; band < n; ++band) {
      __m256d s0 = _mm256_setzero_pd(), s1 = _mm256_setzero_pd(), s2 = _mm256_setzero_pd(), s3 = _mm256_setzero_pd();
      for (uint32_t l = 0; l < n; ++l) {
        const __m256d w = _mm256_set1_pd(double(basis[size_t(l) * n + band]));
        const double* e = in + size_t(l) * in_stride + i0;
        s0 = _mm256_add_pd(s0, _mm256_mul_pd(w, _mm256_loadu_pd(e)));
        s1 = _mm256_add_pd(s1, _mm256_mul_pd(w, _mm256_loadu_pd(e + 4)));
        s2 = _mm256_add_pd(s2, _mm256_mul_pd(w, _mm256_loadu_pd(e + 8)));
        s3 = _mm256_add_pd(s3, _mm256_mul_pd(w, _mm256_loadu_pd(e + 12)));
      }
      double* o = out + size_t(band) * stride + i0;
      _mm256_storeu_pd(o, s0);
      _mm256_storeu_pd(o + 4, s1);
      _mm256_storeu_pd(o + 8, s2);
      _mm256_storeu_pd(o + 12, s3);
    }
  }
  for (; i0 < count; ++i0)  // the last columns one by one
    for (uint32_t band = 0; band < n; ++band) {
      double sum = 0;
      for (uint32_t l = 0; l < n; ++l) sum += double(basis[size_t(l) * n + band]) * in[size_t(l) * in_stride + i0];
      out[size_t(band) * stride + i0] = sum;
    }
}
#endif

void dct_tile_portable(const float* basis, uint32_t n, const double* in, size_t in_stride, size_t stride, size_t count,
                       double* out) {
  double sum[kDctTile];
  for (uint32_t band = 0; band < n; ++band) {
    std::fill(sum, sum + kDctTile, 0.0);
    for (uint32_t l = 0; l < n; ++l) {
      const double w = basis[size_t(l) * n + band];
      const double* e = in + size_t(l) * in_stride;
      for (size_t i = 0; i < count; ++i) sum[i] += w * e[i];
    }
    std::copy(sum, sum + count, out + size_t(band) * stride);
  }
}

void dct_tile(const float* basis, uint32_t n, const double* in, size_t in_stride, size_t stride, size_t count,
              double* out) {
#if defined(__x86_64__)
  if (__builtin_cpu_supports("avx2")) return dct_tile_avx2(basis, n, in, in_stride, stride, count, out);
#endif
  dct_tile_portable(basis, n, in, in_stride, stride, count, out);
}

// The quantised cluster maps of one segmentation and the affine predictor that codes them smallest. They do not
// depend on the block length, so the candidates at one K share them.
struct AffinePart {
  std::vector<int32_t> q;  // K x T x 12
  uint32_t predictor = format::kAffineFromIdentity;
  size_t bytes = 0;        // coded alone with fresh contexts
  std::vector<double> fitted;  // the maps before quantisation (fit_cluster_maps()), for other precisions
  std::vector<uint32_t> labels;  // the labels coded with these maps (EncoderParams::labels_in_runs)
};

// The first vertex of every range of a V-vertex stream (EncoderParams::range_starts, else the automatic plan).
std::vector<uint32_t> range_starts(const EncoderParams& params, uint32_t V) {
  std::vector<uint32_t> starts{0};
  if (!params.range_starts.empty()) {
    for (uint32_t v : params.range_starts)
      if (v > 0 && v < V) starts.push_back(v);
    return starts;
  }
  const uint32_t by_size = params.min_range_vertices ? V / params.min_range_vertices : 1;
  const uint32_t R = std::max(1u, std::min({by_size, std::max(1u, params.max_ranges), format::kMaxRanges}));
  for (uint32_t r = 1; r < R; ++r) starts.push_back(uint32_t(uint64_t(V) * r / R));
  return starts;
}

// The header fields that do not depend on the vertex sample: everything but vertex_count.
format::Header candidate_header(const Setup& s, const EncoderParams& params, uint32_t K, uint32_t block_length) {
  const uint32_t T = s.T;
  format::Header h;
  for (int a = 0; a < 3; ++a) h.center[a] = s.center[a];
  h.scale = s.scale;
  h.vertex_count = s.V;
  h.frame_count = s.F;
  h.block_length = T == 0 ? 1 : (block_length == 0 || block_length > T ? T : block_length);
  h.cluster_count = K;
  h.affine_step_log2 = params.affine_bits - 2;
  h.flags = params.level_order ? format::kFlagLevelOrder : 0;
  h.channel_count = uint32_t(s.channel_values.size());
  std::vector<uint32_t> first_bands = layer_first_bands(h.block_length, params.max_layers);
  h.layer_count = uint32_t(first_bands.size());
  for (uint32_t j = 0; j < h.layer_count; ++j) h.layers[j].first_band = first_bands[j];
  const std::vector<uint32_t> starts = range_starts(params, s.V);
  h.range_count = uint32_t(starts.size());
  std::copy(starts.begin(), starts.end(), h.range_first);
  return h;
}

// The affine predictor that codes `part.q` smallest (each tried on the threads, chosen in order), and its size.
void choose_affine_predictor(const Setup& s, const EncoderParams& params, const std::vector<uint32_t>& labels,
                             uint32_t K, AffinePart& part) {
  const format::Header h = candidate_header(s, params, K, 0);
  const std::vector<uint16_t> labels16(labels.begin(), labels.end());
  StreamBuilder builder(h, labels16, part.q);
  std::vector<size_t> predictor_bytes(format::kAffineExtrapolate + 1, SIZE_MAX);
  std::vector<std::function<void()>> trials;
  for (uint32_t predictor = format::kAffineFromIdentity; predictor <= format::kAffineExtrapolate; ++predictor)
    trials.emplace_back([&, predictor] { predictor_bytes[predictor] = builder.affine_bytes(predictor); });
  parallel_invoke(trials);
  part.bytes = SIZE_MAX;
  for (uint32_t predictor = format::kAffineFromIdentity; predictor <= format::kAffineExtrapolate; ++predictor) {
    const size_t bytes = predictor_bytes[predictor];
    if (bytes < part.bytes) {
      part.bytes = bytes;
      part.predictor = predictor;
    }
  }
}

// Labels cost a "same as the previous vertex" bit when they repeat and a cluster index when they change. A vertex
// that the previous vertex's cluster predicts as well as its own (on every channel, within float rounding: static
// vertices under any cluster that does not move them, a cluster boundary through a rigid part) takes that label:
// a shorter label run at the same residuals. The maps stay those of the segmentation; `q` are their quantised
// coefficients (K x T x 12).
std::vector<uint32_t> labels_in_runs(const Setup& s, const format::Header& h, const std::vector<uint32_t>& labels,
                                     const std::vector<int32_t>& q) {
  const uint32_t V = s.V, T = s.T, K = h.cluster_count;
  std::vector<uint32_t> out = labels;
  if (K <= 1 || T == 0 || V < 2) return out;
  std::vector<AffineMap> frame_maps(size_t(K) * T);
  for (uint32_t k = 0; k < K; ++k)
    for (uint32_t f = 0; f < T; ++f)
      frame_maps[size_t(k) * T + f] =
          dequantize_affine(&q[(size_t(k) * T + f) * 12], h.affine_step_log2, h.center, h.scale);
  const uint32_t C = uint32_t(s.channel_values.size());
  // Squared-error tolerance per channel and frame: a millionth of the diagonal (positions) or of a unit vector.
  std::vector<double> tolerance(C);
  for (uint32_t ch = 0; ch < C; ++ch) {
    const double unit = ch == 0 ? double(s.scale) : 1.0;
    tolerance[ch] = 3.0 * (1e-6 * unit) * (1e-6 * unit);
  }
  auto cost = [&](uint32_t ch, uint32_t v, uint32_t k) {
    const uint32_t predictor = ch == 0 ? format::kPredictAffine : format::kPredictLinear;
    const float* values = s.channel_values[ch];
    double sum = 0;
    for (uint32_t f = 1; f <= T; ++f) {
      float p[3];
      predict(predictor, frame_maps[size_t(k) * T + (f - 1)], h.center, values + size_t(v) * 3, p);
      for (int a = 0; a < 3; ++a) {
        const double e = double(values[(size_t(f) * V + v) * 3 + a]) - double(p[a]);
        sum += e * e;
      }
    }
    return sum;
  };
  parallel_for(h.range_count, 1, [&](size_t r_begin, size_t r_end) {
    for (size_t r = r_begin; r < r_end; ++r) {
      const uint32_t v0 = h.range_first[r], v1 = r + 1 < h.range_count ? h.range_first[r + 1] : V;
      for (uint32_t v = v0 + 1; v < v1; ++v) {
        const uint32_t previous = out[v - 1];
        if (out[v] == previous) continue;
        bool as_good = true;
        for (uint32_t ch = 0; ch < C && as_good; ++ch)
          as_good = cost(ch, v, previous) <= cost(ch, v, out[v]) + double(T) * tolerance[ch];
        if (as_good) out[v] = previous;
      }
    }
  });
  return out;
}

// Piecewise affine prediction (section 2.2): quantises `maps` (fit_cluster_maps() of `labels`), picks the
// affine predictor that codes smallest and the labels to code with them.
AffinePart make_affine(const Setup& s, const EncoderParams& params, const std::vector<uint32_t>& labels, uint32_t K,
                       const std::vector<double>& maps) {
  const uint32_t T = s.T;
  AffinePart part;
  const format::Header h = candidate_header(s, params, K, 0);
  part.q.assign(size_t(K) * T * 12, 0);
  if (T > 0) {
    const double inverse_step = std::ldexp(1.0, int(h.affine_step_log2));
    for (size_t i = 0; i < maps.size(); ++i) {
      double q = std::nearbyint(maps[i] * inverse_step);
      // A quarter of the coded range, so that every predictor's residual (up to 4 |q|) stays codable.
      require(std::fabs(q) <= double(format::kMaxQuantized / 4),
              "motion too large for the affine precision: lower the affine bits");
      part.q[i] = int32_t(q);
    }
  }
  choose_affine_predictor(s, params, labels, K, part);
  part.fitted = maps;
  // Once per set of maps: every block length of the search codes the same labels with them.
  part.labels = params.labels_in_runs ? labels_in_runs(s, h, labels, part.q) : labels;
  return part;
}

// The maps of the model without affine prediction (K = 1, kPredictNone): the identity in every frame, unused by
// the prediction but coded (in a few bytes), with the affine predictor that codes them smallest.
AffinePart identity_affine(const Setup& s, const EncoderParams& params) {
  AffinePart part;
  const format::Header h = candidate_header(s, params, 1, 0);
  int32_t identity[12];
  identity_quantized(h.affine_step_log2, identity);
  part.q.resize(size_t(s.T) * 12);
  for (size_t i = 0; i < part.q.size(); ++i) part.q[i] = identity[i % 12];
  part.labels.assign(s.V, 0);
  choose_affine_predictor(s, params, part.labels, 1, part);
  return part;
}

// Whether a coded basis (2.1) can replace the DCT of a channel of V vertices in blocks of `block_length` (0: the
// whole sequence) of T frames: blocks within the format's limit and no longer than the trajectories are many
// (the basis is square and the coefficients determine it).
bool coded_basis_allowed(uint32_t T, uint32_t block_length, uint32_t V) {
  const uint32_t n = block_length == 0 || block_length > T ? T : block_length;
  return T > 0 && n <= format::kMaxBasisLength && uint64_t(n) <= uint64_t(V) * 3;
}

// The candidate (K, block length) with `maps` (make_affine(), with their labels). With `sample` (ascending vertex
// indices), only those vertices' residual spectra: a stand-in whose coded size, scaled up, estimates the whole
// candidate's at a fraction of the cost (each vertex's spectrum is computed exactly as in the whole candidate).
// Without `affine` prediction every channel is predicted by frame 0 itself (kPredictNone), K is 1, the labels are
// 0 and `maps` are identity_affine(): the model for short animations, where the maps cost more than the residual
// bits they save.
Candidate make_candidate(const Setup& s, const EncoderParams& params, uint32_t K, uint32_t block_length,
                         const AffinePart& maps, const std::vector<uint32_t>* sample = nullptr, bool affine = true,
                         bool coded_basis = false) {
  if (!affine) K = 1;
  const uint32_t T = s.T;
  const uint32_t V = sample ? uint32_t(sample->size()) : s.V;
  const size_t width = size_t(V) * 3;
  // Vertex i of the candidate is vertex_of(i) of the sequence.
  auto vertex_of = [&](uint32_t i) { return sample ? (*sample)[i] : i; };
  Candidate c;
  c.h = candidate_header(s, params, K, block_length);
  format::Header& h = c.h;
  c.labels = affine ? maps.labels : std::vector<uint32_t>(s.V, 0);  // the whole mesh's (a sample's are a subset)
  h.vertex_count = V;
  // A sample is coded as one range: its coefficient bytes scale to the whole mesh without the ranges' fixed costs,
  // which the search adds for the whole mesh (size_of in encode()).
  if (sample) h.range_count = 1;
  c.labels16.resize(V);
  for (uint32_t i = 0; i < V; ++i) c.labels16[i] = uint16_t(c.labels[vertex_of(i)]);
  c.affine = affine;
  c.affine_q = maps.q;
  c.affine_bytes = maps.bytes;
  h.affine_predictor = maps.predictor;

  // Closed-loop residuals against the dequantised maps, and their temporal DCT spectra (section 2.3), each channel's
  // computed in place of its spectra (no second T x 3V array to allocate and fault in).
  c.spectra.resize(h.channel_count);
  if (!sample) c.prediction.resize(size_t(T) * width);
  DctBases bases;
  for (uint32_t ch = 0; ch < h.channel_count; ++ch) {
    Spectra& sp = c.spectra[ch];
    sp.type = s.channel_types[ch];
    sp.predictor = !affine ? format::kPredictNone : ch == 0 ? format::kPredictAffine : format::kPredictLinear;
    const float* values = s.channel_values[ch];
    std::vector<double>& residual = sp.coefficients;
    residual.resize(size_t(T) * width);
    const bool coded = ch == 0 && coded_basis && coded_basis_allowed(T, h.block_length, V);
    // Frames on threads: a residual depends on its own frame only.
    parallel_for(T, 4, [&](size_t f_begin, size_t f_end) {
      std::vector<AffineMap> frame_maps(K);
      for (uint32_t f = uint32_t(f_begin) + 1; f <= f_end; ++f) {
        for (uint32_t k = 0; k < K; ++k)
          frame_maps[k] = dequantize_affine(&c.affine_q[(size_t(k) * T + (f - 1)) * 12], h.affine_step_log2, h.center, h.scale);
        for (uint32_t i = 0; i < V; ++i) {
          const uint32_t v = vertex_of(i);
          float p[3];
          predict(sp.predictor, frame_maps[c.labels[v]], h.center, values + size_t(v) * 3, p);
          for (int a = 0; a < 3; ++a)
            residual[size_t(f - 1) * width + size_t(i) * 3 + a] =
                double(values[(size_t(f) * s.V + v) * 3 + a]) - double(p[a]);
          if (ch == 0 && !sample)
            std::copy(p, p + 3, &c.prediction[size_t(f - 1) * width + size_t(i) * 3]);
        }
      }
    });
    // A coded basis is fitted to the residuals, with a precision set by the step the DCT would have at the
    // target (or the fixed step): both transforms are orthonormal, so their steps at one error are alike.
    std::vector<double> residual_copy;
    if (coded) residual_copy = residual;
    for (uint32_t b = 0; b < h.block_count(); ++b) {
      const uint32_t n = h.block_frames(b);
      const float* basis = bases.of(n);
      const size_t first = size_t(b) * h.block_length;
      // coefficient[band][i] = sum over l, in order from +0, of basis[l][band] * residual[l][i]. Computed on
      // tiles of columns (the residual tile, copied out before its spectra overwrite it, stays in cache across
      // bands) and tiles on threads: each sum keeps its order, so the doubles are the same as column by column.
      parallel_for((width + kDctTile - 1) / kDctTile, 1, [&](size_t t_begin, size_t t_end) {
        std::vector<double> tile(size_t(n) * kDctTile);
        for (size_t t = t_begin; t < t_end; ++t) {
          const size_t i0 = t * kDctTile, count = std::min(kDctTile, width - i0);
          double* block = &residual[first * width + i0];
          for (uint32_t l = 0; l < n; ++l)
            std::copy(block + size_t(l) * width, block + size_t(l) * width + count, &tile[size_t(l) * kDctTile]);
          dct_tile(basis, n, tile.data(), kDctTile, width, count, block);
        }
      });
    }
    if (coded) {
      const double target_rms = params.target_rmse_percent / 100.0 * s.diagonal;
      const double reference =
          params.step_mode == StepMode::Fixed
              ? params.step_relative * s.scale
              : largest_step_within(residual, double(s.scale) * 1e-7, double(s.scale), params.rounding,
                                    double(V) * s.F * target_rms * target_rms);
      residual.swap(residual_copy);
      std::vector<double>().swap(residual_copy);
      for (uint32_t b = 0; b < h.block_count(); ++b) {
        double* block = &residual[size_t(b) * h.block_length * width];
        sp.coded.push_back(principal_basis(block, width, h.block_frames(b), reference));
        project_on_basis(sp.coded.back(), block, width);
      }
      h.channels[0].transform = format::kTransformCodedBasis;
      h.version_minor = format::kVersionMinorCodedBasis;
    }
  }
  return c;
}

// Largest position step whose total squared error stays within V * F * target^2 (bisection in log space, see
// quantisation_error.h). By Jensen's inequality this bounds the mean per-frame rmse from above.
double step_for_error(const Candidate& c, const Setup& s, double rounding, double target_rms) {
  const double budget = double(c.h.vertex_count) * s.F * target_rms * target_rms;
  return largest_step_within(c.spectra[0].coefficients, double(s.scale) * 1e-7, double(s.scale), rounding, budget);
}

constexpr uint32_t kChunkVertices = 16, kChunkLanes = kChunkVertices * 3;

// The quantised positions as the decoder reconstructs them: per (block, chunk of 16 vertices) the bands where a
// lane is non-zero, in order, and their dequantised values, 48 lanes each (lanes past the last vertex are zero),
// and the DCT bases by block length.
struct SparsePositions {
  uint32_t chunks = 0;
  std::vector<uint32_t> offsets;  // (block, chunk) -> first entry; blocks * chunks + 1
  std::vector<uint16_t> active;   // entry -> band
  std::vector<float> values;      // entry -> 48 lanes
  DctBases bases;  // every block length of the stream, built by gather_positions()
  std::vector<const float*> block_bases;  // per block: its DCT basis or its coded basis (frame f at [f * n])
  const float* basis(uint32_t b) const { return block_bases[b]; }
};

SparsePositions gather_positions(const Candidate& c, const Quantized& q, const Setup& s) {
  const format::Header& h = c.h;
  const uint32_t V = s.V;
  const size_t width = s.width;
  const float step = h.channels[0].step;
  SparsePositions sp;
  const uint32_t chunks = sp.chunks = (V + kChunkVertices - 1) / kChunkVertices, blocks = h.block_count();
  std::vector<uint32_t>& offsets = sp.offsets;
  offsets.assign(size_t(blocks) * chunks + 1, 0);
  parallel_for(size_t(blocks) * chunks, 64, [&](size_t begin, size_t end) {
    for (size_t bc = begin; bc < end; ++bc) {
      const uint32_t b = uint32_t(bc / chunks), chunk = uint32_t(bc % chunks);
      const size_t i0 = size_t(chunk) * kChunkLanes, i1 = std::min(width, i0 + kChunkLanes);
      uint32_t count = 0;
      for (uint32_t band = 0; band < h.block_frames(b); ++band) {
        const int32_t* row = &q.rows[(size_t(b) * h.block_length + band) * width];
        bool nonzero = false;
        for (size_t i = i0; i < i1; ++i) nonzero |= row[i] != 0;
        count += nonzero;
      }
      offsets[bc + 1] = count;
    }
  });
  for (size_t bc = 0; bc < size_t(blocks) * chunks; ++bc) offsets[bc + 1] += offsets[bc];
  std::vector<uint16_t>& active = sp.active;
  std::vector<float>& values = sp.values;
  active.assign(offsets.back(), 0);
  values.assign(size_t(offsets.back()) * kChunkLanes, 0.0f);
  parallel_for(size_t(blocks) * chunks, 64, [&](size_t begin, size_t end) {
    for (size_t bc = begin; bc < end; ++bc) {
      const uint32_t b = uint32_t(bc / chunks), chunk = uint32_t(bc % chunks);
      const size_t i0 = size_t(chunk) * kChunkLanes, i1 = std::min(width, i0 + kChunkLanes);
      uint32_t k = offsets[bc];
      for (uint32_t band = 0; band < h.block_frames(b); ++band) {
        const int32_t* row = &q.rows[(size_t(b) * h.block_length + band) * width];
        bool nonzero = false;
        for (size_t i = i0; i < i1; ++i) nonzero |= row[i] != 0;
        if (!nonzero) continue;
        active[k] = uint16_t(band);
        float* x = &values[size_t(k) * kChunkLanes];
        for (size_t i = i0; i < i1; ++i) x[i - i0] = float(row[i]) * step;
        ++k;
      }
    }
  });
  for (uint32_t b = 0; b < blocks; ++b)
    sp.block_bases.push_back(q.coded ? (*q.coded)[b].table.data() : sp.bases.of(h.block_frames(b)));
  return sp;
}

// The position rmse (METRICS.md: mean over all F frames of the per-frame rmse) of every layer prefix of the
// stream `c` codes with positions quantised as `q` at c.h.channels[0].step: rmse[j] is that of layers 0..j
// (the last, of the whole stream), for the layers c.h has now, on the coded frames (no shown frames). Computed
// from the quantised spectra without coding or decoding them, with the decoder's own float32
// operations in its order: per lane, the residual is acc = sum over bands in increasing order, from +0, of
// basis[frame][band] * (float(q) * step), and the position is prediction + acc. As in the decoder, a chunk of
// 16 vertices visits only the bands where one of its lanes is non-zero (a zero coefficient adds +-0 to an acc
// that starts at +0 and changes nothing), 48 lanes at once. The errors are summed as decode_and_measure() sums
// them, so the results are the doubles it gives on the decoded stream (the encoder checks it on the stream it
// keeps) when spectra_reconstruct_exactly(), at a fraction of the cost of coding and decoding every prefix.
std::vector<double> position_errors(const Candidate& c, const Quantized& q, const Setup& s) {
  const format::Header& h = c.h;
  const uint32_t V = s.V, T = s.T, L = h.layer_count;
  const size_t width = s.width;
  const SparsePositions sp = gather_positions(c, q, s);
  const uint32_t chunks = sp.chunks;
  const std::vector<uint32_t>& offsets = sp.offsets;
  const std::vector<uint16_t>& active = sp.active;
  const std::vector<float>& values = sp.values;
  // Per frame (on threads) and layer prefix, the sum over vertices (in order) of the squared error.
  std::vector<double> frame_sums(size_t(L) * s.F, 0.0);
  const float* input = s.seq->positions.data();
  parallel_for(T, 4, [&](size_t f_begin, size_t f_end) {
    std::vector<double> sums(L);
    for (uint32_t f = uint32_t(f_begin) + 1; f <= f_end; ++f) {
      const uint32_t b = (f - 1) / h.block_length, l = (f - 1) - b * h.block_length, n = h.block_frames(b);
      const float* basis = sp.basis(b) + size_t(l) * n;
      const float* p = &c.prediction[size_t(f - 1) * width];
      const float* x_in = input + size_t(f) * width;
      std::fill(sums.begin(), sums.end(), 0.0);
      for (uint32_t chunk = 0; chunk < chunks; ++chunk) {
        const size_t bc = size_t(b) * chunks + chunk;
        const uint32_t v0 = chunk * kChunkVertices, v1 = std::min(V, v0 + kChunkVertices);
        float acc[kChunkLanes];
        for (uint32_t i = 0; i < kChunkLanes; ++i) acc[i] = 0.0f;
        uint32_t k = offsets[bc];
        for (uint32_t j = 0; j < L; ++j) {
          const uint32_t band_end = j + 1 == L ? n : h.layer_end_band(j);
          for (; k < offsets[bc + 1] && active[k] < band_end; ++k) {
            const float w = basis[active[k]];
            const float* x = &values[size_t(k) * kChunkLanes];
            for (uint32_t i = 0; i < kChunkLanes; ++i) acc[i] = acc[i] + w * x[i];
          }
          for (uint32_t v = v0; v < v1; ++v) {
            double e2 = 0;
            for (int a = 0; a < 3; ++a) {
              const size_t lane = size_t(v) * 3 + a;
              const float value = p[lane] + acc[lane - size_t(v0) * 3];
              const double e = double(value) - double(x_in[lane]);
              e2 += e * e;
            }
            sums[j] += e2;
          }
        }
      }
      for (uint32_t j = 0; j < L; ++j) frame_sums[size_t(j) * s.F + f] = sums[j];
    }
  });
  // Frame 0 is the base itself (error 0); the mean over frames in frame order.
  std::vector<double> rmse(L);
  for (uint32_t j = 0; j < L; ++j) {
    double rmse_sum = 0;
    for (uint32_t f = 0; f < s.F; ++f) rmse_sum += std::sqrt(frame_sums[size_t(j) * s.F + f] / V);
    rmse[j] = rmse_sum / s.F;
  }
  return rmse;
}

// The positions the decoder gives for layer prefixes of the stream `c` codes with positions `sp`
// (gather_positions()), F x 3V with frame 0 the base: prediction + acc per lane, acc summed over the bands below
// the prefix's end with the decoder's float32 operations in its order, as position_errors() does. For
// measure_positions() (shown frames, largest errors) without coding and decoding. Prefixes are reconstructed in
// increasing order, each continuing the previous one's sums (one pass over the bands for all of them).
class PrefixReconstruction {
 public:
  PrefixReconstruction(const Candidate& c, const SparsePositions& sp, const Setup& s)
      : c_(c), sp_(sp), s_(s), acc_(size_t(s.T) * s.width, 0.0f), next_(size_t(s.T) * sp.chunks) {
    for (uint32_t f = 1; f <= s.T; ++f) {
      const uint32_t b = (f - 1) / c.h.block_length;
      for (uint32_t chunk = 0; chunk < sp.chunks; ++chunk)
        next_[size_t(f - 1) * sp.chunks + chunk] = sp.offsets[size_t(b) * sp.chunks + chunk];
    }
    positions_.resize(size_t(s.F) * s.width);
    std::copy(s.seq->positions.begin(), s.seq->positions.begin() + long(s.width), positions_.begin());
  }

  // The positions of the first `layers` layers (0 = all), at least as many as the previous call's.
  const std::vector<float>& positions(uint32_t layers) {
    const format::Header& h = c_.h;
    const uint32_t V = s_.V, chunks = sp_.chunks;
    const size_t width = s_.width;
    parallel_for(s_.T, 4, [&](size_t f_begin, size_t f_end) {
      for (uint32_t f = uint32_t(f_begin) + 1; f <= f_end; ++f) {
        const uint32_t b = (f - 1) / h.block_length, l = (f - 1) - b * h.block_length, n = h.block_frames(b);
        const uint32_t band_end = layers == 0 || layers >= h.layer_count ? n : h.layer_end_band(layers - 1);
        const float* basis = sp_.basis(b) + size_t(l) * n;
        const float* p = &c_.prediction[size_t(f - 1) * width];
        float* frame_acc = &acc_[size_t(f - 1) * width];
        float* x_out = &positions_[size_t(f) * width];
        for (uint32_t chunk = 0; chunk < chunks; ++chunk) {
          const size_t bc = size_t(b) * chunks + chunk;
          const size_t lane0 = size_t(chunk) * kChunkLanes, lanes = size_t(std::min(V, (chunk + 1) * kChunkVertices)) * 3 - lane0;
          float acc[kChunkLanes] = {};
          std::copy(frame_acc + lane0, frame_acc + lane0 + lanes, acc);
          uint32_t& k = next_[size_t(f - 1) * chunks + chunk];
          for (; k < sp_.offsets[bc + 1] && sp_.active[k] < band_end; ++k) {
            const float w = basis[sp_.active[k]];
            const float* x = &sp_.values[size_t(k) * kChunkLanes];
            for (uint32_t i = 0; i < kChunkLanes; ++i) acc[i] = acc[i] + w * x[i];
          }
          std::copy(acc, acc + lanes, frame_acc + lane0);
          for (size_t i = 0; i < lanes; ++i) x_out[lane0 + i] = p[lane0 + i] + acc[i];
        }
      }
    });
    return positions_;
  }

 private:
  const Candidate& c_;
  const SparsePositions& sp_;
  const Setup& s_;
  std::vector<float> acc_;        // T x 3V: each lane's sum so far
  std::vector<uint32_t> next_;    // (frame, chunk): the next entry of sp_ to add
  std::vector<float> positions_;  // F x 3V
};

// Whether position_errors() and PrefixReconstruction give the decoder's values for `q`: the decoder sums
// coefficient differences (coefficient prediction) in float32, exact for integers up to 2^24: values within 2^23
// keep every difference and sum within it.
bool spectra_reconstruct_exactly(const Candidate& c, const Quantized& q) {
  if (c.h.channels[0].coefficient_prediction != format::kCoefficientsFromPrevious) return true;
  return std::all_of(q.rows.begin(), q.rows.end(), [](int32_t x) { return x <= (1 << 23) && x >= -(1 << 23); });
}

class CandidateCoder {
 public:
  CandidateCoder(Candidate& c, const EncoderParams& params, double min_step)
      : c_(c), params_(params), min_step_(min_step), quantized_(c.h.channel_count) {
    for (uint32_t ch = 0; ch < c.h.channel_count; ++ch) {
      const uint8_t prediction = c.coefficient_prediction_chosen ? c.h.channels[ch].coefficient_prediction
                                                                 : uint8_t(format::kCoefficientsUnpredicted);
      c.h.channels[ch] = {uint8_t(c.spectra[ch].type), uint8_t(c.spectra[ch].predictor), prediction,
                          uint8_t(c.spectra[ch].coded.empty() ? format::kTransformDct : format::kTransformCodedBasis),
                          float(ch == 0 ? min_step : params.normal_step)};
      if (ch > 0) quantize_channel(ch);
    }
  }
  // Refined position values (refine_outliers()) that the following builds use; valid for one step only.
  void set_overrides(Overrides overrides) {
    overrides_ = std::move(overrides);
    quantized_as_[0].step = -1;  // the positions must be quantised again
  }
  const Overrides& overrides() const { return overrides_; }
  // Whether the positions are quantised rate-distortion optimised (EncoderParams::rdo_lambda > 0), until switched off.
  bool rdo() const { return rdo_ && params_.rdo_lambda > 0; }
  void set_rdo(bool on) {
    rdo_ = on;
    quantized_as_[0].step = -1;  // the positions must be quantised again
  }
  std::vector<uint8_t> build(double step) {
    c_.h.channels[0].step = float(std::max(step, min_step_));
    quantize_channel(0);
    built_step_ = step;
    return StreamBuilder(c_.h, c_.labels16, c_.affine_q).build(written_, quantized_, &prefix_);
  }
  // Per channel, keeps coefficient prediction from the previous vertex where it makes the stream smaller.
  // `known_size` (0: unknown) is the size of build(step) in the coder's initial state, if already measured.
  // Returns the size of the stream with the choice made.
  size_t choose_coefficient_prediction(double step, size_t known_size = 0) {
    size_t best = known_size;
    uint32_t first = 0;
    if (!known_size) {
      // The unpredicted size and channel 0's predicted one do not depend on each other: coded on two threads
      // after the labels and affine maps they share, the same sizes as one after the other.
      c_.h.channels[0].step = float(std::max(step, min_step_));
      quantize_channel(0);
      if (!prefix_.valid) StreamBuilder(c_.h, c_.labels16, c_.affine_q).make_prefix(prefix_);
      format::Header predicted_header = c_.h;
      predicted_header.channels[0].coefficient_prediction = format::kCoefficientsFromPrevious;
      std::vector<Quantized> predicted(c_.h.channel_count);
      for (uint32_t ch = 1; ch < c_.h.channel_count; ++ch) predicted[ch] = quantized_[ch];
      bool in_range = false;
      size_t sizes[2] = {0, SIZE_MAX};
      std::vector<std::function<void()>> builds;
      builds.emplace_back([&] {
        format::Header written;
        sizes[0] = StreamBuilder(c_.h, c_.labels16, c_.affine_q).build(written, quantized_, &prefix_).size();
      });
      builds.emplace_back([&] {
        in_range = quantize(c_.spectra[0], predicted_header, predicted_header.channels[0].step, params_.rounding, rdo_lambda(0), true,
                            predicted[0], overrides_.empty() ? nullptr : &overrides_, &rdo_levels_);
        format::Header written;
        if (in_range)
          sizes[1] = StreamBuilder(predicted_header, c_.labels16, c_.affine_q).build(written, predicted, &prefix_).size();
      });
      parallel_invoke(builds);
      best = sizes[0];
      if (in_range && sizes[1] < best) {
        best = sizes[1];
        c_.h.channels[0].coefficient_prediction = format::kCoefficientsFromPrevious;
        quantized_[0] = std::move(predicted[0]);
        quantized_as_[0] = {c_.h.channels[0].step, uint8_t(format::kCoefficientsFromPrevious),
                            uint8_t(format::kCoefficientsFromPrevious)};
      }
      first = 1;
    }
    c_.h.channels[0].step = float(std::max(step, min_step_));  // the positions at `step`, not at a stale one
    for (uint32_t ch = first; ch < c_.h.channel_count; ++ch) {
      c_.h.channels[ch].coefficient_prediction = format::kCoefficientsFromPrevious;
      if (!quantize_channel(ch)) continue;
      size_t size = build(step).size();
      if (size < best) {
        best = size;
      } else {
        c_.h.channels[ch].coefficient_prediction = format::kCoefficientsUnpredicted;
        quantize_channel(ch);
      }
    }
    c_.coefficient_prediction_chosen = true;
    return best;
  }
  // The coded size of the end-of-block and coefficient data at `step` alone: layer 0 starts from a fresh coder
  // instead of after the labels and affine maps (the search adds their sizes, coded alone).
  size_t coefficient_bytes(double step) {
    c_.h.channels[0].step = float(std::max(step, min_step_));
    quantize_channel(0);
    LayerZeroPrefix fresh;
    fresh.valid = true;
    format::Header header;
    const size_t size = StreamBuilder(c_.h, c_.labels16, c_.affine_q).build(header, quantized_, &fresh).size();
    return size - header.payload_offset();
  }
  // Quantises the positions at `step` without coding them (for position_errors(), PrefixReconstruction).
  // The values only: the next build() quantises again, with coefficient prediction as the header says.
  const Quantized& quantize_positions(double step) {
    c_.h.channels[0].step = float(std::max(step, min_step_));
    quantize(c_.spectra[0], c_.h, c_.h.channels[0].step, params_.rounding, rdo_lambda(0), false, quantized_[0],
             overrides_.empty() ? nullptr : &overrides_, &rdo_levels_);
    quantized_as_[0] = {c_.h.channels[0].step, uint8_t(format::kCoefficientsUnpredicted),
                        uint8_t(format::kCoefficientsUnpredicted)};
    return quantized_[0];
  }
  const format::Header& written() const { return written_; }
  double built_step() const { return built_step_; }
  const std::vector<Quantized>& quantized() const { return quantized_; }

 private:
  // Quantises channel ch as its header entry says, unless quantized_[ch] already holds that (a build after the
  // prediction choice at the same step).
  bool quantize_channel(uint32_t ch) {
    format::Header::Channel& channel = c_.h.channels[ch];
    QuantizedAs& as = quantized_as_[ch];
    if (as.step == channel.step && as.requested == channel.coefficient_prediction) {
      channel.coefficient_prediction = as.result;
      return as.requested == as.result;
    }
    as.step = channel.step;
    as.requested = channel.coefficient_prediction;
    const bool predict = channel.coefficient_prediction == format::kCoefficientsFromPrevious;
    const Overrides* overrides = ch == 0 && !overrides_.empty() ? &overrides_ : nullptr;
    RdoLevels* levels = ch == 0 ? &rdo_levels_ : nullptr;
    if (!quantize(c_.spectra[ch], c_.h, channel.step, params_.rounding, rdo_lambda(ch), predict, quantized_[ch],
                  overrides, levels)) {
      channel.coefficient_prediction = format::kCoefficientsUnpredicted;
      quantize(c_.spectra[ch], c_.h, channel.step, params_.rounding, rdo_lambda(ch), false, quantized_[ch], overrides,
               levels);
    }
    as.result = channel.coefficient_prediction;
    return as.requested == as.result;
  }

  // Rate-distortion optimised quantisation of the positions only (the normals' step is fixed, not searched).
  double rdo_lambda(uint32_t ch) const { return ch == 0 && rdo_ ? params_.rdo_lambda : 0.0; }
  bool rdo_ = true;
  RdoLevels rdo_levels_;  // the positions' last optimised levels

  // What quantized_[ch] holds: the step and coefficient prediction asked for, and the one it got.
  struct QuantizedAs {
    float step = -1;
    uint8_t requested = 0, result = 0;
  };
  std::vector<QuantizedAs> quantized_as_ = std::vector<QuantizedAs>(format::kMaxChannels);

  Candidate& c_;
  const EncoderParams& params_;
  double min_step_;
  std::vector<Quantized> quantized_;
  format::Header written_;
  double built_step_ = -1;
  LayerZeroPrefix prefix_;
  Overrides overrides_;
};

// The max-error refinement: for each vertex whose largest error exceeds `limit`, its position values are chosen
// for the smallest largest error over each block's frames instead of by the rate-minded dead-zone rounding:
// greedily, one value one step at a time (the change that lowers the worst frame's 3D error most), until the
// vertex is within 0.9 x limit or no change helps. Bits go only to the vertices that would pop. `rows` are the
// position values quantised at `step` (with the previous overrides); returns the new overrides, which include
// the previous ones.
Overrides refine_outliers(const Candidate& c, const std::vector<int32_t>& rows, double step,
                          const std::vector<float>& vertex_max, double limit, const Overrides& previous,
                          DctBases& dct_bases, uint32_t* refined) {
  const format::Header& h = c.h;
  const size_t width = size_t(h.vertex_count) * 3;
  const std::vector<double>& coefficients = c.spectra[0].coefficients;
  std::vector<uint32_t> outliers;
  for (uint32_t v = 0; v < h.vertex_count; ++v)
    if (double(vertex_max[v]) > limit) outliers.push_back(v);
  std::vector<Overrides> found(outliers.size());
  std::vector<const float*> bases(h.block_count());
  for (uint32_t b = 0; b < h.block_count(); ++b)
    bases[b] = c.spectra[0].coded.empty() ? dct_bases.of(h.block_frames(b)) : c.spectra[0].coded[b].table.data();
  // A coded basis is coded up to the last component any value uses (n numbers each): values change only within
  // the components already in use, so that one vertex does not add a component for all.
  std::vector<uint32_t> changeable(h.block_count());
  for (uint32_t b = 0; b < h.block_count(); ++b) {
    changeable[b] = h.block_frames(b);
    if (c.spectra[0].coded.empty()) continue;
    uint32_t used = 0;
    for (uint32_t k = 0; k < h.block_frames(b); ++k) {
      const int32_t* row = &rows[(size_t(b) * h.block_length + k) * width];
      if (std::any_of(row, row + width, [](int32_t x) { return x != 0; })) used = k + 1;
    }
    changeable[b] = used;
  }
  const double goal = 0.9 * limit;
  parallel_for(outliers.size(), 1, [&](size_t o_begin, size_t o_end) {
    std::vector<double> error;  // n x 3: the block's time-domain error of the vertex per frame and axis
    std::vector<int32_t> q;     // n x 3
    for (size_t o = o_begin; o < o_end; ++o) {
      const uint32_t v = outliers[o];
      for (uint32_t b = 0; b < h.block_count(); ++b) {
        const uint32_t n = h.block_frames(b);
        const float* basis = bases[b];  // basis[l * n + k]: frame l of band k
        auto index = [&](uint32_t k, int a) { return (size_t(b) * h.block_length + k) * width + size_t(v) * 3 + a; };
        q.assign(size_t(n) * 3, 0);
        error.assign(size_t(n) * 3, 0.0);
        for (uint32_t k = 0; k < n; ++k)
          for (int a = 0; a < 3; ++a) {
            q[k * 3 + a] = rows[index(k, a)];
            const double e = coefficients[index(k, a)] - step * q[k * 3 + a];
            for (uint32_t l = 0; l < n; ++l) error[l * 3 + a] += double(basis[size_t(l) * n + k]) * e;
          }
        auto frame_error = [&](uint32_t l) {
          return std::sqrt(error[l * 3] * error[l * 3] + error[l * 3 + 1] * error[l * 3 + 1] +
                           error[l * 3 + 2] * error[l * 3 + 2]);
        };
        bool changed = false;
        for (uint32_t it = 0; it < 4 * n; ++it) {
          uint32_t worst_frame = 0;
          double worst = 0;
          for (uint32_t l = 0; l < n; ++l)
            if (frame_error(l) > worst) worst = frame_error(worst_frame = l);
          if (worst <= goal) break;
          // The value change (band k, axis a, +-1) that lowers the largest frame error most.
          double best_max = worst;
          uint32_t best_k = 0;
          int best_a = -1, best_delta = 0;
          for (uint32_t k = 0; k < changeable[b]; ++k)
            for (int a = 0; a < 3; ++a) {
              const double weight = double(basis[size_t(worst_frame) * n + k]);
              if (weight == 0) continue;
              const int delta = (error[worst_frame * 3 + a] > 0) == (weight > 0) ? 1 : -1;
              double new_max = 0;
              for (uint32_t l = 0; l < n && new_max < best_max; ++l) {
                double e2 = 0;
                for (int b2 = 0; b2 < 3; ++b2) {
                  double e = error[l * 3 + b2];
                  if (b2 == a) e -= step * delta * double(basis[size_t(l) * n + k]);
                  e2 += e * e;
                }
                new_max = std::max(new_max, std::sqrt(e2));
              }
              if (new_max < best_max) {
                best_max = new_max;
                best_k = k;
                best_a = a;
                best_delta = delta;
              }
            }
          if (best_a < 0) break;
          q[best_k * 3 + best_a] += best_delta;
          for (uint32_t l = 0; l < n; ++l) error[l * 3 + best_a] -= step * best_delta * double(basis[size_t(l) * n + best_k]);
          changed = true;
        }
        if (!changed) continue;
        for (uint32_t k = 0; k < n; ++k)
          for (int a = 0; a < 3; ++a)
            if (q[k * 3 + a] != rows[index(k, a)] && std::abs(int64_t(q[k * 3 + a])) <= format::kMaxQuantized)
              found[o].push_back({index(k, a), q[k * 3 + a]});
      }
    }
  });
  // Previous overrides, replaced where a vertex was refined again; in index order (deterministic).
  Overrides merged = previous;
  uint32_t count = 0;
  for (const Overrides& f : found) {
    count += f.empty() ? 0 : 1;
    merged.insert(merged.end(), f.begin(), f.end());
  }
  std::stable_sort(merged.begin(), merged.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  Overrides unique;
  for (size_t i = 0; i < merged.size(); ++i) {
    if (!unique.empty() && unique.back().first == merged[i].first) unique.back() = merged[i];  // the later one
    else unique.push_back(merged[i]);
  }
  if (refined) *refined += count;
  return unique;
}

// ---- Rate control -----------------------------------------------------------------------------------------
// A target error is met from below to within this fraction. The issue asks for 5 % of the whole file's error, of
// which a motion stream aims at its share (AnimatedMorphCube's: 0.972 of the target; 2 % below that is 0.953).
constexpr double kRateTolerance = 0.02;
constexpr int kRateIterations = 16;
// Where rate control starts the rate-distortion optimised quantiser: at this fraction of the dead-zone quantiser's
// step (Cow ends at 0.954 of it, Horse gallop at 0.933).
constexpr double kRdoStartRatio = 0.95;
// How much larger than the dead-zone result's its largest error may be (AnimatedMorphSphere: 10 % larger at a 0.3 %
// smaller file, its animated largest error then 4.2 x the rmse; Cow and Horse gallop: within 0.3 %).
constexpr double kRdoMaxErrorGrowth = 1.05;
// Refinement rounds of the max-error cap at one step (refine_outliers() then a decode each).
constexpr int kRefineRounds = 3;
// A target within this factor of the base's error floor is not attempted (it would take the finest step): rate
// control aims at floor x kFloorMargin and reports the target as not met.
constexpr double kFloorMargin = 1.1;

// The rmse that rate control measures when every coded frame is decoded exactly: what the base's own error
// leaves, (1 - sum w) e_0 per shown frame, and e_0 in frame 0 of the key-frame form; the larger (0 without an
// original base).
double error_floor(const ShownFrames& shown, const MeshSequence& seq) {
  if (!shown.original_base || seq.frame_count < 2) return 0;
  const uint32_t T = seq.frame_count - 1, V = seq.vertex_count;
  double base_ms = 0;  // mean square base error over vertices
  for (size_t i = 0; i < size_t(V) * 3; ++i) {
    const double e = double(seq.positions[i]) - double(shown.original_base[i]);
    base_ms += e * e;
  }
  base_ms /= V;
  const size_t frames = shown.weights.size() / T;
  double sum = 0;
  for (size_t s = 0; s < frames; ++s) {
    double w = 1;
    for (uint32_t t = 0; t < T; ++t) w -= shown.weights[s * T + t];
    sum += std::fabs(w) * std::sqrt(base_ms);
  }
  return std::max(frames ? sum / double(frames) : 0.0, std::sqrt(base_ms) / seq.frame_count);
}

std::string format_percent(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g %%", x);
  return text;
}

// What rate control could not do, in words (empty when the request was met). `met`: the target (and cap) was met
// at some step; `ceiling`: even the coarsest step meets it.
std::string rate_control_note(const EncoderParams& params, EncoderStats& st, bool met, bool ceiling, double aim_percent,
                              double cap_percent, uint32_t V, uint32_t F, double above_percent) {
  if (params.step_mode == StepMode::TargetBpfv) {
    const double bpfv = 8.0 * double(st.stream_bytes) / (double(V) * F);
    st.target_met = met;
    if (!met)
      return "target " + std::to_string(params.target_bpfv) + " bpfv is below the smallest stream (" +
             std::to_string(bpfv) + " bpfv at the coarsest step, rmse " + format_percent(st.rmse_percent) + ")";
    if (ceiling)
      return "target " + std::to_string(params.target_bpfv) + " bpfv is above what the finest step needs (" +
             std::to_string(bpfv) + " bpfv, rmse " + format_percent(st.rmse_percent) + ")";
    return "";
  }
  if (params.step_mode != StepMode::TargetRmse) return "";
  std::string note;
  const double target = params.target_rmse_percent;
  st.target_met = met && aim_percent <= target * (1 + 1e-9);
  st.max_error_met = cap_percent <= 0 || st.max_error_percent <= cap_percent * (1 + 1e-9);
  if (aim_percent > target * (1 + 1e-9))
    note = "target error " + format_percent(target) + " is below what the base mesh allows (its own error leaves " +
           format_percent(st.error_floor_percent) + " rmse in the animation): reached " + format_percent(st.rmse_percent);
  else if (!met)
    note = "target error " + format_percent(target) + (cap_percent > 0 ? " with max error " + format_percent(cap_percent) : "") +
           " not met at the finest step: reached rmse " + format_percent(st.rmse_percent) + ", max " +
           format_percent(st.max_error_percent);
  else if (ceiling && st.rmse_percent < (1 - kRateTolerance) * target)
    note = "target error " + format_percent(target) + " is above what the smallest stream gives: reached " +
           format_percent(st.rmse_percent);
  else if (above_percent >= 0 && st.rmse_percent < 0.95 * target)
    note = "target error " + format_percent(target) + " falls between two steps (the error jumps from " +
           format_percent(st.rmse_percent) + " to " + format_percent(above_percent) + "): reached " +
           format_percent(st.rmse_percent);
  st.rate_control_finer = !note.empty() && st.target_met;
  return note;
}

// ---- Model choice by rate-distortion: the candidate set and the selection criterion ---------------------------
// Which models are tried and which one is kept; how fast each candidate is built and sized is elsewhere
// (segment(), make_candidate(), CandidateCoder).

// DCT block lengths to try besides the configured one (0 = the whole sequence). Long sequences: 32 and 16 frames
// (smooth motion wants long blocks, jittery motion short). Short ones (up to 64 coded frames, as morph-target keys,
// often unrelated poses): every power of two below T down to 1, since a DCT across unrelated frames gains nothing.
std::vector<uint32_t> block_length_candidates(const Setup& s, const EncoderParams& params) {
  std::vector<uint32_t> blocks{params.block_length};
  if (!params.auto_tune || s.T <= 1) return blocks;
  const uint32_t configured = params.block_length == 0 || params.block_length > s.T ? s.T : params.block_length;
  std::vector<uint32_t> more{32u, 16u};
  if (s.T <= 64) more.insert(more.end(), {8u, 4u, 2u, 1u});
  for (uint32_t b : more)
    if (b < s.T && b != configured) blocks.push_back(b);
  return blocks;
}

// Cluster counts to try besides K (at the block length chosen for K): K/4, K/2 and 2K where the segmentation
// features allow them, and K = 1 (one global affine map, no labels), which needs no segmentation.
std::vector<uint32_t> cluster_count_candidates(const Setup& s, const EncoderParams& params, uint32_t K) {
  std::vector<uint32_t> clusters;
  if (!params.auto_tune || s.T == 0) return clusters;
  // Other K > 1 need the segmentation features, which make_setup() only computes when the configured K > 1.
  for (uint32_t k : {K / 4, K / 2, K * 2})
    if (k >= 2 && s.dimension > 0 && k <= std::min<uint32_t>(format::kMaxClusters, s.V / 8) && k != K)
      clusters.push_back(k);
  if (K > 1) clusters.push_back(1);
  return clusters;
}

// Affine precisions to try besides params.affine_bits, for the model chosen at it: one and two bits coarser. The
// maps are most of the side information, and a coarser map whose prediction error stays below the residual step
// costs fewer bits than the residuals it adds (Cow: 13 bits, 4.5 % smaller at the same error; Horse gallop: 14).
std::vector<uint32_t> affine_precision_candidates(const EncoderParams& params) {
  std::vector<uint32_t> bits;
  if (!params.auto_tune || !params.search_affine_bits) return bits;
  for (uint32_t fewer : {1u, 2u})
    if (params.affine_bits >= format::kMinAffineStepLog2 + 2 + fewer) bits.push_back(params.affine_bits - fewer);
  return bits;
}

// Whether the models without affine prediction (kPredictNone, K = 1) are tried at every block length of the
// search (short sequences, where the maps' side information weighs most and each candidate is cheap) or only at
// the block length chosen for K.
bool unpredicted_at_every_block(const Setup& s) { return s.T <= 64; }

// The selection criterion: the smallest stream at the step that bounds each candidate's error by the same target;
// the first of equal ones, so the candidates' order breaks ties (simpler models come later, so they must win).
size_t smallest_candidate(const std::vector<size_t>& sizes) {
  size_t best = 0;
  for (size_t i = 1; i < sizes.size(); ++i)
    if (sizes[i] < sizes[best]) best = i;
  return best;
}

// Coefficient prediction is chosen per channel by building the stream both ways, which costs a build per channel:
// done for the candidates within this factor of the smallest unpredicted size (others cannot catch up: the
// prediction has saved at most a few percent of a whole stream on the corpus).
constexpr double kCoefficientPredictionMargin = 1.15;

// The vertices whose spectra stand in for the whole mesh in the search over K and the block length: every
// stride-th vertex in the stream's order (the Draco traversal, so the sample spreads over the surface). Empty when
// the mesh is small enough to search on every vertex, as the search always did.
constexpr uint32_t kSearchSampleVertices = 1024;
std::vector<uint32_t> search_sample(uint32_t V) {
  const uint32_t stride = (V + kSearchSampleVertices - 1) / kSearchSampleVertices;
  std::vector<uint32_t> sample;
  if (stride <= 1) return sample;
  for (uint32_t v = 0; v < V; v += stride) sample.push_back(v);
  return sample;
}

}  // namespace

EncodeResult encode(const EncoderInput& input, const EncoderParams& params) {
  const auto start = Clock::now();
  EncoderStats::StageSeconds times;
  Setup setup;
  {
    StageTimer timer(times.features);
    validate(input, params);
    setup = make_setup(input, params);
  }
  const MeshSequence& seq = *input.positions;
  const uint32_t K = setup.T == 0 ? 1 : std::min(params.clusters, setup.V);
  const double min_step = double(setup.scale) * 1e-7;
  const double target_rms = params.target_rmse_percent / 100.0 * setup.diagonal;
  // A target bpfv is searched too: the models are compared at the default error target, a proxy operating point
  // (the side information a model needs matters most on small streams).
  const bool searching = params.auto_tune &&
                         (params.step_mode == StepMode::TargetRmse || params.step_mode == StepMode::TargetBpfv) &&
                         setup.T >= 1;

  // Choose K and the block length: compare stream sizes at the step the spectral bound gives for the target
  // (the same error bound for every candidate), first over block lengths at the configured K, then over K.
  // Independent work runs as tasks on the threads (stage times then add up the threads' time); the choices are
  // made afterwards in the candidates' order, as one at a time would make them.
  auto segment_timed = [&](uint32_t k) {
    StageTimer timer(times.segmentation);
    return segment(setup, params, k);
  };
  // The search also tries coarser affine maps than params.affine_bits (affine_precision_candidates()).
  auto with_affine_bits = [&](uint32_t bits) {
    EncoderParams p = params;
    if (bits) p.affine_bits = bits;
    return p;
  };
  auto affine_timed = [&](const std::vector<uint32_t>& l, uint32_t k, uint32_t bits = 0,
                          const std::vector<double>* fitted = nullptr) {
    StageTimer timer(times.prediction);
    return make_affine(setup, with_affine_bits(bits), l, k, fitted ? *fitted : fit_cluster_maps(setup.normalised, l, k));
  };
  auto candidate_timed = [&](uint32_t k, uint32_t block, const AffinePart& maps, const std::vector<uint32_t>* sample,
                             bool affine, uint32_t bits = 0, bool coded_basis = false) {
    StageTimer timer(times.prediction);
    return make_candidate(setup, with_affine_bits(bits), k, block, maps, sample, affine,
                          coded_basis || params.transform == Transform::CodedBasis);
  };
  // On large meshes the search compares candidates built on a vertex sample (search_sample()): the exact sizes of
  // the labels and affine maps plus the sample's coefficient bytes scaled to the whole mesh. Only the chosen
  // candidate is then built on every vertex. On small meshes every candidate is built and coded whole.
  const std::vector<uint32_t> sample = searching ? search_sample(setup.V) : std::vector<uint32_t>();
  const std::vector<uint32_t>* sample_or_null = sample.empty() ? nullptr : &sample;
  // A whole candidate's size: its stream at the step that bounds its error by the target.
  auto whole_size = [&](Candidate& c) -> size_t {
    StageTimer timer(times.search);
    c.bound_step = step_for_error(c, setup, params.rounding, target_rms);
    CandidateCoder coder(c, params, min_step);
    // The search compares models at the step whose dead-zone error meets the target: with the dead-zone quantiser
    // (the optimised one's error there is larger, more so where it zeroes more, which would favour such models).
    coder.set_rdo(false);
    c.bound_size = coder.build(c.bound_step).size();
    return c.bound_size;
  };
  auto size_of = [&](Candidate& c) -> size_t {
    if (!sample_or_null) return whole_size(c);
    StageTimer timer(times.search);
    c.bound_step = step_for_error(c, setup, params.rounding, target_rms);
    CandidateCoder coder(c, params, min_step);
    coder.set_rdo(false);  // as whole_size()
    const format::Header whole = candidate_header(setup, params, c.h.cluster_count, c.h.block_length);
    const std::vector<uint16_t> labels16(c.labels.begin(), c.labels.end());
    const size_t label_bytes = StreamBuilder(whole, labels16, c.affine_q).label_bytes();
    const double scale_up = double(setup.V) / double(sample.size());
    // Each substream beyond one per layer costs its layer-table record and the range coder's flush (5 bytes).
    const size_t substream_bytes = size_t(whole.range_count - 1) * whole.layer_count * (format::kSubstreamRecordBytes + 5);
    // The sample's coefficients scale to the whole mesh; a coded basis (fitted to the sample) does not.
    const size_t coefficients = coder.coefficient_bytes(c.bound_step);
    const size_t basis = StreamBuilder(c.h, c.labels16, c.affine_q).basis_bytes(coder.quantized());
    return c.affine_bytes + label_bytes + substream_bytes + basis +
           size_t(std::llround(double(coefficients - std::min(basis, coefficients)) * scale_up));
  };
  std::vector<uint32_t> labels;
  Candidate best;
  std::vector<EncoderStats::CandidateSize> tried;
  if (!searching) {
    labels = segment_timed(K);
    const bool affine = params.affine_prediction || K > 1;
    best = candidate_timed(K, params.block_length, affine ? affine_timed(labels, K) : identity_affine(setup, params),
                           nullptr, affine);
  } else {
    const std::vector<uint32_t> blocks = block_length_candidates(setup, params);
    std::vector<uint32_t> cluster_counts{K};
    for (uint32_t k : cluster_count_candidates(setup, params, K)) cluster_counts.push_back(k);
    // Every segmentation (it does not depend on the block length).
    // Largest K first (it costs most), so that the threads finish together; results stay in their slots.
    std::vector<size_t> by_cost(cluster_counts.size());
    for (size_t i = 0; i < by_cost.size(); ++i) by_cost[i] = i;
    std::stable_sort(by_cost.begin(), by_cost.end(), [&](size_t a, size_t b) { return cluster_counts[a] > cluster_counts[b]; });
    std::vector<std::vector<uint32_t>> segmentations(cluster_counts.size());
    std::vector<std::function<void()>> tasks;
    for (size_t i : by_cost) tasks.emplace_back([&, i] { segmentations[i] = segment_timed(cluster_counts[i]); });
    parallel_invoke(tasks);
    labels = segmentations[0];
    // Every candidate in one list, in the order that breaks ties: first the block lengths at K (one set of
    // quantised cluster maps for all) and, for short sequences, the unpredicted model at each block length.
    std::vector<AffinePart> maps(cluster_counts.size());
    maps[0] = affine_timed(labels, K);
    const AffinePart identity = identity_affine(setup, params);
    // What each candidate is made of, to build it again on every vertex when the search sized it on a sample.
    struct Recipe {
      const std::vector<uint32_t>* labels;
      uint32_t clusters, block_length;
      const AffinePart* maps;
      bool affine;
      uint32_t affine_bits = 0;  // 0: params.affine_bits
      bool coded_basis = false;  // a coded temporal basis instead of the DCT (format 2.1)
    };
    std::vector<Recipe> recipes;
    std::vector<Candidate> candidates;
    std::vector<size_t> sizes;
    auto run_batch = [&](const std::vector<Recipe>& batch_recipes) {
      const size_t first = candidates.size();
      recipes.insert(recipes.end(), batch_recipes.begin(), batch_recipes.end());
      candidates.resize(recipes.size());
      sizes.resize(recipes.size());
      std::vector<std::function<void()>> batch;
      for (size_t i = first; i < recipes.size(); ++i)
        batch.emplace_back([&, i] {
          const Recipe& r = recipes[i];
          candidates[i] = candidate_timed(r.clusters, r.block_length, *r.maps, sample_or_null, r.affine, r.affine_bits,
                                          r.coded_basis);
          sizes[i] = size_of(candidates[i]);
          // A sample's spectra are not used again (the chosen candidate is built anew on every vertex): their
          // memory goes to the next candidates instead of fresh pages.
          if (sample_or_null) std::vector<Spectra>().swap(candidates[i].spectra);
        });
      parallel_invoke(batch);
    };
    std::vector<Recipe> batch;
    for (uint32_t b : blocks) batch.push_back({&labels, K, b, &maps[0], true});
    if (unpredicted_at_every_block(setup))
      for (uint32_t b : blocks) batch.push_back({&labels, 1, b, &identity, false});
    run_batch(batch);
    std::vector<size_t> at_k(sizes.begin(), sizes.begin() + long(blocks.size()));
    const uint32_t chosen_block = blocks[smallest_candidate(at_k)];
    // Then the other cluster counts (and the unpredicted model for long sequences) at that block length.
    tasks.clear();
    for (size_t i : by_cost)
      if (i > 0) tasks.emplace_back([&, i] { maps[i] = affine_timed(segmentations[i], cluster_counts[i]); });
    parallel_invoke(tasks);
    batch.clear();
    for (size_t i : by_cost)
      if (i > 0) batch.push_back({&segmentations[i], cluster_counts[i], chosen_block, &maps[i], true});
    if (!unpredicted_at_every_block(setup)) batch.push_back({&labels, 1, chosen_block, &identity, false});
    run_batch(batch);
    // Then the chosen model with coarser affine maps: the maps' bytes against the residual bytes they add.
    const Recipe model = recipes[smallest_candidate(sizes)];
    std::vector<uint32_t> precisions;
    if (model.affine) precisions = affine_precision_candidates(params);
    std::vector<AffinePart> coarser_maps(precisions.size());
    tasks.clear();
    for (size_t i = 0; i < precisions.size(); ++i)
      tasks.emplace_back([&, i] {
        coarser_maps[i] = affine_timed(*model.labels, model.clusters, precisions[i], &model.maps->fitted);
      });
    parallel_invoke(tasks);
    batch.clear();
    for (size_t i = 0; i < precisions.size(); ++i)
      batch.push_back({model.labels, model.clusters, model.block_length, &coarser_maps[i], true, precisions[i]});
    run_batch(batch);
    // Then the smallest so far on a coded temporal basis (format 2.1) at its block length and over the whole
    // sequence: where the trajectories share a few temporal shapes, their principal components code them in
    // fewer coefficients than the DCT's bands (Horse gallop: about 0.6 of the coefficient bytes,
    // tests/bench/results/rd_prototypes.md).
    if (params.transform == Transform::Search) {
      // The smallest affine and the smallest unpredicted candidate so far: without affine prediction the basis
      // takes the rigid motion too (the sequence's principal components, as in PCA coders), which pays on
      // trajectories that a few temporal shapes span.
      size_t best_affine = sizes.size(), best_unpredicted = sizes.size();
      for (size_t i = 0; i < sizes.size(); ++i) {
        size_t& slot = recipes[i].affine ? best_affine : best_unpredicted;
        if (slot == sizes.size() || sizes[i] < sizes[slot]) slot = i;
      }
      const uint32_t sized_vertices = sample_or_null ? uint32_t(sample.size()) : setup.V;
      batch.clear();
      for (size_t from : {best_affine, best_unpredicted}) {
        if (from == sizes.size()) continue;
        const Recipe smallest = recipes[from];
        std::vector<uint32_t> lengths{smallest.block_length};
        if (smallest.block_length != 0 && smallest.block_length < setup.T) lengths.push_back(0);  // and the whole sequence
        for (uint32_t block : lengths) {
          if (!coded_basis_allowed(setup.T, block, sized_vertices)) continue;
          Recipe r = smallest;
          r.block_length = block;
          r.coded_basis = true;
          batch.push_back(r);
        }
      }
      run_batch(batch);
    }
    // Coefficient prediction for the candidates close to the smallest, then the final choice. Candidates sized on a
    // vertex sample cannot choose it (the sample's previous vertex is not the stream's): the chosen one does,
    // once built whole, before rate control.
    const size_t unpredicted_best = sizes[smallest_candidate(sizes)];
    if (params.coefficient_prediction && !sample_or_null) {
      tasks.clear();
      for (size_t i = 0; i < candidates.size(); ++i)
        if (double(sizes[i]) <= kCoefficientPredictionMargin * double(unpredicted_best))
          tasks.emplace_back([&, i] {
            StageTimer timer(times.search);
            CandidateCoder coder(candidates[i], params, min_step);
            coder.set_rdo(false);  // as whole_size()
            sizes[i] = candidates[i].bound_size = coder.choose_coefficient_prediction(candidates[i].bound_step, sizes[i]);
          });
      parallel_invoke(tasks);
    }
    const size_t chosen = smallest_candidate(sizes);
    for (size_t i = 0; i < candidates.size(); ++i)
      tried.push_back({candidates[i].h.cluster_count, candidates[i].h.block_length, candidates[i].affine,
                       candidates[i].h.affine_step_log2 + 2, sizes[i], candidates[i].coefficient_prediction_chosen,
                       recipes[i].coded_basis});
    if (sample_or_null) {  // the chosen candidate on every vertex
      const Recipe& r = recipes[chosen];
      candidates.clear();
      best = candidate_timed(r.clusters, r.block_length, *r.maps, nullptr, r.affine, r.affine_bits, r.coded_basis);
      // A basis fitted to the sample flatters its candidate (the generated Dance-size sequence: estimated smaller,
      // 4.7 % larger on every vertex): the smallest DCT candidate is built on every vertex too, and the smaller of
      // the two streams at the target is kept.
      if (r.coded_basis) {
        size_t rival = sizes.size();
        for (size_t i = 0; i < sizes.size(); ++i)
          if (!recipes[i].coded_basis && (rival == sizes.size() || sizes[i] < sizes[rival])) rival = i;
        if (rival < sizes.size()) {
          const Recipe& d = recipes[rival];
          Candidate dct = candidate_timed(d.clusters, d.block_length, *d.maps, nullptr, d.affine, d.affine_bits, false);
          if (whole_size(dct) < whole_size(best)) best = std::move(dct);
        }
      }
    } else {
      best = std::move(candidates[chosen]);
    }
  }
  // The segmentation's inputs are not used past the model choice: rate control reuses their memory.
  setup.normalised = NormalisedFrames();
  std::vector<float>().swap(setup.features);
  std::vector<float>().swap(setup.reliable_features);
  const auto rate_start = Clock::now();
  auto decode_and_measure = [&](const std::vector<uint8_t>& stream, const std::vector<const float*>& base_values,
                                const MeshSequence& sequence, uint32_t max_layers = 0) {
    StageTimer timer(times.measure);
    return tdct::decode_and_measure(stream, base_values, sequence, input.shown, max_layers);
  };
  Candidate& chosen = best;
  CandidateCoder coder(chosen, params, min_step);

  // Quantiser step.
  double step = min_step;
  switch (params.step_mode) {
    case StepMode::PaperEightBit: {
      double mn = 0, mx = 0;
      for (double c : chosen.spectra[0].coefficients) {
        mn = std::min(mn, c);
        mx = std::max(mx, c);
      }
      step = (mx - mn) / 255.0;
      break;
    }
    case StepMode::Fixed: step = params.step_relative * setup.scale; break;
    case StepMode::TargetRmse:
      step = chosen.bound_step >= 0 ? chosen.bound_step : step_for_error(chosen, setup, params.rounding, target_rms);
      break;
    case StepMode::TargetBpfv: break;  // below, it needs the coder
  }
  step = std::max(step, min_step);
  if (params.coefficient_prediction) {
    const double prediction_step = params.step_mode == StepMode::TargetBpfv
                                       ? step_for_error(chosen, setup, params.rounding, target_rms)
                                       : step;
    // The search coded this candidate at its bound step in the same initial state: its size is known, and its
    // choice made, with the dead-zone quantiser. The optimised levels are chosen for again (they code smaller
    // unpredicted more often: Cow's stream is 3 % larger coded with the prediction the dead-zone levels chose).
    if (coder.rdo())
      coder.choose_coefficient_prediction(prediction_step, 0);
    else if (!(chosen.coefficient_prediction_chosen && prediction_step == chosen.bound_step))
      coder.choose_coefficient_prediction(prediction_step, prediction_step == chosen.bound_step ? chosen.bound_size : 0);
  }

  // Rate control's error measure, candidates and outcome. `aim_rms` is the target, or just above the floor the
  // base alone leaves in the shown frames when the target is below it (it cannot be met; a warning says so).
  const double floor_rms = input.shown ? error_floor(*input.shown, seq) : 0.0;
  const double aim_rms = std::max(target_rms, kFloorMargin * floor_rms);
  // The hard cap (--max-error) is part of what a step must meet; the soft one (max_error_ratio x the target) only
  // has the outliers above it refined at the step the rmse target chose.
  const bool rate_controlled = params.step_mode == StepMode::TargetRmse;
  const double max_cap = rate_controlled && params.max_error_percent > 0 ? params.max_error_percent / 100.0 * setup.diagonal : 0.0;
  const double refine_limit = max_cap > 0                                          ? max_cap
                              : rate_controlled && params.max_error_ratio > 0 ? params.max_error_ratio * aim_rms
                                                                              : 0.0;
  struct RateState {
    bool met = true, ceiling = false;
    double above_rms = -1;  // met, but not within the tolerance: the rmse of the nearest coarser step tried
  } rate_state;
  DctBases bases;  // for refine_outliers()
  uint32_t refined_vertices = 0;
  // One step tried: measured, and with a max-error cap its outliers refined (at most kRefineRounds). The error
  // comes from the quantised values (PrefixReconstruction, the decoder's float operations) without coding and
  // decoding, where that is exact; else the trial is coded and decoded (`stream` then holds it).
  struct Trial {
    double step = 0;
    std::vector<uint8_t> stream;
    Measured m;
    Overrides overrides;
    uint32_t refined = 0;
  };
  auto measure_trial = [&](Trial& t) {
    const Quantized& q = coder.quantize_positions(t.step);
    if (spectra_reconstruct_exactly(chosen, q)) {
      StageTimer timer(times.measure);
      const SparsePositions sparse = gather_positions(chosen, q, setup);
      t.m = Measured();
      measure_positions(PrefixReconstruction(chosen, sparse, setup).positions(0).data(), seq, input.shown, t.m);
      t.stream.clear();
    } else {
      t.stream = coder.build(t.step);
      t.m = decode_and_measure(t.stream, setup.channel_values, seq);
    }
  };
  auto evaluate = [&](double s) {
    Trial t;
    t.step = s;
    coder.set_overrides({});
    measure_trial(t);
    for (int round = 0; round < kRefineRounds && refine_limit > 0 && t.m.max_error > refine_limit; ++round) {
      Overrides refined = refine_outliers(chosen, coder.quantized()[0].rows, std::max(s, min_step), t.m.vertex_max,
                                          refine_limit, t.overrides, bases, &t.refined);
      if (refined == t.overrides) break;
      coder.set_overrides(refined);
      t.overrides = std::move(refined);
      measure_trial(t);
    }
    return t;
  };

  std::vector<uint8_t> stream;
  Measured measured;
  double chosen_step = step;
  if (params.step_mode == StepMode::TargetBpfv) {
    const double budget_bytes = params.target_bpfv * double(setup.V) * setup.F / 8.0;
    double a = std::log(min_step), b = std::log(double(setup.scale));
    for (int it = 0; it < 24; ++it) {
      double mid = 0.5 * (a + b);
      if (double(coder.build(std::exp(mid)).size()) <= budget_bytes) b = mid; else a = mid;
    }
    chosen_step = std::exp(b);
    stream = coder.build(chosen_step);
    measured = decode_and_measure(stream, setup.channel_values, seq);
    rate_state.met = double(stream.size()) <= budget_bytes;
    rate_state.ceiling = double(stream.size()) < 0.9 * budget_bytes;  // even the finest step needs fewer bits
  } else if (params.step_mode == StepMode::TargetRmse && setup.T > 0) {
    // Rate control on the decoded (shown) error itself. The spectral bound's step, an upper bound on the error,
    // starts a search for the largest step whose measured rmse meets the target and whose largest error meets the
    // cap (after refine_outliers()), stopped once the rmse is within kRateTolerance below the target (or the
    // largest error within it below the cap): secant steps on log(error) against log(step) until the target is
    // bracketed, then bisection in log(step).
    const double log_min = std::log(min_step), log_max = std::log(double(setup.scale));
    auto meets = [&](const Trial& t) { return t.m.rmse <= aim_rms && (max_cap <= 0 || t.m.max_error <= max_cap); };
    auto close = [&](const Trial& t) {
      return t.m.rmse >= (1 - kRateTolerance) * aim_rms || (max_cap > 0 && t.m.max_error >= (1 - kRateTolerance) * max_cap);
    };
    struct Search {
      bool have_lo = false, have_hi = false, at_ceiling = false;
      Trial best_trial, smallest_error;
      double above_rms = -1;
    };
    // The search as a whole: it runs first with the dead-zone quantiser, then with the optimised one from near the
    // dead-zone result (below).
    auto search = [&](double first_step) {
      Search r;
      bool& have_lo = r.have_lo;
      bool& have_hi = r.have_hi;
      Trial& best_trial = r.best_trial;
      Trial& smallest_error = r.smallest_error;
      bool& at_ceiling = r.at_ceiling;
      double log_lo = 0, log_hi = 0, ls = std::log(first_step), slope = 1.0, previous_ls = 0, previous_error = 0;
      for (int it = 0; it < kRateIterations; ++it) {
        Trial t = evaluate(std::exp(ls));
        const double error = std::log(std::max(t.m.rmse, 1e-300));
        // The same error at another step: every coefficient rounds to zero at both (the prediction alone meets
        // or misses the target), so the next trial goes as far as it may.
        const bool flat = it > 0 && error == previous_error;
        if (it > 0 && std::fabs(ls - previous_ls) > 1e-9) slope = std::max(0.2, (error - previous_error) / (ls - previous_ls));
        previous_ls = ls;
        previous_error = error;
        const bool ok = meets(t);
        if (!have_lo && !have_hi) smallest_error = t;
        else if (!ok && t.m.rmse < smallest_error.m.rmse) smallest_error = t;
        if (ok) {
          if (!have_lo || ls > log_lo) {
            log_lo = ls;
            best_trial = std::move(t);
          }
          have_lo = true;
          if (close(best_trial)) break;
        } else if (!have_hi || ls < log_hi) {
          log_hi = ls;
          have_hi = true;
          r.above_rms = t.m.rmse;
        }
        double next;
        if (have_lo && have_hi) {
          if (log_hi - log_lo < 0.003) break;
          next = 0.5 * (log_lo + log_hi);
        } else {
          const Trial& last = have_lo ? best_trial : smallest_error;
          next = flat ? (have_lo ? ls + std::log(4.0) : ls - std::log(4.0))
                      : ls + (std::log(aim_rms) - std::log(std::max(last.m.rmse, 1e-300))) / slope;
          if (max_cap > 0 && last.m.max_error > 0)
            next = std::min(next, ls + (std::log(max_cap) - std::log(last.m.max_error)) / slope);
          if (have_lo) {
            if (ls >= log_max - 1e-9) {
              at_ceiling = true;  // the coarsest step still meets the target
              break;
            }
            next = std::min(log_max, std::clamp(next, ls + 0.003, ls + std::log(4.0)));
          } else {
            if (ls <= log_min + 1e-9) break;  // the finest step does not meet it
            next = std::max(log_min, std::clamp(next, ls - std::log(4.0), ls - 0.003));
          }
        }
        ls = next;
      }
      return r;
    };
    // First with the dead-zone quantiser, whose trials cost less; then the rate-distortion optimised one from the
    // step found (its error at a step is a little larger, so it ends a few percent finer, in a few trials). Its
    // decisions, made together, can make the error jump between two nearby steps past the tolerance (tiny streams:
    // a few hundred coefficients), and it must not make the largest error noticeably larger (issue 11: at most 4x
    // the rmse); else the dead-zone result stays.
    const bool rdo = coder.rdo();
    coder.set_rdo(false);
    Search found = search(step);
    if (rdo && found.have_lo && !found.at_ceiling) {
      coder.set_rdo(true);
      Search optimised = search(found.best_trial.step * kRdoStartRatio);
      if (optimised.have_lo && close(optimised.best_trial) &&
          optimised.best_trial.m.max_error <= kRdoMaxErrorGrowth * found.best_trial.m.max_error)
        found = std::move(optimised);
      else
        coder.set_rdo(false);
    }
    bool have_lo = found.have_lo;
    Trial& best_trial = found.best_trial;
    Trial& smallest_error = found.smallest_error;
    const bool at_ceiling = found.at_ceiling;
    rate_state.above_rms = found.above_rms;
    Trial& kept = have_lo ? best_trial : smallest_error;
    refined_vertices = kept.refined;
    chosen_step = kept.step;
    coder.set_overrides(kept.overrides);
    if (kept.stream.empty()) {
      // Measured without coding: the one stream coded and decoded must give the same errors.
      stream = coder.build(chosen_step);
      measured = decode_and_measure(stream, setup.channel_values, seq);
      if (measured.rmse != kept.m.rmse || measured.max_error != kept.m.max_error)
        throw std::logic_error("internal error: the encoder's error differs from the decoded stream's");
    } else {
      stream = std::move(kept.stream);
      measured = std::move(kept.m);
    }
    rate_state.met = have_lo;
    rate_state.ceiling = at_ceiling;
    if (!have_lo || close(best_trial) || at_ceiling) rate_state.above_rms = -1;
  } else {
    stream = coder.build(chosen_step);
    measured = decode_and_measure(stream, setup.channel_values, seq);
  }

  // Progressive prefixes must never look worse than shorter ones. The total squared error can only fall from one
  // layer to the next, but the rmse (a mean over frames of per-frame rmse) can rise a little when a band moves
  // error between frames: then that layer is merged into the previous one (one boundary fewer), until every layer
  // boundary lowers the rmse. Merging changes no quantised value, so the prefixes' errors after a merge are those
  // before it, less the merged boundary's. The errors come from the quantised values where that is exact
  // (position_errors() in one pass without shown frames, else PrefixReconstruction per prefix), else from
  // decoding each prefix.
  bool positions_requantised = false;
  if (setup.T > 0 && chosen.h.layer_count > 1) {
    const uint32_t L = chosen.h.layer_count;
    std::vector<double> prefix_rmse(L, measured.rmse);
    {
      StageTimer timer(times.measure);
      const Quantized& q = coder.quantize_positions(chosen_step);
      // Unpredicted, the coder still holds the stream's values; predicted, the next build quantises again.
      positions_requantised = chosen.h.channels[0].coefficient_prediction == format::kCoefficientsFromPrevious;
      if (!spectra_reconstruct_exactly(chosen, q)) {
        std::vector<std::function<void()>> decodes;
        for (uint32_t j = 0; j + 1 < L; ++j)
          decodes.emplace_back([&, j] {
            prefix_rmse[j] = tdct::decode_and_measure(stream, setup.channel_values, seq, input.shown, j + 1).rmse;
          });
        parallel_invoke(decodes);
      } else if (!input.shown) {
        prefix_rmse = position_errors(chosen, q, setup);
        if (measured.rmse != prefix_rmse.back())
          throw std::logic_error("internal error: the encoder's error differs from the decoded stream's");
      } else {
        const SparsePositions sparse = gather_positions(chosen, q, setup);
        PrefixReconstruction prefixes(chosen, sparse, setup);
        for (uint32_t j = 0; j + 1 < L; ++j) {
          Measured m;
          measure_positions(prefixes.positions(j + 1).data(), seq, input.shown, m, true);
          prefix_rmse[j] = m.rmse;
        }
      }
    }
    for (uint32_t guard = 0; guard < format::kMaxLayers && chosen.h.layer_count > 1; ++guard) {
      uint32_t rising = 0;
      for (uint32_t j = 1; j < chosen.h.layer_count && !rising; ++j)
        if (prefix_rmse[j] > prefix_rmse[j - 1]) rising = j;
      if (!rising) break;
      for (uint32_t k = rising; k + 1 < chosen.h.layer_count; ++k) chosen.h.layers[k] = chosen.h.layers[k + 1];
      --chosen.h.layer_count;
      prefix_rmse.erase(prefix_rmse.begin() + (rising - 1));
    }
  }
  // The merged layers change the bytes; the coder must describe the stream kept.
  const uint32_t layers_before = coder.written().layer_count;
  if (coder.built_step() != chosen_step || positions_requantised || chosen.h.layer_count != layers_before) {
    std::vector<uint8_t> rebuilt = coder.build(chosen_step);
    if (chosen.h.layer_count == layers_before && rebuilt != stream)
      throw std::logic_error("internal error: encoding is not repeatable");
    stream = std::move(rebuilt);
  }

  // (The coder's header and quantised spectra now describe the chosen stream.)
  const format::Header& written = coder.written();

  EncodeResult result;
  result.labels = chosen.labels;
  result.decoded = std::move(measured.decoded);
  StreamBuilder builder(chosen.h, chosen.labels16, chosen.affine_q);
  EncoderStats& st = result.stats;
  st.clusters = chosen.h.cluster_count;
  st.block_length = written.block_length;
  st.affine_predictor = written.affine_predictor;
  st.affine_bits = written.affine_step_log2 + 2;
  st.position_predictor = written.channels[0].predictor;
  st.candidates = std::move(tried);
  st.position_step = written.channels[0].step;
  st.stream_bytes = stream.size();
  st.header_bytes = written.payload_offset();
  st.label_bytes = builder.label_bytes();
  st.affine_bytes = chosen.affine_bytes;
  st.end_of_block_bytes = builder.end_of_block_bytes(coder.quantized());
  st.basis_bytes = builder.basis_bytes(coder.quantized());
  st.position_transform = written.channels[0].transform;
  uint64_t side = st.header_bytes + st.label_bytes + st.affine_bytes + st.end_of_block_bytes + st.basis_bytes;
  st.coefficient_bytes = stream.size() > side ? stream.size() - side : 0;
  for (uint32_t j = 0; j < written.layer_count; ++j) st.layer_bytes.push_back(written.layers[j].byte_size);
  st.diagonal = setup.diagonal;
  st.rmse = measured.rmse;
  st.max_error = measured.max_error;
  auto percent = [&](double x) { return setup.diagonal > 0 ? 100.0 * x / setup.diagonal : 0.0; };
  st.rmse_percent = percent(st.rmse);
  st.max_error_percent = percent(st.max_error);
  st.error_floor_percent = percent(floor_rms);
  st.refined_vertices = refined_vertices;
  st.rate_control_note = rate_control_note(params, st, rate_state.met, rate_state.ceiling, percent(aim_rms),
                                           percent(max_cap), setup.V, setup.F,
                                           rate_state.above_rms >= 0 ? percent(rate_state.above_rms) : -1.0);
  result.stream = std::move(stream);
  st.encode_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  times.rate_control = std::chrono::duration<double>(Clock::now() - rate_start).count();
  st.stage_seconds = times;
  return result;
}

}  // namespace tdct
