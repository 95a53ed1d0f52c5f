// Several threads decode the same streams at once, each into its own buffers, and every result is bit-identical to
// the frozen golden output: the decoder keeps no hidden shared state (tdct_decoder.h: "allocates nothing"). Each
// motion-stream decode also splits its reconstruction into jobs run on threads of their own
// (tdct_decode_parallel). .ci/run builds this program under ThreadSanitizer, which fails the run on any data race;
// the plain build runs it through ctest (decode_threads).
//   test_decode_threads GOLDEN_DIR
// Depends on the decoder library only (no encoder), so the ThreadSanitizer build compiles little.
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "tdct_decoder.h"

namespace {

constexpr int kThreads = 4;
constexpr int kRounds = 3;
constexpr uint32_t kJobs = 3;

std::vector<uint8_t> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

// Runs every job on its own thread and joins them (tdct_run_jobs_function).
void run_on_threads(void*, tdct_job_function job, void* context, uint32_t count) {
  std::vector<std::thread> threads;
  for (uint32_t i = 0; i < count; ++i) threads.emplace_back(job, context, i);
  for (std::thread& t : threads) t.join();
}

// One full decode of the mesh motion stream into fresh buffers; returns the positions of every frame.
bool decode_motion(const std::vector<uint8_t>& stream, const float* base, bool parallel, std::vector<float>& out) {
  tdct_stream_info info;
  if (tdct_read_info(stream.data(), stream.size(), &info) != TDCT_OK) return false;
  out.assign(size_t(info.vertex_count) * info.frame_count * 3, 0.0f);
  tdct_channel_buffers io = {};
  io.base = base;
  io.output = out.data();
  io.output_size = out.size() * sizeof(float);
  if (!parallel) {
    std::vector<uint8_t> scratch(size_t(info.scratch_size));
    return tdct_decode(stream.data(), stream.size(), nullptr, &io, 1, scratch.data(), scratch.size()) == TDCT_OK;
  }
  std::vector<uint8_t> scratch(size_t(info.scratch_size + (kJobs - 1) * TDCT_JOB_SCRATCH_BYTES(info.block_length)));
  const tdct_parallel_options options = {kJobs, run_on_threads, nullptr};
  return tdct_decode_parallel(stream.data(), stream.size(), nullptr, &io, 1, scratch.data(), scratch.size(), &options) ==
         TDCT_OK;
}

// One full decode of the keyed-track stream; returns every track's floats, concatenated.
bool decode_tracks(const std::vector<uint8_t>& stream, std::vector<float>& out) {
  tdct_tracks_info info;
  if (tdct_read_tracks_info(stream.data(), stream.size(), &info) != TDCT_OK) return false;
  std::vector<tdct_track_info> tracks(info.track_count);
  if (tdct_read_track_infos(stream.data(), stream.size(), tracks.data(), info.track_count) != TDCT_OK) return false;
  out.assign(size_t(info.value_count), 0.0f);
  std::vector<float*> outputs;
  std::vector<size_t> sizes;
  size_t offset = 0;
  for (const tdct_track_info& t : tracks) {
    outputs.push_back(out.data() + offset);
    sizes.push_back(size_t(t.value_count) * sizeof(float));
    offset += size_t(t.value_count);
  }
  std::vector<uint8_t> scratch(size_t(info.scratch_size));
  return tdct_decode_tracks(stream.data(), stream.size(), outputs.data(), sizes.data(), info.track_count,
                            scratch.data(), scratch.size()) == TDCT_OK;
}

bool same_bits(const std::vector<float>& a, const std::vector<uint8_t>& expected) {
  return a.size() * sizeof(float) == expected.size() && std::memcmp(a.data(), expected.data(), expected.size()) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: test_decode_threads GOLDEN_DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  // Both frozen motion streams: format 1.0 (entropy decoding serial) and 2.0 (three vertex ranges, entropy decoding
  // split over the jobs too).
  const char* motion_names[2] = {"golden_v1_0_grid", "golden_v2_0_grid"};
  std::vector<uint8_t> motions[2], motions_expected[2];
  std::vector<float> bases[2];
  for (int m = 0; m < 2; ++m) {
    motions[m] = read_file(dir + "/" + motion_names[m] + ".tdct");
    motions_expected[m] = read_file(dir + "/" + motion_names[m] + ".f32");
  }
  const std::vector<uint8_t> tracks = read_file(dir + "/golden_v1_0_tracks.tdct");
  const std::vector<uint8_t> tracks_expected = read_file(dir + "/golden_v1_0_tracks.f32");
  for (int m = 0; m < 2; ++m) {
    if (motions[m].empty() || motions_expected[m].empty()) {
      std::fprintf(stderr, "missing golden files in %s\n", dir.c_str());
      return 1;
    }
    // Frame 0 of the frozen output is the base the decoder was given (frame 0 carries no coefficients).
    tdct_stream_info info;
    if (tdct_read_info(motions[m].data(), motions[m].size(), &info) != TDCT_OK) return 1;
    bases[m].resize(size_t(info.vertex_count) * 3);
    if (motions_expected[m].size() < bases[m].size() * sizeof(float)) return 1;
    std::memcpy(bases[m].data(), motions_expected[m].data(), bases[m].size() * sizeof(float));
  }
  if (tracks.empty() || tracks_expected.empty()) {
    std::fprintf(stderr, "missing golden files in %s\n", dir.c_str());
    return 1;
  }

  // Every thread decodes the streams kRounds times, alternating serial and job-parallel motion decodes, into
  // buffers of its own, while the others do the same: the streams and the bases are shared, read-only.
  std::vector<int> failures(kThreads, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      for (int round = 0; round < kRounds; ++round) {
        std::vector<float> positions, values;
        for (int m = 0; m < 2; ++m)
          if (!decode_motion(motions[m], bases[m].data(), (round + t) % 2 == 0, positions) ||
              !same_bits(positions, motions_expected[m]))
            ++failures[size_t(t)];
        if (!decode_tracks(tracks, values) || !same_bits(values, tracks_expected)) ++failures[size_t(t)];
      }
    });
  for (std::thread& t : threads) t.join();
  int total = 0;
  for (int t = 0; t < kThreads; ++t) {
    if (failures[size_t(t)]) std::fprintf(stderr, "thread %d: %d decodes differ from the golden output\n", t, failures[size_t(t)]);
    total += failures[size_t(t)];
  }
  std::printf("decode_threads: %d threads x %d rounds x 3 streams (%u jobs per parallel decode): %s\n", kThreads, kRounds,
              kJobs, total ? "MISMATCH" : "all bit-identical to the golden output");
  return total ? 1 : 0;
}
