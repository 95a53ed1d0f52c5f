// gltf-tdct: command-line front end. Parses arguments, calls src/convert, prints.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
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

#include "common/allocator.h"
#include "compare.h"
#include "gltf/morph_sequence_writer.h"
#include "import_pc2.h"
#include "tdct_gltf.h"

namespace {

using namespace tdct::gltf;

const char* kOverview = R"(gltf-tdct: makes animated glTF files small. Morph-target animations become a Draco base mesh plus a
Temporal-DCT motion stream (EXT_tdct_compression), keyed animations a keyed-track stream, and static and skinned
meshes a Draco base; everything else in the file is kept as it was.

usage (options may come before, between or after the file arguments; --name=value also works):
  gltf-tdct compress IN OUT [options]             compress a .glb or .gltf
  gltf-tdct compress IN... --out-dir DIR [options]  several files, each to DIR/<name>.glb
  gltf-tdct decompress IN OUT [options]           back to plain glTF (all levels, a stream prefix, or one level)
  gltf-tdct info FILE                             sizes, and per compressed primitive V, F, K, layers, quality
  gltf-tdct compare A B [--json]                  position error of B against A, as a loader shows them
  gltf-tdct import-obj DIR OUT [options]          a folder of OBJ frames (one connectivity), compressed
  gltf-tdct import-pc2 FILE.pc2 BASE.obj OUT [options]  a point cache with BASE.obj's faces, compressed

  gltf-tdct help COMMAND   (or gltf-tdct COMMAND --help): the command's options, their ranges, and examples

exit codes: 0 ok, 1 usage, 2 invalid or unreadable input, 3 unsupported input, 4 output not written,
5 written but a --max-error cap not met (several inputs: the worst of them)
)";

const char* kCompressOptionsHelp = R"(options (numbers outside the range given are refused with exit 1):
  --preset paper|default   codec settings: the paper's (K=20, 3-ring fits, 17-bit affine, 8-bit residual
                           step) or ours (default; robust segmentation, rate-distortion optimised quantiser,
                           error target)
  --target-error PCT       in (0, 100]: mean position rmse over frames, % of the frame-0 bounding-box diagonal
                           (default 0.05); the motion stream, the keyed tracks and the Draco bases share it
  --max-error PCT          in (0, 100]: hard cap on the largest vertex error of morph-target primitives (shown
                           frames and key frames, % of the diagonal; default: 3.8 x the target rmse, kept when
                           it can be) and of the vertices the keyed tracks move (with the Draco bases' error;
                           default: the tracks that make errors above 3.8 x the rmse get finer, where they can).
                           Met closed loop (outlier vertices re-quantised, else a finer step; finer tracks); if a
                           primitive or the tracks cannot meet it the output is still written, a warning says
                           what was reached, and the exit status is 5
  --target-bpfv N          in (0, 100]: motion stream bits per frame and vertex instead of an error target
  --step PCT               in (0, 100]: fixed residual quantiser step, % of the bbox diagonal
  --clusters K             in [1, 1024]: motion clusters (default: searched in 8..64; paper 20); disables the
                           search; K is clamped to the vertex count (a warning names the K used)
  --affine-bits N          in [6, 26]: affine map precision in bits (default: 15, 14 or 13, whichever codes
                           smallest; paper 17); an explicit N is used as given
  --block-length N         in [0, 4096]: temporal DCT length in frames, 0 = whole sequence (default: searched
                           among whole, 32, 16; paper: whole); disables the search
  --transform T            temporal transform of the position residuals: auto (default: the DCT, or a coded
                           basis, the trajectories' principal components, where it codes smaller; format 2.1),
                           dct, or basis (where allowed: blocks of at most 256 frames and 3V)
  --layers N               in [1, 64]: progressive layers at most (default 16)
  --position-bits N        in [0, 30]: Draco position quantisation, 0 = lossless float (default: from
                           --target-error: the fewest bits whose rounding keeps the vertex rmse within 0.71 x
                           the target on static and skinned meshes, whose keyed tracks get the other 0.71; on
                           morph-target bases the whole target and at least 12)
  --normal-bits N          in [0, 30]: Draco normal and tangent quantisation (default 8: a step of about 0.75
                           degree, whatever the target: shading shows the angle, not the vertex error)
  --texcoord-bits N        in [0, 30]: Draco texture-coordinate quantisation (default: half a texel of the
                           largest texture the material samples, 1024 texels when it has none)
  --weights-bits N         skin weights in a Draco base: 8 (unorm8, default), 16 (unorm16, the default below a
                           0.01 target) or 0 (float, exact); each vertex's weights sum exactly to one
  --normal-step X          in (0, 2]: quantiser step of normal/tangent residuals (unit vectors, default 0.0078)
  --no-draco               keep base meshes uncompressed (vertex order unchanged)
  --keep-static            keep the primitives without morph targets (static or skinned meshes) exactly as
                           they are; by default their base is Draco-coded too (--draco-static: the default,
                           still accepted)
  --keep-frames            keep every morph target of a vertex cache; by default a target that repeats an
                           earlier one (a clip baked for two loops, a held pose) within 0.1 x the target error is
                           merged into it, and one equal to the base is dropped, the weights animation showing
                           the kept ones (only meshes with 16 or more targets shown one at a time)
  --lod N                  in [1, 16]: N levels of detail by nested simplification (with or without Draco):
                           shown to every loader as MSFT_lod nodes; the stream orders vertices coarse to fine
                           so a level decodes alone (decompress --level picks one)
  --lod-ratio R            in (0, 1): triangles kept from one level to the next coarser (default 0.25)
  --no-tracks              leave animation samplers (key times and values) uncompressed
  --track-rotation DEG     in (0, 180]: cap on a rotation key's error in degrees (default 0.05 x target / 0.05)
  --track-translation R    in (0, 1]: cap on a translation key's error, fraction of the scene's bbox diagonal
                           (default 1e-4 x target / 0.05)
  --track-scale X          in (0, 1]: cap on a scale key's error (default 1e-4 x target / 0.05)
  --track-weights X        in (0, 1]: cap on a morph weight key's error (default 0.001 x target / 0.05)
                           The caps are lowered together until the animated (skinned, morphed) vertices
                           meet --target-error at the key times.
  --bake-skin              first evaluate every skinned mesh at its animations' key times and replace it by
                           morph-target key frames (one STEP weights channel per animation), which are then
                           compressed; the skin is removed from the mesh node, the skeleton and its
                           channels are kept
  -j, --threads N          worker threads in [0, 1024] (default 0 = every core); the output is the same for
                           every N
  --quiet                  no progress line or summary (warnings and errors still go to stderr)
  --json                   the summary as one JSON object on stdout: sizes per primitive and in total, bpfv,
                           rmse and max error, K used, time per stage, peak memory (getrusage), warnings
  --root DIR               external buffer files must resolve (symlinks followed) inside DIR; without it any
                           relative path is read; absolute paths and file: URIs are always refused
A primitive or animation whose coded form would not make the file smaller is kept as it was, and a file that
would come out larger than its input is written as the input (not with --lod or --bake-skin, which add data on
purpose). While it works, a progress line goes to stderr when stderr is a terminal and the work takes more than a
second (none with --quiet or --json). Outputs are written atomically and never over an input.
)";

const char* kCompressHelp = R"(usage: gltf-tdct compress IN OUT [options]
       gltf-tdct compress IN... --out-dir DIR [options]

Compresses IN (.glb or .gltf) into OUT (.glb, or .gltf with a .bin next to it). With --out-dir, every IN is
written to DIR/<its name>.glb, one summary line each and a total; the exit status is the worst of them, and
inputs that would share an output name are refused.
  --out-dir DIR            write each input to DIR/<name>.glb (DIR must exist)
)";

const char* kCompressExamples = R"(
examples:
  gltf-tdct compress Fox.glb Fox.tdct.glb
  gltf-tdct compress --preset paper cow.glb cow.paper.glb --json
  gltf-tdct compress scenes/*.glb --out-dir compressed/ --target-error 0.1 -j 2
  gltf-tdct compress character.glb character.lod.glb --lod 3 --lod-ratio 0.3
)";

const char* kDecompressHelp = R"(usage: gltf-tdct decompress IN OUT [options]

Decodes every EXT_tdct_compression and KHR_draco_mesh_compression primitive and keyed-track stream of IN into
plain accessors: OUT loads in any glTF loader.
  --layers N               in [1, 64]: decode only the first N progressive layers of each motion stream
  --max-stream-bytes N     in [0, 10^18]: decode only the layers that fit in the first N bytes of each motion
                           stream (0 = whole streams): what a loader has after N bytes of each stream arrived
  --level L                in [0, 16]: write level of detail L alone, as a plain single-level file; levels are
                           numbered as the spec's EXT_tdct_compression.lod does, 0 = coarsest, the last = full
                           detail (L beyond it: full detail)
  --quiet                  no summary
  --root DIR               external buffer files must resolve inside DIR
deprecated (accepted for one release, with a warning): --max-bytes N (= --max-stream-bytes N) and --lod N
(N levels coarser than full detail, the other way round from --level).

examples:
  gltf-tdct decompress Fox.tdct.glb Fox.plain.glb
  gltf-tdct decompress cow.lod.glb cow.coarsest.glb --level 0
  gltf-tdct decompress cow.tdct.glb cow.preview.glb --max-stream-bytes 20000
)";

const char* kInfoHelp = R"(usage: gltf-tdct info FILE [--root DIR]

Prints the file's size and, per compressed primitive, V, F, K, layers, bytes, bpfv and the quality the
compressor measured; per animation with coded tracks, its accessors and stream bytes.

example:
  gltf-tdct info Fox.tdct.glb
)";

const char* kCompareHelp = R"(usage: gltf-tdct compare A B [--json] [--root DIR]

The position error of B against A as a loader shows them (animated at A's key times, and the key-frame form),
per primitive and overall: rmse and max in % of the frame-0 bbox diagonal and in model units, and the
Karni-Gotsman error (METRICS.md); file sizes.
  --json                   one JSON object instead of the table

example:
  gltf-tdct compare Fox.glb Fox.tdct.glb
)";

const char* kImportObjHelp = R"(usage: gltf-tdct import-obj DIR OUT [--fps X] [compress options | --no-compress]

The .obj files of DIR in file-name order are the frames of one morph-target animation (every file must have the
same faces and vertex count), shown at frame / fps seconds; compressed unless --no-compress.
  --fps X                  in (0, 1000]: frames per second (default 24)
  --no-compress            write the plain key-frame glTF
)";

const char* kImportPc2Help = R"(usage: gltf-tdct import-pc2 FILE.pc2 BASE.obj OUT [--fps X] [compress options | --no-compress]

A point cache (PC2, from Blender or 3ds Max) with the faces of BASE.obj: cache point i is the i-th OBJ `v` line;
sample i is shown at (startFrame + i * sampleRate) / fps seconds; compressed unless --no-compress.
  --fps X                  in (0, 1000]: the scene's frame rate, which PC2 counts in (default 24)
  --no-compress            write the plain key-frame glTF
)";

const char* kImportExamples = R"(
examples:
  gltf-tdct import-obj frames/ anim.glb --fps 30
  gltf-tdct import-pc2 cloth.pc2 cloth.obj cloth.glb --target-error 0.1
)";

// The help of one command ("" when there is no such command).
std::string command_help(const std::string& command) {
  if (command == "compress") return std::string(kCompressHelp) + kCompressOptionsHelp + kCompressExamples;
  if (command == "decompress") return kDecompressHelp;
  if (command == "info") return kInfoHelp;
  if (command == "compare") return kCompareHelp;
  if (command == "import-obj") return std::string(kImportObjHelp) + "\ncompress " + kCompressOptionsHelp + kImportExamples;
  if (command == "import-pc2") return std::string(kImportPc2Help) + "\ncompress " + kCompressOptionsHelp + kImportExamples;
  return "";
}

[[noreturn]] void usage_error(const std::string& message) {
  std::fprintf(stderr, "gltf-tdct: %s\n(run gltf-tdct --help, or gltf-tdct help COMMAND, for usage)\n", message.c_str());
  std::exit(kExitUsage);
}

// The options of a command: name -> whether it takes a value.
using OptionTable = std::map<std::string, bool>;

const OptionTable kCompressOptions = {
    {"--preset", true},       {"--target-error", true},  {"--target-bpfv", true},      {"--max-error", true},      {"--step", true},
    {"--clusters", true},     {"--affine-bits", true},   {"--block-length", true},     {"--transform", true},     {"--layers", true},
    {"--position-bits", true}, {"--normal-bits", true},  {"--texcoord-bits", true},    {"--weights-bits", true},
    {"--normal-step", true},  {"--no-draco", false},     {"--draco-static", false}, {"--keep-static", false}, {"--keep-frames", false},    {"--lod", true},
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
    if (a == "--help" || a == "-h") {  // every command's own help, whatever else is on the line
      std::fputs(command_help(command).c_str(), stdout);
      std::exit(kExitOk);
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
  o.codec = tdct::default_preset();
  for (const auto& [name, value] : line.options)
    if (name == "--preset" && !tdct::preset_by_name(value, &o.codec))
      usage_error("unknown preset " + value + " (paper or default)");
  for (const auto& [a, value] : line.options) {
    if (a == "--preset" || a == "--root" || a == "--fps" || a == "--no-compress" || a == "--out-dir") continue;
    if (a == "--target-error") {
      // The library makes it the codec's and the tracks' target (resolve_compress_options); the mode is the
      // command line's: the last of --target-error, --target-bpfv and --step decides it.
      o.codec.step_mode = tdct::StepMode::TargetRmse;
      o.target_error_percent = real_value(a, value, 0, 100, true, false);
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
      o.codec.search_affine_bits = false;  // an explicit precision is honoured
    } else if (a == "--block-length") {
      o.codec.block_length = uint32_t(integer_value(a, value, 0, 4096));
      o.codec.auto_tune = false;
    } else if (a == "--transform") {
      if (value == "dct")
        o.codec.transform = tdct::Transform::Dct;
      else if (value == "basis")
        o.codec.transform = tdct::Transform::CodedBasis;
      else if (value == "auto")
        o.codec.transform = tdct::Transform::Search;
      else
        usage_error("--transform takes dct, basis or auto, not '" + value + "'");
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
    } else if (a == "--keep-frames") {
      o.merge_repeated_frames = false;
    } else if (a == "--lod") {
      o.lod_levels = uint32_t(integer_value(a, value, 1, 16));
    } else if (a == "--lod-ratio") {
      o.lod_ratio = real_value(a, value, 0, 1, true, true);
    } else if (a == "--no-tracks") {
      o.tracks.enabled = false;
    } else if (a == "--track-rotation") {
      o.tracks.rotation_degrees = real_value(a, value, 0, 180, true, false);
      o.track_caps_given.rotation = true;
    } else if (a == "--track-translation" || a == "--track-scale" || a == "--track-weights") {
      (a == "--track-translation" ? o.tracks.translation_relative
       : a == "--track-scale"     ? o.tracks.scale_absolute
                                  : o.tracks.weights_absolute) = real_value(a, value, 0, 1, true, false);
      (a == "--track-translation" ? o.track_caps_given.translation
       : a == "--track-scale"     ? o.track_caps_given.scale
                                  : o.track_caps_given.weights) = true;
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
  return o;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The progress line on stderr: only when stderr is a terminal and not --quiet or --json, and only once the work
// has taken more than a second (quick runs print nothing). A thread redraws it with the elapsed time, since one
// primitive can take many seconds; the line is erased when the work ends.
class ProgressLine {
 public:
  ProgressLine(const OutputMode& mode, std::string label)
      : enabled_(!mode.quiet && !mode.json && isatty(STDERR_FILENO)), label_(std::move(label)) {
    if (enabled_) thread_ = std::thread([this] { draw_loop(); });
  }
  ~ProgressLine() {
    if (!enabled_) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
    }
    wake_.notify_all();
    thread_.join();
    if (drawn_) std::fprintf(stderr, "\r\033[K");
  }
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  // For CompressOptions::progress.
  std::function<void(const CompressProgress&)> callback() {
    if (!enabled_) return {};
    return [this](const CompressProgress& p) {
      std::lock_guard<std::mutex> lock(mutex_);
      state_ = "[" + std::to_string(p.done) + "/" + std::to_string(p.total) + "] meshes[" + std::to_string(p.mesh) +
               "].primitives[" + std::to_string(p.primitive) + "]";
    };
  }

 private:
  void draw_loop() {
    std::unique_lock<std::mutex> lock(mutex_);
    const auto start = std::chrono::steady_clock::now();
    while (!wake_.wait_for(lock, std::chrono::milliseconds(250), [this] { return done_; })) {
      const double elapsed = seconds_since(start);
      if (elapsed < 1.0) continue;
      char seconds[32];
      std::snprintf(seconds, sizeof seconds, " %.0f s", elapsed);
      const std::string text = label_ + ": " + (state_.empty() ? "animation tracks" : state_) + seconds;
      if (text == drawn_text_) continue;  // redraw only what changed
      std::fprintf(stderr, "\r\033[K%s", text.c_str());
      std::fflush(stderr);
      drawn_text_ = text;
      drawn_ = true;
    }
  }

  bool enabled_;
  std::string label_;
  std::string state_, drawn_text_;
  bool done_ = false, drawn_ = false;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::thread thread_;
};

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

// Wall seconds per stage (CompressStages); the encoder's own stages nested; read_primitive and levels are parts
// of draco.
nlohmann::json stages_json(const CompressStages& s) {
  const auto& e = s.encoder;
  return {{"load", s.load}, {"tracks", s.tracks}, {"draco", s.draco}, {"read_primitive", s.read_primitive},
          {"levels", s.levels}, {"sequence", s.sequence},
          {"encoder", {{"features", e.features}, {"segmentation", e.segmentation}, {"prediction", e.prediction},
                       {"search", e.search}, {"rate_control", e.rate_control}, {"measure", e.measure}}},
          {"measure", s.measure}, {"write", s.write}};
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
                {"block_length", p.block_length}, {"affine_bits", p.affine_bits},
                {"transform", p.coded_basis ? "basis" : "dct"},
                {"motion_parts", {{"header", p.header_bytes}, {"labels", p.label_bytes}, {"affine_maps", p.affine_bytes},
                                  {"end_of_block", p.end_of_block_bytes}, {"basis", p.basis_bytes},
                                  {"coefficients", p.coefficient_bytes}}},
                {"motion_bpfv", n > 0 ? 8.0 * double(p.stream_bytes) / n : 0.0},
                {"rmse_percent", 100.0 * p.rmse / p.diagonal}, {"max_percent", 100.0 * p.max_error / p.diagonal},
                {"encode_seconds", p.encode_seconds}, {"stages", stages_json(p.stages)}});
      if (!p.rate_control.empty()) j["rate_control"] = p.rate_control;
    }
    primitives.push_back(std::move(j));
  }
  const tdct::gltf::TrackReport& k = r.tracks;
  json tracks = {{"animations", k.animations}, {"accessors", k.tracks}, {"constant", k.constant_tracks},
                 {"uniform_times", k.uniform_times}, {"skipped_accessors", k.skipped_accessors},
                 {"shared_time_accessors", k.shared_time_accessors},
                 {"accessor_bytes", k.accessor_bytes}, {"stream_bytes", k.stream_bytes},
                 {"max_rotation_degrees", k.max_rotation_degrees}, {"max_translation_error", k.max_translation_error},
                 {"scene_size", k.scene_size}, {"max_scale_error", k.max_scale_error},
                 {"max_weight_error", k.max_weight_error}};
  if (k.vertex_checked)
    tracks.update({{"vertex_rmse_percent", k.vertex_rmse_percent}, {"vertex_max_percent", k.vertex_max_percent},
                   {"cap_growth", k.cap_growth}, {"refine_rounds", k.refine_rounds}});
  if (!k.rate_control.empty()) tracks["rate_control"] = k.rate_control;
  const double vf = t.vertex_frames;
  json totals = {{"vertex_frames", vf}, {"motion_bytes", t.motion_bytes}, {"base_bytes", t.base_bytes}};
  if (vf > 0)
    totals.update({{"motion_bpfv", 8 * t.motion_bytes / vf}, {"with_base_bpfv", 8 * (t.motion_bytes + t.base_bytes) / vf},
                   {"file_bpfv", 8.0 * double(r.output_bytes) / vf}, {"rmse_percent", t.rmse_percent},
                   {"max_percent", t.max_percent}});
  return {{"input", input}, {"output", output}, {"input_bytes", r.input_bytes}, {"output_bytes", r.output_bytes},
          {"ratio", r.output_bytes ? double(r.input_bytes) / double(r.output_bytes) : 0.0},
          {"primitives", std::move(primitives)}, {"tracks", std::move(tracks)}, {"totals", std::move(totals)},
          {"repeated_frames", {{"meshes", r.repeated_frames.meshes}, {"merged", r.repeated_frames.merged},
                               {"dropped", r.repeated_frames.dropped}}},
          {"seconds", seconds}, {"stages", stages_json(r.stages)}, {"peak_memory_bytes", peak_memory_bytes()},
          {"warnings", r.warnings}};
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
      std::printf("; animated vertices rmse %.4f %% max %.4f %% of bbox diagonal (per-track displacement %.3g x target", t.vertex_rmse_percent,
                  t.vertex_max_percent, t.alpha);
    if (t.vertex_checked && t.morph_alpha > 0) std::printf(", %.3g x on the tracks that move morph-target primitives", t.morph_alpha);
    if (t.vertex_checked && t.cap_growth > 1) std::printf("; caps %.3g x theirs", t.cap_growth);
    if (t.vertex_checked) std::printf(")");
    std::printf("\n");
    if (t.skipped_accessors) std::printf("animation tracks: %u sampler accessors left as they are (shared or not a TRS/weights track)\n", t.skipped_accessors);
    if (t.shared_time_accessors) std::printf("animation tracks: %u key-time accessors identical to another of their animation merged into it\n", t.shared_time_accessors);
  }
  const tdct::gltf::RepeatedFrames& rf = r.repeated_frames;
  if (rf.merged + rf.dropped)
    std::printf("repeated frames: %u morph targets merged into an earlier one like them, %u equal to the base dropped "
                "(%u vertex-cache meshes; --keep-frames keeps them)\n", rf.merged, rf.dropped, rf.meshes);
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
  Document built;
  try {
    built = build_morph_sequence_document(seq, fps);
  } catch (const tdct::gltf::Error& e) {
    throw ConvertError(kExitBadInput, dir + ": " + e.what());
  }
  CompressReport report;
  {
    ProgressLine progress(mode, out);
    options.progress = progress.callback();
    report = compress_built_document(built, dir, out, options);
  }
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
  ImportPc2Report report;
  {
    ProgressLine progress(mode, out);
    options.compression.progress = progress.callback();
    report = import_pc2_file(pc2, line.positional[1], out, options);
  }
  if (options.compress) add_option_notes(options.compression, line.has("--clusters"), report.compression);
  if (!mode.quiet && !mode.json)
    std::printf("read %s: %u samples x %u points, %.4g..%.4g s at %g fps\n", pc2.c_str(), report.frames,
                report.vertices, report.first_time, report.last_time, double(options.fps));
  if (options.compress) print_report(report.compression, mode, pc2, out, seconds_since(start));
  else if (!mode.quiet) std::printf("wrote %s\n", out.c_str());
  return kExitOk;
}

// One line per input for `compress IN... --out-dir DIR`: sizes, ratio, bpfv and error, or why it failed.
struct FileResult {
  std::string input, output;
  int code = kExitOk;
  std::string error;
  CompressReport report;
  double seconds = 0;
};

void print_file_line(const FileResult& f) {
  if (f.code != kExitOk) {
    std::printf("%s: failed (exit %d): %s\n", f.input.c_str(), f.code, f.error.c_str());
    return;
  }
  const CompressReport& r = f.report;
  const Totals t = totals_of(r);
  std::printf("%s -> %s: %llu B -> %llu B, ratio %.2f:1", f.input.c_str(), f.output.c_str(),
              (unsigned long long)r.input_bytes, (unsigned long long)r.output_bytes,
              r.output_bytes ? double(r.input_bytes) / double(r.output_bytes) : 0.0);
  if (t.vertex_frames > 0)
    std::printf(", %.3f bpfv file, rmse %.4f %% max %.4f %%", 8.0 * double(r.output_bytes) / t.vertex_frames,
                t.rmse_percent, t.max_percent);
  std::printf(", %.2f s\n", f.seconds);
}

// `compress IN... --out-dir DIR`: each input to DIR/<stem>.glb, a line each and a total; the worst exit status.
int compress_many(const CommandLine& line, const CompressOptions& options, const OutputMode& mode) {
  namespace fs = std::filesystem;
  const auto start = std::chrono::steady_clock::now();
  std::string dir;
  for (const auto& [name, value] : line.options)
    if (name == "--out-dir") dir = value;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) usage_error("--out-dir " + dir + " is not a directory");
  if (line.positional.empty()) usage_error("compress --out-dir needs at least one input");
  std::vector<FileResult> files;
  std::map<std::string, std::string> output_of;  // output path -> the input that writes it
  for (const std::string& input : line.positional) {
    FileResult f;
    f.input = input;
    f.output = (fs::path(dir) / (fs::path(input).stem().string() + ".glb")).string();
    const auto [it, fresh] = output_of.emplace(fs::absolute(f.output).lexically_normal().string(), input);
    if (!fresh) usage_error(input + " and " + it->second + " would both be written to " + f.output);
    files.push_back(f);
  }
  int worst = kExitOk;
  nlohmann::json reports = nlohmann::json::array();
  for (size_t i = 0; i < files.size(); ++i) {
    FileResult& f = files[i];
    const auto file_start = std::chrono::steady_clock::now();
    try {
      ProgressLine progress(mode, "[" + std::to_string(i + 1) + "/" + std::to_string(files.size()) + "] " + f.input);
      CompressOptions file_options = options;
      file_options.progress = progress.callback();
      f.report = compress_file(f.input, f.output, file_options);
      add_option_notes(options, line.has("--clusters"), f.report);
    } catch (const ConvertError& e) {
      f.code = e.code, f.error = e.what();
    } catch (const std::exception& e) {  // tdct::gltf::Error and the rest: the input could not be read
      f.code = kExitBadInput, f.error = e.what();
    }
    f.seconds = seconds_since(file_start);
    worst = std::max(worst, f.code);
    // Written, but some primitive could not be kept within --max-error (the warning says which).
    for (const auto& p : f.report.primitives)
      if (f.code == kExitOk && p.compressed && !p.max_error_met) worst = std::max(worst, int(kExitCapNotMet));
    if (f.code == kExitOk && !f.report.tracks.max_error_met) worst = std::max(worst, int(kExitCapNotMet));
    if (f.code != kExitOk) std::fprintf(stderr, "gltf-tdct: error: %s\n", f.error.c_str());
    for (const auto& w : f.report.warnings) std::fprintf(stderr, "warning: %s: %s\n", f.input.c_str(), w.c_str());
    if (mode.json) {
      nlohmann::json j = f.code == kExitOk ? report_json(f.report, f.input, f.output, f.seconds)
                                           : nlohmann::json{{"input", f.input}, {"output", f.output}};
      j["exit_status"] = f.code;
      if (f.code != kExitOk) j["error"] = f.error;
      reports.push_back(std::move(j));
    } else if (!mode.quiet) {
      print_file_line(f);
      std::fflush(stdout);
    }
  }
  uint64_t in = 0, out = 0;
  size_t ok = 0;
  for (const FileResult& f : files)
    if (f.code == kExitOk) in += f.report.input_bytes, out += f.report.output_bytes, ++ok;
  const double seconds = seconds_since(start);
  if (mode.json) {
    const nlohmann::json total = {{"files", files.size()}, {"compressed", ok}, {"input_bytes", in},
                                  {"output_bytes", out}, {"ratio", out ? double(in) / double(out) : 0.0},
                                  {"seconds", seconds}, {"exit_status", worst}};
    std::printf("%s\n", nlohmann::json({{"files", reports}, {"total", total}}).dump(2).c_str());
  } else if (!mode.quiet) {
    std::printf("total: %zu of %zu files, %llu B -> %llu B, ratio %.2f:1, %.2f s\n", ok, files.size(),
                (unsigned long long)in, (unsigned long long)out, out ? double(in) / double(out) : 0.0, seconds);
  }
  return worst;
}

// A deprecated spelling still works for one release; it says so on stderr.
void warn_deprecated(const std::string& old_name, const std::string& use) {
  std::fprintf(stderr, "gltf-tdct: warning: %s is deprecated and will be removed in the next release; use %s\n",
               old_name.c_str(), use.c_str());
}

int run(const std::vector<std::string>& args) {
  if (args.size() < 2) {
    std::fputs(kOverview, stderr);
    return kExitUsage;
  }
  if (args[1] == "--help" || args[1] == "-h") {
    std::fputs(kOverview, stdout);
    return kExitOk;
  }
  if (args[1] == "help") {
    if (args.size() < 3) {
      std::fputs(kOverview, stdout);
      return kExitOk;
    }
    const std::string help = command_help(args[2]);
    if (help.empty()) usage_error("help: unknown command " + args[2]);
    std::fputs(help.c_str(), stdout);
    return kExitOk;
  }
  const std::string& command = args[1];
  if (command == "compress") {
    const auto start = std::chrono::steady_clock::now();
    const CommandLine line = split_command_line(args, with(kCompressOptions, {{"--out-dir", true}}));
    OutputMode mode;
    CompressOptions options = parse_compress_options(line, &mode);
    apply_read_root(line);
    if (line.has("--out-dir")) return compress_many(line, options, mode);
    if (line.positional.size() != 2)
      usage_error("compress needs IN and OUT (or IN... --out-dir DIR), got " + std::to_string(line.positional.size()) +
                  " file arguments");
    CompressReport report;
    {
      ProgressLine progress(mode, line.positional[0]);
      options.progress = progress.callback();
      report = compress_file(line.positional[0], line.positional[1], options);
    }
    add_option_notes(options, line.has("--clusters"), report);
    print_report(report, mode, line.positional[0], line.positional[1], seconds_since(start));
    for (const auto& p : report.primitives)
      if (p.compressed && !p.max_error_met) return kExitCapNotMet;
    if (!report.tracks.max_error_met) return kExitCapNotMet;
    return kExitOk;
  }
  if (command == "decompress") {
    const CommandLine line = split_command_line(
        args, {{"--layers", true}, {"--max-stream-bytes", true}, {"--max-bytes", true}, {"--level", true},
               {"--lod", true}, {"--quiet", false}, {"--root", true}});
    if (line.positional.size() != 2) usage_error("decompress needs IN and OUT");
    DecompressOptions options;
    for (const auto& [name, value] : line.options) {
      if (name == "--layers") {
        options.max_layers = uint32_t(integer_value(name, value, 1, 64));
      } else if (name == "--max-stream-bytes" || name == "--max-bytes") {
        if (name == "--max-bytes") warn_deprecated("--max-bytes", "--max-stream-bytes (it limits each stream)");
        options.max_stream_bytes = integer_value(name, value, 0, uint64_t(1e18));
      } else if (name == "--level") {
        options.level = uint32_t(integer_value(name, value, 0, 16));
      } else if (name == "--lod") {
        warn_deprecated("decompress --lod N (N levels coarser than full detail)",
                        "--level L (the spec's level numbering: 0 = coarsest)");
        options.coarser_levels = uint32_t(integer_value(name, value, 0, 16));
      }
    }
    if (options.level && line.has("--lod")) usage_error("decompress: give --level or --lod, not both");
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
  tdct::tune_allocator();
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
