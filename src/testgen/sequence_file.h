// .tdseq: a raw, uncompressed MeshSequence file for exchanging test animations between tools.
//
// Layout, all little-endian:
//   char[4] "TDSQ", u32 version (= 1), u32 vertex_count, u32 frame_count, u32 triangle_count,
//   f32 positions[frame_count][vertex_count][3], u32 triangles[triangle_count][3].
#pragma once
#include <string>

#include "common/mesh_sequence.h"

namespace tdct::testgen {

// Writes atomically (to "<path>.tmp", then renamed over path). Throws std::invalid_argument if the
// sequence is inconsistent and std::runtime_error on I/O failure.
void write_sequence_file(const MeshSequence& sequence, const std::string& path);

// Throws std::runtime_error if the file cannot be read, is not a version-1 .tdseq file, its size
// does not match its header, or a triangle references a missing vertex.
MeshSequence read_sequence_file(const std::string& path);

}  // namespace tdct::testgen
