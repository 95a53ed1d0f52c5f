// gltf-tdct decompress / info: decode KHR_draco_mesh_compression and EXT_tdct_compression primitives back into
// plain accessors, or describe what a file holds.
#include <algorithm>
#include <cmath>
#include <map>
#include <cstring>
#include <sstream>

#include "gltf/accessor.h"
#include "gltf/document.h"
#include "gltf/gltf_constants.h"
#include "gltf_util.h"
#include "lod.h"
#include "tdct_decoder.h"
#include "tdct_format.h"
#include "tdct_header.h"
#include "tdct_gltf.h"

namespace tdct::gltf {
namespace {

using nlohmann::json;

const uint8_t* buffer_view_bytes(const Document& doc, int view, size_t* size) {
  const json& views = array_member(doc.json, "bufferViews");
  if (view < 0 || size_t(view) >= views.size()) throw ConvertError(kExitBadInput, "bufferView out of range");
  const json& v = views[size_t(view)];
  size_t buffer = v.value("buffer", size_t(0)), offset = v.value("byteOffset", size_t(0)),
         length = v.value("byteLength", size_t(0));
  if (buffer >= doc.buffers.size() || offset + length > doc.buffers[buffer].size() || offset + length < offset)
    throw ConvertError(kExitBadInput, "bufferView " + std::to_string(view) + " exceeds its buffer");
  *size = length;
  return doc.buffers[buffer].data() + offset;
}

// Replaces an accessor's content by float data in a new bufferView (keeps name and extras).
void fill_accessor(Document& doc, size_t accessor, const float* data, size_t count, int components, bool minmax) {
  json& a = doc.json["accessors"][accessor];
  make_dataless(a, count);
  a["bufferView"] = add_buffer_view(doc, data, count * components * sizeof(float));
  if (minmax) set_min_max(a, data, count, components);
}

void fill_indices(Document& doc, size_t accessor, const std::vector<uint32_t>& indices, uint32_t vertices) {
  json& a = doc.json["accessors"][accessor];
  const bool wide = vertices > 65535;
  make_dataless(a, indices.size(), wide ? component::kUnsignedInt : component::kUnsignedShort);
  if (wide) {
    a["bufferView"] = add_buffer_view(doc, indices.data(), indices.size() * 4);
  } else {
    std::vector<uint16_t> narrow(indices.begin(), indices.end());
    a["bufferView"] = add_buffer_view(doc, narrow.data(), narrow.size() * 2);
  }
}

void decode_draco_primitive(Document& doc, json& prim) {
  const json ext = prim["extensions"][kDracoExtensionName];
  size_t size = 0;
  const uint8_t* bytes = buffer_view_bytes(doc, ext.value("bufferView", -1), &size);
  DracoDecoded decoded;
  try {
    decoded = decode_draco(bytes, size);
  } catch (const Error& e) {
    throw ConvertError(kExitBadInput, std::string("KHR_draco_mesh_compression: ") + e.what());
  }
  for (const auto& a : object_member(ext, "attributes").items()) {
    if (!prim["attributes"].contains(a.key())) continue;
    int id = a.value().get<int>();
    if (!decoded.attributes_by_id.count(id)) throw ConvertError(kExitBadInput, "Draco attribute id missing");
    const size_t accessor = prim["attributes"][a.key()].get<size_t>();
    const int components = decoded.components_by_id[id];
    std::vector<float>& values = decoded.attributes_by_id[id];
    json& acc = doc.json["accessors"][accessor];
    const int weights_type = a.key().rfind("WEIGHTS_", 0) == 0 ? acc.value("componentType", component::kFloat) : component::kFloat;
    if (a.key().rfind("JOINTS_", 0) == 0) {
      std::vector<uint16_t> joints(values.begin(), values.end());
      make_dataless(acc, decoded.vertex_count, component::kUnsignedShort);
      acc["bufferView"] = add_buffer_view(doc, joints.data(), joints.size() * 2);
    } else if (weights_type == component::kUnsignedByte || weights_type == component::kUnsignedShort) {
      // unorm8 / unorm16 skin weights, coded as Draco integers: written back as the same normalized integers.
      const double maximum = weights_type == component::kUnsignedByte ? 255.0 : 65535.0;
      for (float v : values)
        if (!(v >= 0 && v <= maximum && v == std::floor(v)))
          throw ConvertError(kExitBadInput, "KHR_draco_mesh_compression: a skin weight is not a " +
                                                std::string(weights_type == component::kUnsignedByte ? "unorm8" : "unorm16") + " integer");
      make_dataless(acc, decoded.vertex_count, weights_type);
      acc["normalized"] = true;
      if (weights_type == component::kUnsignedByte) {
        std::vector<uint8_t> w(values.begin(), values.end());
        acc["bufferView"] = add_buffer_view(doc, w.data(), w.size());
      } else {
        std::vector<uint16_t> w(values.begin(), values.end());
        acc["bufferView"] = add_buffer_view(doc, w.data(), w.size() * 2);
      }
    } else {
      fill_accessor(doc, accessor, values.data(), decoded.vertex_count, components, a.key() == "POSITION");
    }
  }
  if (prim.contains("indices")) fill_indices(doc, prim["indices"].get<size_t>(), decoded.indices, decoded.vertex_count);
  prim["extensions"].erase(kDracoExtensionName);
}

// Keeps the vertices order[0 .. n-1] of every base attribute, in that order, and replaces the triangles by a
// level's (in base numbering, renumbered to the kept vertices).
void truncate_to_level(Document& doc, json& prim, const std::vector<uint32_t>& order, uint32_t n,
                       std::vector<uint32_t> indices) {
  std::vector<uint32_t> kept_index(order.size(), UINT32_MAX);
  for (uint32_t s = 0; s < n; ++s) kept_index[order[s]] = s;
  for (uint32_t& i : indices) {
    if (i >= kept_index.size() || kept_index[i] == UINT32_MAX)
      throw ConvertError(kExitBadInput, "EXT_tdct_compression.lod: level index out of its vertex range");
    i = kept_index[i];
  }
  for (const auto& a : prim["attributes"].items()) {
    const size_t accessor = a.value().get<size_t>();
    const int components = component_count(doc.json["accessors"][accessor]["type"].get<std::string>());
    const std::vector<float> all = read_accessor_floats(doc, int(accessor));
    if (all.size() != order.size() * components)
      throw ConvertError(kExitBadInput, "EXT_tdct_compression.lod: attribute " + a.key() + " count differs from the stream");
    std::vector<float> values(size_t(n) * components);
    for (uint32_t s = 0; s < n; ++s)
      for (int c = 0; c < components; ++c) values[size_t(s) * components + c] = all[size_t(order[s]) * components + c];
    if (a.key().rfind("JOINTS_", 0) == 0) {
      std::vector<uint16_t> joints(values.begin(), values.end());
      json& acc = doc.json["accessors"][accessor];
      make_dataless(acc, n, component::kUnsignedShort);
      acc["bufferView"] = add_buffer_view(doc, joints.data(), joints.size() * 2);
    } else {
      fill_accessor(doc, accessor, values.data(), n, components, a.key() == "POSITION");
    }
  }
  if (!prim.contains("indices")) throw ConvertError(kExitBadInput, "EXT_tdct_compression.lod: primitive has no indices");
  fill_indices(doc, prim["indices"].get<size_t>(), indices, n);
}

// The levels of detail of a primitive (EXT_tdct_compression.lod) and the stream's vertex order: the base order, or
// with the header flag kFlagLevelOrder the level order recomputed from the levels' index accessors.
struct PrimitiveLevels {
  std::vector<uint32_t> vertex_counts;  // coarse to fine (empty without lod)
  std::vector<int> accessors;           // index accessor per level
  std::vector<uint32_t> order;          // stream vertex -> base vertex
};

PrimitiveLevels read_levels(const Document& doc, const json& prim, const json& ext, uint32_t V, bool level_order_stream) {
  PrimitiveLevels out;
  if (ext.contains("lod")) {
    const json& counts = array_member(ext["lod"], "vertexCounts");
    const json& levels = array_member(ext["lod"], "indices");
    if (counts.empty() || counts.size() != levels.size())
      throw ConvertError(kExitBadInput, "EXT_tdct_compression.lod: vertexCounts and indices differ in length");
    for (size_t l = 0; l < counts.size(); ++l) {
      if (!counts[l].is_number_unsigned() || counts[l].get<uint64_t>() == 0 || counts[l].get<uint64_t>() > V ||
          (l > 0 && counts[l].get<uint64_t>() <= out.vertex_counts.back()) || !levels[l].is_number_integer() ||
          levels[l].get<int64_t>() < 0 || size_t(levels[l].get<int64_t>()) >= array_member(doc.json, "accessors").size())
        throw ConvertError(kExitBadInput, "EXT_tdct_compression.lod: invalid level " + std::to_string(l));
      out.vertex_counts.push_back(counts[l].get<uint32_t>());
      out.accessors.push_back(levels[l].get<int>());
    }
    if (out.vertex_counts.back() != V || !prim.contains("indices") || prim["indices"] != levels.back())
      throw ConvertError(kExitBadInput, "EXT_tdct_compression.lod: the finest level is not the whole primitive");
  }
  if (!level_order_stream) {
    for (uint32_t v = 0; v < V; ++v) out.order.push_back(v);
    return out;
  }
  if (out.accessors.empty())
    throw ConvertError(kExitBadInput, "EXT_tdct_compression: a level-order stream without lod");
  std::vector<std::vector<uint32_t>> coarse;
  for (size_t l = 0; l + 1 < out.accessors.size(); ++l) coarse.push_back(read_indices(doc, out.accessors[l]));
  LevelOrder o = level_order(coarse, V);
  if (o.vertex_counts != out.vertex_counts)
    throw ConvertError(kExitBadInput, "EXT_tdct_compression.lod: vertexCounts do not match the levels' indices");
  out.order = std::move(o.order);
  return out;
}

int channel_type_of(const std::string& name) {
  if (name == "POSITION") return TDCT_CHANNEL_POSITION;
  if (name == "NORMAL") return TDCT_CHANNEL_NORMAL;
  if (name == "TANGENT") return TDCT_CHANNEL_TANGENT;
  return -1;
}

// Decodes the motion of one primitive into its target accessors (after its base has been decoded).
void decode_tdct_primitive(Document& doc, json& prim, const DecompressOptions& options) {
  const json ext = prim["extensions"][kExtensionName];
  size_t size = 0;
  const uint8_t* bytes = buffer_view_bytes(doc, ext.value("bufferView", -1), &size);
  if (options.max_stream_bytes && options.max_stream_bytes < size) size = size_t(options.max_stream_bytes);
  tdct_stream_info info;
  int r = tdct_read_info(bytes, size, &info);
  if (r != TDCT_OK) throw ConvertError(kExitBadInput, std::string("EXT_tdct_compression stream: ") + tdct_result_string(r));
  const json channels = array_member(ext, "channels");
  const json frame_targets = array_member(ext, "frameTargets");
  const size_t target_count = array_member(prim, "targets").size();
  if (channels.size() != info.channel_count || frame_targets.size() + 1 != info.frame_count ||
      target_count + 1 != info.frame_count)
    throw ConvertError(kExitBadInput, "EXT_tdct_compression: channels/frameTargets do not match the stream");
  std::vector<char> seen(target_count, 0);
  for (const auto& t : frame_targets) {
    if (!t.is_number_integer() || t.get<int64_t>() < 0 || size_t(t.get<int64_t>()) >= target_count || seen[t.get<size_t>()])
      throw ConvertError(kExitBadInput, "EXT_tdct_compression: frameTargets is not a permutation of the targets");
    seen[t.get<size_t>()] = 1;
  }
  const uint32_t V = info.vertex_count, F = info.frame_count;
  const PrimitiveLevels levels = read_levels(doc, prim, ext, V, (bytes[7] & format::kFlagLevelOrder) != 0);
  // A coarser level of detail: its vertices are the first `n` of the stream, its triangles a level index accessor.
  uint32_t n = V;
  int level_indices = -1;
  if ((options.level || options.coarser_levels > 0) && !levels.vertex_counts.empty()) {
    const size_t count = levels.vertex_counts.size();
    // The spec numbers levels coarse to fine (0 = coarsest); coarser_levels counts down from the finest.
    const size_t level = options.level ? std::min<size_t>(*options.level, count - 1)
                         : options.coarser_levels >= count ? 0 : count - 1 - options.coarser_levels;
    n = levels.vertex_counts[level];
    level_indices = levels.accessors[level];
  }
  std::vector<std::vector<float>> base(info.channel_count), out(info.channel_count);
  std::vector<tdct_channel_buffers> io(info.channel_count);
  for (uint32_t c = 0; c < info.channel_count; ++c) {
    const std::string name = channels[c].get<std::string>();
    if (channel_type_of(name) != int(info.channel_type[c]))
      throw ConvertError(kExitBadInput, "EXT_tdct_compression: channel " + name + " does not match the stream");
    if (!prim["attributes"].contains(name)) throw ConvertError(kExitBadInput, "EXT_tdct_compression: no base " + name);
    std::vector<float> values = read_accessor_floats(doc, prim["attributes"][name].get<int>());
    const int components = name == "TANGENT" ? 4 : 3;
    if (values.size() != size_t(V) * components)
      throw ConvertError(kExitBadInput, "EXT_tdct_compression: stream vertex count differs from the base " + name);
    base[c].resize(size_t(V) * 3);  // in stream order
    for (uint32_t v = 0; v < V; ++v)
      for (int a = 0; a < 3; ++a) base[c][v * 3 + a] = values[size_t(levels.order[v]) * components + a];
    out[c].resize(size_t(F - 1) * n * 3);
    io[c] = {};
    io[c].base = base[c].data();
    io[c].output = out[c].data();
    io[c].output_size = out[c].size() * sizeof(float);
  }
  std::vector<uint8_t> scratch(size_t(info.scratch_size));
  tdct_decode_options o = {};
  o.first_frame = 1;
  o.frame_count = F - 1;
  o.max_layers = options.max_layers;
  o.output_deltas = 1;
  o.vertex_count = n;
  if (F > 1) {
    r = tdct_decode(bytes, size, &o, io.data(), info.channel_count, scratch.data(), scratch.size());
    if (r != TDCT_OK) throw ConvertError(kExitBadInput, std::string("EXT_tdct_compression stream: ") + tdct_result_string(r));
  }
  // A level keeps its vertices in stream order; the full mesh goes back to the base order.
  const bool scatter = n == V && levels.order.size() == V;
  std::vector<float> base_order(scatter ? size_t(V) * 3 : 0);
  for (uint32_t f = 1; f < F; ++f) {
    json& target = prim["targets"][frame_targets[f - 1].get<size_t>()];
    for (uint32_t c = 0; c < info.channel_count; ++c) {
      const std::string name = channels[c].get<std::string>();
      if (!target.contains(name)) continue;
      const float* values = out[c].data() + size_t(f - 1) * n * 3;
      if (scatter) {
        for (uint32_t s = 0; s < V; ++s)
          for (int a = 0; a < 3; ++a) base_order[size_t(levels.order[s]) * 3 + a] = values[size_t(s) * 3 + a];
        values = base_order.data();
      }
      fill_accessor(doc, target[name].get<size_t>(), values, n, 3, name == "POSITION");
      doc.json["accessors"][target[name].get<size_t>()]["type"] = "VEC3";
    }
  }
  if (level_indices >= 0) truncate_to_level(doc, prim, levels.order, n, read_indices(doc, level_indices));
  prim["extensions"].erase(kExtensionName);
}

void drop_empty_extensions(json& prim) {
  if (prim.contains("extensions") && prim["extensions"].empty()) prim.erase("extensions");
}

}  // namespace

uint32_t decode_extensions(Document& doc, const DecompressOptions& options) {
  uint32_t decoded = 0;
  if (options.level || options.coarser_levels > 0) remove_msft_lod(doc);  // a single level: the other levels' nodes go
  json no_meshes = json::array();
  json& meshes = doc.json.contains("meshes") && doc.json["meshes"].is_array() ? doc.json["meshes"] : no_meshes;
  for (size_t m = 0; m < meshes.size(); ++m) {
    json& mesh = meshes[m];
    if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array()) continue;
    for (size_t p = 0; p < mesh["primitives"].size(); ++p) {
      json& prim = mesh["primitives"][p];
      if (!prim.is_object() || !prim.contains("extensions")) continue;
      check_primitive_accessors(doc, prim, "meshes[" + std::to_string(m) + "].primitives[" + std::to_string(p) + "]");
      if (prim["extensions"].contains(kDracoExtensionName)) decode_draco_primitive(doc, prim);
      if (prim["extensions"].contains(kExtensionName)) {
        decode_tdct_primitive(doc, prim, options);
        ++decoded;
      }
      drop_empty_extensions(prim);
    }
  }
  decode_animation_tracks(doc);
  for (const char* list : {"extensionsUsed", "extensionsRequired"}) {
    remove_extension_name(doc.json, list, kExtensionName);
    remove_extension_name(doc.json, list, kDracoExtensionName);
  }
  compact(doc);
  return decoded;
}

DecompressReport decompress_file(const std::string& input, const std::string& output, const DecompressOptions& options) {
  DecompressReport report;
  Document doc = load_input(input);
  report.input_bytes = asset_size(input, doc);
  try {
    report.primitives_decoded = decode_extensions(doc, options);
  } catch (const ConvertError& e) {
    throw ConvertError(e.code, input + ": " + e.what());
  }
  save_output(doc, output, input);
  report.output_bytes = asset_size(output, load(output));
  return report;
}

std::string describe_file(const std::string& path) {
  Document doc = load_input(path);
  std::ostringstream s;
  s << path << ": " << file_size(path) << " bytes, " << array_member(doc.json, "meshes").size() << " meshes, "
    << array_member(doc.json, "animations").size() << " animations\n";
  uint64_t motion_total = 0, draco_total = 0;
  const json& meshes = array_member(doc.json, "meshes");
  // MSFT_lod level meshes share the POSITION accessor of the compressed primitive they draw a level of.
  std::map<json, std::string> compressed_positions;
  for (size_t m = 0; m < meshes.size(); ++m)
    for (size_t p = 0; p < array_member(meshes[m], "primitives").size(); ++p) {
      const json& prim = meshes[m]["primitives"][p];
      if (object_member(prim, "extensions").contains(kExtensionName) && object_member(prim, "attributes").contains("POSITION"))
        compressed_positions[prim["attributes"]["POSITION"]] = "meshes[" + std::to_string(m) + "].primitives[" + std::to_string(p) + "]";
    }
  for (size_t m = 0; m < meshes.size(); ++m)
    for (size_t p = 0; p < array_member(meshes[m], "primitives").size(); ++p) {
      const json& prim = meshes[m]["primitives"][p];
      s << "  meshes[" << m << "].primitives[" << p << "]: ";
      const json exts = object_member(prim, "extensions");
      const json& attributes = object_member(prim, "attributes");
      if (!exts.contains(kExtensionName) && attributes.contains("POSITION") &&
          compressed_positions.count(attributes["POSITION"]) && prim.contains("indices") &&
          prim["indices"].is_number_unsigned() && prim["indices"].get<size_t>() < array_member(doc.json, "accessors").size()) {
        const json& indices = array_member(doc.json, "accessors")[prim["indices"].get<size_t>()];
        s << "a level of detail of " << compressed_positions[attributes["POSITION"]] << " (same accessors), "
          << indices.value("count", size_t(0)) / 3 << " triangles\n";
        continue;
      }
      if (exts.contains(kDracoExtensionName)) {
        size_t size = 0;
        buffer_view_bytes(doc, exts[kDracoExtensionName].value("bufferView", -1), &size);
        draco_total += size;
        s << "Draco base " << size << " B; ";
      }
      if (!exts.contains(kExtensionName)) {
        s << array_member(prim, "targets").size() << " morph targets, not TDCT-compressed\n";
        continue;
      }
      size_t size = 0;
      const uint8_t* bytes = buffer_view_bytes(doc, exts[kExtensionName].value("bufferView", -1), &size);
      tdct_stream_info info;
      int r = tdct_read_info(bytes, size, &info);
      if (r != TDCT_OK) {
        s << "TDCT stream unreadable: " << tdct_result_string(r) << "\n";
        continue;
      }
      motion_total += size;
      const double vf = double(info.vertex_count) * double(info.frame_count);
      s << "TDCT v" << info.version_major << "." << info.version_minor << ", V=" << info.vertex_count
        << " F=" << info.frame_count << " K=" << info.cluster_count << " block=" << info.block_length
        << " channels=" << array_member(exts[kExtensionName], "channels").dump() << " layers=" << info.layer_count;
      // Format 2.0's vertex ranges (independent substreams: parallel entropy decoding, levels of detail that
      // read only theirs), by their first vertices.
      format::Header header;
      if (parse_header(bytes, size, header) == TDCT_OK && header.ranged()) {
        s << " ranges=" << header.range_count << " (first vertices";
        for (uint32_t range = 0; range < header.range_count; ++range) s << (range ? ", " : " ") << header.range_begin(range);
        s << ")";
      }
      // Format 2.1: the channels whose residuals are on a coded temporal basis instead of the DCT.
      if (parse_header(bytes, size, header) == TDCT_OK)
        for (uint32_t c = 0; c < header.channel_count; ++c)
          if (header.coded_basis(c)) s << " coded-basis channel " << c;
      s << ", stream " << size << " B, " << 8.0 * double(size) / vf << " bpfv (motion)";
      if (exts[kExtensionName].contains("quality")) {
        const json& q = exts[kExtensionName]["quality"];
        double diag = q.value("bboxDiagonal", 0.0);
        if (diag > 0)
          s << ", stored quality: rmse " << 100.0 * q.value("rmse", 0.0) / diag << " %, max "
            << 100.0 * q.value("maxError", 0.0) / diag << " % of the bbox diagonal";
      }
      if (exts[kExtensionName].contains("lod"))
        s << ", levels of detail V = " << array_member(exts[kExtensionName]["lod"], "vertexCounts").dump()
          << ((bytes[7] & format::kFlagLevelOrder) ? " (stream in level order)" : "");
      s << "\n";
    }
  s << describe_animation_tracks(doc);
  uint64_t tracks_total = 0;
  for (const json& animation : array_member(doc.json, "animations")) {
    const json& ext = object_member(object_member(animation, "extensions"), kExtensionName);
    size_t size = 0;
    if (!ext.empty() && ext.contains("bufferView") && ext["bufferView"].is_number_integer()) {
      buffer_view_bytes(doc, ext["bufferView"].get<int>(), &size);
      tracks_total += size;
    }
  }
  s << "  total: TDCT tracks " << tracks_total << " B, TDCT motion " << motion_total << " B, Draco base " << draco_total << " B\n";
  return s.str();
}

}  // namespace tdct::gltf
