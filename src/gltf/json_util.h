// Checked access to glTF JSON fields (internal to the glTF layer). Every failure throws Error
// with `where` (e.g. "accessors[3]") in the message.
#pragma once
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "gltf/document.h"

namespace tdct::gltf::detail {

inline uint64_t get_uint(const nlohmann::json& object, const char* key, const std::string& where) {
  auto it = object.find(key);
  if (it == object.end()) throw Error(where + ": missing \"" + key + "\"");
  if (!it->is_number_unsigned() && !(it->is_number_integer() && it->get<int64_t>() >= 0))
    throw Error(where + ": \"" + key + "\" is not a non-negative integer");
  return it->get<uint64_t>();
}

inline uint64_t get_uint_or(const nlohmann::json& object, const char* key, uint64_t fallback,
                            const std::string& where) {
  return object.contains(key) ? get_uint(object, key, where) : fallback;
}

// root[array][index], or Error when the array or the entry is missing or not an object.
inline const nlohmann::json& get_item(const nlohmann::json& root, const char* array, uint64_t index,
                                      const std::string& where) {
  auto it = root.find(array);
  if (it == root.end() || !it->is_array() || index >= it->size())
    throw Error(where + ": " + array + "[" + std::to_string(index) + "] does not exist");
  const nlohmann::json& item = (*it)[index];
  if (!item.is_object()) throw Error(where + ": " + array + "[" + std::to_string(index) + "] is not an object");
  return item;
}

inline std::string item_name(const char* array, uint64_t index) {
  return std::string(array) + "[" + std::to_string(index) + "]";
}

}  // namespace tdct::gltf::detail
