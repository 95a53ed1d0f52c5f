#include "share_key_times.h"

#include <cstring>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "gltf/accessor.h"
#include "gltf_util.h"

namespace tdct::gltf {
namespace {

using nlohmann::json;

// A key-time accessor that may be merged into another: plain float data, nothing of the user's attached to it.
bool mergeable_times(const json& acc) {
  if (!acc.is_object() || !acc.contains("bufferView") || acc.contains("sparse")) return false;
  if (acc.contains("name") || acc.contains("extras") || acc.contains("extensions") || acc.contains("normalized"))
    return false;
  const json component = acc.value("componentType", json()), type = acc.value("type", json()),
             count = acc.value("count", json());
  return component.is_number_integer() && component.get<int64_t>() == 5126 && type.is_string() &&
         type.get<std::string>() == "SCALAR" && count.is_number_unsigned() && count.get<uint64_t>() > 0;
}

}  // namespace

SharedKeyTimes share_identical_key_times(Document& doc) {
  SharedKeyTimes result;
  if (!doc.json.contains("animations") || !doc.json["animations"].is_array() || !doc.json.contains("accessors") ||
      !doc.json["accessors"].is_array())
    return result;
  if (extensions_may_name_accessors(doc.json)) {
    result.skipped_unknown_extension = true;
    return result;
  }

  json& accessors = doc.json["accessors"];
  const size_t accessor_count = accessors.size();
  const std::vector<int> uses = accessor_use_counts(doc);
  std::vector<int> replaced_by(accessor_count, -1);
  for (json& animation : doc.json["animations"]) {
    if (!animation.is_object() || !animation.contains("samplers") || !animation["samplers"].is_array()) continue;
    json& samplers = animation["samplers"];
    // Accessors this animation's samplers use as inputs, and how often: only those used there alone, and only as
    // inputs, are merged (an accessor also used as an output or elsewhere keeps its identity).
    // An accessor index, or -1 when the value is none (the validator reports those; they are left as they are).
    auto index_of = [&](const json& sampler, const char* key) -> int {
      const json v = sampler.is_object() ? sampler.value(key, json()) : json();
      if (!v.is_number_integer() || v.get<int64_t>() < 0 || uint64_t(v.get<int64_t>()) >= accessor_count) return -1;
      return int(v.get<int64_t>());
    };
    std::map<int, int> input_uses, output_uses;
    for (const json& s : samplers) {
      if (const int in = index_of(s, "input"); in >= 0) input_uses[in]++;
      if (const int out = index_of(s, "output"); out >= 0) output_uses[out]++;
    }
    // The lowest-numbered accessor with each set of times, keyed by count then by the float bits.
    std::map<std::pair<uint32_t, std::string>, int> first_with_times;
    for (const auto& [index, count] : input_uses) {
      if (uses[size_t(index)] != count || output_uses.count(index) || !mergeable_times(accessors[size_t(index)]))
        continue;
      std::vector<float> times;
      try {
        times = read_accessor_floats(doc, index);
      } catch (const Error&) {  // bad data is the validator's and the codec's to report, not ours
        continue;
      }
      std::string bits(times.size() * sizeof(float), '\0');
      if (!times.empty()) std::memcpy(bits.data(), times.data(), bits.size());
      const auto key = std::make_pair(uint32_t(times.size()), std::move(bits));
      const auto [it, inserted] = first_with_times.emplace(key, index);
      if (!inserted) replaced_by[size_t(index)] = it->second;
    }
    for (json& s : samplers) {
      const int in = index_of(s, "input");
      if (in >= 0 && replaced_by[size_t(in)] >= 0) s["input"] = uint64_t(replaced_by[size_t(in)]);  // unsigned, as parsed
    }
  }

  // Take the merged accessors out and renumber every reference to the others.
  std::vector<bool> removed(accessor_count, false);
  for (size_t i = 0; i < accessor_count; ++i) removed[i] = replaced_by[i] >= 0;
  result.removed_accessors = remove_accessors(doc.json, removed);
  return result;
}

}  // namespace tdct::gltf
