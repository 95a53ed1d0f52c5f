// tdct_bench_progressive: what a prefix of a layered TDCT stream is worth (issue 7). For each sequence and
// preset: the error after every layer boundary, the error of 20 evenly spaced byte prefixes (a prefix decodes
// the complete layers inside it), the byte cost of layering (the same encoding with one layer), and the decode
// time per layer count. Every number follows /work/shared/docs/METRICS.md.
//
// Unlike tdct_bench_codec there is no Draco base mesh here: the motion is encoded against the original frame 0
// and the decoder gets that exact frame 0, so frame 0 is exact in every table; the errors are the codec's own
// (frame 0 counts as an error-free frame in the mean over frames).
//
// Exit status is non-zero when a stream or a prefix fails to decode as expected, a prefix decodes differently
// from the last complete layer inside it, or the KG error (the total squared error over all frames and vertices)
// ever rises from one layer boundary to the next by more than 1e-9 relative. CTest runs it with --quick as the
// smoke test bench_progressive_quick.
//
// Why KG and not the rmse: adding a band of quantised DCT coefficients can only lower the squared error summed
// over each vertex trajectory (the DCT is orthogonal and a rounding quantiser never moves a coefficient further
// than it is from zero), so the total squared error, hence KG, falls monotonically. The rmse of METRICS.md is a
// mean over frames of per-frame rmse (a mean of square roots): the new band moves error between frames, and the
// mean of the square roots can rise slightly while the total falls (seen: the paper preset on the --quick
// sequence, +6.7e-6 relative at layer 5, 18 of 40 frames worse). Rises of the rmse and of the max error are
// marked "(rises)" in the tables; --strict-rmse makes an rmse rise fatal as well.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "gltf/document.h"
#include "gltf/morph_sequence_writer.h"
#include "tdct_decoder.h"
#include "tdct_encoder.h"
#include "testgen/animation_generator.h"
#include "bench_common.h"

#ifndef TDCT_BENCH_CORPUS_DIR
#define TDCT_BENCH_CORPUS_DIR "../shared/corpus"
#endif
#ifndef TDCT_BENCH_RESULTS_DIR
#define TDCT_BENCH_RESULTS_DIR "tests/bench/results"
#endif

namespace {

using namespace tdct_bench;

using Clock = std::chrono::steady_clock;
using tdct::EncoderParams;
using tdct::MeshSequence;

constexpr double kMonotoneTolerance = 1e-9;  // relative rise allowed from one layer boundary to the next
constexpr int kPrefixCount = 20;
constexpr int kDecodeRuns = 5;

// ---------------------------------------------------------------------------------------------------------
// Command line

struct Options {
  std::string corpus_dir = TDCT_BENCH_CORPUS_DIR;
  std::string out_path;  // empty: the default (full run) or print only (--quick)
  bool out_given = false;
  bool quick = false;
  bool strict_rmse = false;  // also fail when the rmse (mean of per-frame rmse) rises between layers
};

[[noreturn]] void usage(int status) {
  std::fprintf(status == 0 ? stdout : stderr,
               "usage: tdct_bench_progressive [--corpus DIR] [--out FILE] [--quick] [--strict-rmse]\n"
               "  --corpus DIR  directory holding classic/cow.glb and classic/horse-gallop.glb (default %s)\n"
               "  --out FILE    markdown tables (default %s/progressive.md; with --quick, print only);\n"
               "                the SVG plots go beside it as progressive_<sequence>.svg\n"
               "  --quick       one small generated sequence, no corpus (CI smoke run)\n"
               "  --strict-rmse also fail when the rmse rises from one layer boundary to the next (by default only\n"
               "                a rise of KG, the total squared error, fails; rmse rises are marked)\n",
               TDCT_BENCH_CORPUS_DIR, TDCT_BENCH_RESULTS_DIR);
  std::exit(status);
}

Options parse_options(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", arg.c_str());
        usage(2);
      }
      return argv[++i];
    };
    if (arg == "--corpus") o.corpus_dir = value();
    else if (arg == "--out") {
      o.out_path = value();
      o.out_given = true;
    } else if (arg == "--quick") o.quick = true;
    else if (arg == "--strict-rmse") o.strict_rmse = true;
    else if (arg == "--help" || arg == "-h") usage(0);
    else {
      std::fprintf(stderr, "unknown argument '%s'\n", arg.c_str());
      usage(2);
    }
  }
  if (!o.out_given && !o.quick) o.out_path = std::string(TDCT_BENCH_RESULTS_DIR) + "/progressive.md";
  return o;
}

// ---------------------------------------------------------------------------------------------------------
// Distortion (METRICS.md): frame 0 is exact here, so the reference's frame 0 is also the decoder's base.

// ---------------------------------------------------------------------------------------------------------
// Decoding

class Decoder {
 public:
  Decoder(const MeshSequence& seq, uint64_t scratch_size)
      : seq_(seq), scratch_(size_t(scratch_size)), output_(size_t(seq.vertex_count) * seq.frame_count * 3) {}

  // Decodes all frames of `size` bytes of `stream`, at most max_layers layers (0: every complete layer).
  int decode(const std::vector<uint8_t>& stream, size_t size, uint32_t max_layers) {
    std::fill(output_.begin(), output_.end(), 0.0f);
    tdct_decode_options options = {};
    options.max_layers = max_layers;
    tdct_channel_buffers io = {};
    io.base = seq_.frame(0);
    io.output = output_.data();
    io.output_size = output_.size() * sizeof(float);
    return tdct_decode(stream.data(), size, &options, &io, 1, scratch_.data(), scratch_.size());
  }
  const std::vector<float>& output() const { return output_; }

 private:
  const MeshSequence& seq_;
  std::vector<uint8_t> scratch_;
  std::vector<float> output_;
};

// ---------------------------------------------------------------------------------------------------------
// One preset on one sequence

struct LayerRow {
  uint32_t bands = 0;       // bands 0 .. bands-1 of each DCT block
  uint64_t end_offset = 0;  // stream bytes holding layers 0..j
  Distortion error;
  double decode_seconds = 0;  // median of kDecodeRuns, all frames, max_layers = j + 1
  bool rmse_rose = false;
  bool max_error_rose = false;
};

struct PrefixRow {
  uint64_t bytes = 0;
  uint32_t layers = 0;  // complete layers inside the prefix (tdct_read_info's layers_available)
  int result = TDCT_OK;
  double rmse_percent = 0;
  bool matches_layer = false;  // output bit-identical to the decode of the last complete layer
};

struct PresetRun {
  std::string label;
  bool ok = true;
  std::vector<std::string> failures;
  uint64_t stream_bytes = 0, single_layer_bytes = 0;
  uint32_t clusters = 0, block_length = 0, single_clusters = 0, single_block_length = 0;
  double step = 0, single_step = 0;  // position step, model units
  Distortion single_error;
  double encode_seconds = 0, single_encode_seconds = 0;
  std::vector<LayerRow> layers;
  std::vector<PrefixRow> prefixes;

  void fail(const std::string& why) {
    ok = false;
    failures.push_back(why);
  }
};

tdct::EncodeResult timed_encode(const MeshSequence& seq, const EncoderParams& params, double* seconds) {
  tdct::EncoderInput input;
  input.positions = &seq;
  const auto start = Clock::now();
  tdct::EncodeResult r = tdct::encode(input, params);
  *seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return r;
}

bool rose(double previous, double current) { return current > previous * (1 + kMonotoneTolerance); }

PresetRun run_preset(const MeshSequence& seq, double diagonal, const std::string& label,
                     const EncoderParams& params, bool strict_rmse) {
  PresetRun run;
  run.label = label;
  tdct::EncodeResult layered, single;
  EncoderParams single_params = params;
  single_params.max_layers = 1;
  try {
    layered = timed_encode(seq, params, &run.encode_seconds);
    single = timed_encode(seq, single_params, &run.single_encode_seconds);
  } catch (const std::exception& e) {
    run.fail(std::string("encode failed: ") + e.what());
    return run;
  }
  const std::vector<uint8_t>& stream = layered.stream;
  run.stream_bytes = stream.size();
  run.single_layer_bytes = single.stream.size();
  run.clusters = layered.stats.clusters;
  run.block_length = layered.stats.block_length;
  run.step = layered.stats.position_step;
  run.single_clusters = single.stats.clusters;
  run.single_block_length = single.stats.block_length;
  run.single_step = single.stats.position_step;

  tdct_stream_info info;
  int r = tdct_read_info(stream.data(), stream.size(), &info);
  if (r != TDCT_OK) {
    run.fail(std::string("tdct_read_info failed: ") + tdct_result_string(r));
    return run;
  }
  if (info.layers_available != info.layer_count || info.layer_end_offset[info.layer_count - 1] != stream.size())
    run.fail("the full stream does not end with its last layer");
  Decoder decoder(seq, info.scratch_size);

  // The single-layer stream must decode to what its encoder reconstructed.
  {
    tdct_stream_info single_info;
    if (tdct_read_info(single.stream.data(), single.stream.size(), &single_info) != TDCT_OK ||
        single_info.layer_count != 1) {
      run.fail("the max_layers = 1 stream does not have exactly one layer");
    } else {
      Decoder single_decoder(seq, single_info.scratch_size);
      r = single_decoder.decode(single.stream, single.stream.size(), 0);
      if (r != TDCT_OK || single.decoded.empty() || single_decoder.output() != single.decoded[0])
        run.fail("the max_layers = 1 stream does not decode to the encoder's reconstruction");
      run.single_error = measure(seq, single_decoder.output(), diagonal);
    }
  }

  // Layer boundaries: the prefix holding layers 0..j, which must decode like max_layers = j + 1.
  std::vector<std::vector<float>> layer_outputs;
  for (uint32_t j = 0; j < info.layer_count; ++j) {
    LayerRow row;
    row.bands = info.layer_end_band[j];
    row.end_offset = info.layer_end_offset[j];
    r = decoder.decode(stream, size_t(row.end_offset), 0);
    if (r != TDCT_OK) {
      run.fail(format_string("prefix of layers 0..%u (%llu bytes) fails: %s", j,
                      static_cast<unsigned long long>(row.end_offset), tdct_result_string(r)));
      return run;
    }
    layer_outputs.push_back(decoder.output());
    std::vector<double> seconds;
    for (int k = 0; k < kDecodeRuns; ++k) {
      const auto start = Clock::now();
      r = decoder.decode(stream, stream.size(), j + 1);
      seconds.push_back(std::chrono::duration<double>(Clock::now() - start).count());
      if (r != TDCT_OK) break;
    }
    if (r != TDCT_OK || decoder.output() != layer_outputs.back())
      run.fail(format_string("max_layers = %u on the full stream differs from the prefix of layers 0..%u", j + 1, j));
    row.decode_seconds = median(seconds);
    row.error = measure(seq, layer_outputs.back(), diagonal);
    if (!std::isfinite(row.error.rmse_percent) || !std::isfinite(row.error.kg_percent) ||
        !std::isfinite(row.error.max_error_percent))
      run.fail(format_string("layer %u: error is not finite", j));
    if (j > 0) {
      const LayerRow& prev = run.layers.back();
      row.rmse_rose = rose(prev.error.rmse_percent, row.error.rmse_percent);
      if (row.rmse_rose && strict_rmse)
        run.fail(format_string("rmse rises from layer %u (%.9g %%) to layer %u (%.9g %%)", j - 1, prev.error.rmse_percent,
                        j, row.error.rmse_percent));
      if (rose(prev.error.kg_percent, row.error.kg_percent))
        run.fail(format_string("KG rises from layer %u (%.9g %%) to layer %u (%.9g %%)", j - 1, prev.error.kg_percent, j,
                        row.error.kg_percent));
      row.max_error_rose = rose(prev.error.max_error_percent, row.error.max_error_percent);
    }
    run.layers.push_back(row);
  }
  if (layered.decoded.empty() || layer_outputs.back() != layered.decoded[0])
    run.fail("the full stream does not decode to the encoder's reconstruction");

  // Evenly spaced prefixes: k/20 of the stream, k = 1..20.
  for (int k = 1; k <= kPrefixCount; ++k) {
    PrefixRow p;
    p.bytes = uint64_t(std::llround(double(stream.size()) * k / kPrefixCount));
    uint32_t expected = 0;
    while (expected < info.layer_count && info.layer_end_offset[expected] <= p.bytes) ++expected;
    tdct_stream_info prefix_info;
    const int info_result = tdct_read_info(stream.data(), size_t(p.bytes), &prefix_info);
    p.layers = info_result == TDCT_OK ? prefix_info.layers_available : 0;
    if (info_result == TDCT_OK && p.layers != expected)
      run.fail(format_string("prefix %llu bytes: layers_available %u, the layer table says %u",
                      static_cast<unsigned long long>(p.bytes), p.layers, expected));
    p.result = decoder.decode(stream, size_t(p.bytes), 0);
    if (expected == 0) {
      if (p.result != TDCT_ERROR_TRUNCATED)
        run.fail(format_string("prefix %llu bytes without a complete layer 0: %s, expected truncated",
                        static_cast<unsigned long long>(p.bytes), tdct_result_string(p.result)));
    } else if (p.result != TDCT_OK) {
      run.fail(format_string("prefix %llu bytes fails: %s", static_cast<unsigned long long>(p.bytes),
                      tdct_result_string(p.result)));
    } else {
      p.rmse_percent = measure(seq, decoder.output(), diagonal).rmse_percent;
      p.matches_layer = decoder.output() == layer_outputs[expected - 1] &&
                        p.rmse_percent == run.layers[expected - 1].error.rmse_percent;
      if (!p.matches_layer)
        run.fail(format_string("prefix %llu bytes does not decode like layers 0..%u",
                        static_cast<unsigned long long>(p.bytes), expected - 1));
    }
    run.prefixes.push_back(p);
  }
  return run;
}

// ---------------------------------------------------------------------------------------------------------
// SVG: rmse (log scale) against the fraction of the stream received, one step curve per preset

std::string svg_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else out += c;
  }
  return out;
}

std::string tick_label(double value) {
  std::string s = format_string("%.10g", value);
  return s;
}

std::string svg_plot(const std::string& title, const std::vector<PresetRun>& runs) {
  const double W = 720, H = 440, left = 80, right = 200, top = 50, bottom = 60;
  const double pw = W - left - right, ph = H - top - bottom;
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  for (const PresetRun& run : runs)
    for (const LayerRow& l : run.layers)
      if (l.error.rmse_percent > 0) {
        lo = std::min(lo, l.error.rmse_percent);
        hi = std::max(hi, l.error.rmse_percent);
      }
  if (!(hi > 0)) lo = 1e-3, hi = 1;
  double d_lo = std::floor(std::log10(lo)), d_hi = std::ceil(std::log10(hi));
  if (d_hi <= d_lo) d_hi = d_lo + 1;
  auto X = [&](double fraction) { return left + pw * fraction; };
  auto Y = [&](double rmse) {
    const double l = std::log10(std::max(rmse, std::pow(10.0, d_lo)));
    return top + ph * (d_hi - l) / (d_hi - d_lo);
  };
  std::ostringstream s;
  s << format_string("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" viewBox=\"0 0 %.0f %.0f\" "
              "font-family=\"sans-serif\" font-size=\"12\">\n",
              W, H, W, H);
  s << format_string("<rect x=\"0\" y=\"0\" width=\"%.0f\" height=\"%.0f\" fill=\"white\"/>\n", W, H);
  s << format_string("<text x=\"%.1f\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">%s</text>\n", left + pw / 2,
              svg_escape(title).c_str());
  s << format_string("<text x=\"%.1f\" y=\"38\" text-anchor=\"middle\" fill=\"#555\">a prefix decodes the complete layers "
              "inside it; dots: layer boundaries</text>\n",
              left + pw / 2);
  // Grid and ticks.
  const bool label_minor = d_hi - d_lo <= 2;
  for (double d = d_lo; d <= d_hi; ++d) {
    for (int m = 1; m <= 9; ++m) {
      const double value = m * std::pow(10.0, d);
      if (std::log10(value) > d_hi + 1e-9) break;
      const double y = Y(value);
      const bool major = m == 1;
      s << format_string("<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" stroke-width=\"1\"/>\n",
                  left, y, left + pw, y, major ? "#ccc" : "#eee");
      s << format_string("<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"black\"/>\n", left - (major ? 6 : 3),
                  y, left, y);
      if (major || (label_minor && (m == 2 || m == 5)))
        s << format_string("<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\"%s>%s</text>\n", left - 9, y + 4,
                    major ? "" : " fill=\"#666\" font-size=\"10\"", tick_label(value).c_str());
    }
  }
  for (int t = 0; t <= 10; ++t) {
    const double x = X(t / 10.0);
    s << format_string("<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#eee\"/>\n", x, top, x, top + ph);
    s << format_string("<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"black\"/>\n", x, top + ph, x,
                top + ph + 6);
    s << format_string("<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%.1f</text>\n", x, top + ph + 20, t / 10.0);
  }
  s << format_string("<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" stroke=\"black\"/>\n", left,
              top, pw, ph);
  s << format_string("<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">fraction of the stream received</text>\n",
              left + pw / 2, H - 18);
  s << format_string("<text x=\"18\" y=\"%.1f\" text-anchor=\"middle\" transform=\"rotate(-90 18 %.1f)\">rmse, %% of the "
              "frame-0 bbox diagonal (log)</text>\n",
              top + ph / 2, top + ph / 2);
  // Curves.
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd"};
  for (size_t i = 0; i < runs.size(); ++i) {
    const PresetRun& run = runs[i];
    if (run.layers.empty() || run.stream_bytes == 0) continue;
    const char* colour = colours[i % 4];
    std::ostringstream points;
    for (size_t j = 0; j < run.layers.size(); ++j) {
      const double f = double(run.layers[j].end_offset) / double(run.stream_bytes);
      if (j > 0) points << format_string("%.2f,%.2f ", X(f), Y(run.layers[j - 1].error.rmse_percent));
      points << format_string("%.2f,%.2f ", X(f), Y(run.layers[j].error.rmse_percent));
    }
    s << format_string("<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"2\" points=\"%s\"/>\n", colour,
                points.str().c_str());
    for (const LayerRow& l : run.layers)
      s << format_string("<circle cx=\"%.2f\" cy=\"%.2f\" r=\"3\" fill=\"%s\"/>\n",
                  X(double(l.end_offset) / double(run.stream_bytes)), Y(l.error.rmse_percent), colour);
    const double ly = top + 10 + 36 * double(i);
    s << format_string("<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" stroke-width=\"2\"/>\n",
                left + pw + 15, ly, left + pw + 40, ly, colour);
    s << format_string("<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"%s\"/>\n", left + pw + 27.5, ly, colour);
    s << format_string("<text x=\"%.1f\" y=\"%.1f\">%s preset</text>\n", left + pw + 46, ly + 4,
                svg_escape(run.label).c_str());
    s << format_string("<text x=\"%.1f\" y=\"%.1f\" fill=\"#555\" font-size=\"10\">%zu layers, %llu bytes</text>\n",
                left + pw + 46, ly + 18, run.layers.size(), static_cast<unsigned long long>(run.stream_bytes));
  }
  s << "</svg>\n";
  return s.str();
}

// ---------------------------------------------------------------------------------------------------------
// Tables

struct Sequence {
  std::string name;  // file-name friendly: progressive_<name>.svg
  std::string description;
  MeshSequence mesh;
};

void report_sequence(Report& report, const Sequence& seq, double diagonal, const std::vector<PresetRun>& runs) {
  const MeshSequence& m = seq.mesh;
  const double vf = double(m.vertex_count) * m.frame_count;
  report.line();
  report.line(format_string("## %s: V = %u, F = %u, frame-0 bbox diagonal %.6g model units", seq.description.c_str(),
                     m.vertex_count, m.frame_count, diagonal));
  for (const PresetRun& run : runs)
    for (const std::string& f : run.failures) report.line(format_string("- FAILED (%s): %s", run.label.c_str(), f.c_str()));

  report.line();
  report.line("Layer boundaries: the prefix holding layers 0..j (bytes = layer_end_offset[j]); bands = DCT bands "
              "0..bands-1 of each block decoded. Decode: tdct_decode of all frames with max_layers = j + 1, one "
              "thread, median of 5.");
  report.line();
  report.line("| preset | j | bands | bytes | % of stream | bpfv_motion | rmse % | max err % | KG % | decode ms | "
              "decode Mvf/s |");
  report.line("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
  for (const PresetRun& run : runs)
    for (size_t j = 0; j < run.layers.size(); ++j) {
      const LayerRow& l = run.layers[j];
      report.line(format_string("| %s | %zu | %u / %u | %llu | %.1f | %.3f | %.4f%s | %.4f%s | %.4f | %.2f | %.1f |",
                         run.label.c_str(), j, l.bands, run.block_length,
                         static_cast<unsigned long long>(l.end_offset),
                         100.0 * double(l.end_offset) / double(run.stream_bytes), 8.0 * double(l.end_offset) / vf,
                         l.error.rmse_percent,
                         l.rmse_rose ? format_string(" (rises, +%.2g rel.)", l.error.rmse_percent /
                                                                         run.layers[j - 1].error.rmse_percent - 1)
                                           .c_str()
                                     : "",
                         l.error.max_error_percent, l.max_error_rose ? " (rises)" : "",
                         l.error.kg_percent, 1e3 * l.decode_seconds, vf / l.decode_seconds / 1e6));
    }

  report.line();
  report.line("Evenly spaced prefixes (k/20 of each stream): complete layers inside, and the rmse of decoding the "
              "prefix; \"= layer\" means the output is bit-identical to the decode of the last complete layer.");
  report.line();
  std::string header = "| k/20 |", rule = "|---:|";
  for (const PresetRun& run : runs) {
    header += format_string(" %s bytes | layers | rmse %% | check |", run.label.c_str());
    rule += "---:|---:|---:|---|";
  }
  report.line(header);
  report.line(rule);
  for (int k = 0; k < kPrefixCount; ++k) {
    std::string row = format_string("| %d |", k + 1);
    for (const PresetRun& run : runs) {
      if (size_t(k) >= run.prefixes.size()) {
        row += " | | | |";
        continue;
      }
      const PrefixRow& p = run.prefixes[size_t(k)];
      if (p.layers == 0)
        row += format_string(" %llu | 0 | - | %s |", static_cast<unsigned long long>(p.bytes),
                      p.result == TDCT_ERROR_TRUNCATED ? "truncated (layer 0 incomplete)"
                                                       : format_string("FAIL: %s", tdct_result_string(p.result)).c_str());
      else
        row += format_string(" %llu | %u | %.4f | %s |", static_cast<unsigned long long>(p.bytes), p.layers, p.rmse_percent,
                      p.matches_layer ? format_string("= layer %u", p.layers - 1).c_str() : "FAIL");
    }
    report.line(row);
  }

  report.line();
  report.line("Cost of layering: the same encoder parameters with EncoderParams::max_layers = 1 (one layer) against "
              "the default 16 (merged to fit the block). Overhead = layered / one layer - 1.");
  report.line();
  report.line("| preset | layers | K | block | step (model units) | bytes layered | bytes 1 layer | overhead bytes | "
              "overhead % | rmse % layered | rmse % 1 layer | encode s layered / 1 layer |");
  report.line("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
  for (const PresetRun& run : runs) {
    report.line(format_string("| %s | %zu | %u%s | %u%s | %.6g%s | %llu | %llu | %lld | %.2f | %.4f | %.4f | %.2f / %.2f |",
                       run.label.c_str(), run.layers.size(), run.clusters,
                       run.clusters == run.single_clusters ? "" : format_string(" (1 layer: %u)", run.single_clusters).c_str(),
                       run.block_length,
                       run.block_length == run.single_block_length
                           ? ""
                           : format_string(" (1 layer: %u)", run.single_block_length).c_str(),
                       run.step, run.step == run.single_step ? "" : format_string(" (1 layer: %.6g)", run.single_step).c_str(),
                       static_cast<unsigned long long>(run.stream_bytes),
                       static_cast<unsigned long long>(run.single_layer_bytes),
                       static_cast<long long>(run.stream_bytes) - static_cast<long long>(run.single_layer_bytes),
                       100.0 * (double(run.stream_bytes) / double(run.single_layer_bytes) - 1),
                       run.layers.empty() ? 0.0 : run.layers.back().error.rmse_percent, run.single_error.rmse_percent,
                       run.encode_seconds, run.single_encode_seconds));
  }
}

void report_summary(Report& report, const std::vector<Sequence>& sequences,
                    const std::vector<std::vector<PresetRun>>& all_runs) {
  report.line();
  report.line("## Summary");
  report.line();
  report.line("| sequence | preset | layers | stream bytes | layer 0: % of stream | layer 0 rmse % | half the stream: "
              "rmse % | full rmse % | layering overhead % |");
  report.line("|---|---|---:|---:|---:|---:|---:|---:|---:|");
  for (size_t i = 0; i < sequences.size(); ++i)
    for (const PresetRun& run : all_runs[i]) {
      if (run.layers.empty()) continue;
      const PrefixRow* half = run.prefixes.size() >= size_t(kPrefixCount / 2) ? &run.prefixes[kPrefixCount / 2 - 1]
                                                                               : nullptr;
      report.line(format_string("| %s | %s | %zu | %llu | %.1f | %.4f | %s | %.4f | %.2f |", sequences[i].name.c_str(),
                         run.label.c_str(), run.layers.size(), static_cast<unsigned long long>(run.stream_bytes),
                         100.0 * double(run.layers[0].end_offset) / double(run.stream_bytes),
                         run.layers[0].error.rmse_percent,
                         half && half->layers ? format_string("%.4f", half->rmse_percent).c_str() : "-",
                         run.layers.back().error.rmse_percent,
                         100.0 * (double(run.stream_bytes) / double(run.single_layer_bytes) - 1)));
    }
}

bool write_file(const std::filesystem::path& path, const std::string& text) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  std::ofstream file(path);
  file << text;
  return bool(file);
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse_options(argc, argv);
  Report report;
  report.line("# Progressive decoding benchmark (tdct_bench_progressive" +
              std::string(options.quick ? " --quick" : "") + ")");
  report.line();
  report.line(format_string("Machine: %u hardware threads, CPU: %s, load average at start %s (the machine is shared: "
                     "timings are indicative, rates and errors are exact). Encoder and decoder single-threaded.",
                     std::thread::hardware_concurrency(), cpu_model().c_str(), load_average().c_str()));
  report.line("No Draco base mesh: the motion is encoded against the original frame 0 and the decoder gets it, so "
              "frame 0 is exact in every table. rmse = mean over all F frames (frame 0 included) of the per-frame "
              "vertex rmse, % of the frame-0 bbox diagonal; max err = largest vertex error, same unit; KG = "
              "Karni-Gotsman; bpfv_motion = 8 x bytes / (V x F). The program fails if KG (the total squared error, "
              "which a further band of a rounding quantiser on an orthogonal DCT can only lower) rises by more than "
              "1e-9 relative from one layer boundary to the next. A rise of the rmse (a mean over frames of "
              "per-frame rmse: a band moves error between frames) or of the max error is marked (rises)" +
              std::string(options.strict_rmse ? "; with --strict-rmse an rmse rise fails too." : "."));

  std::vector<Sequence> sequences;
  if (!options.quick) {
    const std::filesystem::path classic = std::filesystem::path(options.corpus_dir) / "classic";
    for (const char* stem : {"cow", "horse-gallop"}) {
      const std::filesystem::path path = classic / (std::string(stem) + ".glb");
      if (!std::filesystem::exists(path)) {
        report.line();
        report.line("skipping " + std::string(stem) + ": corpus file not found at " + path.string());
        continue;
      }
      try {
        sequences.push_back({stem, std::string(stem) + ".glb (morph-target key frames)",
                             tdct::gltf::read_morph_sequence(tdct::gltf::load(path.string()), 0, 0)});
      } catch (const std::exception& e) {
        std::fprintf(stderr, "cannot read %s: %s\n", path.c_str(), e.what());
        return 1;
      }
    }
  }
  struct Generated {
    tdct::testgen::Kind kind;
    uint32_t vertices, frames;
  };
  std::vector<Generated> generated;
  if (options.quick) generated.push_back({tdct::testgen::Kind::ArticulatedLimbs, 1000, 40});
  else {
    generated.push_back({tdct::testgen::Kind::ArticulatedLimbs, 7061, 201});
    generated.push_back({tdct::testgen::Kind::ClothWave, 3000, 120});
  }
  for (const Generated& g : generated) {
    tdct::testgen::GeneratorOptions gen;
    gen.kind = g.kind;
    gen.target_vertices = g.vertices;
    gen.frames = g.frames;
    try {
      sequences.push_back({tdct::testgen::kind_name(g.kind),
                           format_string("generated %s (target %u V x %u F, seed %llu)", tdct::testgen::kind_name(g.kind),
                                  g.vertices, g.frames, static_cast<unsigned long long>(gen.seed)),
                           tdct::testgen::generate(gen)});
    } catch (const std::exception& e) {
      std::fprintf(stderr, "cannot generate %s: %s\n", tdct::testgen::kind_name(g.kind), e.what());
      return 2;
    }
  }

  const std::filesystem::path out_dir =
      options.out_path.empty() ? std::filesystem::path() : std::filesystem::path(options.out_path).parent_path();
  bool all_ok = true;
  std::vector<std::vector<PresetRun>> all_runs;
  for (const Sequence& seq : sequences) {
    const double diagonal = frame0_diagonal(seq.mesh);
    std::vector<PresetRun> runs;
    runs.push_back(run_preset(seq.mesh, diagonal, "default", tdct::default_preset(), options.strict_rmse));
    runs.push_back(run_preset(seq.mesh, diagonal, "paper", tdct::paper_preset(), options.strict_rmse));
    for (const PresetRun& run : runs)
      if (!run.ok) {
        all_ok = false;
        for (const std::string& f : run.failures)
          std::fprintf(stderr, "%s, %s preset: %s\n", seq.name.c_str(), run.label.c_str(), f.c_str());
      }
    report_sequence(report, seq, diagonal, runs);
    if (!options.out_path.empty()) {
      const std::filesystem::path svg = out_dir / ("progressive_" + seq.name + ".svg");
      if (!write_file(svg, svg_plot(seq.description + ": rmse vs stream prefix", runs))) {
        std::fprintf(stderr, "cannot write %s\n", svg.c_str());
        return 1;
      }
      report.line();
      report.line(format_string("Plot: [%s](%s)", svg.filename().c_str(), svg.filename().c_str()));
    }
    all_runs.push_back(std::move(runs));
  }
  report_summary(report, sequences, all_runs);

  if (!options.out_path.empty() && !write_file(options.out_path, report.text())) {
    std::fprintf(stderr, "cannot write %s\n", options.out_path.c_str());
    return 1;
  }
  if (!all_ok) std::fprintf(stderr, "FAILED: see the lines marked FAILED\n");
  return all_ok ? 0 : 1;
}
