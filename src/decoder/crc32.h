// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320) of each stream layer, so that a decoder can tell a
// corrupt layer from a short one.
#pragma once
#include <cstddef>
#include <cstdint>

namespace tdct {

struct Crc32Table {
  uint32_t entry[256];
};

constexpr Crc32Table make_crc32_table() {
  Crc32Table t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t.entry[i] = c;
  }
  return t;
}

// Built at compile time: no static initialisation guard, so no C++ runtime is needed.
inline constexpr Crc32Table kCrc32Table = make_crc32_table();

inline uint32_t crc32(const uint8_t* data, size_t size) {
  const Crc32Table& table = kCrc32Table;
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = 0; i < size; ++i) crc = table.entry[(crc ^ data[i]) & 0xFF] ^ (crc >> 8);
  return crc ^ 0xFFFFFFFFu;
}

}  // namespace tdct
