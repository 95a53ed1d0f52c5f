// Reading and writing glTF accessors. Every read range-checks the accessor, its bufferView and
// its buffer, and throws Error instead of reading out of bounds.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "gltf/document.h"

namespace tdct::gltf {

// Components per element for an accessor type: SCALAR 1, VEC2 2, VEC3 3, VEC4 4, MAT2 4, MAT3 9,
// MAT4 16. Throws Error for any other string.
int component_count(const std::string& type);

// The accessor's values as count * components floats, element-major (matrices column-major).
// Handles every componentType (5120..5126), `normalized` per glTF 2.0 (non-normalized integers, as
// KHR_mesh_quantization allows, are plain values), byteStride, matrix column padding, accessors
// without bufferView (zeros) and sparse substitution on top.
std::vector<float> read_accessor_floats(const Document& doc, int accessor);

// An index accessor (SCALAR of 5121, 5123 or 5125, sparse allowed) as uint32 values.
std::vector<uint32_t> read_indices(const Document& doc, int accessor);

// Throws Error when the accessor cannot be read: unknown type or componentType, count 0, bufferView
// or sparse ranges outside their bufferViews, sparse indices out of range. load() calls this.
void validate_accessor(const Document& doc, int accessor);

// Appends a float accessor of `count` elements of `type` ("SCALAR", "VEC3", ...) read from `data`
// (count * components floats). With `with_bufferview` the data goes into a new bufferView; without,
// the accessor has no bufferView (its data comes from an extension) and `data` only feeds min/max.
// With `minmax`, "min"/"max" are the exact per-component float32 extremes of the data, as the
// glTF-Validator requires for POSITION accessors (morph targets included). Values must be finite.
// Returns the accessor index.
int add_float_accessor(Document& doc, const float* data, size_t count, const char* type,
                       bool with_bufferview, bool minmax);

// Appends a SCALAR index accessor with a bufferView: 5123 (uint16) when every index fits, else 5125.
int add_index_accessor(Document& doc, const uint32_t* indices, size_t count);

}  // namespace tdct::gltf
