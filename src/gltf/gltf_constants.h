// glTF 2.0 enumerations by name (the spec's accessor.componentType, bufferView.target and primitive.mode values)
// and the small rules built on them, so src/convert and src/gltf need no raw numbers.
#pragma once
#include <cstdint>

namespace tdct::gltf {

namespace component {  // accessor.componentType
constexpr int kByte = 5120, kUnsignedByte = 5121, kShort = 5122, kUnsignedShort = 5123, kUnsignedInt = 5125,
              kFloat = 5126;
}  // namespace component

namespace buffer_target {  // bufferView.target
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;
}  // namespace buffer_target

namespace primitive_mode {  // mesh.primitive.mode (absent = kTriangles)
constexpr int kPoints = 0, kLines = 1, kLineLoop = 2, kLineStrip = 3, kTriangles = 4, kTriangleStrip = 5,
              kTriangleFan = 6;
}  // namespace primitive_mode

// Bytes of one component (0 for a value that is not a glTF component type).
constexpr uint32_t component_byte_size(int component_type) {
  switch (component_type) {
    case component::kByte: case component::kUnsignedByte: return 1;
    case component::kShort: case component::kUnsignedShort: return 2;
    case component::kUnsignedInt: case component::kFloat: return 4;
    default: return 0;
  }
}

// The narrowest index type for `vertex_count` vertices that we write: 16-bit up to 65535 vertices, else 32-bit
// (we never write 8-bit indices; the unsigned short maximum itself stays usable as an index).
constexpr int index_component_type(uint64_t vertex_count) {
  return vertex_count > 65535 ? component::kUnsignedInt : component::kUnsignedShort;
}

}  // namespace tdct::gltf
