// The residual quantisers of the default preset compared at equal rmse (issue 11): rate-distortion optimised
// quantisation (EncoderParams::rdo_lambda, the default) against the dead-zone quantiser alone (rdo_lambda = 0), on
// every generated kind. The dead-zone streams are encoded at the target and 6 % above it, and their size at the
// optimised stream's rmse is interpolated log-linearly between the two (METRICS.md: ratios at equal error).
// Prints a markdown table; --out FILE writes it too. --quick: small sequences, and a non-zero exit if a stream misses
// its target or does not decode as the encoder reported.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "tdct_decoder.h"
#include "tdct_encoder.h"
#include "testgen/animation_generator.h"

namespace {

struct Point {
  double bytes = 0, rmse = 0, max = 0, seconds = 0;
  bool decodes = false;
};

bool decodes_as_reported(const tdct::MeshSequence& seq, const tdct::EncodeResult& r) {
  tdct_stream_info info;
  if (tdct_read_info(r.stream.data(), r.stream.size(), &info) != TDCT_OK) return false;
  std::vector<uint8_t> scratch(size_t(info.scratch_size));
  std::vector<float> out(size_t(seq.vertex_count) * seq.frame_count * 3);
  tdct_channel_buffers io = {};
  io.base = seq.frame(0);
  io.output = out.data();
  io.output_size = out.size() * sizeof(float);
  tdct_decode_options options = {};
  if (tdct_decode(r.stream.data(), r.stream.size(), &options, &io, 1, scratch.data(), scratch.size()) != TDCT_OK)
    return false;
  return out.size() == r.decoded[0].size() && std::memcmp(out.data(), r.decoded[0].data(), out.size() * 4) == 0;
}

Point encode(const tdct::MeshSequence& seq, double lambda, double target) {
  tdct::EncoderParams p = tdct::default_preset();
  p.rdo_lambda = lambda;
  p.target_rmse_percent = target;
  tdct::EncoderInput input;
  input.positions = &seq;
  const auto start = std::chrono::steady_clock::now();
  const tdct::EncodeResult r = tdct::encode(input, p);
  Point point;
  point.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  point.bytes = double(r.stream.size());
  point.rmse = r.stats.rmse_percent;
  point.max = r.stats.max_error_percent;
  point.decodes = decodes_as_reported(seq, r);
  return point;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string out_path;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out_path = argv[++i];
    else {
      std::fprintf(stderr, "usage: tdct_bench_quantiser [--quick] [--out FILE.md]\n");
      return 2;
    }
  }
  const uint32_t vertices = quick ? 800 : 3000, frames = quick ? 30 : 120;
  const double target = 0.05;
  std::string table = "| kind | V x F | dead zone: B at rmse % (and at 1.06 x target) | optimised: B, rmse %, max % | "
                      "dead zone at the optimised rmse (B) | ratio | encode s (dead zone, optimised) |\n"
                      "|---|---|---|---|---:|---:|---|\n";
  double log_sum = 0;
  int counted = 0, failures = 0;
  for (tdct::testgen::Kind kind : tdct::testgen::all_kinds()) {
    tdct::testgen::GeneratorOptions o;
    o.kind = kind;
    o.target_vertices = vertices;
    o.frames = frames;
    const tdct::MeshSequence seq = tdct::testgen::generate(o);
    const Point a = encode(seq, 0, target), b = encode(seq, 0, 1.06 * target);
    const Point optimised = encode(seq, tdct::default_preset().rdo_lambda, target);
    for (const Point* p : {&a, &b, &optimised}) {
      const double limit = (p == &b ? 1.06 * target : target) * 1.0001;
      if (!p->decodes || p->rmse > limit) {
        std::fprintf(stderr, "%s: a stream misses its target or decodes otherwise\n", tdct::testgen::kind_name(kind));
        ++failures;
      }
    }
    char ratio[48] = "n/a (same error at both)";
    double reference = 0;
    if (std::fabs(std::log(b.rmse) - std::log(a.rmse)) > 1e-9) {
      const double w = (std::log(optimised.rmse) - std::log(a.rmse)) / (std::log(b.rmse) - std::log(a.rmse));
      reference = std::exp((1 - w) * std::log(a.bytes) + w * std::log(b.bytes));
      std::snprintf(ratio, sizeof ratio, "%.4f", optimised.bytes / reference);
      log_sum += std::log(optimised.bytes / reference);
      ++counted;
    }
    char row[512];
    std::snprintf(row, sizeof row, "| %s | %u x %u | %.0f at %.5f (%.0f at %.5f) | %.0f, %.5f, %.4f | %.0f | %s | %.2f, %.2f |\n",
                  tdct::testgen::kind_name(kind), seq.vertex_count, seq.frame_count, a.bytes, a.rmse, b.bytes, b.rmse,
                  optimised.bytes, optimised.rmse, optimised.max, reference, ratio, a.seconds, optimised.seconds);
    table += row;
  }
  char summary[160];
  std::snprintf(summary, sizeof summary, "\nGeometric mean of the ratios over the %d kinds whose error moves with the step: %.4f\n",
                counted, counted ? std::exp(log_sum / counted) : 1.0);
  table += summary;
  std::fputs(table.c_str(), stdout);
  if (!out_path.empty()) {
    FILE* f = std::fopen(out_path.c_str(), "w");
    if (!f) return 1;
    std::fputs("# Residual quantisers at equal rmse (tdct_bench_quantiser)\n\n", f);
    std::fprintf(f, "Default preset at a %.2f %% target on the generated kinds: the rate-distortion optimised quantiser "
                    "(rdo_lambda %.2f) against the dead-zone quantiser alone; ratio = optimised bytes / dead-zone bytes "
                    "interpolated (log-linear) to the optimised stream's rmse. Encode times: one encode each, both "
                    "threads, indicative.\n\n", target, tdct::default_preset().rdo_lambda);
    std::fputs(table.c_str(), f);
    std::fclose(f);
  }
  return failures ? 1 : 0;
}
