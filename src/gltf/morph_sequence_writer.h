// Converting between a MeshSequence and the morph-target key-frame form of the classic corpus files
// (../shared/corpus/classic/cow.glb): frame 0 is the base mesh, frame i the base plus morph target i.
#pragma once
#include <string>

#include "common/mesh_sequence.h"
#include "gltf/document.h"

namespace tdct::gltf {

// Builds that form: one node, one mesh, one primitive (POSITION, NORMAL from frame 0, indices,
// a double-sided grey material), frame_count - 1 POSITION morph targets holding frame i minus
// frame 0 (with min/max), mesh weights all 0, mesh.extras.targetNames "f1".."fN", and one
// animation with one weights channel: STEP interpolation, key i at time i / fps, weights one-hot
// on target i - 1 (key 0 all zeros, the base). Throws Error on an inconsistent sequence.
Document build_morph_sequence_document(const tdct::MeshSequence& sequence, float fps = 24);

// Writes build_morph_sequence_document() as a .glb (atomically, see save()).
void write_morph_sequence(const tdct::MeshSequence& sequence, const std::string& path, float fps = 24);

// The inverse, for tests and benchmarks: frame 0 = the primitive's POSITION, frame i = POSITION +
// target i - 1's POSITION (targets in order; a target without POSITION repeats the base), and the
// triangle list (non-indexed primitives give 0..n-1). Only triangle-list primitives (mode 4) are
// accepted; the animation is not consulted. Throws Error otherwise.
tdct::MeshSequence read_morph_sequence(const Document& doc, int mesh, int primitive);

}  // namespace tdct::gltf
