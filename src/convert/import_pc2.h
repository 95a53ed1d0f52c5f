// `gltf-tdct import-pc2`: a Blender / 3ds Max point cache (PC2) plus the connectivity of an OBJ becomes the
// morph-target key-frame glTF that import-obj writes (gltf/morph_sequence_writer.h), optionally compressed.
//
// PC2 layout (little-endian): char[12] "POINTCACHE2\0", int32 version (= 1), int32 numPoints, float32 startFrame,
// float32 sampleRate, int32 numSamples, then numSamples x numPoints x 3 float32. startFrame and sampleRate are in
// frames of the scene's frame rate, so sample i is shown at (startFrame + i * sampleRate) / fps seconds.
// Point p of the cache is the OBJ's p-th `v` line (file order, as Blender's exporters write both); the OBJ's own
// vertex positions are not used, only its vertex count and faces.
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/mesh_sequence.h"
#include "gltf/document.h"  // tdct_gltf.h needs it first
#include "tdct_gltf.h"

namespace tdct::gltf {

struct Pc2Cache {
  uint32_t points = 0, samples = 0;
  float start_frame = 0, sample_rate = 1;
  std::vector<float> positions;  // samples x points x 3
};

// Reads and validates a PC2 file: signature, version, positive counts, the size the header claims against the
// file's real size (before allocating anything), finite startFrame, sampleRate > 0, finite positions.
// Throws ConvertError(kExitBadInput).
Pc2Cache read_pc2(const std::string& path);

// The vertices (`v` lines, in order) and triangles (`f` lines, polygons fanned, negative indices relative) of an
// OBJ file. Throws ConvertError(kExitBadInput).
tdct::MeshSequence read_obj_mesh(const std::string& path);

struct ImportPc2Options {
  float fps = 24;
  bool compress = true;         // false: write the plain key-frame glTF
  CompressOptions compression;  // used when `compress`
};

struct ImportPc2Report {
  uint32_t vertices = 0, frames = 0;
  double first_time = 0, last_time = 0;  // seconds
  CompressReport compression;             // filled when compressed
};

// Reads both inputs, checks the cache's point count against the OBJ's vertex count, writes `output` atomically
// (never over either input). Throws ConvertError: kExitBadInput for bad inputs, kExitOutputFailed when the output
// cannot be written.
ImportPc2Report import_pc2_file(const std::string& pc2, const std::string& obj, const std::string& output,
                                const ImportPc2Options& options);

}  // namespace tdct::gltf
