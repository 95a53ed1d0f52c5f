#include "error_split.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "gltf/accessor.h"
#include "gltf_util.h"

namespace tdct::gltf {

using nlohmann::json;

double ErrorSplit::track_share() const { return std::sqrt(std::max(0.0, 1.0 - position_share * position_share)); }

namespace {

// Distinct positions of one accessor: Draco codes a welded mesh (equal vertices merged, seams connected), so the
// duplicates along normal and UV seams cost no position bits.
uint64_t distinct_positions(const Document& doc, int accessor) {
  std::vector<float> p;
  try {
    p = read_accessor_floats(doc, accessor);
  } catch (const Error&) {  // reported when the primitive is coded
    return 0;
  }
  std::set<std::array<uint32_t, 3>> seen;
  for (size_t i = 0; i + 3 <= p.size(); i += 3) {
    std::array<uint32_t, 3> bits;
    std::memcpy(bits.data(), &p[i], sizeof(bits));
    seen.insert(bits);
  }
  return seen.size();
}

}  // namespace

ErrorSplit static_error_split(const Document& doc) {
  ErrorSplit split;
  const size_t accessor_count = array_member(doc.json, "accessors").size();
  std::set<int> positions;
  for (const json& mesh : array_member(doc.json, "meshes"))
    for (const json& prim : array_member(mesh, "primitives")) {
      if (!array_member(prim, "targets").empty()) continue;
      const json& p = object_member(prim, "attributes").value("POSITION", json());
      if (p.is_number_integer() && p.get<int64_t>() >= 0 && uint64_t(p.get<int64_t>()) < accessor_count)
        positions.insert(p.get<int>());
    }
  for (int a : positions) split.position_values += 3 * distinct_positions(doc, a);
  std::set<int> outputs;
  for (const json& animation : array_member(doc.json, "animations"))
    for (const json& sampler : array_member(animation, "samplers")) {
      const json& o = sampler.value("output", json());
      if (o.is_number_integer() && o.get<int64_t>() >= 0 && uint64_t(o.get<int64_t>()) < accessor_count)
        outputs.insert(o.get<int>());
    }
  for (int a : outputs) {
    const json& acc = doc.json["accessors"][size_t(a)];
    int components = 1;
    try {
      components = component_count(acc.value("type", std::string("SCALAR")));
    } catch (const Error&) {
    }
    split.track_values += acc.value("count", uint64_t(0)) * uint64_t(components);
  }
  if (split.position_values == 0 || split.track_values == 0) return split;  // one part gets the whole target
  const double share = std::sqrt(double(split.position_values) / double(split.position_values + split.track_values));
  split.position_share = std::clamp(share, 0.25, 0.97);
  return split;
}

MorphSplit morph_error_split(const Document& doc) {
  MorphSplit split;
  const json& accessors = array_member(doc.json, "accessors");
  auto accessor_count_of = [&](const json& index) -> uint64_t {
    if (!index.is_number_integer() || index.get<int64_t>() < 0 || uint64_t(index.get<int64_t>()) >= accessors.size())
      return 0;
    return accessors[size_t(index.get<int64_t>())].value("count", uint64_t(0));
  };
  for (const json& mesh : array_member(doc.json, "meshes"))
    for (const json& prim : array_member(mesh, "primitives")) {
      const size_t targets = array_member(prim, "targets").size();
      if (targets == 0) continue;
      split.motion_values += 3 * targets * accessor_count_of(object_member(prim, "attributes").value("POSITION", json()));
    }
  std::set<int64_t> outputs;  // a sampler shared by several channels counts once
  for (const json& animation : array_member(doc.json, "animations")) {
    const json& samplers = array_member(animation, "samplers");
    for (const json& channel : array_member(animation, "channels")) {
      const json& target = object_member(channel, "target");
      const json& sampler = channel.value("sampler", json());
      if (target.value("path", std::string()) != "weights" || !sampler.is_number_integer() ||
          sampler.get<int64_t>() < 0 || uint64_t(sampler.get<int64_t>()) >= samplers.size())
        continue;
      const json& output = samplers[size_t(sampler.get<int64_t>())].value("output", json());
      if (output.is_number_integer() && outputs.insert(output.get<int64_t>()).second)
        split.weight_values += accessor_count_of(output);
    }
  }
  if (split.motion_values == 0 || split.weight_values == 0) return split;
  const double share = std::sqrt(double(split.weight_values) / double(split.weight_values + split.motion_values));
  split.weights_share = std::clamp(share, MorphSplit::kMinMorphShare, MorphSplit::kMaxMorphShare);
  return split;
}

}  // namespace tdct::gltf
