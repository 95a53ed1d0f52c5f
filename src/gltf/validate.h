// Structural validation of a loaded glTF 2.0 document: everything the spec rules out that would make the tools
// crash, loop, read out of range or silently produce garbage. parse()/load() call validate_document() on every
// file, so compress, decompress, info and compare all refuse the same inputs. Every Error names the offending
// object the way the JSON path reads (`nodes[1].children`, `animations[0].samplers[0]`).
//
// Data checks (key times increasing, index and joint values in range, sparse indices increasing) only look at
// accessors that carry data (a bufferView or sparse values): accessors without data are zeros until an extension
// (Draco, EXT_tdct_compression) supplies them, and the glTF-Validator skips them the same way; so are accessors
// on an EXT_meshopt_compression bufferView (its fallback buffer holds zeros until decoded).
//
// All traversals are iterative and linear in the number of objects: a 100,000-node chain validates in
// milliseconds and uses no stack.
#pragma once
#include <cstddef>
#include <cstdint>

#include "gltf/document.h"

namespace tdct::gltf {

// parse() refuses JSON nested deeper than this (objects and arrays). nlohmann's parser is iterative, but
// copying and dumping a document recurse once per level; glTF itself needs fewer than 10 levels.
constexpr size_t kMaxJsonDepth = 512;

// Throws Error on the first problem found.
void validate_document(const Document& doc);

// The deepest nesting of JSON objects/arrays in `text` (strings skipped), scanned without recursion.
size_t json_nesting_depth(const uint8_t* text, size_t size);

}  // namespace tdct::gltf
