// example_loader: how an engine loads a gltf-tdct file and poses its morph-target animation at a time t.
//
// Two paths, both printing the same summary per morph-target primitive (vertex count, number of targets, the
// active weights at t and the bounding box of the morphed positions at t, in the mesh's local space):
//
//   default  The engine uses this project's glTF layer: tdct::gltf::load(), then tdct::gltf::decode_extensions()
//            turns every KHR_draco_mesh_compression and EXT_tdct_compression primitive into plain accessors, and
//            everything after that is ordinary glTF (read_accessor_floats on POSITION and the target POSITIONs).
//   --raw    The engine has its own glTF parser and only links the runtime decoder (tdct_decoder.h, C API): it finds
//            primitive.extensions.EXT_tdct_compression, takes the stream's bufferView bytes, calls tdct_read_info()
//            and tdct_decode() with buffers it allocated itself (scratch of info.scratch_size; frames 1..F-1 as
//            deltas, output_deltas = 1) and maps stream frame f to target frameTargets[f - 1]. (Here the JSON and
//            the buffers still come from tdct::gltf::load(), standing in for the engine's parser; nothing decodes
//            the extension for it.) The base mesh must then be plain accessors: --raw needs a file compressed
//            with `gltf-tdct compress ... --no-draco` (a Draco base needs a Draco decoder, e.g.
//            tdct::gltf::decode_draco(), which this example leaves to the default path).
//   --check-raw  Both paths on the same (--no-draco) file; exits 1 unless every primitive gets the same vertex and
//            target counts and weights, and bounding boxes equal within 1e-6 relative (|a - b| <= 1e-6 * the
//            largest of 1e-30, |a|, |b| and the box diagonal, per coordinate).
//
// The animation: the first animation with a channel of path "weights" targeting a node that instantiates the mesh
// (the first such node; without one, the mesh's default weights). Samplers LINEAR, STEP and CUBICSPLINE are
// evaluated as the glTF 2.0 spec says, clamped to the first / last key outside the keyed range. --time T (seconds)
// applies to every primitive; without it each primitive is posed at the middle of its animation's time range (the
// union of the input ranges of that animation's samplers).
//
// Exit status: 0 ok, 1 usage or a --check-raw mismatch, 2 invalid or unsupported input.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "gltf/accessor.h"
#include "gltf/document.h"
#include "tdct_decoder.h"
#include "tdct_gltf.h"

namespace {

using nlohmann::json;
using tdct::gltf::Document;

struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

const char* kRawNeedsNoDraco =
    "--raw needs a file whose base mesh is not Draco-compressed: compress it with "
    "`gltf-tdct compress IN OUT --no-draco` (or load it without --raw: decode_extensions() decodes Draco too)";

// ---------------------------------------------------------------------------------------------------------
// JSON helpers (an engine's parser would have its own)

const json& member(const json& j, const char* key) {
  static const json null_value;
  return j.is_object() && j.contains(key) ? j[key] : null_value;
}

int index_member(const json& j, const char* key) {
  const json& v = member(j, key);
  return v.is_number_integer() && v.get<int64_t>() >= 0 && v.get<int64_t>() < std::numeric_limits<int>::max()
             ? v.get<int>()
             : -1;
}

std::string name_of(const json& j) {
  const json& n = member(j, "name");
  return n.is_string() ? n.get<std::string>() : std::string();
}

std::vector<float> read_floats(const Document& doc, int accessor, size_t expected_components, const char* what) {
  if (accessor < 0 || size_t(accessor) >= member(doc.json, "accessors").size())
    throw InputError(std::string(what) + ": missing accessor");
  const json& a = doc.json["accessors"][size_t(accessor)];
  const size_t components = size_t(tdct::gltf::component_count(member(a, "type").is_string()
                                                                   ? a["type"].get<std::string>()
                                                                   : std::string()));
  if (expected_components && components != expected_components)
    throw InputError(std::string(what) + ": accessor " + std::to_string(accessor) + " has " +
                     std::to_string(components) + " components, expected " + std::to_string(expected_components));
  return tdct::gltf::read_accessor_floats(doc, accessor);
}

// ---------------------------------------------------------------------------------------------------------
// Animation: the weights at time t

struct Weights {
  std::vector<float> values;
  std::string source;  // what drove them, for the printout
  double time = 0;
  bool animated = false;
};

// glTF 2.0 sampler evaluation for a "weights" channel: `keys` input times, `out` the sampler output
// (keys * n values for LINEAR/STEP, keys * 3 * n for CUBICSPLINE: in-tangent, value, out-tangent).
std::vector<float> sample_weights(const std::vector<float>& keys, const std::vector<float>& out,
                                  const std::string& interpolation, size_t n, double t) {
  const bool cubic = interpolation == "CUBICSPLINE";
  const size_t per_key = cubic ? 3 * n : n;
  auto value = [&](size_t k, size_t i) { return double(out[k * per_key + (cubic ? n : 0) + i]); };
  std::vector<float> w(n, 0.0f);
  if (keys.empty()) return w;
  size_t k1 = size_t(std::upper_bound(keys.begin(), keys.end(), float(t)) - keys.begin());  // first key > t
  if (k1 == 0 || keys.size() == 1) {
    for (size_t i = 0; i < n; ++i) w[i] = float(value(0, i));
    return w;
  }
  if (k1 == keys.size()) {
    for (size_t i = 0; i < n; ++i) w[i] = float(value(keys.size() - 1, i));
    return w;
  }
  const size_t k0 = k1 - 1;
  const double t0 = keys[k0], t1 = keys[k1], dt = t1 - t0;
  const double s = dt > 0 ? (t - t0) / dt : 0.0;
  for (size_t i = 0; i < n; ++i) {
    double v;
    if (interpolation == "STEP") {
      v = value(k0, i);
    } else if (cubic) {
      const double p0 = value(k0, i), p1 = value(k1, i);
      const double m0 = dt * double(out[k0 * per_key + 2 * n + i]);  // out-tangent of k0
      const double m1 = dt * double(out[k1 * per_key + i]);          // in-tangent of k1
      const double s2 = s * s, s3 = s2 * s;
      v = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1;
    } else {  // LINEAR (the default)
      v = value(k0, i) + s * (value(k1, i) - value(k0, i));
    }
    w[i] = float(v);
  }
  return w;
}

Weights evaluate_weights(const Document& doc, int mesh_index, size_t target_count, std::optional<double> time) {
  const json& nodes = member(doc.json, "nodes");
  const json& animations = member(doc.json, "animations");
  std::vector<int> users;
  for (size_t n = 0; n < nodes.size(); ++n)
    if (index_member(nodes[n], "mesh") == mesh_index) users.push_back(int(n));

  Weights result;
  for (int node : users)
    for (size_t a = 0; a < animations.size(); ++a) {
      const json& channels = member(animations[a], "channels");
      const json& samplers = member(animations[a], "samplers");
      for (size_t c = 0; c < channels.size(); ++c) {
        const json& target = member(channels[c], "target");
        if (index_member(target, "node") != node || member(target, "path") != "weights") continue;
        const int s = index_member(channels[c], "sampler");
        if (s < 0 || size_t(s) >= samplers.size()) throw InputError("animation channel names a missing sampler");
        const json& sampler = samplers[size_t(s)];
        const std::string interpolation =
            member(sampler, "interpolation").is_string() ? sampler["interpolation"].get<std::string>() : "LINEAR";
        if (interpolation != "LINEAR" && interpolation != "STEP" && interpolation != "CUBICSPLINE")
          throw InputError("unknown sampler interpolation " + interpolation);
        const std::vector<float> keys = read_floats(doc, index_member(sampler, "input"), 1, "sampler input");
        const std::vector<float> out = read_floats(doc, index_member(sampler, "output"), 1, "sampler output");
        const size_t per_key = (interpolation == "CUBICSPLINE" ? 3 : 1) * target_count;
        if (keys.empty() || out.size() != keys.size() * per_key)
          throw InputError("weights sampler output does not hold " + std::to_string(per_key) + " values per key");
        for (size_t k = 1; k < keys.size(); ++k)
          if (!(keys[k] > keys[k - 1])) throw InputError("sampler input times are not strictly increasing");
        if (time) {
          result.time = *time;
        } else {  // the middle of the animation: the union of its samplers' input ranges
          double lo = keys.front(), hi = keys.back();
          for (const json& other : samplers) {
            const std::vector<float> in = read_floats(doc, index_member(other, "input"), 1, "sampler input");
            if (in.empty()) continue;
            lo = std::min(lo, double(*std::min_element(in.begin(), in.end())));
            hi = std::max(hi, double(*std::max_element(in.begin(), in.end())));
          }
          result.time = 0.5 * (lo + hi);
        }
        result.values = sample_weights(keys, out, interpolation, target_count, result.time);
        result.animated = true;
        char text[256];
        std::snprintf(text, sizeof text, "node %d \"%s\", animation %zu \"%s\" channel %zu (%s, %zu keys, %g..%g s)",
                      node, name_of(nodes[size_t(node)]).c_str(), a, name_of(animations[a]).c_str(), c,
                      interpolation.c_str(), keys.size(), double(keys.front()), double(keys.back()));
        result.source = text;
        return result;
      }
    }

  // Not animated: the node's weights, else the mesh's, else zeros.
  const json* defaults = nullptr;
  if (!users.empty() && member(nodes[size_t(users[0])], "weights").is_array()) {
    defaults = &nodes[size_t(users[0])]["weights"];
    result.source = "node " + std::to_string(users[0]) + " default weights (no weights animation)";
  } else if (member(doc.json["meshes"][size_t(mesh_index)], "weights").is_array()) {
    defaults = &doc.json["meshes"][size_t(mesh_index)]["weights"];
    result.source = "mesh default weights (no weights animation)";
  } else {
    result.source = "all zero (no weights animation, no default weights)";
  }
  result.values.assign(target_count, 0.0f);
  if (defaults)
    for (size_t i = 0; i < std::min(target_count, defaults->size()); ++i)
      if ((*defaults)[i].is_number()) result.values[i] = (*defaults)[i].get<float>();
  result.time = time.value_or(0.0);
  return result;
}

// ---------------------------------------------------------------------------------------------------------
// Morphing and the summary

struct PrimitiveSummary {
  int mesh = 0, primitive = 0;
  size_t vertices = 0, targets = 0;
  Weights weights;
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
};

// positions = base + sum_i w_i * delta_i (float arithmetic, as a CPU skinning/morph path would do).
void morph_bbox(const std::vector<float>& base, const std::vector<const float*>& deltas,
                const std::vector<float>& weights, PrimitiveSummary* s) {
  const size_t V = base.size() / 3;
  std::vector<float> p(base);
  for (size_t i = 0; i < deltas.size(); ++i) {
    const float w = weights[i];
    if (w == 0.0f || !deltas[i]) continue;
    const float* d = deltas[i];
    for (size_t k = 0; k < V * 3; ++k) p[k] += w * d[k];
  }
  for (int a = 0; a < 3; ++a) {
    s->lo[a] = std::numeric_limits<double>::infinity();
    s->hi[a] = -std::numeric_limits<double>::infinity();
  }
  for (size_t v = 0; v < V; ++v)
    for (int a = 0; a < 3; ++a) {
      s->lo[a] = std::min(s->lo[a], double(p[v * 3 + a]));
      s->hi[a] = std::max(s->hi[a], double(p[v * 3 + a]));
    }
}

void print_summary(const PrimitiveSummary& s, const char* path_name) {
  std::printf("mesh %d primitive %d [%s]: %zu vertices, %zu morph targets\n", s.mesh, s.primitive, path_name,
              s.vertices, s.targets);
  std::printf("  weights from %s\n", s.weights.source.c_str());
  std::printf("  t = %.6g s, active weights:", s.weights.time);
  size_t active = 0;
  for (size_t i = 0; i < s.weights.values.size(); ++i)
    if (s.weights.values[i] != 0.0f) {
      std::printf(" [%zu] %.6g", i, double(s.weights.values[i]));
      ++active;
    }
  std::printf(active ? " (%zu of %zu)\n" : " none (%zu of %zu)\n", active, s.weights.values.size());
  std::printf("  morphed bbox (mesh space): min (%.9g, %.9g, %.9g) max (%.9g, %.9g, %.9g)\n", s.lo[0], s.lo[1],
              s.lo[2], s.hi[0], s.hi[1], s.hi[2]);
}

// ---------------------------------------------------------------------------------------------------------
// Default path: decode_extensions(), then plain glTF

std::vector<PrimitiveSummary> load_with_decode_extensions(const std::string& path, std::optional<double> time) {
  Document doc = tdct::gltf::load(path);
  const uint32_t decoded = tdct::gltf::decode_extensions(doc);
  std::printf("%s: decode_extensions() decoded %u EXT_tdct_compression primitive(s)\n", path.c_str(), decoded);
  std::vector<PrimitiveSummary> out;
  const json& meshes = member(doc.json, "meshes");
  for (size_t m = 0; m < meshes.size(); ++m) {
    const json& prims = member(meshes[m], "primitives");
    for (size_t p = 0; p < prims.size(); ++p) {
      const json& targets = member(prims[p], "targets");
      if (!targets.is_array() || targets.empty()) continue;
      PrimitiveSummary s;
      s.mesh = int(m);
      s.primitive = int(p);
      const std::vector<float> base =
          read_floats(doc, index_member(member(prims[p], "attributes"), "POSITION"), 3, "POSITION");
      s.vertices = base.size() / 3;
      s.targets = targets.size();
      std::vector<std::vector<float>> deltas(targets.size());
      std::vector<const float*> views(targets.size(), nullptr);
      for (size_t t = 0; t < targets.size(); ++t) {
        if (index_member(targets[t], "POSITION") < 0) continue;  // a target without POSITION moves nothing
        deltas[t] = read_floats(doc, index_member(targets[t], "POSITION"), 3, "target POSITION");
        if (deltas[t].size() != base.size()) throw InputError("a target's POSITION count differs from the base");
        views[t] = deltas[t].data();
      }
      s.weights = evaluate_weights(doc, int(m), targets.size(), time);
      morph_bbox(base, views, s.weights.values, &s);
      out.push_back(std::move(s));
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------------------
// --raw path: the extension JSON, the stream bytes and the C API

const uint8_t* buffer_view_bytes(const Document& doc, int view, size_t* size) {
  const json& views = member(doc.json, "bufferViews");
  if (view < 0 || size_t(view) >= views.size()) throw InputError("EXT_tdct_compression.bufferView out of range");
  const json& v = views[size_t(view)];
  const size_t buffer = v.value("buffer", size_t(0)), offset = v.value("byteOffset", size_t(0)),
               length = v.value("byteLength", size_t(0));
  if (buffer >= doc.buffers.size() || offset + length < offset || offset + length > doc.buffers[buffer].size())
    throw InputError("EXT_tdct_compression bufferView exceeds its buffer");
  *size = length;
  return doc.buffers[buffer].data() + offset;
}

int channel_type_of(const std::string& name) {
  if (name == "POSITION") return TDCT_CHANNEL_POSITION;
  if (name == "NORMAL") return TDCT_CHANNEL_NORMAL;
  if (name == "TANGENT") return TDCT_CHANNEL_TANGENT;
  return -1;
}

// Keyed tracks: animations[i].extensions.EXT_tdct_compression names the sampler accessors its stream rebuilds.
// The engine decodes them with tdct_decode_tracks() into storage it owns (here: new bufferViews of the same
// document, standing in for the engine's accessor storage) before it reads any sampler.
uint32_t decode_track_streams_raw(Document& doc) {
  uint32_t streams = 0;
  if (!doc.json.contains("animations")) return 0;
  for (json& animation : doc.json["animations"]) {
    const json& ext = member(member(animation, "extensions"), tdct::gltf::kExtensionName);
    if (!ext.is_object()) continue;
    size_t size = 0;
    const uint8_t* bytes = buffer_view_bytes(doc, ext.value("bufferView", -1), &size);
    tdct_tracks_info info;
    int r = tdct_read_tracks_info(bytes, size, &info);
    if (r != TDCT_OK) throw InputError(std::string("tdct_read_tracks_info: ") + tdct_result_string(r));
    const json& accessors = member(ext, "accessors");
    if (!accessors.is_array() || accessors.size() != info.track_count)
      throw InputError("EXT_tdct_compression.accessors does not match the track stream");
    std::vector<tdct_track_info> tracks(info.track_count);
    r = tdct_read_track_infos(bytes, size, tracks.data(), info.track_count);
    if (r != TDCT_OK) throw InputError(std::string("tdct_read_track_infos: ") + tdct_result_string(r));
    std::vector<std::vector<float>> values(info.track_count);
    std::vector<float*> outputs;
    std::vector<size_t> sizes;
    for (uint32_t i = 0; i < info.track_count; ++i) {
      values[i].resize(size_t(tracks[i].value_count));
      outputs.push_back(values[i].data());
      sizes.push_back(values[i].size() * sizeof(float));
    }
    std::vector<uint8_t> scratch(size_t(info.scratch_size));
    r = tdct_decode_tracks(bytes, size, outputs.data(), sizes.data(), info.track_count, scratch.data(), scratch.size());
    if (r != TDCT_OK) throw InputError(std::string("tdct_decode_tracks: ") + tdct_result_string(r));
    for (uint32_t i = 0; i < info.track_count; ++i) {
      const int index = accessors[i].is_number_integer() ? accessors[i].get<int>() : -1;
      if (index < 0 || size_t(index) >= member(doc.json, "accessors").size())
        throw InputError("EXT_tdct_compression.accessors index out of range");
      json& a = doc.json["accessors"][size_t(index)];
      if (uint64_t(a.value("count", 0)) * tdct::gltf::component_count(a.value("type", std::string("SCALAR"))) !=
          tracks[i].value_count)
        throw InputError("a decoded track does not fit its accessor");
      a["bufferView"] = tdct::gltf::add_buffer_view(doc, values[i].data(), sizes[i]);
      a["componentType"] = 5126;
    }
    ++streams;
  }
  return streams;
}

std::vector<PrimitiveSummary> load_raw(const std::string& path, std::optional<double> time) {
  Document doc = tdct::gltf::load(path);  // JSON + buffers only: stands in for the engine's own parser
  const uint32_t track_streams = decode_track_streams_raw(doc);
  if (track_streams)
    std::printf("%s: --raw decoded %u keyed-track stream(s) with tdct_decode_tracks()\n", path.c_str(), track_streams);
  std::vector<PrimitiveSummary> out;
  uint32_t streams = 0;
  const json& meshes = member(doc.json, "meshes");
  for (size_t m = 0; m < meshes.size(); ++m) {
    const json& prims = member(meshes[m], "primitives");
    for (size_t p = 0; p < prims.size(); ++p) {
      const json& prim = prims[p];
      const json& targets = member(prim, "targets");
      if (!targets.is_array() || targets.empty()) continue;
      const json& extensions = member(prim, "extensions");
      if (extensions.contains(tdct::gltf::kDracoExtensionName))
        throw InputError("meshes[" + std::to_string(m) + "].primitives[" + std::to_string(p) +
                         "] uses KHR_draco_mesh_compression: " + kRawNeedsNoDraco);
      const json& attributes = member(prim, "attributes");
      PrimitiveSummary s;
      s.mesh = int(m);
      s.primitive = int(p);
      s.targets = targets.size();
      const std::vector<float> base = read_floats(doc, index_member(attributes, "POSITION"), 3, "POSITION");
      s.vertices = base.size() / 3;

      // Per-target POSITION deltas: views into one block the engine owns (frame order), or plain accessors.
      std::vector<const float*> views(targets.size(), nullptr);
      std::vector<float> block;                    // the decoder writes here: (F - 1) x V x 3 per channel
      std::vector<std::vector<float>> plain(targets.size());
      const json& ext = member(extensions, tdct::gltf::kExtensionName);
      if (ext.is_object()) {
        ++streams;
        size_t size = 0;
        const uint8_t* bytes = buffer_view_bytes(doc, index_member(ext, "bufferView"), &size);
        tdct_stream_info info;
        int r = tdct_read_info(bytes, size, &info);
        if (r != TDCT_OK) throw InputError(std::string("tdct_read_info: ") + tdct_result_string(r));
        const json& channels = member(ext, "channels");
        const json& frame_targets = member(ext, "frameTargets");
        const uint32_t V = info.vertex_count, F = info.frame_count;
        if (V != s.vertices) throw InputError("stream vertex count differs from the base POSITION count");
        if (!channels.is_array() || channels.size() != info.channel_count || !frame_targets.is_array() ||
            frame_targets.size() + 1 != F || targets.size() + 1 != F)
          throw InputError("EXT_tdct_compression channels/frameTargets do not match the stream");
        // Every channel needs its base and an output block (channel_count must equal the stream's).
        std::vector<std::vector<float>> bases(info.channel_count);
        std::vector<std::vector<float>> blocks(info.channel_count);
        std::vector<tdct_channel_buffers> io(info.channel_count);
        int position_channel = -1;
        for (uint32_t c = 0; c < info.channel_count; ++c) {
          const std::string name = channels[c].is_string() ? channels[c].get<std::string>() : "";
          if (channel_type_of(name) < 0 || uint32_t(channel_type_of(name)) != info.channel_type[c])
            throw InputError("EXT_tdct_compression channel " + name + " does not match the stream");
          const size_t components = name == "TANGENT" ? 4 : 3;
          bases[c] = read_floats(doc, index_member(attributes, name.c_str()), components, name.c_str());
          if (bases[c].size() != size_t(V) * components) throw InputError("base " + name + " count differs");
          blocks[c].assign(size_t(F - 1) * V * 3, 0.0f);
          io[c] = {};
          io[c].base = bases[c].data();
          io[c].base_stride = components * sizeof(float);  // TANGENT: xyz of a VEC4, no copy needed
          io[c].output = blocks[c].data();
          io[c].output_size = blocks[c].size() * sizeof(float);
          if (name == "POSITION") position_channel = int(c);
        }
        std::vector<uint8_t> scratch(size_t(info.scratch_size));  // caller-owned; the decoder never allocates
        tdct_decode_options options = {};
        options.first_frame = 1;
        options.frame_count = F - 1;
        options.output_deltas = 1;  // morph target displacements, value - base
        if (F > 1) {
          r = tdct_decode(bytes, size, &options, io.data(), info.channel_count, scratch.data(), scratch.size());
          if (r != TDCT_OK) throw InputError(std::string("tdct_decode: ") + tdct_result_string(r));
        }
        std::vector<char> seen(targets.size(), 0);
        for (uint32_t f = 1; f < F; ++f) {
          const json& t = frame_targets[f - 1];
          if (!t.is_number_integer() || t.get<int64_t>() < 0 || size_t(t.get<int64_t>()) >= targets.size() ||
              seen[t.get<size_t>()]++)
            throw InputError("frameTargets is not a permutation of the targets");
          if (position_channel >= 0 && index_member(targets[t.get<size_t>()], "POSITION") >= 0)
            views[t.get<size_t>()] = blocks[size_t(position_channel)].data() + size_t(f - 1) * V * 3;
        }
        if (position_channel >= 0) block = std::move(blocks[size_t(position_channel)]);
        // Views point into the moved-from vector's heap buffer, which std::move keeps: still valid.
      } else {
        for (size_t t = 0; t < targets.size(); ++t) {
          if (index_member(targets[t], "POSITION") < 0) continue;
          plain[t] = read_floats(doc, index_member(targets[t], "POSITION"), 3, "target POSITION");
          if (plain[t].size() != base.size()) throw InputError("a target's POSITION count differs from the base");
          views[t] = plain[t].data();
        }
      }
      s.weights = evaluate_weights(doc, int(m), targets.size(), time);
      morph_bbox(base, views, s.weights.values, &s);
      out.push_back(std::move(s));
    }
  }
  std::printf("%s: --raw decoded %u EXT_tdct_compression stream(s) with tdct_decode()\n", path.c_str(), streams);
  return out;
}

// ---------------------------------------------------------------------------------------------------------

bool same_summaries(const std::vector<PrimitiveSummary>& a, const std::vector<PrimitiveSummary>& b) {
  if (a.size() != b.size()) {
    std::fprintf(stderr, "--check-raw: %zu vs %zu morph-target primitives\n", a.size(), b.size());
    return false;
  }
  bool ok = true;
  for (size_t i = 0; i < a.size(); ++i) {
    const PrimitiveSummary &x = a[i], &y = b[i];
    if (x.mesh != y.mesh || x.primitive != y.primitive || x.vertices != y.vertices || x.targets != y.targets ||
        x.weights.values != y.weights.values) {
      std::fprintf(stderr, "--check-raw: mesh %d primitive %d: counts or weights differ\n", x.mesh, x.primitive);
      ok = false;
      continue;
    }
    double diagonal = 0;
    for (int k = 0; k < 3; ++k) diagonal += (x.hi[k] - x.lo[k]) * (x.hi[k] - x.lo[k]);
    diagonal = std::sqrt(diagonal);
    double worst = 0;
    for (int k = 0; k < 3; ++k)
      for (auto [p, q] : {std::pair{x.lo[k], y.lo[k]}, std::pair{x.hi[k], y.hi[k]}}) {
        const double scale = std::max({1e-30, std::fabs(p), std::fabs(q), diagonal});
        worst = std::max(worst, std::fabs(p - q) / scale);
      }
    std::printf("check-raw: mesh %d primitive %d: largest bbox difference %.3g relative (limit 1e-6)\n", x.mesh,
                x.primitive, worst);
    if (!(worst <= 1e-6)) ok = false;
  }
  return ok;
}

[[noreturn]] void usage(int status) {
  std::fprintf(status ? stderr : stdout,
               "usage: example_loader FILE.glb|FILE.gltf [--time T] [--raw | --check-raw]\n"
               "  Poses every morph-target primitive at time T and prints its vertex count, target count, the\n"
               "  active weights and the bounding box of the morphed positions.\n"
               "  --time T     seconds (default: the middle of the animation that drives the weights)\n"
               "  (default)    load + tdct::gltf::decode_extensions() (Draco and EXT_tdct_compression), plain glTF after\n"
               "  --raw        the runtime C API only (tdct_read_info / tdct_decode into caller buffers). Needs a file\n"
               "               whose base mesh is not Draco-compressed: `gltf-tdct compress IN OUT --no-draco`\n"
               "  --check-raw  both paths on the same --no-draco file; exit 1 unless the bounding boxes agree\n"
               "               within 1e-6 relative\n");
  std::exit(status);
}

}  // namespace

int main(int argc, char** argv) {
  std::string path;
  std::optional<double> time;
  bool raw = false, check = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") usage(0);
    if (a == "--raw") {
      raw = true;
    } else if (a == "--check-raw") {
      check = true;
    } else if (a == "--time") {
      if (i + 1 >= argc) usage(1);
      char* end = nullptr;
      const double t = std::strtod(argv[++i], &end);
      if (end == argv[i] || *end || !std::isfinite(t)) {
        std::fprintf(stderr, "--time needs a number of seconds, got '%s'\n", argv[i]);
        usage(1);
      }
      time = t;
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      usage(1);
    } else if (path.empty()) {
      path = a;
    } else {
      usage(1);
    }
  }
  if (path.empty() || (raw && check)) usage(1);

  try {
    if (check) {
      const std::vector<PrimitiveSummary> engine = load_with_decode_extensions(path, time);
      for (const auto& s : engine) print_summary(s, "decode_extensions");
      const std::vector<PrimitiveSummary> low = load_raw(path, time);
      for (const auto& s : low) print_summary(s, "raw C API");
      if (engine.empty()) {
        std::fprintf(stderr, "--check-raw: no morph-target primitive in %s\n", path.c_str());
        return 1;
      }
      if (!same_summaries(engine, low)) {
        std::fprintf(stderr, "--check-raw: FAILED, the two paths disagree\n");
        return 1;
      }
      std::printf("check-raw: OK, both paths agree on %zu primitive(s)\n", engine.size());
      return 0;
    }
    const std::vector<PrimitiveSummary> summaries =
        raw ? load_raw(path, time) : load_with_decode_extensions(path, time);
    for (const auto& s : summaries) print_summary(s, raw ? "raw C API" : "decode_extensions");
    if (summaries.empty()) std::printf("no primitive with morph targets\n");
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s: %s\n", path.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {  // tdct::gltf::Error, ConvertError: already name the file or the problem
    std::fprintf(stderr, "%s: %s\n", path.c_str(), e.what());
    return 2;
  }
}
