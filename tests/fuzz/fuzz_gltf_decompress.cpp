// libFuzzer target: arbitrary bytes as a .glb (or .gltf: the loader looks at the content) through
// tdct::gltf::decompress_file, which has no in-memory entry point, so each input goes through a temp file.
// Errors the CLI reports as a bad input (ConvertError, tdct::gltf::Error) are expected. Other exceptions are what
// the CLI's last-resort handler catches; set TDCT_FUZZ_STRICT=1 to have them reported as crashes.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "gltf/document.h"
#include "tdct_gltf.h"

namespace {

std::string g_dir;
bool g_strict = false;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  char pattern[] = "/tmp/fuzz_gltf_decompress.XXXXXX";
  if (!mkdtemp(pattern)) std::abort();
  g_dir = pattern;
  const char* strict = std::getenv("TDCT_FUZZ_STRICT");
  g_strict = strict && std::string(strict) == "1";
  std::atexit([] { std::filesystem::remove_all(g_dir); });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string input = g_dir + "/in.glb", output = g_dir + "/out.glb";
  {
    std::ofstream out(input, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  }
  try {
    tdct::gltf::decompress_file(input, output, tdct::gltf::DecompressOptions());
  } catch (const tdct::gltf::ConvertError&) {
  } catch (const tdct::gltf::Error&) {
  } catch (const std::exception& e) {
    if (g_strict) {
      std::fprintf(stderr, "unexpected exception: %s\n", e.what());
      std::abort();
    }
  }
  std::error_code ec;
  std::filesystem::remove(output, ec);
  return 0;
}
