// tdct_bench_encode: how long `gltf-tdct compress` takes, end to end and per stage, next to gltfpack.
//
// Inputs: ../shared/corpus/classic/cow.glb and horse-gallop.glb (skipped with a message when absent) and a
// generated animation of the paper's Dance size (testgen articulated-limbs, 7061 V x 201 F target) written as a
// morph-target .glb. For each input and preset (default, paper):
//  - end to end: the gltf-tdct binary (--tdct) run as a process, load to written file, median wall time of --runs
//    runs, and vertex-frames per second (V = Draco points of the compressed primitives, F = frames, METRICS.md);
//  - the same with -j 1 (one thread), whose output must equal the all-threads output byte for byte;
//  - with --baseline OLD_BINARY, an older gltf-tdct in the same run: its time and whether its bytes are equal;
//  - gltfpack -cc -af 0 (--gltfpack, tests/bench/competitors/install.sh), same input, same run;
//  - the stages (in process, compress_file's CompressReport::stages): median of --runs runs each.
// Writes the table to --out (tests/bench/results/encode.md) with the command line; prints it always.
// Exit status 1 when a run fails or -j 1 bytes differ (and with --baseline, when its bytes differ).
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench_common.h"
#include "common/allocator.h"
#include "gltf/document.h"
#include "gltf/morph_sequence_writer.h"
#include "tdct_gltf.h"
#include "testgen/animation_generator.h"

extern char** environ;

namespace {

using tdct_bench::format_string;
using tdct_bench::median;
using Clock = std::chrono::steady_clock;

struct Options {
  std::string tdct = TDCT_BENCH_CLI;
  std::string baseline;
  std::string gltfpack = TDCT_BENCH_GLTFPACK;
  std::string corpus = TDCT_BENCH_CORPUS_DIR;
  std::string work = (std::filesystem::temp_directory_path() / "tdct_bench_encode").string();
  std::string out;
  int runs = 5;
  bool quick = false;
  bool stages_only = false;  // no processes: the in-process stage table alone
  unsigned threads = 0;      // in-process thread count (0 = every core)
  uint32_t vertices = 7061, frames = 201;
};

[[noreturn]] void usage(const std::string& message) {
  std::fprintf(stderr,
               "%s\nusage: tdct_bench_encode [--tdct BIN] [--baseline OLD_BIN] [--gltfpack BIN] [--runs N] [--corpus DIR]\n"
               "                         [--work DIR] [--out FILE.md] [--quick] [--stages-only] [--threads N]\n"
               "  --stages-only  skip the process runs (end to end, -j 1, baseline, gltfpack): stages only\n"
               "  --threads N    threads of the in-process stage runs (default 0 = every core)\n"
               "  --quick  smoke run: a 1500 V x 40 F generated animation only, 1 run, no gltfpack\n",
               message.c_str());
  std::exit(2);
}

struct ProcessTime {
  double wall = -1, cpu = -1;  // negative: the run failed
};

// Runs a program with its output discarded; returns its wall time and CPU time (user + system, all threads).
ProcessTime run_process(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  const auto start = Clock::now();
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return {};
  int status = 0;
  struct rusage usage = {};
  if (wait4(pid, &status, 0, &usage) != pid) return {};
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return {};
  auto s = [](const timeval& t) { return double(t.tv_sec) + 1e-6 * double(t.tv_usec); };
  return {seconds, s(usage.ru_utime) + s(usage.ru_stime)};
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string sha256(const std::string& path) {
  std::string command = "sha256sum '" + path + "'";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return "?";
  char buffer[128] = {0};
  const bool ok = std::fgets(buffer, sizeof buffer, pipe) != nullptr;
  pclose(pipe);
  return ok ? std::string(buffer).substr(0, 64) : "?";
}

// Median wall and CPU time of `runs` runs (negative if any failed).
ProcessTime timed(const std::vector<std::string>& args, int runs) {
  std::vector<double> wall, cpu;
  for (int r = 0; r < runs; ++r) {
    const ProcessTime t = run_process(args);
    if (t.wall < 0) return {};
    wall.push_back(t.wall);
    cpu.push_back(t.cpu);
  }
  return {median(wall), median(cpu)};
}

struct Input {
  std::string name, path;
};

}  // namespace

int main(int argc, char** argv) {
  tdct::tune_allocator();  // as gltf-tdct does, so that the in-process stages are timed as the program runs them
  Options o;
  std::vector<std::string> args(argv + 1, argv + argc);
  for (size_t i = 0; i < args.size(); ++i) {
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) usage(args[i] + " needs a value");
      return args[++i];
    };
    const std::string& a = args[i];
    if (a == "--tdct") o.tdct = value();
    else if (a == "--baseline") o.baseline = value();
    else if (a == "--gltfpack") o.gltfpack = value();
    else if (a == "--corpus") o.corpus = value();
    else if (a == "--work") o.work = value();
    else if (a == "--out") o.out = value();
    else if (a == "--runs") o.runs = std::max(1, std::atoi(value().c_str()));
    else if (a == "--quick") o.quick = true;
    else if (a == "--stages-only") o.stages_only = true;
    else if (a == "--threads") o.threads = unsigned(std::atoi(value().c_str()));
    else usage("unknown option " + a);
  }
  if (o.quick) {
    o.runs = 1;
    o.vertices = 1500;
    o.frames = 40;
    o.gltfpack.clear();
  }
  std::filesystem::create_directories(o.work);
  const bool have_gltfpack = !o.gltfpack.empty() && access(o.gltfpack.c_str(), X_OK) == 0;

  std::vector<Input> inputs;
  tdct_bench::Report report;
  if (!o.quick)
    for (const char* stem : {"cow", "horse-gallop"}) {
      const std::filesystem::path p = std::filesystem::path(o.corpus) / "classic" / (std::string(stem) + ".glb");
      if (std::filesystem::exists(p))
        inputs.push_back({stem, p.string()});
      else
        std::fprintf(stderr, "skipping %s: not found at %s\n", stem, p.string().c_str());
    }
  {
    tdct::testgen::GeneratorOptions g;
    g.kind = tdct::testgen::Kind::ArticulatedLimbs;
    g.target_vertices = o.vertices;
    g.frames = o.frames;
    const std::string path = (std::filesystem::path(o.work) / "generated.glb").string();
    tdct::gltf::write_morph_sequence(tdct::testgen::generate(g), path);
    inputs.push_back({format_string("generated %s %u x %u", tdct::testgen::kind_name(g.kind), o.vertices, o.frames), path});
  }

  std::string command = "tdct_bench_encode";
  for (const std::string& a : args) command += " " + a;
  report.line("# Encode speed: gltf-tdct compress end to end and per stage, next to gltfpack");
  report.line();
  report.line("Command: `" + command + "` (binary " + o.tdct + (o.baseline.empty() ? "" : ", baseline " + o.baseline) + ")");
  report.line(format_string("Machine: %s, %u hardware threads; load average at start %s. Median of %d runs.",
                            tdct_bench::cpu_model().c_str(), std::thread::hardware_concurrency(),
                            tdct_bench::load_average().c_str(), o.runs));
  report.line();
  report.line("End to end = the process `gltf-tdct compress IN OUT [--preset paper]` from start to exit (load, tracks, "
              "Draco, encode, measure, write). M vf/s = V x F / 1e6 / seconds, V = Draco points of the compressed "
              "primitives, F = frames. -j 1 = one thread; its output must be the same bytes. gltfpack = npm gltfpack "
              "`-cc -af 0` (node start-up included), same input, same run. CPU s = user + system time of the process, "
              "all its threads (wait4, median of the runs): less sensitive than wall time to other work on the machine, "
              "which the load average shows; the baseline runs with all threads, so compare its CPU s with ours at all "
              "threads.");
  report.line();
  report.line("| input | preset | V x F | all threads s | M vf/s | all threads CPU s | -j 1 s | M vf/s (-j 1) | -j 1 CPU s | M vf per CPU s | same bytes -j 1 | " +
              std::string(o.baseline.empty() ? "" : "baseline s | baseline CPU s | baseline bytes equal | ") +
              "gltfpack s | ours / gltfpack | sha256 (first 16) |");
  report.line(std::string("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|") + (o.baseline.empty() ? "" : "---:|---:|---|") + "---:|---:|---|");

  bool ok = true;
  std::map<std::string, tdct::gltf::CompressStages> stage_rows;
  std::vector<std::string> stage_names;
  for (const Input& in : inputs) {
    double gltfpack_seconds = -1;
    if (have_gltfpack && !o.stages_only) {
      const std::string out = (std::filesystem::path(o.work) / "gltfpack.glb").string();
      gltfpack_seconds = timed({o.gltfpack, "-cc", "-af", "0", "-i", in.path, "-o", out}, o.runs).wall;
    }
    for (const char* preset : {"default", "paper"}) {
      const std::string out = (std::filesystem::path(o.work) / (std::string("out_") + preset + ".glb")).string();
      const std::string out1 = (std::filesystem::path(o.work) / (std::string("out_j1_") + preset + ".glb")).string();
      const std::string out_base = (std::filesystem::path(o.work) / (std::string("out_base_") + preset + ".glb")).string();
      std::vector<std::string> cmd{o.tdct, "compress", in.path, out, "--preset", preset, "--quiet"};
      double all = 0, all_cpu = 0, one = 0, one_cpu = 0;
      std::vector<std::string> cmd1 = cmd;
      cmd1[3] = out1;
      cmd1.insert(cmd1.end(), {"-j", "1"});
      if (!o.stages_only) {
        const ProcessTime t = timed(cmd, o.runs);
        all = t.wall;
        all_cpu = t.cpu;
        const ProcessTime t1 = timed(cmd1, o.runs);
        one = t1.wall;
        one_cpu = t1.cpu;
      }
      double base = -1, base_cpu = -1;
      bool base_equal = false;
      if (!o.baseline.empty() && !o.stages_only) {
        // The baseline may predate options after the positional arguments and -j.
        const ProcessTime t = timed({o.baseline, "compress", in.path, out_base, "--preset", preset, "--quiet"}, o.runs);
        base = t.wall;
        base_cpu = t.cpu;
        base_equal = base >= 0 && file_bytes(out_base) == file_bytes(out);
        ok &= base_equal;
      }
      const bool same = o.stages_only || (all >= 0 && one >= 0 && file_bytes(out) == file_bytes(out1));
      ok &= same && all >= 0 && one >= 0;

      // Stages, in process.
      tdct::gltf::CompressOptions options;
      tdct::preset_by_name(preset, &options.codec);
      options.threads = o.threads;
      std::vector<tdct::gltf::CompressReport> reports;
      double vf = 0;
      try {
        for (int r = 0; r < o.runs; ++r)
          reports.push_back(tdct::gltf::compress_file(in.path, (std::filesystem::path(o.work) / "inproc.glb").string(), options));
        for (const tdct::gltf::PrimitiveReport& p : reports.front().primitives)
          if (p.compressed) vf += double(p.vertices) * p.frames;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", in.name.c_str(), e.what());
        ok = false;
        continue;
      }
      auto stage_median = [&](const std::function<double(const tdct::gltf::CompressStages&)>& get) {
        std::vector<double> v;
        for (const auto& r : reports) v.push_back(get(r.stages));
        return median(v);
      };
      tdct::gltf::CompressStages m;
      m.load = stage_median([](const auto& s) { return s.load; });
      m.tracks = stage_median([](const auto& s) { return s.tracks; });
      m.draco = stage_median([](const auto& s) { return s.draco; });
      m.sequence = stage_median([](const auto& s) { return s.sequence; });
      m.encoder.features = stage_median([](const auto& s) { return s.encoder.features; });
      m.encoder.segmentation = stage_median([](const auto& s) { return s.encoder.segmentation; });
      m.encoder.prediction = stage_median([](const auto& s) { return s.encoder.prediction; });
      m.encoder.search = stage_median([](const auto& s) { return s.encoder.search; });
      m.encoder.rate_control = stage_median([](const auto& s) { return s.encoder.rate_control; });
      m.encoder.measure = stage_median([](const auto& s) { return s.encoder.measure; });
      m.measure = stage_median([](const auto& s) { return s.measure; });
      m.write = stage_median([](const auto& s) { return s.write; });
      const std::string row_name = in.name + " / " + preset;
      stage_rows[row_name] = m;
      stage_names.push_back(row_name);

      const uint32_t frames = reports.front().primitives.empty() ? 0 : reports.front().primitives.front().frames;
      std::string line = format_string("| %s | %s | %.0f x %u | %.3f | %.2f | %.3f | %.3f | %.2f | %.3f | %.2f | %s | ",
                                       in.name.c_str(), preset, frames ? vf / frames : 0.0, frames, all, vf / 1e6 / all,
                                       all_cpu, one, vf / 1e6 / one, one_cpu, vf / 1e6 / one_cpu, same ? "yes" : "**NO**");
      if (!o.baseline.empty())
        line += format_string("%.3f | %.3f | %s | ", base, base_cpu, base_equal ? "yes" : "**NO**");
      line += gltfpack_seconds > 0 ? format_string("%.3f | %.2f | ", gltfpack_seconds, all / gltfpack_seconds) : "- | - | ";
      line += sha256(out).substr(0, 16) + " |";
      report.line(line);
    }
  }

  report.line();
  report.line(std::string("Stages (seconds, in process, ") +
              (o.threads == 0 ? std::string("all threads") : format_string("%u thread(s)", o.threads)) +
              "; CompressReport::stages, median per stage). load: read and parse; "
              "tracks: keyed-track coding and its vertex-error control; draco: read the primitive, Draco encode + decode; "
              "sequence: frames in point order; features: k-ring affine fits; segmentation: k-means + refinement for "
              "every K tried; prediction: cluster maps, residuals, DCT for every candidate; search: each candidate's step "
              "bound and coded size; rate: final step, coefficient prediction, secant steps, layer merging (of which "
              "decode: the error of the rate-control trials and layer prefixes reconstructed from the quantised values, and "
              "the one runtime decode of the kept stream); measure: the converter's error and JSON; write: compact, save, "
              "size. Share = stage / sum of stages. Stages that run as tasks on several threads at once (segmentation, "
              "prediction and search of the default preset's candidates) add up their "
              "threads' time, so the sum can exceed the wall time.");
  report.line();
  report.line("| input / preset | load | tracks | draco | sequence | features | segmentation | prediction | search | rate (decode) | measure | write | sum |");
  report.line("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
  for (const std::string& name : stage_names) {
    const tdct::gltf::CompressStages& s = stage_rows[name];
    const double parts[] = {s.load, s.tracks, s.draco, s.sequence, s.encoder.features, s.encoder.segmentation,
                            s.encoder.prediction, s.encoder.search, s.encoder.rate_control, s.measure, s.write};
    double sum = 0;
    for (double p : parts) sum += p;
    std::string line = "| " + name + " |";
    for (size_t i = 0; i < sizeof parts / sizeof parts[0]; ++i) {
      line += format_string(" %.3f (%.0f %%)", parts[i], sum > 0 ? 100 * parts[i] / sum : 0.0);
      if (i == 8) line += format_string(" (%.3f)", s.encoder.measure);
      line += " |";
    }
    line += format_string(" %.3f |", sum);
    report.line(line);
  }
  if (!o.out.empty()) {
    std::ofstream f(o.out);
    f << report.text();
    if (!f) {
      std::fprintf(stderr, "cannot write %s\n", o.out.c_str());
      return 1;
    }
  }
  if (!ok) std::fprintf(stderr, "FAILED: a run failed or outputs differ (see the table)\n");
  return ok ? 0 : 1;
}
