#include "gltf/morph_sequence_writer.h"

#include <cmath>

#include "gltf/accessor.h"
#include "gltf/json_util.h"

namespace tdct::gltf {
namespace {

using nlohmann::json;

constexpr int kTriangles = 4;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

// Tags the accessor's bufferView with its GPU buffer target, as the corpus files do (the
// glTF-Validator hints BUFFER_VIEW_TARGET_MISSING otherwise).
int with_target(Document& doc, int accessor, int target) {
  doc.json["bufferViews"][doc.json["accessors"][accessor]["bufferView"].get<size_t>()]["target"] = target;
  return accessor;
}

void check_sequence(const tdct::MeshSequence& s) {
  if (s.vertex_count == 0 || s.frame_count == 0)
    throw Error("morph sequence: no vertices or no frames");
  if (s.positions.size() != size_t(s.frame_count) * s.vertex_count * 3)
    throw Error("morph sequence: positions hold " + std::to_string(s.positions.size()) + " floats, expected " +
                std::to_string(size_t(s.frame_count) * s.vertex_count * 3));
  if (s.triangles.empty() || s.triangles.size() % 3)
    throw Error("morph sequence: the triangle list is empty or not a multiple of 3");
  for (uint32_t index : s.triangles)
    if (index >= s.vertex_count) throw Error("morph sequence: triangle index out of range");
}

// Area-weighted vertex normals of frame 0; vertices on no (or only degenerate) faces get +Z so
// every normal is unit length, as the glTF-Validator expects.
std::vector<float> vertex_normals(const tdct::MeshSequence& s) {
  std::vector<double> sum(size_t(s.vertex_count) * 3, 0.0);
  const float* p = s.frame(0);
  for (size_t t = 0; t < s.triangles.size(); t += 3) {
    const uint32_t a = s.triangles[t], b = s.triangles[t + 1], c = s.triangles[t + 2];
    double e1[3], e2[3];
    for (int k = 0; k < 3; ++k) {
      e1[k] = double(p[b * 3 + k]) - p[a * 3 + k];
      e2[k] = double(p[c * 3 + k]) - p[a * 3 + k];
    }
    const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    for (uint32_t v : {a, b, c})
      for (int k = 0; k < 3; ++k) sum[v * 3 + k] += n[k];
  }
  std::vector<float> normals(sum.size());
  for (size_t v = 0; v < s.vertex_count; ++v) {
    const double* n = &sum[v * 3];
    const double length = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int k = 0; k < 3; ++k)
      normals[v * 3 + k] = length > 0 ? float(n[k] / length) : (k == 2 ? 1.0f : 0.0f);
  }
  return normals;
}

}  // namespace

Document build_morph_sequence_document(const tdct::MeshSequence& s, float fps) {
  check_sequence(s);
  if (!(fps > 0) || !std::isfinite(fps)) throw Error("morph sequence: fps must be positive");
  Document doc;
  doc.json = {{"asset", {{"version", "2.0"}, {"generator", "gltf-tdct"}}},
              {"scene", 0},
              {"scenes", json::array({{{"nodes", {0}}}})},
              {"nodes", json::array({{{"mesh", 0}}})},
              {"materials", json::array({{{"doubleSided", true},
                                          {"pbrMetallicRoughness", {{"baseColorFactor", {0.8, 0.8, 0.8, 1.0}}}}}})}};

  const size_t vertex_floats = size_t(s.vertex_count) * 3;
  json primitive = {{"mode", kTriangles}, {"material", 0}};
  primitive["attributes"]["POSITION"] =
      with_target(doc, add_float_accessor(doc, s.frame(0), s.vertex_count, "VEC3", true, true), kArrayBuffer);
  const std::vector<float> normals = vertex_normals(s);
  primitive["attributes"]["NORMAL"] =
      with_target(doc, add_float_accessor(doc, normals.data(), s.vertex_count, "VEC3", true, false), kArrayBuffer);
  primitive["indices"] =
      with_target(doc, add_index_accessor(doc, s.triangles.data(), s.triangles.size()), kElementArrayBuffer);

  const uint32_t target_count = s.frame_count - 1;
  json mesh = json::object();
  if (target_count > 0) {
    json targets = json::array();
    json names = json::array();
    std::vector<float> delta(vertex_floats);
    for (uint32_t t = 1; t <= target_count; ++t) {
      for (size_t i = 0; i < vertex_floats; ++i) delta[i] = s.frame(t)[i] - s.frame(0)[i];
      const int target = add_float_accessor(doc, delta.data(), s.vertex_count, "VEC3", true, true);
      targets.push_back({{"POSITION", with_target(doc, target, kArrayBuffer)}});
      names.push_back("f" + std::to_string(t));
    }
    primitive["targets"] = std::move(targets);
    mesh["weights"] = std::vector<double>(target_count, 0.0);
    mesh["extras"]["targetNames"] = std::move(names);

    std::vector<float> times(s.frame_count);
    for (uint32_t k = 0; k < s.frame_count; ++k) times[k] = float(k) / fps;
    std::vector<float> weights(size_t(s.frame_count) * target_count, 0.0f);
    for (uint32_t k = 1; k < s.frame_count; ++k) weights[size_t(k) * target_count + (k - 1)] = 1.0f;
    const int input = add_float_accessor(doc, times.data(), times.size(), "SCALAR", true, true);
    const int output = add_float_accessor(doc, weights.data(), weights.size(), "SCALAR", true, false);
    doc.json["animations"] = json::array(
        {{{"name", "frames"},
          {"samplers", json::array({{{"input", input}, {"output", output}, {"interpolation", "STEP"}}})},
          {"channels", json::array({{{"sampler", 0}, {"target", {{"node", 0}, {"path", "weights"}}}}})}}});
  }
  mesh["primitives"] = json::array({std::move(primitive)});
  doc.json["meshes"] = json::array({std::move(mesh)});
  return doc;
}

void write_morph_sequence(const tdct::MeshSequence& sequence, const std::string& path, float fps) {
  save(build_morph_sequence_document(sequence, fps), path);
}

tdct::MeshSequence read_morph_sequence(const Document& doc, int mesh, int primitive) {
  const std::string where = "meshes[" + std::to_string(mesh) + "].primitives[" + std::to_string(primitive) + "]";
  if (mesh < 0 || primitive < 0) throw Error(where + " does not exist");
  const json& mesh_json = detail::get_item(doc.json, "meshes", uint64_t(mesh), where);
  const json& prim = detail::get_item(mesh_json, "primitives", uint64_t(primitive), where);
  if (detail::get_uint_or(prim, "mode", kTriangles, where) != kTriangles)
    throw Error(where + ": only triangle lists (mode 4) are supported");
  const auto attributes = prim.find("attributes");
  if (attributes == prim.end() || !attributes->contains("POSITION")) throw Error(where + ": no POSITION");

  const std::vector<float> base = read_accessor_floats(doc, int(detail::get_uint(*attributes, "POSITION", where)));
  const auto count = static_cast<uint32_t>(base.size() / 3);
  const json targets = prim.value("targets", json::array());

  tdct::MeshSequence s;
  s.vertex_count = count;
  s.frame_count = uint32_t(targets.size() + 1);
  s.positions.reserve(base.size() * s.frame_count);
  s.positions.insert(s.positions.end(), base.begin(), base.end());
  for (size_t t = 0; t < targets.size(); ++t) {
    std::vector<float> frame = base;
    if (targets[t].contains("POSITION")) {
      const std::vector<float> delta =
          read_accessor_floats(doc, int(detail::get_uint(targets[t], "POSITION", where + ".targets")));
      if (delta.size() != base.size()) throw Error(where + ": target " + std::to_string(t) + " count differs");
      for (size_t i = 0; i < frame.size(); ++i) frame[i] += delta[i];
    }
    s.positions.insert(s.positions.end(), frame.begin(), frame.end());
  }
  if (prim.contains("indices")) {
    s.triangles = read_indices(doc, int(detail::get_uint(prim, "indices", where)));
    for (uint32_t index : s.triangles)
      if (index >= count) throw Error(where + ": index " + std::to_string(index) + " out of range");
  } else {
    s.triangles.resize(count);
    for (uint32_t v = 0; v < count; ++v) s.triangles[v] = v;
  }
  if (s.triangles.size() % 3) throw Error(where + ": index count is not a multiple of 3");
  return s;
}

}  // namespace tdct::gltf
