// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320) of each stream layer, so that a decoder can tell a
// corrupt layer from a short one.
#pragma once
#include <cstddef>
#include <cstdint>

namespace tdct {

inline uint32_t crc32(const uint8_t* data, size_t size) {
  static const struct Table {
    uint32_t entry[256];
    Table() {
      for (uint32_t i = 0; i < 256; ++i) {
        uint32_t c = i;
        for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        entry[i] = c;
      }
    }
  } table;
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = 0; i < size; ++i) crc = table.entry[(crc ^ data[i]) & 0xFF] ^ (crc >> 8);
  return crc ^ 0xFFFFFFFFu;
}

}  // namespace tdct
