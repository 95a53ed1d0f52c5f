// gltf-tdct: command-line front end. Parses arguments, calls src/convert, prints.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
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

usage:
  gltf-tdct compress IN.glb|gltf OUT.glb|gltf [options]
  gltf-tdct decompress IN OUT [--layers N] [--max-bytes N] [--lod N]
  gltf-tdct info FILE
  gltf-tdct import-obj DIR OUT.glb [--fps N] [compress options | --no-compress]
  gltf-tdct import-pc2 FILE.pc2 BASE.obj OUT.glb [--fps N] [compress options | --no-compress]
                                   a point cache (PC2) with the faces of BASE.obj (cache point i = the
                                   i-th OBJ `v` line); sample i at (startFrame + i * sampleRate) / fps s
                                   (default fps 24: PC2 counts frames of the scene's frame rate)
  gltf-tdct compare A B [--json]   position error of B against A (animated and key-frame form), sizes

compress options:
  --preset paper|default   codec settings: the paper's (K=20, 3-ring fits, 17-bit affine, 8-bit residual
                           step) or ours (default; robust segmentation, dead-zone quantiser, error target)
  --target-error PCT       mean position rmse over frames, % of the frame-0 bounding-box diagonal
                           (default 0.05)
  --target-bpfv N          motion stream bits per frame and vertex instead of an error target
  --step PCT               fixed residual quantiser step, % of the bbox diagonal
  --clusters K             motion clusters (default: searched in 8..64; paper 20); disables the search
  --affine-bits N          affine map precision in bits (default 15; paper 17)
  --block-length N         temporal DCT length in frames, 0 = whole sequence (default: searched among whole,
                           32, 16; paper: whole); disables the search
  --layers N               progressive layers at most (default 16)
  --position-bits N        Draco position quantisation (default: from --target-error: the fewest bits whose
                           rounding keeps the vertex rmse within 0.71 x the target on static and skinned
                           meshes, whose keyed tracks get the other 0.71; on morph-target bases at least 12)
  --normal-bits N          Draco normal and tangent quantisation (default 8: a step of about 0.75 degree,
                           whatever the target: shading shows the angle, not the vertex error)
  --texcoord-bits N        Draco texture-coordinate quantisation (default: half a texel of the largest texture
                           the material samples, 1024 texels when it has none)
  --weights-bits N         skin weights in a Draco base: 8 (unorm8, default), 16 (unorm16, the default below a
                           0.02 target) or 0 (float, exact); each vertex's weights sum exactly to one
  --normal-step X          quantiser step of normal/tangent residuals (unit vectors, default 0.0078)
  --no-draco               keep the base mesh uncompressed (vertex order unchanged)
  --keep-static            keep the primitives without morph targets (static or skinned meshes) exactly as
                           they are; by default their base is Draco-coded too (--draco-static, still accepted)
                           A primitive or animation whose coded form would not make the file smaller is kept as
                           it was, and a file that would come out larger than its input is written as the input
                           (not with --lod or --bake-skin, which add data on purpose).
  --lod N                  N levels of detail by nested simplification (with or without Draco): shown to
                           every loader as MSFT_lod nodes; the stream orders vertices coarse to fine so a
                           level decodes alone; decompress --lod picks a level
  --lod-ratio R            triangles kept from one level to the next coarser (default 0.25)
  --no-tracks              leave animation samplers (key times and values) uncompressed
  --track-rotation DEG     cap on a rotation key's error in degrees (default 0.05 x target / 0.05)
  --track-translation R    cap on a translation key's error, fraction of the scene's bbox diagonal (1e-4)
  --track-scale X          cap on a scale key's error (default 1e-4)
  --track-weights X        cap on a morph weight key's error (default 0.001)
                           The caps are lowered together until the animated (skinned, morphed) vertices
                           meet --target-error at the key times.
  --bake-skin              first evaluate every skinned mesh at its animations' key times and replace it by
                           morph-target key frames (one STEP weights channel per animation), which are then
                           compressed; the skin is removed from the mesh node, the skeleton and its
                           channels are kept
  --quiet                  no progress or summary

exit codes: 0 ok, 1 usage, 2 invalid or unreadable input, 3 unsupported input, 4 output not written
)";

[[noreturn]] void usage_error(const std::string& message) {
  std::fprintf(stderr, "gltf-tdct: %s\n(run gltf-tdct --help for usage)\n", message.c_str());
  std::exit(kExitUsage);
}

double number(const std::vector<std::string>& args, size_t& i, const std::string& flag) {
  if (i + 1 >= args.size()) usage_error(flag + " needs a value");
  const std::string& text = args[++i];
  char* end = nullptr;
  double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end || !std::isfinite(v)) usage_error(flag + ": not a number: " + text);
  return v;
}

uint32_t count(const std::vector<std::string>& args, size_t& i, const std::string& flag, double lo, double hi) {
  double v = number(args, i, flag);
  if (v < lo || v > hi || v != std::floor(v))
    usage_error(flag + " must be an integer in [" + std::to_string(int64_t(lo)) + ", " + std::to_string(int64_t(hi)) + "]");
  return uint32_t(v);
}

// Parses compress options from args[start..]; returns the index of the first unparsed argument.
CompressOptions parse_compress_options(const std::vector<std::string>& args, size_t start, bool* quiet,
                                       bool* no_compress) {
  CompressOptions o;
  std::set<std::string> caps_given;  // --track-* options the user gave
  o.codec = tdct::default_preset();
  // The preset first, so that explicit options refine it whatever their order.
  for (size_t i = start; i + 1 < args.size(); ++i)
    if (args[i] == "--preset" && !tdct::preset_by_name(args[i + 1], &o.codec))
      usage_error("unknown preset " + args[i + 1] + " (paper or default)");
  for (size_t i = start; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--preset") ++i;
    else if (a == "--target-error") {
      o.codec.step_mode = tdct::StepMode::TargetRmse;
      o.codec.target_rmse_percent = number(args, i, a);
      if (!(o.codec.target_rmse_percent > 0)) usage_error("--target-error must be positive");
      o.tracks.target_vertex_rmse_percent = o.codec.target_rmse_percent;
    } else if (a == "--target-bpfv") {
      o.codec.step_mode = tdct::StepMode::TargetBpfv;
      o.codec.target_bpfv = number(args, i, a);
      if (!(o.codec.target_bpfv > 0)) usage_error("--target-bpfv must be positive");
    } else if (a == "--step") {
      o.codec.step_mode = tdct::StepMode::Fixed;
      o.codec.step_relative = number(args, i, a) / 100.0;
      if (!(o.codec.step_relative > 0)) usage_error("--step must be positive");
    } else if (a == "--clusters") o.codec.clusters = count(args, i, a, 1, 1024);
    else if (a == "--affine-bits") o.codec.affine_bits = count(args, i, a, 6, 26);
    else if (a == "--block-length") {
      o.codec.block_length = count(args, i, a, 0, 4096);
      o.codec.auto_tune = false;
    }
    else if (a == "--layers") o.codec.max_layers = count(args, i, a, 1, 64);
    else if (a == "--position-bits") o.draco.position_bits = int(count(args, i, a, 0, 30));
    else if (a == "--normal-bits") o.draco.normal_bits = o.draco.tangent_bits = int(count(args, i, a, 0, 30));
    else if (a == "--texcoord-bits") o.draco.texcoord_bits = int(count(args, i, a, 0, 30));
    else if (a == "--weights-bits") {
      o.draco.weights_bits = int(count(args, i, a, 0, 16));
      if (o.draco.weights_bits != 0 && o.draco.weights_bits != 8 && o.draco.weights_bits != 16)
        usage_error("--weights-bits must be 0 (float, exact), 8 or 16");
    }
    else if (a == "--normal-step") {
      o.codec.normal_step = number(args, i, a);
      if (!(o.codec.normal_step > 0)) usage_error("--normal-step must be positive");
    } else if (a == "--no-draco") {
      o.use_draco = false;
    } else if (a == "--draco-static") {
      o.draco_static = true;
    } else if (a == "--keep-static") {
      o.draco_static = false;
    } else if (a == "--lod") {
      o.lod_levels = count(args, i, a, 1, 16);
    } else if (a == "--lod-ratio") {
      o.lod_ratio = number(args, i, a);
      if (!(o.lod_ratio > 0 && o.lod_ratio < 1)) usage_error("--lod-ratio must be in (0, 1)");
    } else if (a == "--no-tracks") {
      o.tracks.enabled = false;
    } else if (a == "--track-rotation" || a == "--track-translation" || a == "--track-scale" ||
               a == "--track-weights") {
      const double x = number(args, i, a);
      if (!(x > 0)) usage_error(a + " must be positive");
      (a == "--track-rotation"      ? o.tracks.rotation_degrees
       : a == "--track-translation" ? o.tracks.translation_relative
       : a == "--track-scale"       ? o.tracks.scale_absolute
                                    : o.tracks.weights_absolute) = x;
      caps_given.insert(a);
    } else if (a == "--bake-skin") {
      o.bake_skin = true;
    } else if (a == "--quiet") {
      *quiet = true;
    }
    else if (a == "--no-compress" && no_compress) *no_compress = true;
    else usage_error("unknown option " + a);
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
  o.progress = !*quiet;
  return o;
}

void print_summary(const CompressReport& r) {
  for (const auto& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  double vf = 0, motion = 0, draco = 0, weighted_rmse = 0, worst = 0;
  for (const auto& p : r.primitives) {
    if (!p.compressed) continue;
    const double n = double(p.vertices) * p.frames;
    vf += n;
    motion += double(p.stream_bytes);
    draco += double(p.draco_bytes);
    weighted_rmse += n * 100.0 * p.rmse / p.diagonal;
    worst = std::max(worst, 100.0 * p.max_error / p.diagonal);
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
  if (vf > 0)
    std::printf(", %.3f bpfv motion, %.3f bpfv with base, %.3f bpfv file; rmse %.4f %%, max %.4f %% of bbox diagonal",
                8 * motion / vf, 8 * (motion + draco) / vf, 8.0 * double(r.output_bytes) / vf, weighted_rmse / vf, worst);
  std::printf("\n");
}

int import_obj(const std::vector<std::string>& args) {
  if (args.size() < 4) usage_error("import-obj needs DIR and OUT");
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(args[2], ec))
    if (e.path().extension() == ".obj") files.push_back(e.path().string());
  if (ec) throw ConvertError(kExitBadInput, args[2] + ": " + ec.message());
  if (files.empty()) throw ConvertError(kExitBadInput, args[2] + ": no .obj files");
  std::sort(files.begin(), files.end());  // frame order = file name order (zero-padded numbers)
  float fps = 24;
  std::vector<std::string> rest(args.begin(), args.end());
  for (size_t i = 4; i + 1 < rest.size(); ++i)
    if (rest[i] == "--fps") {
      fps = float(number(rest, i, "--fps"));
      rest.erase(rest.begin() + long(i) - 1, rest.begin() + long(i) + 1);
      break;
    }
  tdct::MeshSequence seq = tdct::gltf::read_obj_mesh(files[0]);
  seq.frame_count = uint32_t(files.size());
  for (size_t f = 1; f < files.size(); ++f) {
    tdct::MeshSequence frame = tdct::gltf::read_obj_mesh(files[f]);
    if (frame.vertex_count != seq.vertex_count || frame.triangles != seq.triangles)
      throw ConvertError(kExitBadInput, files[f] + ": connectivity differs from " + files[0]);
    seq.positions.insert(seq.positions.end(), frame.positions.begin(), frame.positions.end());
  }
  bool quiet = false, no_compress = false;
  CompressOptions options = parse_compress_options(rest, 4, &quiet, &no_compress);
  const std::string& out = args[3];
  if (no_compress) {
    write_morph_sequence(seq, out, fps);
    if (!quiet) std::printf("wrote %s: %zu frames x %u vertices\n", out.c_str(), files.size(), seq.vertex_count);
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
  if (!quiet) print_summary(report);
  return kExitOk;
}

int import_pc2(const std::vector<std::string>& args) {
  if (args.size() < 5) usage_error("import-pc2 needs FILE.pc2, BASE.obj and OUT");
  ImportPc2Options options;
  std::vector<std::string> rest(args.begin(), args.end());
  for (size_t i = 5; i < rest.size(); ++i)
    if (rest[i] == "--fps") {
      options.fps = float(number(rest, i, "--fps"));
      if (!(options.fps > 0)) usage_error("--fps must be positive");
      rest.erase(rest.begin() + long(i) - 1, rest.begin() + long(i) + 1);
      break;
    }
  bool quiet = false, no_compress = false;
  options.compression = parse_compress_options(rest, 5, &quiet, &no_compress);
  options.compress = !no_compress;
  const ImportPc2Report report = import_pc2_file(args[2], args[3], args[4], options);
  if (!quiet) {
    std::printf("read %s: %u samples x %u points, %.4g..%.4g s at %g fps\n", args[2].c_str(), report.frames,
                report.vertices, report.first_time, report.last_time, double(options.fps));
    if (options.compress) print_summary(report.compression);
    else std::printf("wrote %s\n", args[4].c_str());
  }
  return kExitOk;
}

int run(const std::vector<std::string>& args) {
  if (args.size() < 2 || args[1] == "--help" || args[1] == "-h" || args[1] == "help") {
    std::fputs(kUsage, args.size() < 2 ? stderr : stdout);
    return args.size() < 2 ? kExitUsage : kExitOk;
  }
  const std::string& command = args[1];
  if (command == "compress") {
    if (args.size() < 4) usage_error("compress needs IN and OUT");
    bool quiet = false;
    CompressOptions options = parse_compress_options(args, 4, &quiet, nullptr);
    CompressReport report = compress_file(args[2], args[3], options);
    if (!quiet) print_summary(report);
    else for (const auto& w : report.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    return kExitOk;
  }
  if (command == "decompress") {
    if (args.size() < 4) usage_error("decompress needs IN and OUT");
    DecompressOptions options;
    for (size_t i = 4; i < args.size(); ++i) {
      if (args[i] == "--layers") options.max_layers = count(args, i, args[i], 1, 64);
      else if (args[i] == "--max-bytes") options.max_bytes = uint64_t(number(args, i, args[i]));
      else if (args[i] == "--lod") options.lod = count(args, i, args[i], 0, 16);
      else usage_error("unknown option " + args[i]);
    }
    DecompressReport report = decompress_file(args[2], args[3], options);
    std::printf("input %llu B -> output %llu B, %u primitives decoded\n", (unsigned long long)report.input_bytes,
                (unsigned long long)report.output_bytes, report.primitives_decoded);
    return kExitOk;
  }
  if (command == "info") {
    if (args.size() != 3) usage_error("info needs one FILE");
    std::fputs(describe_file(args[2]).c_str(), stdout);
    return kExitOk;
  }
  if (command == "import-obj") return import_obj(args);
  if (command == "import-pc2") return import_pc2(args);
  if (command == "compare") {
    if (args.size() < 4 || args.size() > 5 || (args.size() == 5 && args[4] != "--json"))
      usage_error("compare needs A and B, optionally --json");
    const tdct::compare::CompareReport report = tdct::compare::compare_files(args[2], args[3]);
    if (args.size() == 5) std::printf("%s\n", tdct::compare::to_json(report).dump(2).c_str());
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
