// tdct_bench_lod: what each level of detail of `gltf-tdct compress --lod 3` is worth (issue 7). For Cow, Horse
// gallop (skipped when ../shared is absent) and a generated sequence, the product's path is replayed below the
// glTF layer, so that every decoded vertex is known to come from one original vertex (METRICS.md: vertex
// correspondence): Draco-code the base (edgebreaker valence, 12-bit positions), plan the levels on the decoded
// mesh (lod.h, the strategy compress uses), put the stream in level order, encode the motion with the default
// preset, then per level:
//   - V and triangles of the level;
//   - decode time of the level (tdct_decode with vertex_count = the level's vertices, every frame, one thread),
//     median of kRuns, measured interleaved with the full decode in the same run, as a ratio to it;
//   - the rmse / max error of the level's vertices against the original animation (METRICS.md, % of the frame-0
//     bbox diagonal; frame 0 carries the Draco quantisation), i.e. what the level's vertices show;
//   - the surface error of the level: how far every full-resolution original vertex is from the level's
//     triangles over the animation (lod.h animation_surface_error), i.e. what the simplification loses.
// Plus the byte cost of the level order and its ranges (the same encoding with the Draco order, no levels, automatic
// ranges) and, for the choice of collapses (issue 7 item 3), the surface error of the levels planned by each strategy.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench_common.h"
#include "gltf/document.h"
#include "gltf/draco_codec.h"
#include "gltf/morph_sequence_writer.h"
#include "lod.h"
#include "tdct_gltf.h"
#include "tdct_decoder.h"
#include "tdct_encoder.h"
#include "testgen/animation_generator.h"

#ifndef TDCT_BENCH_CORPUS_DIR
#define TDCT_BENCH_CORPUS_DIR "../shared/corpus"
#endif
#ifndef TDCT_BENCH_RESULTS_DIR
#define TDCT_BENCH_RESULTS_DIR "tests/bench/results"
#endif

namespace {

using namespace tdct_bench;
using Clock = std::chrono::steady_clock;
using tdct::MeshSequence;
using tdct::gltf::LodStrategy;
using tdct::gltf::MeshFrames;

constexpr int kRuns = 15;
constexpr uint32_t kLevels = 3;
constexpr double kRatio = 0.25;

struct Sequence {
  std::string name, description;
  MeshSequence mesh;
  std::string path;  // the glb the product compresses
};

// The product itself: `gltf-tdct compress` with and without --lod 3, the bytes of each part of the output.
struct ProductSizes {
  uint64_t stream = 0, draco = 0, file = 0;
  double rmse = 0;  // % of the diagonal (the output's stored quality)
};

ProductSizes compress_sizes(const std::string& path, uint32_t levels) {
  tdct::gltf::CompressOptions options;
  options.lod_levels = levels;
  options.lod_ratio = kRatio;
  const std::string out = (std::filesystem::temp_directory_path() / "tdct_bench_lod_out.glb").string();
  const tdct::gltf::CompressReport report = tdct::gltf::compress_file(path, out, options);
  std::filesystem::remove(out);
  ProductSizes sizes;
  sizes.file = report.output_bytes;
  for (const auto& p : report.primitives) {
    sizes.stream += p.stream_bytes;
    sizes.draco += p.draco_bytes;
    if (p.compressed && p.diagonal > 0) sizes.rmse = 100.0 * p.rmse / p.diagonal;
  }
  return sizes;
}

struct LevelRow {
  uint32_t vertices = 0, triangles = 0;
  double decode_seconds = 0, full_seconds = 0;  // medians, same run
  double decode_min = 0, full_min = 0;          // fastest runs (least disturbed by other load)
  Distortion vertex_error;                      // the level's vertices vs the original
  tdct::gltf::SurfaceError surface;             // the full-resolution original vs the level's surface, %
};

struct StrategyRow {
  const char* name;
  std::vector<tdct::gltf::SurfaceError> levels;  // coarse to fine, without the full level
  std::vector<uint32_t> vertices;
};

struct Result {
  std::string failure;
  uint32_t draco_vertices = 0;
  uint64_t stream_lod = 0, stream_plain = 0, draco_bytes = 0;
  double rmse_lod = 0, rmse_plain = 0;  // % of the diagonal, whole animation
  uint32_t clusters_lod = 0, clusters_plain = 0, block_lod = 0, block_plain = 0;
  std::vector<LevelRow> levels;  // coarse to fine, the last is the full mesh
  std::vector<StrategyRow> strategies;
};

// The original animation in Draco point order (frame 0 included).
MeshSequence reorder(const MeshSequence& seq, const std::vector<uint32_t>& point_to_input,
                     const std::vector<uint32_t>& triangles) {
  MeshSequence out;
  out.vertex_count = uint32_t(point_to_input.size());
  out.frame_count = seq.frame_count;
  out.triangles = triangles;
  out.positions.resize(size_t(out.frame_count) * out.vertex_count * 3);
  for (uint32_t f = 0; f < seq.frame_count; ++f)
    for (uint32_t p = 0; p < out.vertex_count; ++p)
      for (int a = 0; a < 3; ++a) out.frame(f)[p * 3 + a] = seq.frame(f)[size_t(point_to_input[p]) * 3 + a];
  return out;
}

MeshFrames frames_of(const MeshSequence& s) {
  MeshFrames f;
  f.vertex_count = s.vertex_count;
  f.frame_count = s.frame_count;
  f.positions = s.positions;
  return f;
}

tdct::gltf::SurfaceError in_percent(tdct::gltf::SurfaceError e, double diagonal) {
  return {100.0 * e.rmse / diagonal, 100.0 * e.max / diagonal};
}

Result run(const MeshSequence& seq) {
  Result r;
  tdct::gltf::DracoInput in;
  in.vertex_count = seq.vertex_count;
  in.indices = seq.triangles;
  in.attributes.push_back({"POSITION", 3, std::vector<float>(seq.frame(0), seq.frame(0) + size_t(seq.vertex_count) * 3)});
  const tdct::gltf::DracoOutput draco = tdct::gltf::encode_draco(in);
  r.draco_bytes = draco.bytes.size();
  const uint32_t V = draco.decoded_vertex_count;
  r.draco_vertices = V;
  // Original animation and Draco-decoded base, both in Draco order.
  const MeshSequence original = reorder(seq, draco.decoded_to_input, draco.decoded_indices);
  const MeshFrames frames = frames_of(original);
  const double diagonal = frame0_diagonal(original);

  for (auto [strategy, name] : {std::pair{LodStrategy::kFrame0, "frame 0"},
                                std::pair{LodStrategy::kMostDeformedFrame, "most deformed frame (before)"},
                                std::pair{LodStrategy::kBestFrame, "best of 4 frames (now)"}}) {
    const tdct::gltf::LodPlan plan = tdct::gltf::plan_levels_of_detail(draco.decoded_indices, frames, kLevels, kRatio, strategy);
    StrategyRow row{name, {}, {}};
    for (size_t l = 0; l + 1 < plan.level_indices.size(); ++l) {
      row.levels.push_back(in_percent(tdct::gltf::animation_surface_error(frames, plan.level_indices[l]), diagonal));
      row.vertices.push_back(plan.order.vertex_counts[l]);
    }
    r.strategies.push_back(row);
  }

  // What compress does: the strategy of lod.h's default, the stream in level order.
  const tdct::gltf::LodPlan plan = tdct::gltf::plan_levels_of_detail(draco.decoded_indices, frames, kLevels, kRatio);
  const std::vector<uint32_t>& order = plan.order.order;
  std::vector<uint32_t> stream_index(V);
  for (uint32_t s = 0; s < V; ++s) stream_index[order[s]] = s;
  std::vector<uint32_t> stream_triangles = draco.decoded_indices;
  for (uint32_t& i : stream_triangles) i = stream_index[i];
  std::vector<uint32_t> stream_to_input(V);
  for (uint32_t s = 0; s < V; ++s) stream_to_input[s] = draco.decoded_to_input[order[s]];
  MeshSequence in_order = reorder(seq, stream_to_input, stream_triangles);
  MeshSequence plain = original;
  // Frame 0 is what the decoder has: the Draco-decoded base.
  for (uint32_t s = 0; s < V; ++s)
    for (int a = 0; a < 3; ++a) {
      in_order.frame(0)[s * 3 + a] = draco.decoded_positions[size_t(order[s]) * 3 + a];
      plain.frame(0)[s * 3 + a] = draco.decoded_positions[size_t(s) * 3 + a];
    }
  const MeshSequence reference_in_order = reorder(seq, stream_to_input, stream_triangles);

  tdct::EncoderInput input;
  input.positions = &in_order;
  // As compress --lod does: one vertex range per level, so that a level decode reads only its own ranges.
  tdct::EncoderParams lod_params = tdct::default_preset();
  lod_params.range_starts = plan.order.vertex_counts;
  const tdct::EncodeResult encoded = tdct::encode(input, lod_params);
  input.positions = &plain;
  const tdct::EncodeResult encoded_plain = tdct::encode(input, tdct::default_preset());
  r.stream_lod = encoded.stream.size();
  r.stream_plain = encoded_plain.stream.size();
  r.clusters_lod = encoded.stats.clusters;
  r.clusters_plain = encoded_plain.stats.clusters;
  r.block_lod = encoded.stats.block_length;
  r.block_plain = encoded_plain.stats.block_length;
  r.rmse_lod = measure(reference_in_order, encoded.decoded[0], diagonal).rmse_percent;
  r.rmse_plain = measure(original, encoded_plain.decoded[0], diagonal).rmse_percent;

  tdct_stream_info info;
  if (tdct_read_info(encoded.stream.data(), encoded.stream.size(), &info) != TDCT_OK) {
    r.failure = "tdct_read_info failed";
    return r;
  }
  std::vector<uint8_t> scratch(size_t(info.scratch_size));
  std::vector<float> output(size_t(V) * seq.frame_count * 3);
  // Seconds per decode of the first n vertices, averaged over `repeat` back-to-back decodes; -1 on failure.
  auto decode = [&](uint32_t n, int repeat = 1) {
    tdct_decode_options o = {};
    o.vertex_count = n;
    tdct_channel_buffers io = {};
    io.base = in_order.frame(0);
    io.output = output.data();
    io.output_size = size_t(n) * seq.frame_count * 3 * sizeof(float);
    const auto start = Clock::now();
    for (int k = 0; k < repeat; ++k)
      if (tdct_decode(encoded.stream.data(), encoded.stream.size(), &o, &io, 1, scratch.data(), scratch.size()) != TDCT_OK)
        return -1.0;
    return std::chrono::duration<double>(Clock::now() - start).count() / repeat;
  };
  // Short decodes are batched to at least 20 ms per timed sample, so that timer and scheduling noise stay small.
  const int repeat = std::max(1, int(std::ceil(0.02 / std::max(1e-6, decode(V)))));
  // Timings first, round-robin over the levels and the full decode, so that load changes on a shared machine hit
  // every level alike.
  const size_t L = plan.level_indices.size();
  std::vector<std::vector<double>> level_times(L), full_times(L);
  for (int k = 0; k < kRuns; ++k)
    for (size_t l = 0; l < L; ++l) {
      full_times[l].push_back(decode(V, repeat));
      level_times[l].push_back(decode(plan.order.vertex_counts[l], repeat));
    }
  for (size_t l = 0; l < L; ++l) {
    LevelRow row;
    row.vertices = plan.order.vertex_counts[l];
    row.triangles = uint32_t(plan.level_indices[l].size() / 3);
    if (decode(row.vertices) < 0 || *std::min_element(level_times[l].begin(), level_times[l].end()) < 0 ||
        *std::min_element(full_times[l].begin(), full_times[l].end()) < 0) {
      r.failure = format_string("level %zu fails to decode", l);
      return r;
    }
    row.decode_seconds = median(level_times[l]);
    row.full_seconds = median(full_times[l]);
    row.decode_min = *std::min_element(level_times[l].begin(), level_times[l].end());
    row.full_min = *std::min_element(full_times[l].begin(), full_times[l].end());
    // The level's vertices (the decode just above left them at output, vertex_count = n layout) vs the original.
    MeshSequence reference;
    reference.vertex_count = row.vertices;
    reference.frame_count = seq.frame_count;
    reference.positions.resize(size_t(row.vertices) * seq.frame_count * 3);
    std::vector<float> decoded(reference.positions.size());
    for (uint32_t f = 0; f < seq.frame_count; ++f)
      for (uint32_t s = 0; s < row.vertices; ++s)
        for (int a = 0; a < 3; ++a) {
          reference.frame(f)[s * 3 + a] = reference_in_order.frame(f)[s * 3 + a];
          const float value = output[(size_t(f) * row.vertices + s) * 3 + a];
          decoded[(size_t(f) * row.vertices + s) * 3 + a] = value;
          // Bit-identical to the same vertex of the encoder's full reconstruction (spec: Levels of detail).
          if (value != encoded.decoded[0][(size_t(f) * V + s) * 3 + a] && r.failure.empty())
            r.failure = format_string("level %zu: vertex %u frame %u differs from the full decode", l, s, f);
        }
    row.vertex_error = measure(reference, decoded, diagonal);
    row.surface = l + 1 < plan.level_indices.size()
                      ? in_percent(tdct::gltf::animation_surface_error(frames, plan.level_indices[l]), diagonal)
                      : tdct::gltf::SurfaceError{};
    r.levels.push_back(row);
  }
  return r;
}

// One SVG: decode time ratio and surface rmse against the level's share of the vertices, every sequence.
std::string svg_plot(const std::vector<Sequence>& seqs, const std::vector<Result>& results) {
  const double W = 760, H = 380, top = 50, bottom = 60, left = 70, gap = 90, pw = (W - 2 * left - gap) / 2 + 20,
               ph = H - top - bottom;
  std::ostringstream s;
  s << format_string("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" font-family=\"sans-serif\" "
                     "font-size=\"12\">\n<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n", W, H);
  s << format_string("<text x=\"%.0f\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">Levels of detail (compress --lod 3, "
                     "Draco): per level, against its share of the vertices</text>\n", W / 2);
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd"};
  double max_surface = 0;
  for (const Result& r : results)
    for (const LevelRow& l : r.levels) max_surface = std::max(max_surface, l.surface.rmse);
  for (int panel = 0; panel < 2; ++panel) {
    const double x0 = left + panel * (pw + gap);
    auto X = [&](double fraction) { return x0 + pw * fraction; };
    const double ymax = panel == 0 ? 1.0 : std::max(1e-3, 1.1 * max_surface);
    auto Y = [&](double y) { return top + ph * (1 - std::min(y, ymax) / ymax); };
    s << format_string("<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" stroke=\"black\"/>\n", x0, top, pw, ph);
    for (int t = 0; t <= 5; ++t) {
      s << format_string("<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#eee\"/>\n", X(t / 5.0), top, X(t / 5.0), top + ph);
      s << format_string("<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%.1f</text>\n", X(t / 5.0), top + ph + 16, t / 5.0);
      s << format_string("<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#eee\"/>\n", x0, Y(ymax * t / 5), x0 + pw, Y(ymax * t / 5));
      s << format_string("<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%.2g</text>\n", x0 - 5, Y(ymax * t / 5) + 4, ymax * t / 5);
    }
    s << format_string("<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">level vertices / V</text>\n", x0 + pw / 2, top + ph + 36);
    s << format_string("<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%s</text>\n", x0 + pw / 2, top - 8,
                       panel == 0 ? "decode time / full decode time (dashed: y = x)"
                                  : "surface rmse of the level, % of bbox diagonal");
    if (panel == 0)
      s << format_string("<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#888\" stroke-dasharray=\"4 3\"/>\n", X(0), Y(0), X(1), Y(1));
    for (size_t i = 0; i < results.size(); ++i) {
      const Result& r = results[i];
      if (r.levels.empty()) continue;
      std::ostringstream points;
      for (const LevelRow& l : r.levels) {
        const double x = double(l.vertices) / r.draco_vertices;
        const double y = panel == 0 ? l.decode_seconds / l.full_seconds : l.surface.rmse;
        points << format_string("%.1f,%.1f ", X(x), Y(y));
        s << format_string("<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"%s\"/>\n", X(x), Y(y), colours[i % 4]);
      }
      s << format_string("<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"2\" points=\"%s\"/>\n", colours[i % 4], points.str().c_str());
      if (panel == 1)
        s << format_string("<text x=\"%.1f\" y=\"%.1f\" fill=\"%s\">%s</text>\n", x0 + pw - 60, top + 16 + 14.0 * double(i),
                           colours[i % 4], seqs[i].name.c_str());
    }
  }
  s << "</svg>\n";
  return s.str();
}

}  // namespace

int main(int argc, char** argv) {
  std::string corpus = TDCT_BENCH_CORPUS_DIR, out = std::string(TDCT_BENCH_RESULTS_DIR) + "/lod.md";
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--corpus" && i + 1 < argc) corpus = argv[++i];
    else if (a == "--out" && i + 1 < argc) out = argv[++i];
    else if (a == "--quick") quick = true, out.clear();
    else {
      std::fprintf(stderr, "usage: tdct_bench_lod [--corpus DIR] [--out FILE.md] [--quick]\n");
      return 2;
    }
  }
  Report report;
  report.line(std::string("# Levels of detail benchmark (tdct_bench_lod") + (quick ? " --quick" : "") + ")");
  report.line();
  report.line(format_string("Machine: %u hardware threads, CPU: %s, load average at start %s (shared machine: timings are "
                            "indicative, sizes and errors exact). One thread.",
                            std::thread::hardware_concurrency(), cpu_model().c_str(), load_average().c_str()));
  report.line(format_string("Levels: `compress --lod %u --lod-ratio %.2f` with Draco (12-bit positions, edgebreaker valence), "
                            "default preset; the stream in level order (header flag kFlagLevelOrder), one vertex range per level.", kLevels, kRatio));
  report.line("Decode: tdct_decode of every frame with vertex_count = the level's vertices, median of 15 timed samples "
              "(each a batch of back-to-back decodes lasting at least 20 ms), interleaved with the full decode; ratio = "
              "level / full; \"ratio of fastest runs\" divides the fastest samples (less sensitive to other load on the "
              "machine). Vertex rmse / max: the level's decoded vertices against the "
              "same original vertices (METRICS.md, % of the frame-0 bbox diagonal, frame 0 included, so the Draco "
              "quantisation counts); a level's vertices are bit-identical to the full decode's (checked). Surface rmse / "
              "max: every full-resolution original vertex against the level's triangles (original positions), per "
              "frame the nearest of the 8 triangles nearest at frame 0, mean over frames of the per-frame rmse / "
              "largest distance, same unit: what the simplification loses.");
  std::vector<Sequence> seqs;
  if (!quick)
    for (const char* stem : {"cow", "horse-gallop"}) {
      const std::filesystem::path path = std::filesystem::path(corpus) / "classic" / (std::string(stem) + ".glb");
      if (!std::filesystem::exists(path)) {
        report.line("\nskipping " + std::string(stem) + ": not found at " + path.string());
        continue;
      }
      seqs.push_back({stem, std::string(stem) + ".glb", tdct::gltf::read_morph_sequence(tdct::gltf::load(path.string()), 0, 0),
                      path.string()});
    }
  tdct::testgen::GeneratorOptions gen;
  gen.kind = tdct::testgen::Kind::ArticulatedLimbs;
  gen.target_vertices = quick ? 1000 : 5000;
  gen.frames = quick ? 20 : 80;
  seqs.push_back({tdct::testgen::kind_name(gen.kind),
                  format_string("generated %s (target %u V x %u F, seed %llu)", tdct::testgen::kind_name(gen.kind),
                                gen.target_vertices, gen.frames, static_cast<unsigned long long>(gen.seed)),
                  tdct::testgen::generate(gen), (std::filesystem::temp_directory_path() / "tdct_bench_lod_generated.glb").string()});
  tdct::gltf::write_morph_sequence(seqs.back().mesh, seqs.back().path);
  std::vector<Result> results;
  bool ok = true;
  for (const Sequence& seq : seqs) {
    Result r = run(seq.mesh);
    const double vf = double(r.draco_vertices) * seq.mesh.frame_count;
    report.line();
    report.line(format_string("## %s: V = %u (Draco points), F = %u", seq.description.c_str(), r.draco_vertices, seq.mesh.frame_count));
    if (!r.failure.empty()) {
      report.line("- FAILED: " + r.failure);
      ok = false;
    }
    report.line();
    report.line("| level | V | % of V | triangles | decode ms | full decode ms | decode ratio | ratio of fastest runs | vertex rmse % | vertex max % | surface rmse % | surface max % |");
    report.line("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (size_t l = 0; l < r.levels.size(); ++l) {
      const LevelRow& row = r.levels[l];
      const bool full = l + 1 == r.levels.size();
      report.line(format_string("| %zu%s | %u | %.1f | %u | %.2f | %.2f | %.3f | %.3f | %.4f | %.4f | %s | %s |", r.levels.size() - 1 - l,
                                full ? " (full)" : "", row.vertices, 100.0 * row.vertices / r.draco_vertices, row.triangles,
                                1e3 * row.decode_seconds, 1e3 * row.full_seconds, row.decode_seconds / row.full_seconds,
                                row.decode_min / row.full_min,
                                row.vertex_error.rmse_percent, row.vertex_error.max_error_percent,
                                full ? "0" : format_string("%.4f", row.surface.rmse).c_str(),
                                full ? "0" : format_string("%.4f", row.surface.max).c_str()));
    }
    report.line();
    report.line(format_string("Cost of the level order (this replay, POSITION-only Draco base): motion stream %llu B in level order vs %llu B in Draco order (%+.2f %%; "
                              "bpfv_motion %.3f vs %.3f); K %u vs %u, block %u vs %u; rmse %.4f %% vs %.4f %%. Draco base %llu B "
                              "either way; the levels' index accessors add %s.",
                              static_cast<unsigned long long>(r.stream_lod), static_cast<unsigned long long>(r.stream_plain),
                              100.0 * (double(r.stream_lod) / double(r.stream_plain) - 1), 8.0 * double(r.stream_lod) / vf,
                              8.0 * double(r.stream_plain) / vf, r.clusters_lod, r.clusters_plain, r.block_lod, r.block_plain, r.rmse_lod,
                              r.rmse_plain, static_cast<unsigned long long>(r.draco_bytes),
                              [&] {
                                uint64_t bytes = 0;
                                for (size_t l = 0; l + 1 < r.levels.size(); ++l)
                                  bytes += uint64_t(r.levels[l].triangles) * 3 * (r.draco_vertices < 65535 ? 2 : 4);
                                return format_string("%llu B raw (uint16/uint32 indices)", static_cast<unsigned long long>(bytes));
                              }()
                                  .c_str()));
    const ProductSizes with = compress_sizes(seq.path, kLevels), without = compress_sizes(seq.path, 1);
    report.line(format_string("The product (`gltf-tdct compress` of the glb, NORMAL in the Draco base too, with / without "
                              "`--lod %u`): motion stream %llu / %llu B (%+.2f %%), Draco base %llu / %llu B, whole file "
                              "%llu / %llu B (%+.2f %%), rmse %.4f / %.4f %%.",
                              kLevels, static_cast<unsigned long long>(with.stream), static_cast<unsigned long long>(without.stream),
                              100.0 * (double(with.stream) / double(without.stream) - 1), static_cast<unsigned long long>(with.draco),
                              static_cast<unsigned long long>(without.draco), static_cast<unsigned long long>(with.file),
                              static_cast<unsigned long long>(without.file), 100.0 * (double(with.file) / double(without.file) - 1),
                              with.rmse, without.rmse));
    report.line();
    report.line("Choice of collapses (surface rmse / max of each coarse level, % of the diagonal; V of the level):");
    report.line();
    std::string header = "| strategy |", rule = "|---|";
    for (size_t l = 0; l + 1 < r.levels.size(); ++l) {
      header += format_string(" level %zu |", r.levels.size() - 1 - l);
      rule += "---:|";
    }
    report.line(header);
    report.line(rule);
    for (const StrategyRow& s : r.strategies) {
      std::string line = format_string("| %s |", s.name);
      for (size_t l = 0; l < s.levels.size(); ++l)
        line += format_string(" %.4f / %.4f (V %u) |", s.levels[l].rmse, s.levels[l].max, s.vertices[l]);
      report.line(line);
    }
    results.push_back(std::move(r));
  }
  if (!seqs.empty()) std::filesystem::remove(seqs.back().path);
  report.line();
  report.line("## Notes");
  report.line();
  report.line("- Format 2.0: the stream has one vertex range per level (compress --lod passes the level vertex counts "
              "as range starts), each coded in independent substreams, so a level decode entropy-decodes only its own "
              "ranges, so its time falls with its share of the vertices; every level still decodes all K x T affine maps "
              "(the other ranges' map shares at the start of their layer-0 substreams). Format 1.0 interleaved every "
              "vertex's symbols in each band row, and a level decoded only 10-25 % faster than the full mesh.");
  report.line("- The level order costs bytes where the Draco traversal's coherence mattered to the contexts (labels "
              "`same_as_previous`, previous-vertex contexts); the levels' index accessors are stored raw.");
  report.line("- Regenerate: `cmake --build build --target tdct_bench_lod && build/tests/bench/tdct_bench_lod` (writes "
              "this file and lod.svg; `--corpus DIR` for another corpus location, `--quick` prints a small run).");
  if (!out.empty()) {
    const std::filesystem::path svg = std::filesystem::path(out).parent_path() / "lod.svg";
    std::ofstream(svg) << svg_plot(seqs, results);
    report.line();
    report.line("Plot: [lod.svg](lod.svg)");
    std::ofstream(out) << report.text();
  }
  if (!ok) std::fprintf(stderr, "FAILED\n");
  return ok ? 0 : 1;
}
