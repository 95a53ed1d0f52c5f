// Reading and writing the stream header (layout in tdct_format.h). Both directions live here so that the
// byte layout is defined once.
#pragma once
#include <cstddef>
#include <cstdint>

#include "tdct_format.h"

namespace tdct {

// Returns a tdct_result code. On success every field is within the format's limits and mutually consistent.
int parse_header(const uint8_t* data, size_t size, format::Header& header);

// A 2.0 stream's substream (layer j, range r) record, read from the validated stream's layer table.
void substream_record(const uint8_t* stream, const format::Header& header, uint32_t j, uint32_t r,
                      uint32_t* byte_size, uint32_t* crc32);

// Writes the header and layer table into `buffer`, which must hold header.payload_offset() bytes. Version 1.0: the
// layer sizes and CRCs are the header's; 2.0: substream_sizes and substream_crcs hold layer_count x range_count
// entries (layer-major), null for 1.0.
void write_header(const format::Header& header, uint8_t* buffer, const uint32_t* substream_sizes = nullptr,
                  const uint32_t* substream_crcs = nullptr);

}  // namespace tdct
