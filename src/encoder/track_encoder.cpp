#include "track_encoder.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <string>

#include "common/parallel.h"
#include "crc32.h"
#include "dct_basis.h"
#include "range_coder.h"
#include "tdct_decoder.h"

namespace tdct {
namespace {

using format::TrackHeader;

uint32_t bits_of(float f) {
  uint32_t b;
  std::memcpy(&b, &f, 4);
  return b;
}

// The coding decided for one track, with the integers it codes.
struct TrackPlan {
  TrackHeader::Track record;
  float uniform_start = 0, uniform_interval = 0;
  std::vector<int32_t> uniform_residuals;    // kTimesUniform: exact times minus the uniform prediction
  std::vector<uint32_t> raw_bits;            // kTimesRaw, kValuesConstant
  std::vector<std::vector<int32_t>> coefficients;  // kValuesDct: per (group, component), block after block
};

void validate(const TrackInput& t, size_t index) {
  const std::string where = "track " + std::to_string(index) + ": ";
  if (t.groups != 1 && t.groups != 3) throw std::invalid_argument(where + "groups must be 1 or 3");
  if (t.components == 0 || t.components > format::kMaxTrackComponents)
    throw std::invalid_argument(where + "component count out of range");
  if (t.kind == format::kTrackTimes && (t.groups != 1 || t.components != 1))
    throw std::invalid_argument(where + "key times are scalars");
  if (t.kind == format::kTrackQuaternions && t.components != 4)
    throw std::invalid_argument(where + "rotations have 4 components");
  if (t.values.empty() || t.values.size() % (size_t(t.groups) * t.components) != 0)
    throw std::invalid_argument(where + "value count is not a multiple of groups * components");
  if (t.key_count() > format::kMaxTrackKeys) throw std::invalid_argument(where + "too many keys");
  for (size_t i = 0; i < t.values.size(); ++i) {
    if (!std::isfinite(t.values[i])) throw std::invalid_argument(where + "value is not finite");
    if (t.kind == format::kTrackTimes && i > 0 && !(t.values[i] > t.values[i - 1]))
      throw std::invalid_argument(where + "key times do not increase strictly");
  }
  if (t.kind != format::kTrackTimes && !(t.step > 0.0f && std::isfinite(t.step)))
    throw std::invalid_argument(where + "quantisation step must be positive");
}

TrackPlan plan_times(const TrackInput& t) {
  TrackPlan plan;
  plan.record.kind = format::kTrackTimes;
  plan.record.groups = 1;
  plan.record.component_count = 1;
  plan.record.key_count = t.key_count();
  const std::vector<float>& v = t.values;
  const uint32_t n = t.key_count();
  // Uniform when start + i * interval (the decoder's float32 arithmetic) is within 1e-4 of the interval of every
  // time; the residuals (in order-key units, usually 0 or +-1) keep it lossless. Lossless matters: a STEP sampler
  // evaluated exactly at its key times would jump a whole key for a time moved by one ulp.
  const float start = v[0];
  const float interval = n > 1 ? float((double(v[n - 1]) - double(v[0])) / double(n - 1)) : 0.0f;
  bool uniform = n == 1 || interval > 0.0f;
  for (uint32_t i = 0; i < n && uniform; ++i) {
    const float r = start + float(i) * interval;
    const int64_t residual = int64_t(float_order_key(bits_of(v[i]))) - int64_t(float_order_key(bits_of(r)));
    if (!std::isfinite(r) || std::fabs(double(r) - double(v[i])) > 1e-4 * double(interval) ||
        std::llabs(residual) > format::kMaxQuantized)
      uniform = false;
    else
      plan.uniform_residuals.push_back(int32_t(residual));
  }
  if (uniform) {
    plan.record.coding = format::kTimesUniform;
    plan.uniform_start = start;
    plan.uniform_interval = interval;
    return plan;
  }
  plan.uniform_residuals.clear();
  // Lossless: differences of order keys, with the change of difference coded from key 2 on.
  bool delta_fits = true;
  int64_t previous_delta = 0;
  for (uint32_t i = 1; i < n && delta_fits; ++i) {
    const int64_t delta =
        int64_t(float_order_key(bits_of(v[i]))) - int64_t(float_order_key(bits_of(v[i - 1])));
    if (i == 1)
      delta_fits = delta - 1 < int64_t(format::kMaxQuantized);
    else
      delta_fits = std::llabs(delta - previous_delta) <= format::kMaxQuantized;
    previous_delta = delta;
  }
  plan.record.coding = delta_fits ? format::kTimesDelta : format::kTimesRaw;
  for (float f : v) plan.raw_bits.push_back(bits_of(f));
  return plan;
}

// The previous uniform times track's start and interval, which the next one may repeat for a bit.
struct UniformTimesContext {
  bool have = false;
  float start = 0, interval = 0;
};

template <class IO>
void code_times(IO& io, TrackModels& models, const TrackPlan& plan, UniformTimesContext& uniform) {
  const uint32_t n = plan.record.key_count;
  if (plan.record.coding == format::kTimesUniform) {
    const bool same = uniform.have && bits_of(uniform.start) == bits_of(plan.uniform_start) &&
                      bits_of(uniform.interval) == bits_of(plan.uniform_interval);
    if (uniform.have) io.bit(models.same_uniform_times, same);
    if (!same) {
      io.direct(bits_of(plan.uniform_start), 32);
      io.direct(bits_of(plan.uniform_interval), 32);
      uniform = {true, plan.uniform_start, plan.uniform_interval};
    }
    for (int32_t r : plan.uniform_residuals) code_signed(io, models.uniform_residual, r);
  } else if (plan.record.coding == format::kTimesDelta) {
    io.direct(float_order_key(plan.raw_bits[0]), 32);
    int64_t previous_delta = 0;
    for (uint32_t i = 1; i < n; ++i) {
      const int64_t delta = int64_t(float_order_key(plan.raw_bits[i])) - int64_t(float_order_key(plan.raw_bits[i - 1]));
      if (i == 1) {
        uint32_t first = uint32_t(delta - 1);
        code_uint(io, models.first_delta, first);
      } else {
        int32_t change = int32_t(delta - previous_delta);
        code_signed(io, models.delta_step, change);
      }
      previous_delta = delta;
    }
  } else {
    for (uint32_t b : plan.raw_bits) io.direct(b, 32);
  }
}

// DCT bases by length, built once per plan (a track's components and candidate block lengths share them).
class BasisCache {
 public:
  const float* get(uint32_t n) {
    for (auto& [length, basis] : bases_)
      if (length == n) return basis.data();
    std::vector<float> basis(size_t(n) * n);
    cosines_.resize(4 * size_t(n));
    dct_basis_with_scratch(n, n, cosines_.data(), basis.data());
    bases_.emplace_back(n, std::move(basis));
    return bases_.back().second.data();
  }

 private:
  std::vector<std::pair<uint32_t, std::vector<float>>> bases_;
  std::vector<double> cosines_;
};

// Rounding each coefficient leaves key errors that add up across bands: about Gaussian, the largest of a few
// hundred keys about one step, three times their rms. Greedy adjustments by one unit (the band that lowers the
// block's largest error most, ties to the lower band) bring the keys towards `limit`, until no single adjustment
// lowers the largest error or after n / 4 of them: the largest error then follows the rms more closely, as a
// quantiser of the keys themselves gives it.
// The converter fits each track's step to a cap on its largest key error, so the limit lets it take a coarser
// step for the same cap; at equal vertex error the largest rotation error falls (RobotExpressive at a 0.02 %
// target: 0.079 -> 0.056 degrees, track bytes +1.7 %; issue 16 asks for at most 1.5x gltfpack's largest angle).
constexpr double kValueErrorLimit = 0.6;     // steps; translations, scales, weights (per component)
constexpr double kRotationErrorLimit = 0.45;  // steps; the error perpendicular to the unit quaternion
// The bands tried per adjustment: those whose basis weighs most at the worst key (they lower it most per unit),
// so that an adjustment costs O(n) however long the block.
constexpr uint32_t kAdjustmentBands = 16;
std::vector<uint32_t> heaviest_bands(const float* basis, uint32_t n, uint32_t key) {
  std::vector<uint32_t> bands(n);
  for (uint32_t b = 0; b < n; ++b) bands[b] = b;
  const uint32_t count = std::min(n, kAdjustmentBands);
  const float* row = basis + size_t(key) * n;
  std::partial_sort(bands.begin(), bands.begin() + count, bands.end(), [&](uint32_t a, uint32_t b) {
    return std::fabs(row[a]) > std::fabs(row[b]) || (std::fabs(row[a]) == std::fabs(row[b]) && a < b);
  });
  bands.resize(count);
  std::sort(bands.begin(), bands.end());  // then in band order: ties go to the lower band
  return bands;
}
// The greedy adjustment of one block of `components` coefficient sequences (q[c] points at the block's first
// band of component c), given e[f * components + c], original minus reconstruction. `key_error(f, d)` is the
// error key f shows when its error vector is d: each step takes the one unit adjustment (component, band) that
// lowers the block's largest key error most, ties to the lower component and band.
template <class KeyError>
void limit_errors(const float* basis, uint32_t n, uint32_t components, double step, double limit,
                  std::vector<double>& e, int32_t* const* q, KeyError key_error) {
  std::vector<double> d(components);
  for (uint32_t budget = std::max(1u, n / 4); budget > 0; --budget) {
    uint32_t worst = 0;
    double current = 0;
    for (uint32_t f = 0; f < n; ++f) {
      const double k = key_error(f, &e[size_t(f) * components]);
      if (k > current) current = k, worst = f;
    }
    if (current <= limit) return;
    double best_max = current;
    uint32_t best_c = components, best_b = 0;
    int best_sign = 0;
    const std::vector<uint32_t> bands = heaviest_bands(basis, n, worst);
    for (uint32_t c = 0; c < components; ++c)
      for (uint32_t b : bands) {
        const double w = double(basis[size_t(worst) * n + b]);
        if (w == 0) continue;
        const int sign = (e[size_t(worst) * components + c] > 0) == (w > 0) ? 1 : -1;
        if (std::abs(int64_t(q[c][b]) + sign) > int64_t(format::kMaxQuantized)) continue;
        double m = 0;
        for (uint32_t f = 0; f < n && m < best_max; ++f) {
          std::copy_n(&e[size_t(f) * components], components, d.begin());
          d[c] -= sign * double(basis[size_t(f) * n + b]) * step;
          m = std::max(m, key_error(f, d.data()));
        }
        if (m < best_max) best_max = m, best_c = c, best_b = b, best_sign = sign;
      }
    if (best_c == components) return;  // no single adjustment lowers the block's largest error
    q[best_c][best_b] += best_sign;
    for (uint32_t f = 0; f < n; ++f)
      e[size_t(f) * components + best_c] -= best_sign * double(basis[size_t(f) * n + best_b]) * step;
  }
}

// Values (translations, scales, weights): each component alone, its key error the absolute difference.
void limit_block_error(const float* basis, uint32_t n, const double* x, double step, double limit, int32_t* q) {
  std::vector<double> e(n);
  for (uint32_t f = 0; f < n; ++f) {
    double r = 0;
    for (uint32_t b = 0; b < n; ++b) r += double(basis[size_t(f) * n + b]) * double(q[b]) * step;
    e[f] = x[f] - r;
  }
  int32_t* sequences[1] = {q};
  limit_errors(basis, n, 1, step, limit, e, sequences, [](uint32_t, const double* d) { return std::fabs(d[0]); });
}

// Forward orthonormal DCT-II of each block (double precision, on the decoder's float basis) and rounding to
// the nearest multiple of the step.
std::vector<int32_t> quantise_sequence(const TrackInput& t, uint32_t group, uint32_t component, uint32_t block_length,
                                       BasisCache& bases) {
  const uint32_t keys = t.key_count(), width = t.groups * t.components;
  std::vector<int32_t> q(keys);
  std::vector<double> x, sums;
  for (uint32_t start = 0; start < keys; start += block_length) {
    const uint32_t n = std::min(block_length, keys - start);
    const float* basis = bases.get(n);
    x.resize(n);
    for (uint32_t f = 0; f < n; ++f) x[f] = double(t.values[size_t(start + f) * width + group * t.components + component]);
    // Every band's sum runs over f in order from +0, as band by band would; keys outermost reads the basis
    // row by row and vectorises over the bands (the same doubles: no contraction, TDCT_FP_FLAGS).
    sums.assign(n, 0.0);
    for (uint32_t f = 0; f < n; ++f) {
      const float* row = basis + size_t(f) * n;
      const double xf = x[f];
      for (uint32_t band = 0; band < n; ++band) sums[band] += double(row[band]) * xf;
    }
    for (uint32_t band = 0; band < n; ++band) {
      const double scaled = std::round(sums[band] / double(t.step));
      if (std::fabs(scaled) > double(format::kMaxQuantized))
        throw std::invalid_argument("track quantisation step too small for its values");
      q[start + band] = int32_t(scaled);
    }
    if (t.kind == format::kTrackValues && t.limit_key_errors)
      limit_block_error(basis, n, x.data(), double(t.step), kValueErrorLimit * double(t.step), &q[start]);
  }
  return q;
}

// The rotation a decoded key shows is its quaternion renormalised: its angle to the original is about twice the
// error's part perpendicular to the (unit) original. Greedy unit adjustments over the four components' bands (the
// one that lowers the block's largest perpendicular error most) bring the keys towards `limit`, as for values.
void limit_rotation_error(const TrackInput& t, uint32_t block_length, BasisCache& bases, double limit,
                          std::vector<std::vector<int32_t>>& q) {
  const uint32_t keys = t.key_count();
  const double step = double(t.step);
  for (uint32_t start = 0; start < keys; start += block_length) {
    const uint32_t n = std::min(block_length, keys - start);
    const float* basis = bases.get(n);
    // e[f * 4 + c]: original minus reconstruction; u: the unit original.
    std::vector<double> e(size_t(n) * 4), u(size_t(n) * 4);
    for (uint32_t f = 0; f < n; ++f) {
      double norm = 0;
      for (uint32_t c = 0; c < 4; ++c) {
        const double x = double(t.values[size_t(start + f) * 4 + c]);
        double r = 0;
        for (uint32_t b = 0; b < n; ++b) r += double(basis[size_t(f) * n + b]) * double(q[c][start + b]) * step;
        e[f * 4 + c] = x - r;
        u[f * 4 + c] = x;
        norm += x * x;
      }
      norm = norm > 0 ? 1.0 / std::sqrt(norm) : 0.0;
      for (uint32_t c = 0; c < 4; ++c) u[f * 4 + c] *= norm;
    }
    auto perpendicular = [&](uint32_t f, const double* d) {
      const double* unit = &u[size_t(f) * 4];
      const double along = d[0] * unit[0] + d[1] * unit[1] + d[2] * unit[2] + d[3] * unit[3];
      double sum = 0;
      for (int c = 0; c < 4; ++c) sum += (d[c] - along * unit[c]) * (d[c] - along * unit[c]);
      return std::sqrt(sum);
    };
    int32_t* sequences[4] = {&q[0][start], &q[1][start], &q[2][start], &q[3][start]};
    limit_errors(basis, n, 4, step, limit, e, sequences, perpendicular);
  }
}

template <class IO>
void code_values(IO& io, TrackModels& models, const TrackPlan& plan) {
  if (plan.record.coding == format::kValuesConstant) {
    for (uint32_t b : plan.raw_bits) io.direct(b, 32);
    return;
  }
  TrackModels::Coefficients& m = models.coefficients[plan.record.kind == format::kTrackQuaternions ? 1 : 0];
  std::vector<uint16_t> ac_counts(plan.record.key_count);
  for (const std::vector<int32_t>& sequence : plan.coefficients) {
    std::vector<int32_t> q = sequence;  // the syntax takes a mutable row (it writes when decoding)
    code_track_sequence(io, m, plan.record.key_count, plan.record.block_length, q.data(), ac_counts.data());
  }
}

template <class Fn>
uint64_t bytes_alone(Fn code) {
  std::vector<uint8_t> bytes;
  RangeEncoder rc(&bytes);
  EncodeIO io{rc};
  auto models = std::make_unique<TrackModels>();
  code(io, *models);
  rc.finish();
  return bytes.size();
}

// The largest step of the format's grid not above `step`.
int32_t step_code_at_most(float step) {
  int32_t lo = format::kMinStepCode, hi = format::kMaxStepCode;
  if (format::step_of_code(lo) > step) throw std::invalid_argument("track quantisation step too small");
  while (lo < hi) {  // the largest code whose step is <= step
    const int32_t mid = lo + (hi - lo + 1) / 2;
    if (format::step_of_code(mid) <= step)
      lo = mid;
    else
      hi = mid - 1;
  }
  return lo;
}

TrackPlan plan_values(const TrackInput& t_in) {
  TrackInput t = t_in;
  const int32_t step_code = step_code_at_most(t_in.step);
  t.step = format::step_of_code(step_code);
  TrackPlan plan;
  plan.record.kind = t.kind;
  plan.record.groups = uint8_t(t.groups);
  plan.record.component_count = t.components;
  plan.record.key_count = t.key_count();
  const uint32_t keys = t.key_count(), width = t.groups * t.components;
  // Constant when one value per (group, component) is within step / 2 of every key: the first key's value for
  // rotations (it is a unit quaternion), the mid-range otherwise.
  bool constant = true;
  std::vector<float> value(width);
  for (uint32_t j = 0; j < width && constant; ++j) {
    double lo = t.values[j], hi = t.values[j];
    for (uint32_t k = 1; k < keys; ++k) {
      lo = std::min(lo, double(t.values[size_t(k) * width + j]));
      hi = std::max(hi, double(t.values[size_t(k) * width + j]));
    }
    value[j] = t.kind == format::kTrackQuaternions ? t.values[j] : float(0.5 * (lo + hi));
    for (uint32_t k = 0; k < keys && constant; ++k)
      constant = std::fabs(double(t.values[size_t(k) * width + j]) - double(value[j])) <= 0.5 * double(t.step);
  }
  if (constant) {
    plan.record.coding = format::kValuesConstant;
    for (float f : value) plan.raw_bits.push_back(bits_of(f));
    return plan;
  }
  plan.record.coding = format::kValuesDct;
  plan.record.step_code = step_code;
  // The block length that gives the fewest bytes: short blocks follow sharp changes (STEP tracks, cuts),
  // long ones concentrate smooth motion in a few bands.
  // Lengths tried on the threads (each with its own bases), chosen in order: the first of the fewest bytes.
  std::vector<uint32_t> lengths;
  for (uint32_t length : {4u, 8u, 16u, 32u, 64u, 128u, 256u, keys}) {
    if (length > keys && length != keys) continue;
    if (length > format::kMaxTrackBlockLength) continue;
    lengths.push_back(length);
  }
  std::vector<TrackPlan> candidates(lengths.size(), plan);
  std::vector<uint64_t> sizes(lengths.size());
  std::vector<std::function<void()>> tasks;
  for (size_t i = 0; i < lengths.size(); ++i)
    tasks.emplace_back([&, i] {
      TrackPlan& candidate = candidates[i];
      BasisCache bases;
      candidate.record.block_length = lengths[i];
      for (uint32_t g = 0; g < t.groups; ++g)
        for (uint32_t c = 0; c < t.components; ++c)
          candidate.coefficients.push_back(quantise_sequence(t, g, c, lengths[i], bases));
      if (t.kind == format::kTrackQuaternions && t.groups == 1 && t.limit_key_errors)
        limit_rotation_error(t, lengths[i], bases, kRotationErrorLimit * double(t.step), candidate.coefficients);
      sizes[i] = bytes_alone([&](EncodeIO& io, TrackModels& m) {
        DescriptorContext ctx;
        TrackHeader::Track record = candidate.record;
        code_track_descriptor(io, m, ctx, record);
        code_values(io, m, candidate);
      });
    });
  parallel_invoke(tasks);
  uint64_t best = UINT64_MAX;
  for (size_t i = 0; i < lengths.size(); ++i)
    if (sizes[i] < best) {
      best = sizes[i];
      plan.record.block_length = lengths[i];
      plan.coefficients = std::move(candidates[i].coefficients);
    }
  return plan;
}

TrackPlan plan_track(const TrackInput& t) { return t.kind == format::kTrackTimes ? plan_times(t) : plan_values(t); }

template <class IO>
void code_plan(IO& io, TrackModels& models, const TrackPlan& plan, UniformTimesContext& uniform) {
  if (plan.record.kind == format::kTrackTimes)
    code_times(io, models, plan, uniform);
  else
    code_values(io, models, plan);
}

std::vector<uint8_t> write_stream(const std::vector<TrackPlan>& plans, std::vector<uint64_t>* track_bits) {
  std::vector<uint8_t> payload;
  RangeEncoder rc(&payload);
  EncodeIO io{rc};
  auto models = std::make_unique<TrackModels>();
  DescriptorContext ctx;
  for (const TrackPlan& plan : plans) {
    TrackHeader::Track record = plan.record;
    code_track_descriptor(io, *models, ctx, record);
  }
  UniformTimesContext uniform;
  for (const TrackPlan& plan : plans) {
    code_plan(io, *models, plan, uniform);
    if (track_bits)
      track_bits->push_back(8 * bytes_alone([&](EncodeIO& alone, TrackModels& m) {
        UniformTimesContext fresh;
        code_plan(alone, m, plan, fresh);
      }));
  }
  rc.finish();
  TrackHeader h;
  h.track_count = uint32_t(plans.size());
  h.payload_size = uint32_t(payload.size());
  h.payload_crc32 = crc32(payload.data(), payload.size());
  std::vector<uint8_t> stream(h.payload_offset());
  write_track_header(h, stream.data());
  stream.insert(stream.end(), payload.begin(), payload.end());
  return stream;
}

std::vector<std::vector<float>> decode_stream(const std::vector<uint8_t>& stream) {
  tdct_tracks_info info;
  int r = tdct_read_tracks_info(stream.data(), stream.size(), &info);
  std::vector<std::vector<float>> decoded(info.track_count);
  std::vector<float*> outputs;
  std::vector<size_t> sizes;
  std::vector<tdct_track_info> infos(info.track_count);
  if (r == TDCT_OK) r = tdct_read_track_infos(stream.data(), stream.size(), infos.data(), info.track_count);
  for (uint32_t i = 0; i < info.track_count && r == TDCT_OK; ++i) {
    decoded[i].resize(infos[i].value_count);
    outputs.push_back(decoded[i].data());
    sizes.push_back(decoded[i].size() * sizeof(float));
  }
  std::vector<uint8_t> scratch(info.scratch_size);
  if (r == TDCT_OK)
    r = tdct_decode_tracks(stream.data(), stream.size(), outputs.data(), sizes.data(), info.track_count, scratch.data(),
                           scratch.size());
  if (r != TDCT_OK)
    throw std::logic_error(std::string("track encoder wrote a stream its decoder rejects: ") + tdct_result_string(r));
  return decoded;
}

}  // namespace

namespace {

// encode_tracks(), with the per-track bit estimates (a second coding of every track) only when wanted.
EncodedTracks encode(const std::vector<TrackInput>& tracks, bool with_track_bits) {
  if (tracks.empty() || tracks.size() > format::kMaxTracks) throw std::invalid_argument("track count out of range");
  uint64_t values = 0;
  std::vector<TrackPlan> plans;
  for (size_t i = 0; i < tracks.size(); ++i) {
    validate(tracks[i], i);
    values += tracks[i].values.size();
    plans.push_back(plan_track(tracks[i]));
  }
  if (values > format::kMaxTrackValues) throw std::invalid_argument("too many track values for one stream");
  EncodedTracks out;
  out.stream = write_stream(plans, with_track_bits ? &out.track_bits : nullptr);
  for (const TrackPlan& p : plans) out.records.push_back(p.record);
  out.decoded = decode_stream(out.stream);
  return out;
}

}  // namespace

EncodedTracks encode_tracks(const std::vector<TrackInput>& tracks) { return encode(tracks, true); }

int32_t track_step_code(float step) { return step_code_at_most(step); }

std::vector<float> reconstruct_track(const TrackInput& track, uint64_t* bits) {
  EncodedTracks e = encode({track}, bits != nullptr);
  if (bits) *bits = e.track_bits[0];
  return std::move(e.decoded[0]);
}

void make_quaternions_continuous(std::vector<float>& q) {
  for (size_t k = 4; k + 4 <= q.size(); k += 4) {
    const double dot = double(q[k]) * q[k - 4] + double(q[k + 1]) * q[k - 3] + double(q[k + 2]) * q[k - 2] +
                       double(q[k + 3]) * q[k - 1];
    if (dot < 0)
      for (int i = 0; i < 4; ++i) q[k + i] = -q[k + i];
  }
}

}  // namespace tdct
