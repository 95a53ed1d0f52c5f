// tdct-animgen: writes a generated test animation to a .tdseq file, or as a morph-target key-frame .glb (the form of
// the classic corpus files) that any glTF tool can read: the benchmarks compare other tools on it.
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "gltf/morph_sequence_writer.h"
#include "testgen/animation_generator.h"
#include "testgen/sequence_file.h"

namespace {

using tdct::testgen::GeneratorOptions;

void print_usage(std::FILE* stream) {
  std::fprintf(stream,
               "Usage: tdct-animgen --kind K --vertices N --frames F --seed S --out FILE.tdseq|FILE.glb\n"
               "\n"
               "Generates a deterministic synthetic mesh animation (30 fps, frame 0 = rest pose).\n"
               "  --kind K       one of:");
  for (tdct::testgen::Kind kind : tdct::testgen::all_kinds()) std::fprintf(stream, " %s", tdct::testgen::kind_name(kind));
  std::fprintf(stream,
               "\n"
               "  --vertices N   approximate vertex count, %u..%u (the result is within 10%%)\n"
               "  --frames F     frame count, 1..%u\n"
               "  --seed S       unsigned 64-bit seed (default 1)\n"
               "  --out FILE     output file: .tdseq (raw sequence format), or .glb (one morph target per frame after the\n"
               "                 first, shown by a STEP weights animation at 30 fps)\n"
               "  --help         show this text\n",
               tdct::testgen::kMinTargetVertices, tdct::testgen::kMaxTargetVertices, tdct::testgen::kMaxFrames);
}

[[noreturn]] void fail_usage(const std::string& message) {
  std::fprintf(stderr, "tdct-animgen: %s\n\n", message.c_str());
  print_usage(stderr);
  std::exit(2);
}

uint64_t parse_unsigned(const std::string& flag, const std::string& text, uint64_t max) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos)
    fail_usage(flag + " expects an unsigned integer, got '" + text + "'");
  errno = 0;
  const unsigned long long value = std::strtoull(text.c_str(), nullptr, 10);
  if (errno == ERANGE || value > max) fail_usage(flag + " value " + text + " is too large");
  return value;
}

}  // namespace

int main(int argc, char** argv) {
  GeneratorOptions options;
  bool have_kind = false, have_vertices = false, have_frames = false;
  std::string out_path;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      print_usage(stdout);
      return 0;
    }
    if (i + 1 >= argc) fail_usage("missing value after " + flag);
    const std::string value = argv[++i];
    if (flag == "--kind") {
      if (!tdct::testgen::parse_kind(value, &options.kind)) fail_usage("unknown kind '" + value + "'");
      have_kind = true;
    } else if (flag == "--vertices") {
      options.target_vertices = uint32_t(parse_unsigned(flag, value, UINT32_MAX));
      have_vertices = true;
    } else if (flag == "--frames") {
      options.frames = uint32_t(parse_unsigned(flag, value, UINT32_MAX));
      have_frames = true;
    } else if (flag == "--seed") {
      options.seed = parse_unsigned(flag, value, UINT64_MAX);
    } else if (flag == "--out") {
      out_path = value;
    } else {
      fail_usage("unknown option " + flag);
    }
  }
  if (!have_kind || !have_vertices || !have_frames || out_path.empty())
    fail_usage("--kind, --vertices, --frames and --out are required");

  try {
    const auto start = std::chrono::steady_clock::now();
    const tdct::MeshSequence sequence = tdct::testgen::generate(options);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const bool glb = out_path.size() >= 4 && out_path.compare(out_path.size() - 4, 4, ".glb") == 0;
    if (glb)
      tdct::gltf::write_morph_sequence(sequence, out_path, 30);
    else
      tdct::testgen::write_sequence_file(sequence, out_path);
    std::printf("%s: %s, %u vertices, %u frames, %zu triangles, seed %llu (generated in %.3f s)\n", out_path.c_str(),
                tdct::testgen::kind_name(options.kind), sequence.vertex_count, sequence.frame_count,
                sequence.triangles.size() / 3, static_cast<unsigned long long>(options.seed), seconds);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tdct-animgen: %s\n", e.what());
    return 1;
  }
  return 0;
}
