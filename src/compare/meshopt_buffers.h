// EXT_meshopt_compression on the read side: expands every compressed bufferView into the (fallback) buffer
// range it describes, so that accessors read the uncompressed data as usual.
#pragma once
#include "gltf/document.h"

namespace tdct::compare {

// Decodes each bufferView carrying EXT_meshopt_compression (modes ATTRIBUTES, TRIANGLES, INDICES; filters
// NONE, OCTAHEDRAL, QUATERNION, EXPONENTIAL) into doc.buffers at the view's own buffer/byteOffset.
// Returns the number of views decoded. Throws gltf::Error on malformed extension fields or streams.
int decode_meshopt_buffer_views(gltf::Document& doc);

}  // namespace tdct::compare
