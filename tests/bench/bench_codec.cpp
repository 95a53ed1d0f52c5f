// tdct_bench_codec: rate, distortion and speed of the TDCT codec presets, a quality sweep of the default
// preset and fixed-step runs of the paper preset, on the classic corpus (Cow, Horse gallop) and on a generated
// animation of the paper's Dance size. Every number follows /work/shared/docs/METRICS.md.
//
// Each sequence goes through the pipeline a real file goes through: the base mesh is Draco-coded (12-bit
// positions), the motion is encoded against the Draco-decoded frame 0 in the Draco-decoded vertex order, and
// the decoded animation is compared with the ORIGINAL positions (so frame 0 carries the Draco error).
//
// Exit status is non-zero when a stream fails to decode, a decoded error is not finite, or the default preset
// misses its rmse target; CTest runs it that way (--quick --only-generated) as a smoke test.
#include <algorithm>
#include <chrono>
#include <cstdarg>
#include <cmath>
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
#include "gltf/draco_codec.h"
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
using tdct::EncoderParams;
using tdct::MeshSequence;
using tdct::StepMode;

// ---------------------------------------------------------------------------------------------------------
// Command line

struct Options {
  std::string corpus_dir = TDCT_BENCH_CORPUS_DIR;
  std::string out_path;  // empty: print only
  bool quick = false;    // the two presets only, fewer runs (CI smoke runs)
  bool only_generated = false;
  uint32_t generated_vertices = 7061;  // the paper's Dance: 7061 V x 201 F
  uint32_t generated_frames = 201;
};

[[noreturn]] void usage(int status) {
  std::fprintf(status == 0 ? stdout : stderr,
               "usage: tdct_bench_codec [--corpus DIR] [--out FILE] [--quick] [--only-generated]\n"
               "                        [--generated-vertices N] [--generated-frames F]\n"
               "  --corpus DIR            directory holding classic/cow.glb and classic/horse-gallop.glb\n"
               "                          (default %s)\n"
               "  --out FILE              also write the tables to FILE (markdown)\n"
               "  --quick                 only the paper and default presets, fewer timing runs\n"
               "  --only-generated        skip the corpus files\n"
               "  --generated-vertices N  target vertex count of the generated animation (default 7061)\n"
               "  --generated-frames F    frames of the generated animation (default 201)\n",
               TDCT_BENCH_CORPUS_DIR);
  std::exit(status);
}

uint32_t parse_count(const char* flag, const char* text) {
  char* end = nullptr;
  unsigned long value = std::strtoul(text, &end, 10);
  if (end == text || *end != '\0' || value == 0 || value > 0xffffffffUL) {
    std::fprintf(stderr, "%s needs a positive integer, got '%s'\n", flag, text);
    usage(2);
  }
  return uint32_t(value);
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
    else if (arg == "--out") o.out_path = value();
    else if (arg == "--quick") o.quick = true;
    else if (arg == "--only-generated") o.only_generated = true;
    else if (arg == "--generated-vertices") o.generated_vertices = parse_count(arg.c_str(), value());
    else if (arg == "--generated-frames") o.generated_frames = parse_count(arg.c_str(), value());
    else if (arg == "--help" || arg == "-h") usage(0);
    else {
      std::fprintf(stderr, "unknown argument '%s'\n", arg.c_str());
      usage(2);
    }
  }
  return o;
}

// Everything printed goes to stdout and, with --out, to the results file as well.
// Other work on the machine slows the timings (not the rates or errors); the load average says how much.
// ---------------------------------------------------------------------------------------------------------
// Input preparation: Draco base mesh, decoded vertex order

struct PreparedSequence {
  std::string name;
  uint32_t input_vertex_count = 0;  // before Draco (which may split or drop vertices)
  MeshSequence original;            // Draco-decoded vertex order, original positions in every frame
  MeshSequence encoder_input;       // same, but frame 0 = the Draco-decoded positions the decoder has
  uint64_t draco_bytes = 0;
  double diagonal = 0;              // frame-0 bounding-box diagonal of the original
  Distortion draco_error;           // of the Draco-decoded frame 0 alone
};

PreparedSequence prepare(const std::string& name, const MeshSequence& source) {
  tdct::gltf::DracoInput draco_input;
  draco_input.vertex_count = source.vertex_count;
  draco_input.indices = source.triangles;
  draco_input.attributes.push_back(
      {"POSITION", 3, std::vector<float>(source.frame(0), source.frame(0) + size_t(source.vertex_count) * 3)});
  tdct::gltf::DracoSettings settings;
  settings.position_bits = 12;
  const tdct::gltf::DracoOutput draco = tdct::gltf::encode_draco(draco_input, settings);

  PreparedSequence p;
  p.name = name;
  p.input_vertex_count = source.vertex_count;
  p.draco_bytes = draco.bytes.size();
  const uint32_t V = draco.decoded_vertex_count;
  const uint32_t F = source.frame_count;
  p.original.vertex_count = V;
  p.original.frame_count = F;
  p.original.triangles = draco.decoded_indices;
  p.original.positions.resize(size_t(V) * F * 3);
  for (uint32_t f = 0; f < F; ++f)
    for (uint32_t v = 0; v < V; ++v)
      std::memcpy(p.original.frame(f) + size_t(v) * 3, source.frame(f) + size_t(draco.decoded_to_input[v]) * 3,
                  3 * sizeof(float));
  p.encoder_input = p.original;
  std::copy(draco.decoded_positions.begin(), draco.decoded_positions.end(), p.encoder_input.frame(0));
  p.diagonal = bbox_diagonal(p.original.frame(0), V);
  MeshSequence original_frame0 = p.original;
  original_frame0.frame_count = 1;
  original_frame0.positions.resize(size_t(V) * 3);
  p.draco_error = measure(original_frame0, draco.decoded_positions, p.diagonal);
  return p;
}

// ---------------------------------------------------------------------------------------------------------
// Measurement

struct DecodeRun {
  int result = TDCT_OK;
  std::vector<float> output;  // F x V x 3, all frames
  double seconds = 0;         // median
  int runs = 0;
};

// Decodes all frames of the full stream `runs` times on this thread; scratch and output are allocated once,
// outside the timed region.
DecodeRun decode_timed(const std::vector<uint8_t>& stream, const MeshSequence& with_base, int min_runs,
                       double min_total_seconds) {
  DecodeRun run;
  tdct_stream_info info;
  run.result = tdct_read_info(stream.data(), stream.size(), &info);
  if (run.result != TDCT_OK) return run;
  std::vector<uint8_t> scratch(size_t(info.scratch_size));
  run.output.assign(size_t(with_base.vertex_count) * with_base.frame_count * 3, 0.0f);
  tdct_channel_buffers io = {};
  io.base = with_base.frame(0);
  io.output = run.output.data();
  io.output_size = run.output.size() * sizeof(float);
  std::vector<double> seconds;
  double total = 0;
  while (int(seconds.size()) < min_runs || (total < min_total_seconds && seconds.size() < 1000)) {
    const auto start = Clock::now();
    run.result = tdct_decode(stream.data(), stream.size(), nullptr, &io, 1, scratch.data(), scratch.size());
    seconds.push_back(std::chrono::duration<double>(Clock::now() - start).count());
    total += seconds.back();
    if (run.result != TDCT_OK) return run;
  }
  run.seconds = median(seconds);
  run.runs = int(seconds.size());
  return run;
}

// ---------------------------------------------------------------------------------------------------------
// Rows

enum class Curve { None, DefaultSweep, PaperFixedSteps };

struct RowSpec {
  std::string label;
  EncoderParams params;
  int encode_runs = 1;
  Curve curve = Curve::None;
  bool check_target = false;  // fail the run if the decoded rmse exceeds params.target_rmse_percent
};

struct RowResult {
  RowSpec spec;
  bool ok = false;
  std::string failure;
  double bpfv_motion = 0, bpfv_with_base = 0;
  Distortion vs_original;
  double side_share = 0;
  uint32_t clusters = 0;
  double encode_vfps = 0, decode_vfps = 0;
  int decode_runs = 0;
};

std::vector<RowSpec> row_specs(bool quick) {
  const int preset_runs = quick ? 1 : 3;
  std::vector<RowSpec> rows;
  rows.push_back({"paper", tdct::paper_preset(), preset_runs, Curve::None, false});
  rows.push_back({"default", tdct::default_preset(), preset_runs, Curve::None, true});
  if (quick) return rows;
  for (double target : {0.2, 0.1, 0.05, 0.02, 0.01, 0.005}) {
    EncoderParams p = tdct::default_preset();
    p.target_rmse_percent = target;
    rows.push_back({format_string("default, target %g %%", target), p, 1, Curve::DefaultSweep, true});
  }
  for (double step : {1.6e-2, 8e-3, 4e-3, 2e-3, 1e-3, 5e-4, 2e-4, 1e-4}) {
    EncoderParams p = tdct::paper_preset();
    p.step_mode = StepMode::Fixed;
    p.step_relative = step;
    rows.push_back({format_string("paper, step %g diag", step), p, 1, Curve::PaperFixedSteps, false});
  }
  return rows;
}

RowResult run_row(const PreparedSequence& seq, const RowSpec& spec, bool quick) {
  RowResult row;
  row.spec = spec;
  const MeshSequence& input = seq.encoder_input;
  const double vertex_frames = double(input.vertex_count) * input.frame_count;
  tdct::EncoderInput encoder_input;
  encoder_input.positions = &input;

  tdct::EncodeResult encoded;
  std::vector<double> encode_seconds;
  try {
    for (int r = 0; r < spec.encode_runs; ++r) {
      const auto start = Clock::now();
      encoded = tdct::encode(encoder_input, spec.params);
      encode_seconds.push_back(std::chrono::duration<double>(Clock::now() - start).count());
    }
  } catch (const std::exception& e) {
    row.failure = std::string("encode failed: ") + e.what();
    return row;
  }

  // Small inputs decode in microseconds: repeat them until the median is meaningful.
  const DecodeRun decoded = decode_timed(encoded.stream, input, quick ? 5 : 7, quick ? 0.05 : 0.5);
  if (decoded.result != TDCT_OK) {
    row.failure = std::string("decode failed: ") + tdct_result_string(decoded.result);
    return row;
  }
  if (encoded.decoded.empty() || encoded.decoded[0] != decoded.output) {
    row.failure = "the decoder's output differs from the encoder's reconstruction";
    return row;
  }

  const tdct::EncoderStats& st = encoded.stats;
  row.bpfv_motion = 8.0 * double(encoded.stream.size()) / vertex_frames;
  row.bpfv_with_base = 8.0 * double(encoded.stream.size() + seq.draco_bytes) / vertex_frames;
  row.vs_original = measure(seq.original, decoded.output, seq.diagonal);
  row.side_share = double(st.header_bytes + st.label_bytes + st.affine_bytes + st.end_of_block_bytes) /
                   double(st.stream_bytes);
  row.clusters = st.clusters;
  row.encode_vfps = vertex_frames / median(encode_seconds);
  row.decode_vfps = vertex_frames / decoded.seconds;
  row.decode_runs = decoded.runs;

  const Distortion& d = row.vs_original;
  if (!std::isfinite(d.rmse_percent) || !std::isfinite(d.max_error_percent) || !std::isfinite(d.kg_percent)) {
    row.failure = "decoded error is not finite";
    return row;
  }
  if (spec.check_target) {
    // The target constrains the error against the encoder's input (frame 0 exact), in % of that input's
    // frame-0 diagonal; the Draco error of frame 0 is outside the codec's control.
    const double achieved = measure(input, decoded.output, bbox_diagonal(input.frame(0), input.vertex_count))
                                .rmse_percent;
    if (!(achieved <= spec.params.target_rmse_percent * (1 + 1e-6))) {
      row.failure = format_string("rmse %.6f %% exceeds the target %.6f %%", achieved, spec.params.target_rmse_percent);
      return row;
    }
  }
  row.ok = true;
  return row;
}

// ---------------------------------------------------------------------------------------------------------
// Rate-distortion comparison

struct CurvePoint {
  double rmse_percent, bpfv;
};

std::vector<CurvePoint> curve_points(const std::vector<RowResult>& rows, Curve curve) {
  std::vector<CurvePoint> points;
  for (const RowResult& r : rows)
    if (r.ok && r.spec.curve == curve) points.push_back({r.vs_original.rmse_percent, r.bpfv_with_base});
  std::sort(points.begin(), points.end(),
            [](const CurvePoint& a, const CurvePoint& b) { return a.rmse_percent < b.rmse_percent; });
  return points;
}

// bpfv at `rmse_percent` on the curve, linear in log(rmse) between the two points that bracket it;
// nothing outside the measured range (no extrapolation).
std::optional<double> bpfv_at(const std::vector<CurvePoint>& curve, double rmse_percent) {
  for (size_t i = 1; i < curve.size(); ++i) {
    const CurvePoint& a = curve[i - 1];
    const CurvePoint& b = curve[i];
    if (rmse_percent < a.rmse_percent || rmse_percent > b.rmse_percent) continue;
    if (b.rmse_percent == a.rmse_percent) return a.bpfv;
    const double t = std::log(rmse_percent / a.rmse_percent) / std::log(b.rmse_percent / a.rmse_percent);
    return a.bpfv + t * (b.bpfv - a.bpfv);
  }
  return std::nullopt;
}

void report_rd_comparison(Report& report, const std::vector<RowResult>& rows) {
  const std::vector<CurvePoint> ours = curve_points(rows, Curve::DefaultSweep);
  const std::vector<CurvePoint> papers = curve_points(rows, Curve::PaperFixedSteps);
  if (ours.size() < 2 || papers.size() < 2) return;
  auto compare_at = [&](const char* where, double rmse) {
    const std::optional<double> a = bpfv_at(ours, rmse), b = bpfv_at(papers, rmse);
    if (a && b)
      report.line(format_string("- at %s (rmse %.4f %%): default %.3f vs paper %.3f bpfv_with_base, ratio %.3f", where,
                         rmse, *a, *b, *a / *b));
    else
      report.line(format_string("- at %s (rmse %.4f %%): outside one of the measured curves", where, rmse));
  };
  report.line("");
  report.line("RD comparison (bpfv_with_base of the default sweep / the paper preset's fixed-step curve at equal "
              "rmse, log-linear interpolation; < 1 means the default preset is smaller):");
  for (const RowResult& r : rows)
    if (r.ok && r.spec.curve == Curve::None) compare_at((r.spec.label + " preset's rmse").c_str(),
                                                         r.vs_original.rmse_percent);
}

// ---------------------------------------------------------------------------------------------------------
// Tables

void report_sequence(Report& report, const PreparedSequence& seq, const std::vector<RowResult>& rows) {
  const MeshSequence& s = seq.original;
  const double vertex_frames = double(s.vertex_count) * s.frame_count;
  report.line("");
  report.line(format_string("## %s: V = %u (Draco-decoded; %u before Draco), F = %u, %zu triangles", seq.name.c_str(),
                     s.vertex_count, seq.input_vertex_count, s.frame_count, s.triangles.size() / 3));
  report.line("");
  report.line(format_string("Draco base mesh (12-bit positions, edgebreaker valence): %llu bytes = %.3f bpfv; its frame-0 "
                     "vertex rmse %.5f %%, max %.5f %% of the diagonal (%.6g model units).",
                     static_cast<unsigned long long>(seq.draco_bytes), 8.0 * double(seq.draco_bytes) / vertex_frames,
                     seq.draco_error.rmse_percent, seq.draco_error.max_error_percent, seq.diagonal));
  report.line("");
  report.line("| row | bpfv_motion | bpfv_with_base | rmse % | max err % | KG % | side info % | K | "
              "encode Mvf/s | decode Mvf/s |");
  report.line("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
  for (const RowResult& r : rows) {
    if (!r.ok) {
      report.line(format_string("| %s | FAILED: %s | | | | | | | | |", r.spec.label.c_str(), r.failure.c_str()));
      continue;
    }
    report.line(format_string("| %s | %.3f | %.3f | %.4f | %.4f | %.4f | %.1f | %u | %.3f | %.1f |", r.spec.label.c_str(),
                       r.bpfv_motion, r.bpfv_with_base, r.vs_original.rmse_percent, r.vs_original.max_error_percent,
                       r.vs_original.kg_percent, 100.0 * r.side_share, r.clusters, r.encode_vfps / 1e6,
                       r.decode_vfps / 1e6));
  }
  int fewest_runs = std::numeric_limits<int>::max();
  for (const RowResult& r : rows)
    if (r.ok) fewest_runs = std::min(fewest_runs, r.decode_runs);
  if (fewest_runs != std::numeric_limits<int>::max())
    report.line(format_string("\nEncode: wall time of tdct::encode (rate control included), median of %d run(s) for the "
                       "two presets, 1 run for the other rows. Decode: tdct_decode of all frames of the full stream, "
                       "one thread, median of >= %d runs.",
                       rows.front().spec.encode_runs, fewest_runs));
  report_rd_comparison(report, rows);
}

std::optional<MeshSequence> load_corpus_sequence(Report& report, const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) {
    report.line("");
    report.line("skipping: corpus not found at " + path.string());
    return std::nullopt;
  }
  return tdct::gltf::read_morph_sequence(tdct::gltf::load(path.string()), 0, 0);
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse_options(argc, argv);
  Report report;
  report.line("# TDCT codec benchmark (tdct_bench_codec" + std::string(options.quick ? " --quick" : "") + ")");
  report.line("");
  report.line(format_string("Machine: %u hardware threads (nproc), CPU: %s, load average at start %s. Encoder and "
                            "decoder single-threaded.",
                            std::thread::hardware_concurrency(), cpu_model().c_str(), load_average().c_str()));
  report.line("Rates: bpfv over all F frames; bpfv_with_base adds the Draco base mesh. Errors against the original "
              "positions (frame 0 included, it carries the Draco error): rmse = mean over frames of the per-frame "
              "vertex rmse, % of the frame-0 bounding-box diagonal (vertex rmse, not the paper's surface rmse); "
              "KG = Karni-Gotsman. Side info = (header + labels + affine + end-of-block bytes) / stream bytes. "
              "Throughput in millions of vertex-frames per second (V x F / s).");

  std::vector<std::pair<std::string, MeshSequence>> sources;
  if (!options.only_generated) {
    const std::filesystem::path classic = std::filesystem::path(options.corpus_dir) / "classic";
    for (const char* file : {"cow.glb", "horse-gallop.glb"}) {
      try {
        if (auto seq = load_corpus_sequence(report, classic / file)) sources.emplace_back(file, std::move(*seq));
      } catch (const std::exception& e) {
        std::fprintf(stderr, "cannot read %s: %s\n", (classic / file).c_str(), e.what());
        return 1;
      }
    }
  }
  tdct::testgen::GeneratorOptions generator;
  generator.kind = tdct::testgen::Kind::ArticulatedLimbs;
  generator.target_vertices = options.generated_vertices;
  generator.frames = options.generated_frames;
  try {
    sources.emplace_back(format_string("generated %s (target %u V x %u F, seed %llu)",
                                tdct::testgen::kind_name(generator.kind), generator.target_vertices,
                                generator.frames, static_cast<unsigned long long>(generator.seed)),
                         tdct::testgen::generate(generator));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cannot generate the animation: %s\n", e.what());
    return 2;
  }

  bool all_ok = true;
  for (const auto& [name, source] : sources) {
    PreparedSequence prepared;
    try {
      prepared = prepare(name, source);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: Draco base mesh failed: %s\n", name.c_str(), e.what());
      return 1;
    }
    std::vector<RowResult> rows;
    for (const RowSpec& spec : row_specs(options.quick)) {
      rows.push_back(run_row(prepared, spec, options.quick));
      if (!rows.back().ok) {
        all_ok = false;
        std::fprintf(stderr, "%s, %s: %s\n", name.c_str(), spec.label.c_str(), rows.back().failure.c_str());
      }
    }
    report_sequence(report, prepared, rows);
  }

  if (!options.out_path.empty()) {
    const std::filesystem::path out(options.out_path);
    if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
    std::ofstream file(out);
    file << report.text();
    if (!file) {
      std::fprintf(stderr, "cannot write %s\n", options.out_path.c_str());
      return 1;
    }
  }
  if (!all_ok) std::fprintf(stderr, "FAILED: see the rows marked FAILED\n");
  return all_ok ? 0 : 1;
}
