// The stream corpora as a regular test: every file under must_fail/ is rejected with an error code, every file
// under corpus/stream/ and corpus/tracks/ (the fuzzers' seeds: real encoder output) decodes. Each file is
// decoded as its stream type says (tdct_stream_type): mesh motion or keyed tracks.
// Usage: check_stream_corpus MUST_FAIL_DIR MUST_DECODE_DIR...
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "stream_fuzz_decode.h"

namespace fs = std::filesystem;

namespace {

std::vector<uint8_t> read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Returns the number of files that did not behave; `count` receives how many were checked.
int check_dir(const fs::path& dir, bool must_decode, int* count) {
  int failures = 0;
  *count = 0;
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_regular_file() && entry.path().filename().string()[0] != '.') files.push_back(entry.path());
  for (const auto& path : files) {
    std::vector<uint8_t> bytes = read_file(path);
    int result = TDCT_OK;
    tdct_fuzz::Outcome outcome = tdct_fuzz::decode_any(bytes.data(), bytes.size(), &result);
    bool decoded = outcome == tdct_fuzz::Outcome::kDecoded;
    bool ok = must_decode ? decoded : !decoded && outcome != tdct_fuzz::Outcome::kTooLarge;
    const int type = tdct_stream_type(bytes.data(), bytes.size());
    std::printf("%s %s (%s): %s\n", ok ? "ok  " : "FAIL", path.filename().c_str(),
                type == TDCT_STREAM_KEYED_TRACKS ? "tracks" : type == TDCT_STREAM_MESH_MOTION ? "mesh" : "?",
                tdct_result_string(result));
    failures += !ok;
    ++*count;
  }
  return failures;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s MUST_FAIL_DIR MUST_DECODE_DIR...\n", argv[0]);
    return 2;
  }
  int failing = 0, decoding = 0;
  int failures = check_dir(argv[1], false, &failing);
  if (failing == 0) {
    std::fprintf(stderr, "empty corpus directory %s\n", argv[1]);
    return 1;
  }
  for (int i = 2; i < argc; ++i) {
    int count = 0;
    failures += check_dir(argv[i], true, &count);
    if (count == 0) {
      std::fprintf(stderr, "empty corpus directory %s\n", argv[i]);
      return 1;
    }
    decoding += count;
  }
  std::printf("%d must-fail and %d must-decode streams, %d unexpected\n", failing, decoding, failures);
  return failures ? 1 : 0;
}
