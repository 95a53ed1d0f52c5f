// libFuzzer target over the compress path: a .glb or .gltf (the loader looks at the content) goes through
// tdct::gltf::compress_file (load + validation, scene evaluation, motion and keyed-track encoding, Draco, the
// output's reload), then the output through decode_extensions. Errors the CLI reports as bad or unsupported input
// (ConvertError, tdct::gltf::Error) are expected; anything else the sanitizers or libFuzzer see is a finding.
//
// Structure-aware mutations (LLVMFuzzerCustomMutator): a GLB input is split into its JSON and BIN chunks; the JSON
// is parsed and one value changed the way hostile files do (an index or count off by one or huge, an array entry
// removed or repeated, a key dropped, an enum string swapped for another valid one), or the BIN chunk's bytes
// mutated, then the container is rebuilt with correct chunk lengths, so most mutants get past the container and
// the JSON parser into the validation and the codec. One in eight mutations is a plain byte mutation.
// Seeds: tests/fuzz/must_fail_gltf (valid/ and every malformed case) and tests/fuzz/corpus/gltf_compress.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gltf/document.h"
#include "tdct_gltf.h"

extern "C" size_t LLVMFuzzerMutate(uint8_t* data, size_t size, size_t max_size);

namespace {

using nlohmann::json;

std::string g_dir;
bool g_strict = false;

constexpr uint32_t kGlbMagic = 0x46546C67, kChunkJson = 0x4E4F534A, kChunkBin = 0x004E4942;

uint32_t read_u32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

void append_u32(std::vector<uint8_t>& out, uint32_t v) {
  const auto* p = reinterpret_cast<const uint8_t*>(&v);
  out.insert(out.end(), p, p + 4);
}

// The JSON text and BIN bytes of a well-formed GLB, or the whole input as JSON text.
bool split(const uint8_t* data, size_t size, std::string& text, std::vector<uint8_t>& bin, bool& glb) {
  glb = size >= 20 && read_u32(data) == kGlbMagic;
  if (!glb) {
    text.assign(reinterpret_cast<const char*>(data), size);
    return true;
  }
  const size_t json_length = read_u32(data + 12);
  if (read_u32(data + 16) != kChunkJson || json_length > size - 20) return false;
  text.assign(reinterpret_cast<const char*>(data + 20), json_length);
  const size_t bin_at = 20 + json_length;
  if (size - bin_at >= 8 && read_u32(data + bin_at + 4) == kChunkBin) {
    const size_t bin_length = std::min<size_t>(read_u32(data + bin_at), size - bin_at - 8);
    bin.assign(data + bin_at + 8, data + bin_at + 8 + bin_length);
  }
  return true;
}

std::vector<uint8_t> join(const std::string& text, const std::vector<uint8_t>& bin, bool glb) {
  if (!glb) return std::vector<uint8_t>(text.begin(), text.end());
  std::vector<uint8_t> json_chunk(text.begin(), text.end()), bin_chunk(bin);
  while (json_chunk.size() % 4) json_chunk.push_back(' ');
  while (bin_chunk.size() % 4) bin_chunk.push_back(0);
  std::vector<uint8_t> out;
  append_u32(out, kGlbMagic);
  append_u32(out, 2);
  append_u32(out, uint32_t(12 + 8 + json_chunk.size() + (bin_chunk.empty() ? 0 : 8 + bin_chunk.size())));
  append_u32(out, uint32_t(json_chunk.size()));
  append_u32(out, kChunkJson);
  out.insert(out.end(), json_chunk.begin(), json_chunk.end());
  if (!bin_chunk.empty()) {
    append_u32(out, uint32_t(bin_chunk.size()));
    append_u32(out, kChunkBin);
    out.insert(out.end(), bin_chunk.begin(), bin_chunk.end());
  }
  return out;
}

// Every value of the document, parents before children, collected with an explicit stack.
std::vector<json*> all_values(json& root) {
  std::vector<json*> values, stack{&root};
  while (!stack.empty()) {
    json* v = stack.back();
    stack.pop_back();
    values.push_back(v);
    if (v->is_object() || v->is_array())
      for (auto& child : *v) stack.push_back(&child);
  }
  return values;
}

// One structural change to one value.
void mutate_json(json& root, std::mt19937& rng) {
  std::vector<json*> values = all_values(root);
  json& v = *values[rng() % values.size()];
  static const char* kStrings[] = {"LINEAR", "STEP", "CUBICSPLINE", "translation", "rotation", "scale", "weights",
                                   "SCALAR", "VEC2", "VEC3", "VEC4", "MAT4", "2.0", "3.0", "2.1", "POSITION",
                                   "NORMAL", "JOINTS_0", "WEIGHTS_0", "../outside.bin", "EXT_tdct_compression"};
  if (v.is_number()) {
    // Bounded first, so that the conversion and n + 1, 2 n cannot overflow (undefined behaviour UBSan reports).
    const double d = v.is_number_integer() ? double(v.get<int64_t>()) : v.get<double>();
    const int64_t n = std::isfinite(d) && std::fabs(d) < 1e15 ? int64_t(d) : 0;
    const int64_t choices[] = {n + 1, n - 1, 0, 1, -1, 2 * n, n / 2, 65535, 1 << 24, int64_t(1) << 31, 5120 + int64_t(rng() % 7)};
    if (rng() % 8 == 0) v = std::ldexp(double(rng() % 1000) - 500.0, int(rng() % 40) - 20);
    else v = choices[rng() % (sizeof choices / sizeof choices[0])];
  } else if (v.is_string()) {
    v = kStrings[rng() % (sizeof kStrings / sizeof kStrings[0])];
  } else if (v.is_array() && !v.empty()) {
    const size_t i = rng() % v.size();
    switch (rng() % 3) {
      case 0: v.erase(i); break;
      case 1: v.push_back(v[i]); break;
      default: std::swap(v[i], v[rng() % v.size()]); break;
    }
  } else if (v.is_object() && !v.empty()) {
    auto it = v.begin();
    std::advance(it, long(rng() % v.size()));
    if (rng() % 2) v.erase(it);
    else it.value() = json::array({0});
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  char pattern[] = "/tmp/fuzz_gltf_compress.XXXXXX";
  if (!mkdtemp(pattern)) std::abort();
  g_dir = pattern;
  const char* strict = std::getenv("TDCT_FUZZ_STRICT");
  g_strict = strict && std::string(strict) == "1";
  std::atexit([] { std::filesystem::remove_all(g_dir); });
  // Reads stay inside the temp dir; data-less accessors may claim at most 64x the input (plus 4 MiB), so every
  // input runs in well under the time limit (the documented default allows 1024x).
  tdct::gltf::ReadPolicy policy;
  policy.root = g_dir;
  policy.unbacked_bytes_per_source_byte = 64;
  policy.unbacked_floor_bytes = uint64_t(4) << 20;
  tdct::gltf::set_read_policy(policy);
  return 0;
}

extern "C" size_t LLVMFuzzerCustomMutator(uint8_t* data, size_t size, size_t max_size, unsigned int seed) {
  std::mt19937 rng(seed);
  std::string text;
  std::vector<uint8_t> bin;
  bool glb = false;
  if (rng() % 8 == 0 || !split(data, size, text, bin, glb)) return LLVMFuzzerMutate(data, size, max_size);
  if (glb && !bin.empty() && rng() % 4 == 0) {
    const size_t old_size = bin.size();
    bin.resize(old_size + 64);
    bin.resize(LLVMFuzzerMutate(bin.data(), old_size, bin.size()));
  } else {
    json doc = json::parse(text, nullptr, false);
    if (doc.is_discarded() || (!doc.is_object() && !doc.is_array())) return LLVMFuzzerMutate(data, size, max_size);
    const int changes = 1 + int(rng() % 3);
    for (int i = 0; i < changes; ++i) mutate_json(doc, rng);
    text = doc.dump();
  }
  const std::vector<uint8_t> out = join(text, bin, glb);
  if (out.size() > max_size) return LLVMFuzzerMutate(data, size, max_size);
  std::memcpy(data, out.data(), out.size());
  return out.size();
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string input = g_dir + "/in.glb", output = g_dir + "/out.glb";
  {
    std::ofstream out(input, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  }
  tdct::gltf::CompressOptions options;
  // A fixed step and no K / block search: one encode per primitive keeps each input fast.
  options.codec.auto_tune = false;
  options.codec.step_mode = tdct::StepMode::Fixed;
  options.codec.clusters = 4;
  options.lod_levels = (size % 3 == 0) ? 2 : 1;  // the levels-of-detail path on a third of the inputs
  try {
    tdct::gltf::compress_file(input, output, options);
    tdct::gltf::Document doc = tdct::gltf::load(output);
    tdct::gltf::decode_extensions(doc);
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
