// gltf-tdct: command-line front end. Parses arguments, calls src/convert, prints.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <set>
#include <string>
#include <vector>

#include "compare.h"
#include "gltf/morph_sequence_writer.h"
#include "import_pc2.h"
#include "tdct_gltf.h"

namespace {

using namespace tdct::gltf;

const char* kUsage = R"(gltf-tdct: compress morph-target animations in glTF with the Temporal-DCT codec

usage (options may come before, between or after the file arguments; --name=value also works):
  gltf-tdct compress IN.glb|gltf OUT.glb|gltf [options]
  gltf-tdct decompress IN OUT [--layers N] [--max-bytes N] [--lod N] [--quiet] [--root DIR]
  gltf-tdct info FILE [--root DIR]
  gltf-tdct import-obj DIR OUT.glb [--fps X] [compress options | --no-compress]
  gltf-tdct import-pc2 FILE.pc2 BASE.obj OUT.glb [--fps X] [compress options | --no-compress]
                                   a point cache (PC2) with the faces of BASE.obj (cache point i = the
                                   i-th OBJ `v` line); sample i at (startFrame + i * sampleRate) / fps s
                                   (--fps in (0, 1000], default 24: PC2 counts frames of the scene's frame rate)
  gltf-tdct compare A B [--json] [--root DIR]   position error of B against A (animated and key-frame form), sizes

compress options (numbers outside the range given are refused):
  --preset paper|default   codec settings: the paper's (K=20, 3-ring fits, 17-bit affine, 8-bit residual
                           step) or ours (default; robust segmentation, dead-zone quantiser, error target)
  --target-error PCT       in (0, 100]: mean position rmse over frames, % of the frame-0 bounding-box diagonal
                           (default 0.05)
  --max-error PCT          in (0, 100]: hard cap on the largest vertex error of morph-target primitives (shown
                           frames and key frames, % of the diagonal; default: 3.8 x the target rmse, kept when
                           it can be). Met closed loop (outlier vertices re-quantised, else a finer step); if a
                           primitive cannot meet it the output is still written, a warning says what was
                           reached, and the exit status is 5
  --target-bpfv N          in (0, 100]: motion stream bits per frame and vertex instead of an error target
  --step PCT               in (0, 100]: fixed residual quantiser step, % of the bbox diagonal
  --clusters K             in [1, 1024]: motion clusters (default: searched in 8..64; paper 20); disables the
                           search; K is clamped to the vertex count (the summary reports the K used)
  --affine-bits N          in [6, 26]: affine map precision in bits (default 15; paper 17)
  --block-length N         in [0, 4096]: temporal DCT length in frames, 0 = whole sequence (default: searched
                           among whole, 32, 16; paper: whole); disables the search
  --layers N               in [1, 64]: progressive layers at most (default 16)
  --position-bits N        in [0, 30]: Draco position quantisation, 0 = lossless float (default: from
                           --target-error: the fewest bits whose rounding keeps the vertex rmse within 0.71 x
                           the target on static and skinned meshes, whose keyed tracks get the other 0.71; on
                           morph-target bases at least 12)
  --normal-bits N          in [0, 30]: Draco normal and tangent quantisation (default 8: a step of about 0.75
                           degree, whatever the target: shading shows the angle, not the vertex error)
  --texcoord-bits N        in [0, 30]: Draco texture-coordinate quantisation (default: half a texel of the
                           largest texture the material samples, 1024 texels when it has none)
  --weights-bits N         skin weights in a Draco base: 8 (unorm8, default), 16 (unorm16, the default below a
                           0.02 target) or 0 (float, exact); each vertex's weights sum exactly to one
  --normal-step X          in (0, 2]: quantiser step of normal/tangent residuals (unit vectors, default 0.0078)
  --no-draco               keep the base mesh uncompressed (vertex order unchanged)
  --keep-static            keep the primitives without morph targets (static or skinned meshes) exactly as
                           they are; by default their base is Draco-coded too (--draco-static, still accepted)
                           A primitive or animation whose coded form would not make the file smaller is kept as
                           it was, and a file that would come out larger than its input is written as the input
                           (not with --lod or --bake-skin, which add data on purpose).
  --lod N                  in [1, 16]: N levels of detail by nested simplification (with or without Draco):
                           shown to every loader as MSFT_lod nodes; the stream orders vertices coarse to fine
                           so a level decodes alone; decompress --lod picks a level
  --lod-ratio R            in (0, 1): triangles kept from one level to the next coarser (default 0.25)
  --no-tracks              leave animation samplers (key times and values) uncompressed
  --track-rotation DEG     in (0, 180]: cap on a rotation key's error in degrees (default 0.05 x target / 0.05)
  --track-translation R    in (0, 1]: cap on a translation key's error, fraction of the scene's bbox diagonal (1e-4)
  --track-scale X          in (0, 1]: cap on a scale key's error (default 1e-4)
  --track-weights X        in (0, 1]: cap on a morph weight key's error (default 0.001)
                           The caps are lowered together until the animated (skinned, morphed) vertices
                           meet --target-error at the key times.
  --bake-skin              first evaluate every skinned mesh at its animations' key times and replace it by
                           morph-target key frames (one STEP weights channel per animation), which are then
                           compressed; the skin is removed from the mesh node, the skeleton and its
                           channels are kept
  -j, --threads N          worker threads in [0, 1024] (default 0 = every core); the output is the same for
                           every N
  --quiet                  no progress or summary (warnings and errors still go to stderr)
  --json                   the summary as one JSON object on stdout: sizes per primitive and in total, bpfv,
                           rmse and max error, K used, time, peak memory (getrusage), warnings
  --root DIR               external buffer files must resolve (symlinks followed) inside DIR; without it any
                           relative path is read; absolute paths and file: URIs are always refused

decompress: --layers in [1, 64], --max-bytes in [0, 10^18] (0 = the whole stream), --lod in [0, 16].

exit codes: 0 ok, 1 usage, 2 invalid or unreadable input, 3 unsupported input, 4 output not written
)";

[[noreturn]] void usage_error(const std::string& message) {
  std::fprintf(stderr, "gltf-tdct: %s\n(run gltf-tdct --help for usage)\n", message.c_str());
  std::exit(kExitUsage);
}

// The options of a command: name -> whether it takes a value.
using OptionTable = std::map<std::string, bool>;

const OptionTable kCompressOptions = {
    {"--preset", true},       {"--target-error", true},  {"--target-bpfv", true},      {"--max-error", true},      {"--step", true},
    {"--clusters", true},     {"--affine-bits", true},   {"--block-length", true},     {"--layers", true},
    {"--position-bits", true}, {"--normal-bits", true},  {"--texcoord-bits", true},    {"--weights-bits", true},
    {"--normal-step", true},  {"--no-draco", false},     {"--draco-static", false}, {"--keep-static", false},    {"--lod", true},
    {"--lod-ratio", true},    {"--no-tracks", false},    {"--track-rotation", true},   {"--track-translation", true},
    {"--track-scale", true},  {"--track-weights", true}, {"--bake-skin", false},       {"--quiet", false},
    {"--json", false},        {"--root", true},          {"-j", true},                 {"--threads", true}};

OptionTable with(OptionTable table, const OptionTable& more) {
  table.insert(more.begin(), more.end());
  return table;
}

// A command's arguments: positionals and options may come in any order (`compress --preset paper IN OUT`);
// `--name=value` equals `--name value`; after `--` everything is positional.
struct CommandLine {
  std::vector<std::string> positional;
  std::vector<std::pair<std::string, std::string>> options;  // in the order given; flags have an empty value
  bool has(const std::string& name) const {
    return std::any_of(options.begin(), options.end(), [&](const auto& o) { return o.first == name; });
  }
};

CommandLine split_command_line(const std::vector<std::string>& args, const OptionTable& table) {
  CommandLine line;
  const std::string& command = args[1];
  bool only_positional = false;
  for (size_t i = 2; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (only_positional || a.size() < 2 || a[0] != '-') {
      line.positional.push_back(a);
      continue;
    }
    if (a == "--") {
      only_positional = true;
      continue;
    }
    const size_t equals = a.find('=');
    const std::string name = a.substr(0, equals);
    const auto spec = table.find(name);
    if (spec == table.end()) usage_error(command + ": unknown option " + name);
    std::string value;
    if (!spec->second) {
      if (equals != std::string::npos) usage_error(name + " takes no value");
    } else if (equals != std::string::npos) {
      value = a.substr(equals + 1);
    } else {
      if (i + 1 >= args.size()) usage_error(name + " needs a value");
      value = args[++i];
    }
    line.options.emplace_back(name, value);
  }
  return line;
}

// A real option value in its range; `open_low`/`open_high` exclude the bound itself.
double real_value(const std::string& flag, const std::string& text, double lo, double hi, bool open_low, bool open_high) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end == text.c_str() || *end || !std::isfinite(v)) usage_error(flag + ": not a number: " + text);
  if ((open_low ? v <= lo : v < lo) || (open_high ? v >= hi : v > hi)) {
    std::ostringstream range;
    range << (open_low ? "(" : "[") << lo << ", " << hi << (open_high ? ")" : "]");
    usage_error(flag + " must be in " + range.str() + ", got " + text);
  }
  return v;
}

// An integer option value in [lo, hi]: decimal digits only.
uint64_t integer_value(const std::string& flag, const std::string& text, uint64_t lo, uint64_t hi) {
  const bool digits = !text.empty() && text.size() <= 19 &&
                      std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
  const uint64_t v = digits ? std::stoull(text) : 0;
  if (!digits || v < lo || v > hi)
    usage_error(flag + " must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + text);
  return v;
}

// The options every loading command shares: --root confines external reads (document.h, ReadPolicy).
void apply_read_root(const CommandLine& line) {
  for (const auto& [name, value] : line.options)
    if (name == "--root") {
      std::error_code ec;
      if (!std::filesystem::is_directory(value, ec)) usage_error("--root " + value + " is not a directory");
      tdct::gltf::ReadPolicy policy;
      policy.root = value;
      tdct::gltf::set_read_policy(policy);
    }
}

struct OutputMode {
  bool quiet = false;  // no progress or summary (warnings and errors still go to stderr)
  bool json = false;   // the summary as one JSON object on stdout instead of text
};

// Parses compress options (any order: the preset is applied first so explicit options refine it).
CompressOptions parse_compress_options(const CommandLine& line, OutputMode* mode) {
  CompressOptions o;
  std::set<std::string> caps_given;  // --track-* options the user gave
  o.codec = tdct::default_preset();
  for (const auto& [name, value] : line.options)
    if (name == "--preset" && !tdct::preset_by_name(value, &o.codec))
      usage_error("unknown preset " + value + " (paper or default)");
  for (const auto& [a, value] : line.options) {
    if (a == "--preset" || a == "--root" || a == "--fps" || a == "--no-compress") continue;
    if (a == "--target-error") {
      o.codec.step_mode = tdct::StepMode::TargetRmse;
      o.codec.target_rmse_percent = real_value(a, value, 0, 100, true, false);
      o.tracks.target_vertex_rmse_percent = o.codec.target_rmse_percent;
    } else if (a == "--max-error") {
      o.codec.max_error_percent = real_value(a, value, 0, 100, true, false);
    } else if (a == "--target-bpfv") {
      o.codec.step_mode = tdct::StepMode::TargetBpfv;
      o.codec.target_bpfv = real_value(a, value, 0, 100, true, false);
    } else if (a == "--step") {
      o.codec.step_mode = tdct::StepMode::Fixed;
      o.codec.step_relative = real_value(a, value, 0, 100, true, false) / 100.0;
    } else if (a == "--clusters") {
      o.codec.clusters = uint32_t(integer_value(a, value, 1, 1024));
      o.codec.auto_tune = false;  // an explicit K is honoured (the search would try K/4..2K)
    } else if (a == "--affine-bits") {
      o.codec.affine_bits = uint32_t(integer_value(a, value, 6, 26));
    } else if (a == "--block-length") {
      o.codec.block_length = uint32_t(integer_value(a, value, 0, 4096));
      o.codec.auto_tune = false;
    } else if (a == "--layers") {
      o.codec.max_layers = uint32_t(integer_value(a, value, 1, 64));
    } else if (a == "--position-bits") {
      o.draco.position_bits = int(integer_value(a, value, 0, 30));
    } else if (a == "--normal-bits") {
      o.draco.normal_bits = o.draco.tangent_bits = int(integer_value(a, value, 0, 30));
    } else if (a == "--texcoord-bits") {
      o.draco.texcoord_bits = int(integer_value(a, value, 0, 30));
    } else if (a == "--weights-bits") {
      o.draco.weights_bits = int(integer_value(a, value, 0, 16));
      if (o.draco.weights_bits != 0 && o.draco.weights_bits != 8 && o.draco.weights_bits != 16)
        usage_error("--weights-bits must be 0 (float, exact), 8 or 16, got " + value);
    } else if (a == "--normal-step") {
      o.codec.normal_step = real_value(a, value, 0, 2, true, false);
    } else if (a == "--no-draco") {
      o.use_draco = false;
    } else if (a == "--draco-static") {
      o.draco_static = true;
    } else if (a == "--keep-static") {
      o.draco_static = false;
    } else if (a == "--lod") {
      o.lod_levels = uint32_t(integer_value(a, value, 1, 16));
    } else if (a == "--lod-ratio") {
      o.lod_ratio = real_value(a, value, 0, 1, true, true);
    } else if (a == "--no-tracks") {
      o.tracks.enabled = false;
    } else if (a == "--track-rotation") {
      o.tracks.rotation_degrees = real_value(a, value, 0, 180, true, false);
      caps_given.insert(a);
    } else if (a == "--track-translation" || a == "--track-scale" || a == "--track-weights") {
      (a == "--track-translation" ? o.tracks.translation_relative
       : a == "--track-scale"     ? o.tracks.scale_absolute
                                  : o.tracks.weights_absolute) = real_value(a, value, 0, 1, true, false);
      caps_given.insert(a);
    } else if (a == "--bake-skin") {
      o.bake_skin = true;
    } else if (a == "--quiet") {
      mode->quiet = true;
    } else if (a == "--json") {
      mode->json = true;
    } else if (a == "-j" || a == "--threads") {
      o.threads = uint32_t(integer_value(a, value, 0, 1024));
    } else {
      usage_error("unknown option " + a);
    }
  }
  // The track caps' defaults are for the default target: the ones not given follow --target-error.
  if (o.codec.step_mode == tdct::StepMode::TargetRmse) {
    const double scale = o.codec.target_rmse_percent / tdct::default_preset().target_rmse_percent;
    const tdct::gltf::TrackOptions defaults;
    if (!caps_given.count("--track-rotation")) o.tracks.rotation_degrees = defaults.rotation_degrees * scale;
    if (!caps_given.count("--track-translation")) o.tracks.translation_relative = defaults.translation_relative * scale;
    if (!caps_given.count("--track-scale")) o.tracks.scale_absolute = defaults.scale_absolute * scale;
    if (!caps_given.count("--track-weights")) o.tracks.weights_absolute = defaults.weights_absolute * scale;
  }
  o.progress = !mode->quiet && !mode->json;
  return o;
}

// Process peak resident memory (getrusage: ru_maxrss is in KiB on Linux).
uint64_t peak_memory_bytes() {
  struct rusage usage {};
  getrusage(RUSAGE_SELF, &usage);
  return uint64_t(usage.ru_maxrss) * 1024;
}

// Totals over the compressed primitives, shared by the text and JSON summaries.
struct Totals {
  double vertex_frames = 0, motion_bytes = 0, base_bytes = 0, rmse_percent = 0, max_percent = 0;
};

Totals totals_of(const CompressReport& r) {
  Totals t;
  for (const auto& p : r.primitives) {
    if (!p.compressed) continue;
    const double n = double(p.vertices) * p.frames;
    t.vertex_frames += n;
    t.motion_bytes += double(p.stream_bytes);
    t.base_bytes += double(p.draco_bytes);
    t.rmse_percent += n * 100.0 * p.rmse / p.diagonal;
    t.max_percent = std::max(t.max_percent, 100.0 * p.max_error / p.diagonal);
  }
  if (t.vertex_frames > 0) t.rmse_percent /= t.vertex_frames;
  return t;
}

// Warnings for values the encoder did not use as given (K is clamped to the vertex count).
void add_option_notes(const CompressOptions& options, bool clusters_given, CompressReport& r) {
  if (!clusters_given) return;
  for (const auto& p : r.primitives)
    if (p.compressed && p.clusters != options.codec.clusters)
      r.warnings.push_back("meshes[" + std::to_string(p.mesh) + "].primitives[" + std::to_string(p.primitive) +
                           "]: K=" + std::to_string(p.clusters) + " used (--clusters " +
                           std::to_string(options.codec.clusters) + " clamped to the vertex count)");
}

nlohmann::json report_json(const CompressReport& r, const std::string& input, const std::string& output, double seconds) {
  using nlohmann::json;
  const Totals t = totals_of(r);
  json primitives = json::array();
  for (const auto& p : r.primitives) {
    const double n = double(p.vertices) * p.frames;
    json j = {{"mesh", p.mesh}, {"primitive", p.primitive}, {"compressed", p.compressed}, {"note", p.note}};
    if (p.compressed) {
      j.update({{"vertices", p.vertices}, {"frames", p.frames}, {"clusters", p.clusters}, {"layers", p.layers},
                {"motion_bytes", p.stream_bytes}, {"base_bytes", p.draco_bytes},
                {"motion_bpfv", n > 0 ? 8.0 * double(p.stream_bytes) / n : 0.0},
                {"rmse_percent", 100.0 * p.rmse / p.diagonal}, {"max_percent", 100.0 * p.max_error / p.diagonal},
                {"encode_seconds", p.encode_seconds}});
    }
    primitives.push_back(std::move(j));
  }
  const tdct::gltf::TrackReport& k = r.tracks;
  json tracks = {{"animations", k.animations}, {"accessors", k.tracks}, {"constant", k.constant_tracks},
                 {"uniform_times", k.uniform_times}, {"skipped_accessors", k.skipped_accessors},
                 {"accessor_bytes", k.accessor_bytes}, {"stream_bytes", k.stream_bytes},
                 {"max_rotation_degrees", k.max_rotation_degrees}, {"max_translation_error", k.max_translation_error},
                 {"scene_size", k.scene_size}, {"max_scale_error", k.max_scale_error},
                 {"max_weight_error", k.max_weight_error}};
  if (k.vertex_checked)
    tracks.update({{"vertex_rmse_percent", k.vertex_rmse_percent}, {"vertex_max_percent", k.vertex_max_percent}});
  const double vf = t.vertex_frames;
  json totals = {{"vertex_frames", vf}, {"motion_bytes", t.motion_bytes}, {"base_bytes", t.base_bytes}};
  if (vf > 0)
    totals.update({{"motion_bpfv", 8 * t.motion_bytes / vf}, {"with_base_bpfv", 8 * (t.motion_bytes + t.base_bytes) / vf},
                   {"file_bpfv", 8.0 * double(r.output_bytes) / vf}, {"rmse_percent", t.rmse_percent},
                   {"max_percent", t.max_percent}});
  return {{"input", input}, {"output", output}, {"input_bytes", r.input_bytes}, {"output_bytes", r.output_bytes},
          {"ratio", r.output_bytes ? double(r.input_bytes) / double(r.output_bytes) : 0.0},
          {"primitives", std::move(primitives)}, {"tracks", std::move(tracks)}, {"totals", std::move(totals)},
          {"seconds", seconds}, {"peak_memory_bytes", peak_memory_bytes()}, {"warnings", r.warnings}};
}

void print_summary(const CompressReport& r) {
  for (const auto& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  const Totals totals = totals_of(r);
  for (const auto& p : r.primitives) {
    if (!p.compressed) continue;
    const double n = double(p.vertices) * p.frames;
    std::printf("meshes[%d].primitives[%d]: V=%u F=%u K=%u, motion %llu B (%.3f bpfv), base %llu B, "
                "rmse %.4f %% max %.4f %% of bbox diagonal, %.2f s (%s)\n",
                p.mesh, p.primitive, p.vertices, p.frames, p.clusters, (unsigned long long)p.stream_bytes,
                8.0 * double(p.stream_bytes) / n, (unsigned long long)p.draco_bytes, 100.0 * p.rmse / p.diagonal,
                100.0 * p.max_error / p.diagonal, p.encode_seconds, p.note.c_str());
  }
  const tdct::gltf::TrackReport& t = r.tracks;
  if (t.animations > 0) {
    std::printf("animation tracks: %u animations, %u accessors (%u constant, %u uniform key times), %llu B -> "
                "%llu B; worst key error: rotation %.4f deg, translation %.3g (%.2g of scene size %.4g), scale %.3g, "
                "weights %.3g",
                t.animations, t.tracks, t.constant_tracks, t.uniform_times, (unsigned long long)t.accessor_bytes,
                (unsigned long long)t.stream_bytes, t.max_rotation_degrees, t.max_translation_error,
                t.max_translation_error / t.scene_size, t.scene_size, t.max_scale_error, t.max_weight_error);
    if (t.vertex_checked)
      std::printf("; animated vertices rmse %.4f %% max %.4f %% of bbox diagonal (per-track displacement %.3g x target)", t.vertex_rmse_percent,
                  t.vertex_max_percent, t.alpha);
    std::printf("\n");
    if (t.skipped_accessors) std::printf("animation tracks: %u sampler accessors left as they are (shared or not a TRS/weights track)\n", t.skipped_accessors);
  }
  std::printf("input %llu B -> output %llu B, ratio %.2f:1", (unsigned long long)r.input_bytes,
              (unsigned long long)r.output_bytes, r.output_bytes ? double(r.input_bytes) / double(r.output_bytes) : 0.0);
  const double vf = totals.vertex_frames;
  if (vf > 0)
    std::printf(", %.3f bpfv motion, %.3f bpfv with base, %.3f bpfv file; rmse %.4f %%, max %.4f %% of bbox diagonal",
                8 * totals.motion_bytes / vf, 8 * (totals.motion_bytes + totals.base_bytes) / vf,
                8.0 * double(r.output_bytes) / vf, totals.rmse_percent, totals.max_percent);
  std::printf("\n");
}

// Prints a compress report as the output mode asks (warnings always reach stderr).
void print_report(const CompressReport& report, const OutputMode& mode, const std::string& input,
                  const std::string& output, double seconds) {
  if (mode.json) {
    for (const auto& w : report.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    std::printf("%s\n", report_json(report, input, output, seconds).dump(2).c_str());
  } else if (!mode.quiet) {
    print_summary(report);
  } else {
    for (const auto& w : report.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

const OptionTable kImportOptions = with(kCompressOptions, {{"--fps", true}, {"--no-compress", false}});

float fps_option(const CommandLine& line) {
  float fps = 24;
  for (const auto& [name, value] : line.options)
    if (name == "--fps") fps = float(real_value(name, value, 0, 1000, true, false));
  return fps;
}

int import_obj(const std::vector<std::string>& args) {
  const auto start = std::chrono::steady_clock::now();
  const CommandLine line = split_command_line(args, kImportOptions);
  if (line.positional.size() != 2) usage_error("import-obj needs DIR and OUT");
  const std::string& dir = line.positional[0];
  const std::string& out = line.positional[1];
  const float fps = fps_option(line);
  OutputMode mode;
  CompressOptions options = parse_compress_options(line, &mode);
  const bool no_compress = line.has("--no-compress");
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.path().extension() == ".obj") files.push_back(e.path().string());
  if (ec) throw ConvertError(kExitBadInput, dir + ": " + ec.message());
  if (files.empty()) throw ConvertError(kExitBadInput, dir + ": no .obj files");
  std::sort(files.begin(), files.end());  // frame order = file name order (zero-padded numbers)
  tdct::MeshSequence seq = tdct::gltf::read_obj_mesh(files[0]);
  seq.frame_count = uint32_t(files.size());
  for (size_t f = 1; f < files.size(); ++f) {
    tdct::MeshSequence frame = tdct::gltf::read_obj_mesh(files[f]);
    if (frame.vertex_count != seq.vertex_count || frame.triangles != seq.triangles)
      throw ConvertError(kExitBadInput, files[f] + ": connectivity differs from " + files[0]);
    seq.positions.insert(seq.positions.end(), frame.positions.begin(), frame.positions.end());
  }
  if (no_compress) {
    write_morph_sequence(seq, out, fps);
    if (!mode.quiet) std::printf("wrote %s: %zu frames x %u vertices\n", out.c_str(), files.size(), seq.vertex_count);
    return kExitOk;
  }
  std::string staging = out + ".import.glb";
  write_morph_sequence(seq, staging, fps);
  CompressReport report;
  try {
    report = compress_file(staging, out, options);
  } catch (...) {
    std::filesystem::remove(staging, ec);
    throw;
  }
  std::filesystem::remove(staging, ec);
  add_option_notes(options, line.has("--clusters"), report);
  print_report(report, mode, dir, out, seconds_since(start));
  return kExitOk;
}

int import_pc2(const std::vector<std::string>& args) {
  const auto start = std::chrono::steady_clock::now();
  const CommandLine line = split_command_line(args, kImportOptions);
  if (line.positional.size() != 3) usage_error("import-pc2 needs FILE.pc2, BASE.obj and OUT");
  ImportPc2Options options;
  options.fps = fps_option(line);
  OutputMode mode;
  options.compression = parse_compress_options(line, &mode);
  options.compress = !line.has("--no-compress");
  const std::string& pc2 = line.positional[0];
  const std::string& out = line.positional[2];
  ImportPc2Report report = import_pc2_file(pc2, line.positional[1], out, options);
  if (options.compress) add_option_notes(options.compression, line.has("--clusters"), report.compression);
  if (!mode.quiet && !mode.json)
    std::printf("read %s: %u samples x %u points, %.4g..%.4g s at %g fps\n", pc2.c_str(), report.frames,
                report.vertices, report.first_time, report.last_time, double(options.fps));
  if (options.compress) print_report(report.compression, mode, pc2, out, seconds_since(start));
  else if (!mode.quiet) std::printf("wrote %s\n", out.c_str());
  return kExitOk;
}

int run(const std::vector<std::string>& args) {
  if (args.size() < 2 || args[1] == "--help" || args[1] == "-h" || args[1] == "help") {
    std::fputs(kUsage, args.size() < 2 ? stderr : stdout);
    return args.size() < 2 ? kExitUsage : kExitOk;
  }
  const std::string& command = args[1];
  if (command == "compress") {
    const auto start = std::chrono::steady_clock::now();
    const CommandLine line = split_command_line(args, kCompressOptions);
    if (line.positional.size() != 2) usage_error("compress needs IN and OUT");
    OutputMode mode;
    CompressOptions options = parse_compress_options(line, &mode);
    apply_read_root(line);
    CompressReport report = compress_file(line.positional[0], line.positional[1], options);
    add_option_notes(options, line.has("--clusters"), report);
    print_report(report, mode, line.positional[0], line.positional[1], seconds_since(start));
    for (const auto& p : report.primitives)
      if (p.compressed && !p.max_error_met) return kExitCapNotMet;
    return kExitOk;
  }
  if (command == "decompress") {
    const CommandLine line = split_command_line(
        args, {{"--layers", true}, {"--max-bytes", true}, {"--lod", true}, {"--quiet", false}, {"--root", true}});
    if (line.positional.size() != 2) usage_error("decompress needs IN and OUT");
    DecompressOptions options;
    for (const auto& [name, value] : line.options) {
      if (name == "--layers") options.max_layers = uint32_t(integer_value(name, value, 1, 64));
      else if (name == "--max-bytes") options.max_bytes = integer_value(name, value, 0, uint64_t(1e18));
      else if (name == "--lod") options.lod = uint32_t(integer_value(name, value, 0, 16));
    }
    apply_read_root(line);
    DecompressReport report = decompress_file(line.positional[0], line.positional[1], options);
    for (const auto& w : report.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    if (!line.has("--quiet"))
      std::printf("input %llu B -> output %llu B, %u primitives decoded\n", (unsigned long long)report.input_bytes,
                  (unsigned long long)report.output_bytes, report.primitives_decoded);
    return kExitOk;
  }
  if (command == "info") {
    const CommandLine line = split_command_line(args, {{"--root", true}});
    if (line.positional.size() != 1) usage_error("info needs one FILE");
    apply_read_root(line);
    std::fputs(describe_file(line.positional[0]).c_str(), stdout);
    return kExitOk;
  }
  if (command == "import-obj") return import_obj(args);
  if (command == "import-pc2") return import_pc2(args);
  if (command == "compare") {
    const CommandLine line = split_command_line(args, {{"--json", false}, {"--root", true}});
    if (line.positional.size() != 2) usage_error("compare needs A and B, optionally --json");
    apply_read_root(line);
    const tdct::compare::CompareReport report = tdct::compare::compare_files(line.positional[0], line.positional[1]);
    if (line.has("--json")) std::printf("%s\n", tdct::compare::to_json(report).dump(2).c_str());
    else std::fputs(tdct::compare::format_table(report).c_str(), stdout);
    return kExitOk;
  }
  usage_error("unknown command " + command);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv, argv + argc);
  try {
    return run(args);
  } catch (const ConvertError& e) {
    std::fprintf(stderr, "gltf-tdct: error: %s\n", e.what());
    return e.code;
  } catch (const tdct::gltf::Error& e) {
    std::fprintf(stderr, "gltf-tdct: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gltf-tdct: error: %s\n", e.what());
    return kExitBadInput;
  }
}
