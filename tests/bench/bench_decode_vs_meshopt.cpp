// tdct_bench_decode_vs_meshopt: decode speed, size, error and decoder memory of a TDCT motion stream against
// the way gltfpack -cc stores the same morph-target animation (int16 deltas, meshopt vertex codec), on the same
// input, timed in the same run (runs alternate between the two decoders). Numbers follow METRICS.md.
//
// Input: a generated animation of the paper's Dance size (testgen articulated-limbs, 7061 V x 201 F) and Cow
// (../shared/corpus/classic/cow.glb through read_morph_sequence(), skipped with a message when absent). Frame 0 is
// the base both decoders are given as exact float positions (no Draco, no base quantization: only the motion
// coding is compared; gltfpack would also quantize the base to 14 bits).
//
// Ours: tdct::encode (default preset, target rmse 0.05 % of the diagonal), then a decode of all F frames into
// float positions (frame 0 included, a copy of the base), scratch and output allocated outside the timed region:
//  - single thread: tdct_decode_parallel with one job and the small scratch of tdct_decode_scratch_size (the
//    coefficients are kept in the output buffer);
//  - multi-thread: the same with one job per hardware thread, run on std::threads by the bench's run_jobs (a 2.0
//    stream's vertex ranges entropy-decode in parallel, then the reconstruction of vertex chunks);
//  - the classic call, tdct_decode with info.scratch_size (coefficients in the scratch), one thread.
// Peak decoder memory = output + the scratch of the call.
//
// meshopt, as gltfpack -cc writes morph targets: one quantization step for all axes, step = (largest extent of the
// frame-0 bounding box) / (2^14 - 1) (gltfpack's default 14-bit position grid, -vp 14); each frame's deltas
// (frame - base) rounded to the nearest multiple of the step as int16, stored x, y, z, 0 (stride 8, as gltfpack
// stores int16 position/delta streams), one meshopt_encodeVertexBuffer buffer per frame (per target). Timed:
// for every frame meshopt_decodeVertexBuffer into one reused V x 8 byte buffer, then base + delta * step into the
// float output (F frames, frame 0 = memcpy of the base): the same output as ours.
//
// Exit status is non-zero when a decoder does not reproduce its input within its quantization error: ours must
// equal the encoder's reconstruction and meet its rmse target; meshopt must give back the int16 deltas exactly and
// every coordinate within step / 2 (plus float rounding) of the original.
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <meshoptimizer.h>

#include "gltf/document.h"
#include "gltf/morph_sequence_writer.h"
#include "tdct_decoder.h"
#include "tdct_encoder.h"
#include "testgen/animation_generator.h"
#include "bench_common.h"

#ifndef TDCT_BENCH_CORPUS_DIR
#define TDCT_BENCH_CORPUS_DIR "../shared/corpus"
#endif

namespace {

using namespace tdct_bench;

using Clock = std::chrono::steady_clock;
using tdct::MeshSequence;

constexpr int kPositionBits = 14;

struct Options {
  std::string corpus_dir = TDCT_BENCH_CORPUS_DIR;
  std::string out_path;
  std::string save_dir;  // --save-streams: each sequence's stream, base and expected output, for profiling
  std::vector<std::string> input_files;  // --input: the user's own glTF files, every morph-target primitive
  bool quick = false;
  int runs = 15;
  uint32_t vertices = 7061, frames = 201;
};

[[noreturn]] void usage(int status) {
  std::fprintf(status ? stderr : stdout,
               "usage: tdct_bench_decode_vs_meshopt [--quick] [--runs N] [--corpus DIR] [--out FILE.md]\n"
               "                                    [--generated-vertices N] [--generated-frames F] [--save-streams DIR]\n"
               "                                    [--input FILE.glb|gltf ...]\n"
               "  --input FILE  also bench every triangle primitive with POSITION morph targets of FILE (repeatable):\n"
               "            frame 0 = the base, frame f = the base + target f-1, as the built-in inputs\n"
               "  --quick   smoke run: a 1500 V x 40 F generated animation only, 5 runs; checks both decoders\n"
               "  --runs N  timed runs per decoder (default 15, at least 11 outside --quick)\n"
               "  --save-streams DIR  writes each sequence's stream, base and expected output there (for profiling)\n");
  std::exit(status);
}

Options parse_options(int argc, char** argv) {
  Options o;
  bool runs_given = false;
  for (Arguments args(argc, argv, usage); args.next();) {
    const std::string a = args.flag();
    if (a == "--quick") o.quick = true;
    else if (a == "--runs") { o.runs = int(args.count()); runs_given = true; }
    else if (a == "--corpus") o.corpus_dir = args.value();
    else if (a == "--out") o.out_path = args.value();
    else if (a == "--save-streams") o.save_dir = args.value();
    else if (a == "--input") o.input_files.push_back(args.value());
    else if (a == "--generated-vertices") o.vertices = args.count();
    else if (a == "--generated-frames") o.frames = args.count();
    else if (a == "--help" || a == "-h") usage(0);
    else usage(2);
  }
  if (o.quick) {
    o.vertices = 1500;
    o.frames = 40;
    if (!runs_given) o.runs = 5;
  } else if (o.runs < 11) {
    std::fprintf(stderr, "--runs: at least 11 outside --quick\n");
    usage(2);
  }
  return o;
}

uint64_t deflated_size(const void* data, size_t size) {
  uLongf bound = compressBound(uLong(size));
  std::vector<Bytef> out(bound);
  if (compress2(out.data(), &bound, static_cast<const Bytef*>(data), uLong(size), 9) != Z_OK) return 0;
  return bound;
}

// ---------------------------------------------------------------------------------------------------------
// Error (METRICS.md)

void bbox(const float* xyz, uint32_t V, double lo[3], double hi[3]) {
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::numeric_limits<double>::infinity();
    hi[k] = -lo[k];
  }
  for (uint32_t v = 0; v < V; ++v)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], double(xyz[v * 3 + k]));
      hi[k] = std::max(hi[k], double(xyz[v * 3 + k]));
    }
}

// ---------------------------------------------------------------------------------------------------------
// meshopt, gltfpack-style

struct MeshoptEncoded {
  float step = 0;                             // model units per int16 unit
  std::vector<std::vector<uint8_t>> frames;   // frames[f - 1]: meshopt buffer of frame f's deltas
  std::vector<std::vector<int16_t>> quantized;  // the int16 x, y, z, 0 each buffer holds (for the check)
  uint64_t bytes = 0, deflated = 0;
  uint64_t clamped = 0;  // deltas outside the int16 range (clamped)
};

// step 0: gltfpack's grid (largest extent / (2^14 - 1)); else that step in model units.
MeshoptEncoded encode_meshopt(const MeshSequence& s, double step) {
  const uint32_t V = s.vertex_count, F = s.frame_count;
  double lo[3], hi[3];
  bbox(s.frame(0), V, lo, hi);
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  MeshoptEncoded e;
  e.step = float(step > 0 ? step : extent / double((1 << kPositionBits) - 1));
  const float inverse = 1.0f / e.step;
  std::vector<uint8_t> all;  // every frame's buffer, concatenated, for the deflate size
  for (uint32_t f = 1; f < F; ++f) {
    std::vector<int16_t> q(size_t(V) * 4, 0);
    for (uint32_t v = 0; v < V; ++v)
      for (int k = 0; k < 3; ++k) {
        const float d = (s.frame(f)[v * 3 + k] - s.frame(0)[v * 3 + k]) * inverse;
        float r = std::nearbyint(d);
        if (r > 32767.0f || r < -32767.0f) {
          ++e.clamped;
          r = std::clamp(r, -32767.0f, 32767.0f);
        }
        q[size_t(v) * 4 + k] = int16_t(r);
      }
    std::vector<uint8_t> buffer(meshopt_encodeVertexBufferBound(V, 8));
    buffer.resize(meshopt_encodeVertexBuffer(buffer.data(), buffer.size(), q.data(), V, 8));
    e.bytes += buffer.size();
    all.insert(all.end(), buffer.begin(), buffer.end());
    e.frames.push_back(std::move(buffer));
    e.quantized.push_back(std::move(q));
  }
  e.deflated = deflated_size(all.data(), all.size());
  return e;
}

// Decodes every frame into `output` (F x V x 3 floats); `deltas` is a V x 4 int16 scratch. Returns false on a
// meshopt error. With dequantize == false only the meshopt decode runs (the int16 deltas are left in `deltas`).
bool decode_meshopt(const MeshoptEncoded& e, const float* base, uint32_t V, uint32_t F, int16_t* deltas,
                    float* output, bool dequantize, const std::vector<std::vector<int16_t>>* verify = nullptr) {
  const float step = e.step;
  if (dequantize) std::memcpy(output, base, size_t(V) * 3 * sizeof(float));
  for (uint32_t f = 1; f < F; ++f) {
    const std::vector<uint8_t>& buffer = e.frames[f - 1];
    if (meshopt_decodeVertexBuffer(deltas, V, 8, buffer.data(), buffer.size()) != 0) return false;
    if (verify && std::memcmp(deltas, (*verify)[f - 1].data(), size_t(V) * 8) != 0) return false;
    if (!dequantize) continue;
    float* out = output + size_t(f) * V * 3;
    for (uint32_t v = 0; v < V; ++v) {
      out[v * 3 + 0] = base[v * 3 + 0] + float(deltas[v * 4 + 0]) * step;
      out[v * 3 + 1] = base[v * 3 + 1] + float(deltas[v * 4 + 1]) * step;
      out[v * 3 + 2] = base[v * 3 + 2] + float(deltas[v * 4 + 2]) * step;
    }
  }
  return true;
}

// ---------------------------------------------------------------------------------------------------------

// The caller side of tdct_decode_parallel: job 0 on this thread, the others on new std::threads (an engine would
// use its own pool; creating 1-2 threads costs tens of microseconds against milliseconds of decoding).
void run_jobs_on_threads(void*, tdct_job_function job, void* context, uint32_t count) {
  std::vector<std::thread> threads;
  threads.reserve(count - 1);
  for (uint32_t i = 1; i < count; ++i) threads.emplace_back(job, context, i);
  job(context, 0);
  for (std::thread& t : threads) t.join();
}

struct Result {
  std::string name;
  uint32_t V = 0, F = 0;
  double diagonal = 0;
  bool ok = true;
  std::string failure;
  // ours
  uint64_t tdct_bytes = 0, tdct_deflated = 0, scratch_bytes = 0, small_scratch_bytes = 0, parallel_scratch_bytes = 0;
  uint32_t threads = 1;
  uint32_t clusters = 0, layers = 0, block_length = 0;
  double encode_seconds = 0;
  Distortion tdct_error;
  std::vector<double> tdct_seconds, tdct_classic_seconds, tdct_parallel_seconds;
  // meshopt
  MeshoptEncoded mo;
  Distortion mo_error;
  std::vector<double> mo_seconds, mo_decode_only_seconds;
  // meshopt on a coarser grid with about our rmse (step = 2 x 0.05 % of the diagonal: uniform rounding gives a
  // vertex rmse of step / 2): size at equal error. Same decode path, timed in the same loop.
  MeshoptEncoded mo_eq;
  Distortion mo_eq_error;
  std::vector<double> mo_eq_seconds;
  std::string load_before, load_after;
};

void fail(Result& r, const std::string& why) {
  if (r.ok) r.failure = why;
  else r.failure += "; " + why;
  r.ok = false;
}

Result run(const std::string& name, const MeshSequence& s, const Options& o) {
  Result r;
  r.name = name;
  r.V = s.vertex_count;
  r.F = s.frame_count;
  double lo[3], hi[3];
  bbox(s.frame(0), r.V, lo, hi);
  r.diagonal = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                         (hi[2] - lo[2]) * (hi[2] - lo[2]));
  const size_t values = size_t(r.V) * r.F * 3;

  // Ours: encode (not timed against meshopt), then prepare the decoder's buffers.
  tdct::EncoderInput input;
  input.positions = &s;
  const tdct::EncoderParams params = tdct::default_preset();
  const auto t0 = Clock::now();
  tdct::EncodeResult encoded = tdct::encode(input, params);
  r.encode_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  r.tdct_bytes = encoded.stream.size();
  r.tdct_deflated = deflated_size(encoded.stream.data(), encoded.stream.size());
  r.clusters = encoded.stats.clusters;
  r.block_length = encoded.stats.block_length;
  tdct_stream_info info;
  if (tdct_read_info(encoded.stream.data(), encoded.stream.size(), &info) != TDCT_OK) {
    fail(r, "tdct_read_info failed");
    return r;
  }
  r.layers = info.layer_count;
  if (!o.save_dir.empty() && !encoded.decoded.empty()) {
    std::string tag = name.rfind("cow", 0) == 0 ? "cow" : name.rfind("generated", 0) == 0 ? "generated" : name;
    for (char& c : tag)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    auto save = [&](const std::string& file, const void* data, size_t size) {
      std::ofstream f(std::filesystem::path(o.save_dir) / (tag + file), std::ios::binary);
      f.write(static_cast<const char*>(data), std::streamsize(size));
    };
    save(".tdct", encoded.stream.data(), encoded.stream.size());
    save(".base.f32", s.frame(0), size_t(r.V) * 12);
    save(".expected.f32", encoded.decoded[0].data(), encoded.decoded[0].size() * sizeof(float));
  }
  r.scratch_bytes = info.scratch_size;
  std::vector<uint8_t> scratch(size_t(info.scratch_size));
  std::vector<float> ours(values, 0.0f);
  tdct_channel_buffers io = {};
  io.base = s.frame(0);
  io.output = ours.data();
  io.output_size = ours.size() * sizeof(float);
  r.threads = std::max(1u, std::thread::hardware_concurrency());
  const uint8_t* stream = encoded.stream.data();
  const size_t stream_size = encoded.stream.size();
  if (tdct_decode_scratch_size(stream, stream_size, nullptr, &io, 1, 1, &r.small_scratch_bytes) != TDCT_OK ||
      tdct_decode_scratch_size(stream, stream_size, nullptr, &io, 1, r.threads, &r.parallel_scratch_bytes) != TDCT_OK) {
    fail(r, "tdct_decode_scratch_size failed");
    return r;
  }
  std::vector<uint8_t> small_scratch(size_t(r.small_scratch_bytes)), parallel_scratch(size_t(r.parallel_scratch_bytes));
  const tdct_parallel_options serial = {1, nullptr, nullptr};
  const tdct_parallel_options threaded = {r.threads, run_jobs_on_threads, nullptr};
  auto decode_single = [&] {
    return tdct_decode_parallel(stream, stream_size, nullptr, &io, 1, small_scratch.data(), small_scratch.size(), &serial);
  };
  auto decode_threaded = [&] {
    return tdct_decode_parallel(stream, stream_size, nullptr, &io, 1, parallel_scratch.data(), parallel_scratch.size(),
                                &threaded);
  };
  auto decode_classic = [&] {
    return tdct_decode(stream, stream_size, nullptr, &io, 1, scratch.data(), scratch.size());
  };

  // meshopt: encode, buffers.
  r.mo = encode_meshopt(s, 0);
  r.mo_eq = encode_meshopt(s, 2.0 * params.target_rmse_percent / 100.0 * r.diagonal);
  std::vector<int16_t> deltas(size_t(r.V) * 4);
  std::vector<float> theirs(values, 0.0f);

  // Warm-up and correctness (not timed).
  const std::pair<const char*, std::function<int()>> paths[] = {
      {"tdct_decode", decode_classic}, {"single-thread small-scratch decode", decode_single},
      {"multi-thread decode", decode_threaded}};
  for (const auto& [what, decode] : paths) {
    std::fill(ours.begin(), ours.end(), -1.0f);
    const int code = decode();
    if (code != TDCT_OK) fail(r, std::string(what) + ": " + tdct_result_string(code));
    else if (encoded.decoded.empty() || encoded.decoded[0] != ours)
      fail(r, std::string(what) + ": output differs from the encoder's reconstruction");
  }
  if (!decode_meshopt(r.mo, s.frame(0), r.V, r.F, deltas.data(), theirs.data(), true, &r.mo.quantized))
    fail(r, "meshopt_decodeVertexBuffer failed or did not return the encoded int16 deltas");
  if (!r.ok) return r;
  r.tdct_error = measure(s, ours, r.diagonal);
  r.mo_error = measure(s, theirs, r.diagonal);
  if (!decode_meshopt(r.mo_eq, s.frame(0), r.V, r.F, deltas.data(), theirs.data(), true, &r.mo_eq.quantized))
    fail(r, "meshopt (coarse grid) did not return the encoded int16 deltas");
  r.mo_eq_error = measure(s, theirs, r.diagonal);
  if (r.mo_eq.clamped) fail(r, "coarse-grid meshopt deltas outside int16");
  if (!(r.tdct_error.rmse_percent <= params.target_rmse_percent * (1 + 1e-6)))
    fail(r, format_string("TDCT rmse %.6f %% above its target %.6f %%", r.tdct_error.rmse_percent, params.target_rmse_percent));
  // Each coordinate: |delta - q * step| <= step / 2, plus float rounding of the delta, the product and the sum.
  float max_abs = 0;
  for (float x : s.positions) max_abs = std::max(max_abs, std::fabs(x));
  const double mo_bound = 0.5 * r.mo.step + 4.0 * std::numeric_limits<float>::epsilon() * (max_abs + 32767.0 * r.mo.step);
  if (r.mo.clamped) fail(r, format_string("%llu meshopt deltas outside int16", static_cast<unsigned long long>(r.mo.clamped)));
  if (!(r.mo_error.max_coordinate_error <= mo_bound))
    fail(r, format_string("meshopt max coordinate error %.3g above step/2 %.3g", r.mo_error.max_coordinate_error, mo_bound));
  if (!r.ok) return r;

  // Timed runs, alternating so that other load on the machine hits both alike.
  r.load_before = load_average();
  for (int i = 0; i < o.runs; ++i) {
    auto a = Clock::now();
    decode_single();
    r.tdct_seconds.push_back(std::chrono::duration<double>(Clock::now() - a).count());
    a = Clock::now();
    decode_threaded();
    r.tdct_parallel_seconds.push_back(std::chrono::duration<double>(Clock::now() - a).count());
    a = Clock::now();
    decode_classic();
    r.tdct_classic_seconds.push_back(std::chrono::duration<double>(Clock::now() - a).count());
    a = Clock::now();
    decode_meshopt(r.mo, s.frame(0), r.V, r.F, deltas.data(), theirs.data(), true);
    r.mo_seconds.push_back(std::chrono::duration<double>(Clock::now() - a).count());
    a = Clock::now();
    decode_meshopt(r.mo, s.frame(0), r.V, r.F, deltas.data(), theirs.data(), false);
    r.mo_decode_only_seconds.push_back(std::chrono::duration<double>(Clock::now() - a).count());
    a = Clock::now();
    decode_meshopt(r.mo_eq, s.frame(0), r.V, r.F, deltas.data(), theirs.data(), true);
    r.mo_eq_seconds.push_back(std::chrono::duration<double>(Clock::now() - a).count());
  }
  r.load_after = load_average();
  // The timed outputs are still right (a decoder that bails out early would look fast).
  if (encoded.decoded[0] != ours) fail(r, "timed tdct_decode output changed");
  std::fill(ours.begin(), ours.end(), -1.0f);
  decode_threaded();
  if (encoded.decoded[0] != ours) fail(r, "timed multi-thread output changed");
  if (measure(s, theirs, r.diagonal).rmse_percent != r.mo_eq_error.rmse_percent) fail(r, "timed meshopt output changed");
  return r;
}

void report_results(Report& rep, const std::vector<Result>& results, const Options& o) {
  rep.line("");
  rep.line("| sequence | V x F | codec | bytes | deflate -9 bytes | bpfv_motion | decode Mvf/s (median) | "
           "TDCT speed / this row's (1 thread; all threads) | rmse % diag | max err % diag | peak decoder memory |");
  rep.line("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|");
  for (const Result& r : results) {
    if (!r.ok) {
      rep.line(format_string("| %s | %u x %u | FAILED: %s | | | | | | | | |", r.name.c_str(), r.V, r.F, r.failure.c_str()));
      continue;
    }
    const double vf = double(r.V) * r.F;
    const double output = double(r.V) * r.F * 12;
    const double ours = vf / median(r.tdct_seconds), parallel = vf / median(r.tdct_parallel_seconds),
                 classic = vf / median(r.tdct_classic_seconds), theirs = vf / median(r.mo_seconds),
                 decode_only = vf / median(r.mo_decode_only_seconds);
    auto memory = [&](uint64_t scratch) {
      return format_string("output %.2f MB + scratch %.3f MB = %.3fx output", output / 1e6, double(scratch) / 1e6,
                           (output + double(scratch)) / output);
    };
    rep.line(format_string("| %s | %u x %u | TDCT (default preset, target 0.05 %%; K = %u, block %u, %u layers), 1 thread, "
                 "small scratch | %llu | %llu | %.3f | %.2f | 1 | %.4f | %.4f | %s |",
                 r.name.c_str(), r.V, r.F, r.clusters, r.block_length, r.layers,
                 static_cast<unsigned long long>(r.tdct_bytes), static_cast<unsigned long long>(r.tdct_deflated),
                 8.0 * double(r.tdct_bytes) / vf, ours / 1e6, r.tdct_error.rmse_percent,
                 r.tdct_error.max_error_percent, memory(r.small_scratch_bytes).c_str()));
    rep.line(format_string("| %s | %u x %u | TDCT, %u threads (tdct_decode_parallel, %u jobs) | | | | %.2f | %.2fx the 1-thread rate | same | same | %s |",
                 r.name.c_str(), r.V, r.F, r.threads, r.threads, parallel / 1e6, parallel / ours,
                 memory(r.parallel_scratch_bytes).c_str()));
    rep.line(format_string("| %s | %u x %u | TDCT, tdct_decode with info.scratch_size, 1 thread | | | | %.2f | %.2fx the 1-thread rate | same | same | %s |",
                 r.name.c_str(), r.V, r.F, classic / 1e6, classic / ours, memory(r.scratch_bytes).c_str()));
    rep.line(format_string("| %s | %u x %u | meshopt (int16 deltas, 14-bit grid, stride 8) + dequantize | %llu | %llu | %.3f | "
                 "%.2f (decode only: %.2f) | **%.4f**; **%.4f** | %.4f | %.4f | output %.2f MB + %.3f MB (one frame of int16) |",
                 r.name.c_str(), r.V, r.F, static_cast<unsigned long long>(r.mo.bytes),
                 static_cast<unsigned long long>(r.mo.deflated), 8.0 * double(r.mo.bytes) / vf, theirs / 1e6,
                 decode_only / 1e6, ours / theirs, parallel / theirs, r.mo_error.rmse_percent, r.mo_error.max_error_percent, output / 1e6,
                 double(r.V) * 8 / 1e6));
    const double eq = vf / median(r.mo_eq_seconds);
    rep.line(format_string("| %s | %u x %u | meshopt, coarse grid for about our rmse (step %.3g = 0.1 %% diag) + dequantize | "
                 "%llu | %llu | %.3f | %.2f | **%.4f**; **%.4f** | %.4f | %.4f | as above |",
                 r.name.c_str(), r.V, r.F, double(r.mo_eq.step), static_cast<unsigned long long>(r.mo_eq.bytes),
                 static_cast<unsigned long long>(r.mo_eq.deflated), 8.0 * double(r.mo_eq.bytes) / vf, eq / 1e6,
                 ours / eq, parallel / eq, r.mo_eq_error.rmse_percent, r.mo_eq_error.max_error_percent));
  }
  rep.line("");
  for (const Result& r : results) {
    if (!r.ok) continue;
    auto spread = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return format_string("min %.3f / median %.3f / max %.3f ms", 1e3 * v.front(), 1e3 * median(v), 1e3 * v.back());
    };
    rep.line(format_string("- %s: diagonal %.6g, meshopt step %.6g model units (%.5f %% of the diagonal); TDCT encode %.1f s; "
                 "%d alternating runs, TDCT 1 thread %s, TDCT %u threads %s, TDCT tdct_decode %s, meshopt+dequantize %s, meshopt decode only %s, coarse-grid meshopt+dequantize %s; load average %s before, "
                 "%s after.",
                 r.name.c_str(), r.diagonal, double(r.mo.step), 100.0 * r.mo.step / r.diagonal, r.encode_seconds,
                 o.runs, spread(r.tdct_seconds).c_str(), r.threads, spread(r.tdct_parallel_seconds).c_str(),
                 spread(r.tdct_classic_seconds).c_str(), spread(r.mo_seconds).c_str(),
                 spread(r.mo_decode_only_seconds).c_str(), spread(r.mo_eq_seconds).c_str(), r.load_before.c_str(), r.load_after.c_str()));
  }
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse_options(argc, argv);
  Report rep;
  rep.line(std::string("# TDCT decode vs meshopt (tdct_bench_decode_vs_meshopt") + (o.quick ? " --quick" : "") + ")");
  rep.line("");
  rep.line(format_string("Machine: %u hardware threads, CPU %s, load average at start %s. meshopt single-threaded, TDCT "
               "single- and multi-threaded, meshoptimizer %d.%d (Debian libmeshoptimizer-dev).",
               std::thread::hardware_concurrency(), cpu_model().c_str(), load_average().c_str(),
               MESHOPTIMIZER_VERSION / 1000, (MESHOPTIMIZER_VERSION % 1000) / 10));
  rep.line("");
  rep.line("Both decoders produce the same thing: float positions of all F frames (F x V x 12 bytes; frame 0 = the "
           "base, given to both as exact floats, so only the motion coding differs). Throughput in millions of "
           "vertex-frames per second (V x F / median seconds), the two decoders' runs alternating in one process. "
           "meshopt is stored as gltfpack -cc stores morph targets: per frame, the deltas quantized to int16 on a "
           "uniform grid of step = largest frame-0 bbox extent / (2^14 - 1) (gltfpack's default -vp 14), x y z + "
           "padding (stride 8), one meshopt_encodeVertexBuffer buffer per frame; decoding = "
           "meshopt_decodeVertexBuffer per frame into one reused buffer, then base + delta * step. bytes = the TDCT "
           "stream / the sum of the meshopt buffers (no glTF container, no base mesh); deflate -9 = zlib level 9 of "
           "the same bytes (meshopt output is meant to be followed by gzip/Brotli). rmse = mean over frames of the "
           "per-frame vertex rmse against the original, % of the frame-0 bbox diagonal; max err = largest vertex "
           "error. Peak decoder memory: what the caller allocates for one decode of all frames (output + the "
           "scratch of that call: tdct_decode_scratch_size for the small-scratch calls, info.scratch_size for "
           "tdct_decode's classic call) vs the output alone. TDCT rows: 1 thread = tdct_decode_parallel with one job "
           "and the small scratch (coefficients kept in the output buffer); N threads = the same with N jobs on "
           "std::threads (format 2.0: entropy decoding split by the stream's vertex ranges, then reconstruction by vertex "
           "chunks). Ratios to meshopt: "
           "TDCT 1-thread rate / meshopt's, TDCT all-threads rate / meshopt's (meshopt single-threaded), in the same "
           "run.");

  std::vector<std::pair<std::string, MeshSequence>> inputs;
  tdct::testgen::GeneratorOptions g;
  g.kind = tdct::testgen::Kind::ArticulatedLimbs;
  g.target_vertices = o.vertices;
  g.frames = o.frames;
  try {
    inputs.emplace_back(format_string("generated %s%s", tdct::testgen::kind_name(g.kind), o.quick ? " (--quick size)" : " (Dance size)"),
                        tdct::testgen::generate(g));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cannot generate: %s\n", e.what());
    return 2;
  }
  if (!o.quick) {
    const std::filesystem::path cow = std::filesystem::path(o.corpus_dir) / "classic" / "cow.glb";
    if (std::filesystem::exists(cow)) {
      try {
        inputs.emplace_back("cow.glb", tdct::gltf::read_morph_sequence(tdct::gltf::load(cow.string()), 0, 0));
      } catch (const std::exception& e) {
        std::fprintf(stderr, "cannot read %s: %s\n", cow.c_str(), e.what());
        return 2;
      }
    } else {
      rep.line("");
      rep.line("skipping Cow: not found at " + cow.string());
    }
  }

  for (const std::string& file : o.input_files) {
    try {
      const tdct::gltf::Document doc = tdct::gltf::load(file);
      size_t found = 0;
      const auto& meshes = doc.json.value("meshes", nlohmann::json::array());
      for (size_t m = 0; m < meshes.size(); ++m) {
        const auto& primitives = meshes[m].value("primitives", nlohmann::json::array());
        for (size_t p = 0; p < primitives.size(); ++p) {
          const auto& prim = primitives[p];
          if (prim.value("mode", 4) != 4 || !prim.contains("targets") || prim["targets"].empty() ||
              !prim["targets"][0].contains("POSITION"))
            continue;
          const std::string name = std::filesystem::path(file).filename().string() +
                                   format_string(" meshes[%zu].primitives[%zu]", m, p);
          inputs.emplace_back(name, tdct::gltf::read_morph_sequence(doc, int(m), int(p)));
          ++found;
        }
      }
      if (found == 0) {
        std::fprintf(stderr, "%s: no triangle primitive with POSITION morph targets\n", file.c_str());
        return 2;
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "cannot read %s: %s\n", file.c_str(), e.what());
      return 2;
    }
  }

  std::vector<Result> results;
  bool ok = true;
  for (const auto& [name, seq] : inputs) {
    try {
      results.push_back(run(name, seq, o));
    } catch (const std::exception& e) {
      Result r;
      r.name = name;
      r.V = seq.vertex_count;
      r.F = seq.frame_count;
      fail(r, e.what());
      results.push_back(r);
    }
    if (!results.back().ok) {
      ok = false;
      std::fprintf(stderr, "%s: FAILED: %s\n", name.c_str(), results.back().failure.c_str());
    }
  }
  report_results(rep, results, o);

  if (!o.out_path.empty()) {
    std::ofstream out(o.out_path);
    out << rep.text();
    if (!out) {
      std::fprintf(stderr, "cannot write %s\n", o.out_path.c_str());
      return 1;
    }
  }
  return ok ? 0 : 1;
}
