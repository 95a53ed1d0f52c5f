// A small glTF 2.0 document layer: the JSON is kept verbatim (nlohmann::json), so everything the
// tools do not touch (materials, skins, extras, unknown extensions) is written back unchanged.
// Only buffers and bufferViews are re-laid-out on save.
#pragma once
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace tdct::gltf {

// Every problem with input files or with writing outputs. The message names the file and the problem.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Document {
  nlohmann::json json;                        // the glTF JSON, verbatim
  std::vector<std::vector<uint8_t>> buffers;  // buffers[i] holds json["buffers"][i]'s bytes
  std::string base_dir;                       // directory that relative URIs resolve against
  bool was_glb = false;
  uint64_t source_bytes = 0;                  // bytes actually read: the file plus its external buffers
};

// Where external buffer URIs may be read from. By default a URI must be a relative path (resolved against the
// file's folder; absolute paths and file: URLs are refused). With `root` set, the resolved file (symlinks
// followed) must also lie inside `root`: a conversion service sets it to the upload's folder so a hostile
// `../../etc/passwd` cannot be read and embedded in the output. Only regular files are ever read.
//
// Accessors without a bufferView are zeros (or come from an extension's stream) and cost memory the file does not
// hold: their total size may be at most max(unbacked_floor_bytes, unbacked_bytes_per_source_byte x the bytes
// read), and so may the sum of the accessors the meshes reference, counted once per reference (many morph
// targets naming one accessor), so memory stays linear in the real input size. Our own outputs need up to ~35x (a TDCT stream at a few
// bits per vertex and frame stands for 96); the default leaves room for streams 30 times smaller still.
struct ReadPolicy {
  std::string root;  // empty: no confinement beyond "relative paths only"
  uint64_t unbacked_bytes_per_source_byte = 1024;
  uint64_t unbacked_floor_bytes = uint64_t(64) << 20;
};

// The process-wide policy every load()/parse() applies (the CLI sets it once from --root, before any work).
void set_read_policy(const ReadPolicy& policy);
const ReadPolicy& read_policy();

// Loads a .glb or .gltf (base64 data URIs, external files relative to the file, the GLB BIN chunk).
// Validates the container, buffers, bufferViews and accessor ranges, then the whole document
// (validate.h: hierarchy, scenes, meshes, skins, animations, asset.version); throws Error on any problem.
Document load(const std::string& path);

// Same as load() on bytes already in memory. `source_name` only appears in error messages;
// `base_dir` resolves external buffer URIs. GLB is recognised by its magic.
Document parse(const uint8_t* data, size_t size, const std::string& base_dir,
               const std::string& source_name);

struct SaveOptions {
  // For .gltf outputs: embed the buffer as a base64 data URI instead of writing `<stem>.bin`.
  bool embed_buffer = false;
  // The file the document was loaded from; save() refuses to overwrite it (and its .bin).
  std::string input_path;
};

// Writes `path` as .glb (when it ends in ".glb", case-insensitive) or as .gltf with one external
// `<stem>.bin` next to it (or an embedded buffer). All buffers are merged into one buffer 0 with every
// bufferView 4-byte aligned. Relative image URIs are rewritten relative to the output's directory
// (the images themselves are not copied). Each file is written atomically (temp file in the same directory, fsync,
// rename); on failure the temp file is removed and Error is thrown.
void save(const Document& doc, const std::string& path, const SaveOptions& options = {});

// One file that save() writes: its path and its bytes.
struct OutputFile {
  std::string path;
  std::string bytes;
};

// The files save() would write for `doc` at `path`, in the order it writes them (a .gltf's .bin first), without
// touching the disk: callers measure an output in memory, then write_files() it. `written_json`, when given,
// receives the JSON as written (image URIs rebased to the output's folder, the .bin's URI). Throws Error as save().
std::vector<OutputFile> serialize(const Document& doc, const std::string& path, const SaveOptions& options = {},
                                  nlohmann::json* written_json = nullptr);
// Writes each file atomically, in order.
void write_files(const std::vector<OutputFile>& files);

// Writes `bytes` to `path` atomically, as save() does (and, like it, never over `input_path`).
void save_bytes(const std::vector<uint8_t>& bytes, const std::string& path, const std::string& input_path);

// The .glb bytes save() would write for `doc`.
std::vector<uint8_t> to_glb_bytes(const Document& doc);

// Appends `bytes` bytes to buffer 0 (creating it if needed) at a 4-byte aligned offset and adds a
// bufferView for them. Returns the new bufferView index.
int add_buffer_view(Document& doc, const void* data, size_t bytes);

// Drops every bufferView that no JSON field named "bufferView" refers to (accessors, sparse
// accessors, images, extensions such as KHR_draco_mesh_compression, anywhere in the JSON), renumbers
// the references, and rebuilds the data as one buffer 0 that holds only the remaining views.
void compact(Document& doc);

// Merges all buffers into one buffer 0 holding exactly the bufferViews' bytes, each 4-byte aligned,
// and rewrites bufferView.buffer/byteOffset. Used by save() and compact().
void merge_buffers(Document& doc);

}  // namespace tdct::gltf
