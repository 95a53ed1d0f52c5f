#include "import_pc2.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "gltf/json_number.h"
#include "gltf/morph_sequence_writer.h"
#include "gltf_util.h"
#include "tdct_format.h"

namespace tdct::gltf {
namespace {

namespace fs = std::filesystem;

constexpr char kSignature[12] = {'P', 'O', 'I', 'N', 'T', 'C', 'A', 'C', 'H', 'E', '2', '\0'};
constexpr uint64_t kHeaderBytes = 32;

int32_t read_i32(const unsigned char* p) {
  const uint32_t u = uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
  int32_t v;
  std::memcpy(&v, &u, 4);
  return v;
}

float read_f32(const unsigned char* p) {
  const uint32_t u = uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
  float v;
  std::memcpy(&v, &u, 4);
  return v;
}

[[noreturn]] void bad(const std::string& path, const std::string& what) {
  throw ConvertError(kExitBadInput, path + ": " + what);
}

bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  return fs::exists(a, ec) && fs::exists(b, ec) && fs::equivalent(a, b, ec);
}

}  // namespace

Pc2Cache read_pc2(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) bad(path, "cannot open");
  std::error_code ec;
  const uint64_t size = fs::file_size(path, ec);
  if (ec) bad(path, "cannot read the file size: " + ec.message());
  unsigned char header[kHeaderBytes];
  if (size < kHeaderBytes || !in.read(reinterpret_cast<char*>(header), kHeaderBytes))
    bad(path, "truncated PC2 header (" + std::to_string(size) + " bytes, a header has 32)");
  if (std::memcmp(header, kSignature, sizeof kSignature) != 0) bad(path, "not a PC2 file (no \"POINTCACHE2\" signature)");
  const int32_t version = read_i32(header + 12), points = read_i32(header + 16), samples = read_i32(header + 28);
  Pc2Cache cache;
  cache.start_frame = read_f32(header + 20);
  cache.sample_rate = read_f32(header + 24);
  if (version != 1) bad(path, "PC2 version " + std::to_string(version) + " is not supported (only 1)");
  if (points <= 0) bad(path, "PC2 numPoints " + std::to_string(points) + " is not positive");
  if (samples <= 0) bad(path, "PC2 numSamples " + std::to_string(samples) + " is not positive");
  if (!std::isfinite(cache.start_frame)) bad(path, "PC2 startFrame is not finite");
  if (!(cache.sample_rate > 0) || !std::isfinite(cache.sample_rate)) bad(path, "PC2 sampleRate must be positive and finite");
  // Both counts are < 2^31, so the product fits in 64 bits; check it against the real size before allocating.
  const uint64_t expected = kHeaderBytes + uint64_t(points) * uint64_t(samples) * 12;
  if (size < expected)
    bad(path, "truncated: the header promises " + std::to_string(samples) + " samples x " + std::to_string(points) +
                  " points (" + std::to_string(expected) + " bytes), the file has " + std::to_string(size));
  if (size > expected)
    bad(path, std::to_string(size - expected) + " bytes after the " + std::to_string(samples) + " x " +
                  std::to_string(points) + " points the header declares");
  if (uint64_t(samples) >= format::kMaxFrames) bad(path, std::to_string(samples) + " samples: more than a TDCT stream holds");
  cache.points = uint32_t(points);
  cache.samples = uint32_t(samples);
  const size_t floats = size_t(points) * size_t(samples) * 3;
  std::vector<unsigned char> bytes(floats * 4);
  if (!in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(bytes.size()))) bad(path, "read error");
  cache.positions.resize(floats);
  for (size_t i = 0; i < floats; ++i) {
    cache.positions[i] = read_f32(&bytes[i * 4]);
    if (!std::isfinite(cache.positions[i]))
      bad(path, "sample " + std::to_string(i / (size_t(points) * 3)) + ", point " + std::to_string(i / 3 % size_t(points)) +
                    " is not finite");
  }
  return cache;
}

tdct::MeshSequence read_obj_mesh(const std::string& path) {
  std::ifstream in(path);
  if (!in) bad(path, "cannot open");
  tdct::MeshSequence m;
  std::string line;
  size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag == "v") {
      float x, y, z;
      if (!(s >> x >> y >> z) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
        bad(path, std::to_string(line_number) + ": bad vertex");
      m.positions.insert(m.positions.end(), {x, y, z});
    } else if (tag == "f") {
      std::vector<uint32_t> face;
      std::string corner;
      const long vertices = long(m.positions.size() / 3);
      while (s >> corner) {
        char* end = nullptr;
        long index = std::strtol(corner.c_str(), &end, 10);
        if (end == corner.c_str()) bad(path, std::to_string(line_number) + ": bad face corner " + corner);
        if (index < 0) index = vertices + index + 1;
        if (index < 1 || index > vertices) bad(path, std::to_string(line_number) + ": face index out of range");
        face.push_back(uint32_t(index - 1));
      }
      if (face.size() < 3) bad(path, std::to_string(line_number) + ": a face needs 3 corners");
      for (size_t k = 2; k < face.size(); ++k) m.triangles.insert(m.triangles.end(), {face[0], face[k - 1], face[k]});
    }
  }
  m.vertex_count = uint32_t(m.positions.size() / 3);
  m.frame_count = 1;
  if (m.vertex_count == 0) bad(path, "no vertices");
  if (m.triangles.empty()) bad(path, "no faces");
  return m;
}

ImportPc2Report import_pc2_file(const std::string& pc2, const std::string& obj, const std::string& output,
                                const ImportPc2Options& options) {
  if (!(options.fps > 0) || !std::isfinite(options.fps)) throw ConvertError(kExitUsage, "--fps must be positive");
  if (same_file(output, pc2) || same_file(output, obj))
    throw ConvertError(kExitOutputFailed, output + ": refusing to write over an input");
  const tdct::MeshSequence mesh = read_obj_mesh(obj);
  const Pc2Cache cache = read_pc2(pc2);
  if (cache.points != mesh.vertex_count)
    throw ConvertError(kExitBadInput, pc2 + ": " + std::to_string(cache.points) + " points, but " + obj + " has " +
                                          std::to_string(mesh.vertex_count) + " vertices (v lines)");
  std::vector<float> times(cache.samples);
  for (uint32_t i = 0; i < cache.samples; ++i) {
    times[i] = float((double(cache.start_frame) + double(i) * cache.sample_rate) / options.fps);
    if (!std::isfinite(times[i]) || (i > 0 && !(times[i] > times[i - 1])))
      throw ConvertError(kExitBadInput, pc2 + ": sample times are not increasing in float32 (startFrame " +
                                            std::to_string(cache.start_frame) + ", sampleRate " +
                                            std::to_string(cache.sample_rate) + ")");
  }

  tdct::MeshSequence sequence;
  sequence.vertex_count = mesh.vertex_count;
  sequence.frame_count = cache.samples;
  sequence.triangles = mesh.triangles;
  sequence.positions = cache.positions;
  Document doc;
  try {
    doc = build_morph_sequence_document(sequence, options.fps);
  } catch (const Error& e) {
    throw ConvertError(kExitBadInput, pc2 + ": " + e.what());
  }
  // The writer keys frame k at k / fps; PC2 samples start at startFrame and are sampleRate frames apart, so the
  // key times are rewritten in place (same count, same accessor).
  if (doc.json.contains("animations")) {
    nlohmann::json& accessor = doc.json["accessors"][doc.json["animations"][0]["samplers"][0]["input"].get<size_t>()];
    const nlohmann::json& view = doc.json["bufferViews"][accessor["bufferView"].get<size_t>()];
    const size_t offset = view.value("byteOffset", size_t(0)) + accessor.value("byteOffset", size_t(0));
    std::vector<uint8_t>& buffer = doc.buffers[view.value("buffer", size_t(0))];
    if (accessor["count"].get<size_t>() != times.size() || offset + times.size() * 4 > buffer.size())
      throw ConvertError(kExitOutputFailed, "internal: unexpected key-frame writer layout");
    std::memcpy(buffer.data() + offset, times.data(), times.size() * 4);
    accessor["min"] = float_array_json(&times.front(), 1);
    accessor["max"] = float_array_json(&times.back(), 1);
  }

  ImportPc2Report report;
  report.vertices = sequence.vertex_count;
  report.frames = sequence.frame_count;
  report.first_time = times.front();
  report.last_time = times.back();
  if (!options.compress) {
    save_output(doc, output, pc2);
    return report;
  }
  report.compression = compress_built_document(doc, pc2, output, options.compression);
  std::error_code ec;
  report.compression.input_bytes = fs::file_size(pc2, ec) + fs::file_size(obj, ec);
  return report;
}

}  // namespace tdct::gltf
