#include "gltf/accessor.h"
#include "gltf/json_number.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "gltf/json_util.h"

namespace tdct::gltf {
namespace {

using nlohmann::json;
using detail::get_item;
using detail::get_uint;
using detail::get_uint_or;
using detail::item_name;

// Accessors without bufferView are zero-filled from their declared count alone; nothing in the file
// bounds that count, so cap it to keep a hostile file from requesting a huge allocation.
constexpr uint64_t kMaxUnbackedAccessorBytes = uint64_t(1) << 30;

constexpr size_t kMaxByteStride = 252;  // glTF 2.0 bufferView.byteStride maximum

constexpr int kByte = 5120, kUnsignedByte = 5121, kShort = 5122, kUnsignedShort = 5123,
              kUnsignedInt = 5125, kFloat = 5126;

size_t component_size(int component_type) {
  switch (component_type) {
    case kByte: case kUnsignedByte: return 1;
    case kShort: case kUnsignedShort: return 2;
    case kUnsignedInt: case kFloat: return 4;
    default: return 0;
  }
}

size_t align4(size_t n) { return (n + 3) & ~size_t(3); }

// How one element is laid out in memory. Matrix columns start on 4-byte boundaries (glTF 2.0 3.6.2.4).
struct ElementLayout {
  int component_type = 0;
  size_t component_size = 0;
  int columns = 1;
  int rows = 1;
  size_t column_stride = 0;
  size_t element_size = 0;
  bool normalized = false;
  int components() const { return columns * rows; }
};

struct Bytes {
  const uint8_t* data = nullptr;
  size_t size = 0;
};

// An accessor with every range checked: reading `count` elements at `data + i * stride` is safe.
struct ResolvedAccessor {
  ElementLayout layout;
  uint64_t count = 0;
  const uint8_t* data = nullptr;  // nullptr: no bufferView, the base values are zeros
  size_t stride = 0;
  uint64_t sparse_count = 0;
  const uint8_t* sparse_indices = nullptr;
  size_t sparse_index_size = 0;
  const uint8_t* sparse_values = nullptr;
};

// The bytes of bufferView `view` from byteOffset `offset` on, checked against its buffer.
Bytes view_bytes(const Document& doc, uint64_t view, uint64_t offset, const std::string& where) {
  const json& bv = get_item(doc.json, "bufferViews", view, where);
  const std::string bv_where = item_name("bufferViews", view);
  const uint64_t buffer = get_uint(bv, "buffer", bv_where);
  const uint64_t view_offset = get_uint_or(bv, "byteOffset", 0, bv_where);
  const uint64_t view_length = get_uint(bv, "byteLength", bv_where);
  if (buffer >= doc.buffers.size())
    throw Error(bv_where + ": buffer " + std::to_string(buffer) + " does not exist");
  const uint64_t buffer_size = doc.buffers[buffer].size();
  if (view_offset > buffer_size || view_length > buffer_size - view_offset)
    throw Error(bv_where + ": byteOffset " + std::to_string(view_offset) + " + byteLength " +
                std::to_string(view_length) + " exceeds buffer " + std::to_string(buffer) + " (" +
                std::to_string(buffer_size) + " bytes)");
  if (offset > view_length)
    throw Error(where + ": byteOffset " + std::to_string(offset) + " is beyond " + bv_where);
  return {doc.buffers[buffer].data() + view_offset + offset, size_t(view_length - offset)};
}

ElementLayout element_layout(const json& acc, const std::string& where) {
  ElementLayout layout;
  layout.component_type = int(get_uint(acc, "componentType", where));
  layout.component_size = component_size(layout.component_type);
  if (layout.component_size == 0)
    throw Error(where + ": unknown componentType " + std::to_string(layout.component_type));
  auto type = acc.find("type");
  if (type == acc.end() || !type->is_string()) throw Error(where + ": missing \"type\"");
  const std::string& name = type->get_ref<const std::string&>();
  const int components = component_count(name);
  const bool matrix = name.rfind("MAT", 0) == 0;
  layout.columns = matrix ? name[3] - '0' : 1;
  layout.rows = components / layout.columns;
  layout.column_stride = layout.rows * layout.component_size;
  if (matrix) layout.column_stride = align4(layout.column_stride);
  layout.element_size = layout.column_stride * layout.columns;
  auto normalized = acc.find("normalized");
  layout.normalized = normalized != acc.end() && normalized->is_boolean() && normalized->get<bool>();
  return layout;
}

const json& accessor_json(const Document& doc, int accessor) {
  if (accessor < 0) throw Error("accessor " + std::to_string(accessor) + " does not exist");
  return get_item(doc.json, "accessors", uint64_t(accessor), "accessor lookup");
}

int append_accessor(Document& doc, json accessor) {
  json& accessors = doc.json["accessors"];
  if (!accessors.is_array()) accessors = json::array();
  accessors.push_back(std::move(accessor));
  return int(accessors.size() - 1);
}

ResolvedAccessor resolve(const Document& doc, int accessor) {
  const json& acc = accessor_json(doc, accessor);
  const std::string where = item_name("accessors", uint64_t(accessor));
  ResolvedAccessor r;
  r.layout = element_layout(acc, where);
  r.count = get_uint(acc, "count", where);
  if (r.count == 0) throw Error(where + ": count is 0");
  const size_t element_size = r.layout.element_size;

  if (acc.contains("bufferView")) {
    const uint64_t view = get_uint(acc, "bufferView", where);
    const Bytes bytes = view_bytes(doc, view, get_uint_or(acc, "byteOffset", 0, where), where);
    const json& bv = doc.json["bufferViews"][view];
    r.stride = size_t(get_uint_or(bv, "byteStride", element_size, where));
    if (r.stride < element_size || r.stride > kMaxByteStride)
      throw Error(where + ": byteStride " + std::to_string(r.stride) + " does not fit the element");
    // count <= size and stride <= 252 keep the product below from overflowing.
    if (r.count > bytes.size || (r.count - 1) * r.stride + element_size > bytes.size)
      throw Error(where + ": " + std::to_string(r.count) + " elements do not fit in bufferView " +
                  std::to_string(view));
    r.data = bytes.data;
  } else if (r.count > kMaxUnbackedAccessorBytes / element_size) {
    throw Error(where + ": count " + std::to_string(r.count) + " without bufferView is implausibly large");
  }

  auto sparse = acc.find("sparse");
  if (sparse == acc.end()) return r;
  const std::string sparse_where = where + ".sparse";
  r.sparse_count = get_uint(*sparse, "count", sparse_where);
  if (r.sparse_count == 0 || r.sparse_count > r.count)
    throw Error(sparse_where + ": count " + std::to_string(r.sparse_count) + " is out of range");
  auto indices = sparse->find("indices");
  auto values = sparse->find("values");
  if (indices == sparse->end() || values == sparse->end() || !indices->is_object() || !values->is_object())
    throw Error(sparse_where + ": missing \"indices\" or \"values\"");
  const int index_type = int(get_uint(*indices, "componentType", sparse_where + ".indices"));
  if (index_type != kUnsignedByte && index_type != kUnsignedShort && index_type != kUnsignedInt)
    throw Error(sparse_where + ".indices: componentType " + std::to_string(index_type) + " is not allowed");
  r.sparse_index_size = component_size(index_type);
  const Bytes index_bytes = view_bytes(doc, get_uint(*indices, "bufferView", sparse_where + ".indices"),
                                       get_uint_or(*indices, "byteOffset", 0, sparse_where), sparse_where);
  const Bytes value_bytes = view_bytes(doc, get_uint(*values, "bufferView", sparse_where + ".values"),
                                       get_uint_or(*values, "byteOffset", 0, sparse_where), sparse_where);
  // sparse_count <= count was checked, and count is bounded by data or by the cap above.
  if (r.sparse_count * r.sparse_index_size > index_bytes.size)
    throw Error(sparse_where + ": indices do not fit in their bufferView");
  if (r.sparse_count * element_size > value_bytes.size)
    throw Error(sparse_where + ": values do not fit in their bufferView");
  r.sparse_indices = index_bytes.data;
  r.sparse_values = value_bytes.data;
  return r;
}

template <typename T>
T load(const uint8_t* p) {
  T value;
  std::memcpy(&value, p, sizeof value);
  return value;
}

uint32_t load_unsigned(const uint8_t* p, size_t size) {
  switch (size) {
    case 1: return p[0];
    case 2: return load<uint16_t>(p);
    default: return load<uint32_t>(p);
  }
}

uint32_t sparse_index(const ResolvedAccessor& r, uint64_t i) {
  const uint32_t index = load_unsigned(r.sparse_indices + i * r.sparse_index_size, r.sparse_index_size);
  if (index >= r.count)
    throw Error("sparse index " + std::to_string(index) + " is out of range (count " +
                std::to_string(r.count) + ")");
  return index;
}

// Component conversion per glTF 2.0 section 3.11 (normalized) or as plain values.
float to_float(const uint8_t* p, const ElementLayout& layout) {
  switch (layout.component_type) {
    case kByte: {
      const float c = load<int8_t>(p);
      return layout.normalized ? std::max(c / 127.0f, -1.0f) : c;
    }
    case kUnsignedByte: {
      const float c = p[0];
      return layout.normalized ? c / 255.0f : c;
    }
    case kShort: {
      const float c = load<int16_t>(p);
      return layout.normalized ? std::max(c / 32767.0f, -1.0f) : c;
    }
    case kUnsignedShort: {
      const float c = load<uint16_t>(p);
      return layout.normalized ? c / 65535.0f : c;
    }
    case kUnsignedInt: return float(load<uint32_t>(p));
    default: return load<float>(p);
  }
}

// Reads every element with `convert(component pointer, layout)`, then applies sparse substitution.
template <typename T, typename Convert>
std::vector<T> read_elements(const Document& doc, int accessor, Convert convert) {
  const ResolvedAccessor r = resolve(doc, accessor);
  const ElementLayout& layout = r.layout;
  const size_t components = size_t(layout.components());
  std::vector<T> out(size_t(r.count) * components, T(0));
  auto read_element = [&](const uint8_t* element, T* dst) {
    for (int c = 0; c < layout.columns; ++c)
      for (int row = 0; row < layout.rows; ++row)
        *dst++ = convert(element + c * layout.column_stride + row * layout.component_size, layout);
  };
  if (r.data)
    for (uint64_t i = 0; i < r.count; ++i) read_element(r.data + i * r.stride, &out[i * components]);
  for (uint64_t i = 0; i < r.sparse_count; ++i)
    read_element(r.sparse_values + i * layout.element_size, &out[sparse_index(r, i) * components]);
  return out;
}

}  // namespace

int component_count(const std::string& type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC2") return 2;
  if (type == "VEC3") return 3;
  if (type == "VEC4" || type == "MAT2") return 4;
  if (type == "MAT3") return 9;
  if (type == "MAT4") return 16;
  throw Error("unknown accessor type \"" + type + "\"");
}

void validate_accessor(const Document& doc, int accessor) {
  const ResolvedAccessor r = resolve(doc, accessor);
  const std::string where = item_name("accessors", uint64_t(accessor));
  try {
    for (uint64_t i = 0; i < r.sparse_count; ++i) sparse_index(r, i);
  } catch (const Error& e) {
    throw Error(where + ": " + e.what());
  }
  // glTF 2.0 3.6.2.3: sparse indices increase strictly.
  for (uint64_t i = 1; i < r.sparse_count; ++i) {
    const uint32_t previous = sparse_index(r, i - 1), index = sparse_index(r, i);
    if (index <= previous)
      throw Error(where + ".sparse: index " + std::to_string(i) + " (" + std::to_string(index) +
                  ") is not greater than index " + std::to_string(i - 1) + " (" + std::to_string(previous) + ")");
  }
}

std::vector<float> read_accessor_floats(const Document& doc, int accessor) {
  return read_elements<float>(doc, accessor, to_float);
}

std::vector<uint32_t> read_indices(const Document& doc, int accessor) {
  const json& acc = accessor_json(doc, accessor);
  const std::string where = item_name("accessors", uint64_t(accessor));
  const uint64_t type = get_uint(acc, "componentType", where);
  const auto type_name = acc.find("type");
  if (type_name == acc.end() || *type_name != "SCALAR" ||
      (type != kUnsignedByte && type != kUnsignedShort && type != kUnsignedInt))
    throw Error(where + ": not an index accessor");
  return read_elements<uint32_t>(doc, accessor, [](const uint8_t* p, const ElementLayout& layout) {
    return load_unsigned(p, layout.component_size);
  });
}

int add_float_accessor(Document& doc, const float* data, size_t count, const char* type,
                       bool with_bufferview, bool minmax) {
  const size_t components = size_t(component_count(type));
  if (count == 0) throw Error(std::string("add_float_accessor: count is 0 for a ") + type + " accessor");
  const size_t values = count * components;
  if (!std::all_of(data, data + values, [](float v) { return std::isfinite(v); }))
    throw Error("add_float_accessor: data contains NaN or infinity");

  json acc = {{"componentType", kFloat}, {"count", count}, {"type", type}};
  if (with_bufferview) acc["bufferView"] = add_buffer_view(doc, data, values * sizeof(float));
  if (minmax) {
    std::vector<float> lo(data, data + components), hi(lo);
    for (size_t i = components; i < values; ++i) {
      lo[i % components] = std::min(lo[i % components], data[i]);
      hi[i % components] = std::max(hi[i % components], data[i]);
    }
    // Shortest decimals that read back as exactly the float32 values present.
    acc["min"] = float_array_json(lo.data(), lo.size());
    acc["max"] = float_array_json(hi.data(), hi.size());
  }
  return append_accessor(doc, std::move(acc));
}

int add_index_accessor(Document& doc, const uint32_t* indices, size_t count) {
  if (count == 0) throw Error("add_index_accessor: no indices");
  // The maximum value of the component type is the primitive restart value, which glTF forbids.
  const uint32_t max_index = *std::max_element(indices, indices + count);
  json acc = {{"count", count}, {"type", "SCALAR"}};
  if (max_index < std::numeric_limits<uint16_t>::max()) {
    const std::vector<uint16_t> narrow(indices, indices + count);
    acc["componentType"] = kUnsignedShort;
    acc["bufferView"] = add_buffer_view(doc, narrow.data(), count * sizeof(uint16_t));
  } else {
    acc["componentType"] = kUnsignedInt;
    acc["bufferView"] = add_buffer_view(doc, indices, count * sizeof(uint32_t));
  }
  return append_accessor(doc, std::move(acc));
}

}  // namespace tdct::gltf
