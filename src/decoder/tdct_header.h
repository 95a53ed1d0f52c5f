// Reading and writing the stream header (layout in tdct_format.h). Both directions live here so that the
// byte layout is defined once.
#pragma once
#include <cstddef>
#include <cstdint>

#include "tdct_format.h"

namespace tdct {

// Returns a tdct_result code. On success every field is within the format's limits and mutually consistent.
int parse_header(const uint8_t* data, size_t size, format::Header& header);

// Writes the header and layer table (layer sizes and CRCs must already be filled in) into `buffer`, which must
// hold header.payload_offset() bytes.
void write_header(const format::Header& header, uint8_t* buffer);

}  // namespace tdct
