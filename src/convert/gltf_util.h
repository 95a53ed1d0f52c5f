// Small helpers over the verbatim glTF JSON shared by compress and decompress.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "gltf/document.h"
#include "gltf/gltf_constants.h"

namespace tdct::gltf {

// j[key] when present, else a shared empty array/object (safe to iterate; never a dangling temporary).
const nlohmann::json& array_member(const nlohmann::json& j, const char* key);
const nlohmann::json& object_member(const nlohmann::json& j, const char* key);

// True when the document uses an extension (extensionsUsed, or an "extensions" key anywhere) that is not known to
// hold no accessor index: renumbering accessors could then break it.
bool extensions_may_name_accessors(const nlohmann::json& root);

// Takes out the accessors marked in `removed` and renumbers every accessor reference of the core spec (mesh
// attributes, indices and targets, inverse bind matrices, sampler inputs and outputs; the same ones
// accessor_use_counts counts) to the others. The removed ones must be referenced nowhere. Returns how many it removed.
uint32_t remove_accessors(nlohmann::json& root, const std::vector<bool>& removed);

// How many times each accessor is referenced by meshes, skins and animations.
std::vector<int> accessor_use_counts(const Document& doc);

// Turns an accessor into one without data (the extension supplies it): no bufferView, byteOffset, sparse
// or normalized; FLOAT unless another component type is given.
void make_dataless(nlohmann::json& accessor, size_t count, int component_type = component::kFloat);

// Exact per-component min/max of float data, printed in the shortest form that reads back as the same float32.
void set_min_max(nlohmann::json& accessor, const float* data, size_t count, int components);

void add_extension_name(nlohmann::json& root, const char* list, const std::string& name);
void remove_extension_name(nlohmann::json& root, const char* list, const std::string& name);
// True if any mesh primitive still carries the extension.
bool any_primitive_uses(const nlohmann::json& root, const std::string& name);
// True if extensionsUsed lists the extension (it may sit on animations as well as on primitives).
bool extension_listed(const nlohmann::json& root, const std::string& name);

// Throws ConvertError (bad input) unless every accessor a primitive names (attributes, indices, targets) exists.
void check_primitive_accessors(const Document& doc, const nlohmann::json& prim, const std::string& where);

uint64_t file_size(const std::string& path);

// About the bytes of the .glb that compact() and save() would write for `doc`: the JSON text without the
// bufferViews nothing refers to, the GLB headers, and the data: whole views for what is not an accessor's own
// data, and for views only accessors read the bytes those accessors span (4-byte aligned). Exact when every
// accessor has its own view; with packed views it counts what an accessor frees when it loses its data. For
// deciding whether a rewrite makes the file smaller before committing to it.
uint64_t estimated_file_bytes(const Document& doc);

// The parts of a document that compressing one primitive or one animation rewrites (its own JSON object, the
// accessors, bufferViews, buffers, extensionsUsed/Required and buffer data, which only grows by appending), so that the rewrite can be undone
// when it does not make the file smaller. `object` is a JSON pointer ("/meshes/0/primitives/1").
class DocumentCheckpoint {
 public:
  DocumentCheckpoint(const Document& doc, const std::string& object);
  void restore(Document& doc) const;

 private:
  nlohmann::json::json_pointer pointer_;
  nlohmann::json object_;
  std::vector<std::pair<std::string, nlohmann::json>> members_;  // top-level members, null when absent
  std::vector<bool> had_member_;
  std::vector<size_t> buffer_sizes_;
};

// load() and save() with their errors mapped to the CLI's exit codes (ConvertError); save never
// overwrites `input`.
Document load_input(const std::string& input);
void save_output(const Document& doc, const std::string& output, const std::string& input);
// Bytes a user downloads for an asset: the file plus its external buffers and images.
uint64_t asset_size(const std::string& path, const Document& doc);

}  // namespace tdct::gltf
