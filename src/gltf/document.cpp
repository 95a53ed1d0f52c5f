#include "gltf/document.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string_view>

#include "gltf/accessor.h"
#include "gltf/json_number.h"
#include "gltf/json_util.h"
#include "gltf/validate.h"

namespace tdct::gltf {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using detail::get_uint;
using detail::get_uint_or;
using detail::item_name;

constexpr uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr uint32_t kGlbVersion = 2;
constexpr uint32_t kChunkJson = 0x4E4F534A;  // "JSON"
constexpr uint32_t kChunkBin = 0x004E4942;   // "BIN\0"
constexpr size_t kGlbHeaderSize = 12;
constexpr size_t kChunkHeaderSize = 8;

uint32_t read_u32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

void append_u32(std::vector<uint8_t>& out, uint32_t v) {
  const auto* p = reinterpret_cast<const uint8_t*>(&v);
  out.insert(out.end(), p, p + 4);
}

void pad_to_4(std::vector<uint8_t>& bytes, uint8_t fill) {
  while (bytes.size() % 4) bytes.push_back(fill);
}

struct Container {
  const uint8_t* json = nullptr;
  size_t json_size = 0;
  const uint8_t* bin = nullptr;  // nullptr when there is no BIN chunk
  size_t bin_size = 0;
};

Container split_glb(const uint8_t* data, size_t size) {
  if (size < kGlbHeaderSize) throw Error("GLB header is truncated");
  if (read_u32(data + 4) != kGlbVersion)
    throw Error("GLB version " + std::to_string(read_u32(data + 4)) + " is not supported");
  if (read_u32(data + 8) != size)
    throw Error("GLB header length " + std::to_string(read_u32(data + 8)) + " does not match the " +
                std::to_string(size) + " bytes present (truncated or corrupt)");
  Container c;
  size_t offset = kGlbHeaderSize;
  for (int chunk = 0; offset < size; ++chunk) {
    if (size - offset < kChunkHeaderSize)
      throw Error("GLB chunk " + std::to_string(chunk) + " header is truncated");
    const size_t length = read_u32(data + offset);
    const uint32_t type = read_u32(data + offset + 4);
    offset += kChunkHeaderSize;
    if (length > size - offset)
      throw Error("GLB chunk " + std::to_string(chunk) + " length " + std::to_string(length) +
                  " runs past the end of the file");
    // glTF 2.0 4.4.3: chunks start and end on 4-byte boundaries; JSON first, an optional BIN second, then any
    // other chunk types, which are ignored.
    if (length % 4 != 0)
      throw Error("GLB chunk " + std::to_string(chunk) + " length " + std::to_string(length) + " is not a multiple of 4");
    if (chunk == 0) {
      if (type != kChunkJson) throw Error("GLB first chunk is not JSON");
      c.json = data + offset;
      c.json_size = length;
    } else if (type == kChunkJson) {
      throw Error("GLB chunk " + std::to_string(chunk) + " is a second JSON chunk");
    } else if (type == kChunkBin) {
      if (chunk != 1) throw Error("GLB chunk " + std::to_string(chunk) + " is a BIN chunk; only chunk 1 may be BIN");
      c.bin = data + offset;
      c.bin_size = length;
    }
    offset += length;
  }
  if (!c.json) throw Error("GLB has no JSON chunk");
  return c;
}

int base64_value(unsigned char ch) {
  if (ch >= 'A' && ch <= 'Z') return ch - 'A';
  if (ch >= 'a' && ch <= 'z') return ch - 'a' + 26;
  if (ch >= '0' && ch <= '9') return ch - '0' + 52;
  if (ch == '+') return 62;
  if (ch == '/') return 63;
  return -1;
}

std::vector<uint8_t> base64_decode(const std::string& text, size_t begin) {
  std::vector<uint8_t> out;
  out.reserve((text.size() - begin) / 4 * 3);
  uint32_t bits = 0;
  int bit_count = 0;
  size_t i = begin;
  for (; i < text.size() && text[i] != '='; ++i) {
    const int v = base64_value(static_cast<unsigned char>(text[i]));
    if (v < 0) throw Error("invalid base64 character in data URI");
    bits = (bits << 6) | uint32_t(v);
    bit_count += 6;
    if (bit_count >= 8) {
      bit_count -= 8;
      out.push_back(uint8_t(bits >> bit_count));
    }
  }
  for (; i < text.size(); ++i)
    if (text[i] != '=') throw Error("invalid base64 padding in data URI");
  return out;
}

std::string base64_encode(const std::vector<uint8_t>& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const size_t n = std::min<size_t>(3, bytes.size() - i);
    uint32_t v = uint32_t(bytes[i]) << 16;
    if (n > 1) v |= uint32_t(bytes[i + 1]) << 8;
    if (n > 2) v |= bytes[i + 2];
    for (size_t k = 0; k < 4; ++k) out += k <= n ? kAlphabet[(v >> (18 - 6 * k)) & 63] : '=';
  }
  return out;
}

std::string percent_decode(const std::string& uri) {
  std::string out;
  for (size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(uint8_t(uri[i + 1])) &&
        std::isxdigit(uint8_t(uri[i + 2]))) {
      out += char(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

// Encodes a relative URI path; '/' separators are kept.
std::string percent_encode(const std::string& path) {
  static const char* kHex = "0123456789ABCDEF";
  std::string out;
  for (unsigned char ch : path) {
    if (std::isalnum(ch) || std::strchr("-._~/", ch)) {
      out += char(ch);
    } else {
      out += '%';
      out += kHex[ch >> 4];
      out += kHex[ch & 15];
    }
  }
  return out;
}

bool is_relative_uri(const std::string& uri) {
  return uri.rfind("data:", 0) != 0 && uri.find("://") == std::string::npos;
}

// Relative image URIs point into the input's directory; when the output goes elsewhere, rewrite
// them relative to the output so it still finds its textures.
void rebase_image_uris(json& root, const std::string& from_dir, const fs::path& to_dir) {
  const fs::path from = fs::absolute(from_dir.empty() ? "." : from_dir).lexically_normal();
  const fs::path to = fs::absolute(to_dir.empty() ? "." : to_dir).lexically_normal();
  auto images = root.find("images");
  if (from == to || images == root.end() || !images->is_array()) return;
  for (json& image : *images) {
    auto uri = image.find("uri");
    if (uri == image.end() || !uri->is_string() || !is_relative_uri(uri->get<std::string>())) continue;
    const fs::path target = (from / percent_decode(uri->get<std::string>())).lexically_normal();
    *uri = percent_encode(target.lexically_relative(to).generic_string());
  }
}

ReadPolicy& policy_storage() {
  static ReadPolicy policy;
  return policy;
}

// True when `path` is `dir` or lies below it (both already canonical).
bool is_inside(const fs::path& path, const fs::path& dir) {
  auto p = path.begin();
  for (auto d = dir.begin(); d != dir.end(); ++d, ++p) {
    if (d->empty()) continue;  // a trailing separator
    if (p == path.end() || *p != *d) return false;
  }
  return true;
}

// The file an external URI names, after the read policy: relative paths only, and inside the root if one is set
// (resolved with symlinks followed, so a link inside the root that points out of it is refused too).
fs::path resolve_external_uri(const std::string& base_dir, const std::string& uri, const std::string& where) {
  const std::string decoded = percent_decode(uri);
  // A URI scheme is letters (RFC 3986 allows more, but then it is no path of ours either) before the first ':'.
  const size_t colon = uri.find(':');
  std::string scheme = colon == std::string::npos ? "" : uri.substr(0, colon);
  if (!std::all_of(scheme.begin(), scheme.end(), [](char ch) { return std::isalpha(uint8_t(ch)) != 0; })) scheme.clear();
  std::transform(scheme.begin(), scheme.end(), scheme.begin(), [](char ch) { return char(std::tolower(uint8_t(ch))); });
  if (scheme == "file") throw Error(where + ": file: URI " + uri + " is refused (external buffers must be relative paths)");
  if (scheme.size() > 1) throw Error(where + ": URI " + uri + " is not supported (only data: URIs and relative paths)");
  if (scheme.size() == 1 || (!decoded.empty() && (decoded[0] == '/' || decoded[0] == '\\')))
    throw Error(where + ": absolute path " + uri + " is refused (external buffers must be relative paths)");
  if (decoded.find('\0') != std::string::npos) throw Error(where + ": uri contains a NUL character");
  const fs::path path = fs::path(base_dir) / decoded;
  const ReadPolicy& policy = policy_storage();
  if (!policy.root.empty()) {
    std::error_code ec;
    const fs::path root = fs::canonical(policy.root, ec);
    if (ec) throw Error("--root " + policy.root + ": " + ec.message());
    const fs::path resolved = fs::weakly_canonical(fs::absolute(path), ec);
    if (ec) throw Error(where + ": cannot resolve " + uri + ": " + ec.message());
    if (!is_inside(resolved, root))
      throw Error(where + ": " + uri + " resolves to " + resolved.string() + ", outside --root " + root.string());
    return resolved;
  }
  return path;
}

std::vector<uint8_t> read_external_buffer(const fs::path& path, uint64_t byte_length) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw Error("external buffer " + path.string() + (fs::exists(path, ec) ? " is not a regular file" : " does not exist"));
  const uintmax_t file_size = fs::file_size(path, ec);
  if (ec) throw Error("cannot open external buffer " + path.string() + ": " + ec.message());
  if (file_size < byte_length)
    throw Error("external buffer " + path.string() + " has " + std::to_string(file_size) +
                " bytes, byteLength is " + std::to_string(byte_length));
  std::ifstream in(path, std::ios::binary);
  std::vector<uint8_t> bytes(static_cast<size_t>(byte_length));
  if (!in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(bytes.size())))
    throw Error("cannot read external buffer " + path.string());
  return bytes;
}

// EXT_meshopt_compression writers leave the uncompressed "fallback" buffer without uri or data; its bytes
// only exist once a decoder expands the compressed bufferViews into it.
bool uses_meshopt_compression(const json& root) {
  const auto views = root.find("bufferViews");
  if (views == root.end() || !views->is_array()) return false;
  return std::any_of(views->begin(), views->end(), [](const json& view) {
    const auto extensions = view.find("extensions");
    return extensions != view.end() && extensions->is_object() && extensions->contains("EXT_meshopt_compression");
  });
}

void load_buffers(Document& doc, const Container& container) {
  const auto buffers = doc.json.find("buffers");
  if (buffers == doc.json.end()) return;
  if (!buffers->is_array()) throw Error("\"buffers\" is not an array");
  const bool meshopt = uses_meshopt_compression(doc.json);
  for (size_t i = 0; i < buffers->size(); ++i) {
    const std::string where = item_name("buffers", i);
    const json& buffer = (*buffers)[i];
    if (!buffer.is_object()) throw Error(where + " is not an object");
    const uint64_t byte_length = get_uint(buffer, "byteLength", where);
    std::vector<uint8_t> bytes;
    const auto uri = buffer.find("uri");
    if (uri == buffer.end() && (i != 0 || !container.bin) && meshopt) {
      // A meshopt fallback placeholder: zeros until decoded. Its size comes from untrusted JSON alone, so it is
      // capped like other data-less content (the compressed views it expands from are far smaller).
      constexpr uint64_t kMaxPlaceholderBytes = uint64_t(1) << 30;
      if (byte_length > kMaxPlaceholderBytes)
        throw Error(where + ": meshopt fallback buffer of " + std::to_string(byte_length) + " bytes exceeds the 1 GiB limit");
      bytes.assign(size_t(byte_length), 0);
    } else if (uri == buffer.end()) {
      if (i != 0 || !container.bin)
        throw Error(where + " has no uri and there is no GLB BIN chunk for it");
      if (container.bin_size < byte_length)
        throw Error(where + ": BIN chunk has " + std::to_string(container.bin_size) +
                    " bytes, byteLength is " + std::to_string(byte_length));
      bytes.assign(container.bin, container.bin + byte_length);
    } else {
      if (!uri->is_string()) throw Error(where + ": uri is not a string");
      const std::string& text = uri->get_ref<const std::string&>();
      if (text.rfind("data:", 0) == 0) {
        const size_t comma = text.find(',');
        if (comma == std::string::npos || text.rfind(";base64", comma) == std::string::npos)
          throw Error(where + ": data URI is not base64");
        try {
          bytes = base64_decode(text, comma + 1);
        } catch (const Error& e) {
          throw Error(where + ": " + e.what());
        }
        if (bytes.size() < byte_length)
          throw Error(where + ": data URI holds " + std::to_string(bytes.size()) +
                      " bytes, byteLength is " + std::to_string(byte_length));
        bytes.resize(size_t(byte_length));
      } else {
        bytes = read_external_buffer(resolve_external_uri(doc.base_dir, text, where), byte_length);
        doc.source_bytes += bytes.size();
      }
    }
    doc.buffers.push_back(std::move(bytes));
  }
}

void validate_buffer_views(const Document& doc) {
  const auto views = doc.json.find("bufferViews");
  if (views == doc.json.end()) return;
  if (!views->is_array()) throw Error("\"bufferViews\" is not an array");
  for (size_t i = 0; i < views->size(); ++i) {
    const std::string where = item_name("bufferViews", i);
    const json& view = (*views)[i];
    if (!view.is_object()) throw Error(where + " is not an object");
    const uint64_t buffer = get_uint(view, "buffer", where);
    const uint64_t offset = get_uint_or(view, "byteOffset", 0, where);
    const uint64_t length = get_uint(view, "byteLength", where);
    if (buffer >= doc.buffers.size()) throw Error(where + ": buffer " + std::to_string(buffer) + " does not exist");
    if (offset > doc.buffers[buffer].size() || length > doc.buffers[buffer].size() - offset)
      throw Error(where + ": range " + std::to_string(offset) + "+" + std::to_string(length) +
                  " exceeds buffer " + std::to_string(buffer));
    // glTF 2.0 5.11: byteStride is 4..252 and a multiple of 4 (vertex attribute alignment).
    if (view.contains("byteStride")) {
      const uint64_t stride = get_uint(view, "byteStride", where);
      if (stride < 4 || stride > 252 || stride % 4 != 0)
        throw Error(where + ": byteStride " + std::to_string(stride) + " is not a multiple of 4 in [4, 252]");
    }
  }
}

// Calls `visit(value)` for every JSON value stored under a key named "bufferView", at any depth.
void for_each_buffer_view_reference(json& node, const std::function<void(json&)>& visit) {
  if (node.is_object()) {
    for (auto it = node.begin(); it != node.end(); ++it) {
      if (it.key() == "bufferView") visit(it.value());
      else for_each_buffer_view_reference(it.value(), visit);
    }
  } else if (node.is_array()) {
    for (json& child : node) for_each_buffer_view_reference(child, visit);
  }
}

bool ends_with_glb(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext == ".glb";
}

bool same_file(const fs::path& a, const std::string& b) {
  std::error_code ec;
  return !b.empty() && fs::equivalent(a, b, ec) && !ec;
}

void fsync_directory(const fs::path& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd >= 0) {
    ::fsync(fd);  // best effort: makes the rename durable
    ::close(fd);
  }
}

// Writes `path` through a temp file in the same directory, fsync and rename, so readers see either
// the old file or the complete new one.
void write_file_atomically(const fs::path& path, const std::string_view bytes) {
  const fs::path dir = path.parent_path();
  std::string temp = (dir / ("." + path.filename().string() + ".XXXXXX")).string();
  const int fd = ::mkstemp(temp.data());
  if (fd < 0) throw Error("cannot create a temp file next to " + path.string() + ": " + std::strerror(errno));
  auto fail = [&](const std::string& what) {
    const std::string reason = std::strerror(errno);
    ::close(fd);
    ::unlink(temp.c_str());
    throw Error(what + " " + path.string() + ": " + reason);
  };
  size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail("cannot write");
    written += size_t(n);
  }
  if (::fchmod(fd, 0644) != 0 || ::fsync(fd) != 0) fail("cannot flush");
  if (::close(fd) != 0) {
    const std::string reason = std::strerror(errno);
    ::unlink(temp.c_str());
    throw Error("cannot close " + path.string() + ": " + reason);
  }
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    ::unlink(temp.c_str());
    throw Error("cannot rename the temp file to " + path.string() + ": " + reason);
  }
  fsync_directory(dir);
}

std::string_view as_chars(const std::vector<uint8_t>& bytes) {
  return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
}

}  // namespace

Document parse(const uint8_t* data, size_t size, const std::string& base_dir, const std::string& source_name) {
  try {
    Document doc;
    doc.base_dir = base_dir;
    doc.source_bytes = size;
    Container container;
    doc.was_glb = size >= 4 && read_u32(data) == kGlbMagic;
    if (doc.was_glb) {
      container = split_glb(data, size);
    } else {
      container.json = data;
      container.json_size = size;
    }
    if (json_nesting_depth(container.json, container.json_size) > kMaxJsonDepth)
      throw Error("the JSON nests objects and arrays deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    try {
      doc.json = json::parse(container.json, container.json + container.json_size);
    } catch (const json::exception& e) {
      throw Error(std::string("invalid JSON: ") + e.what());
    }
    if (!doc.json.is_object()) throw Error("the JSON is not an object");
    load_buffers(doc, container);
    validate_buffer_views(doc);
    const auto accessors = doc.json.find("accessors");
    if (accessors != doc.json.end()) {
      if (!accessors->is_array()) throw Error("\"accessors\" is not an array");
      for (size_t i = 0; i < accessors->size(); ++i) validate_accessor(doc, int(i));
    }
    validate_document(doc);
    return doc;
  } catch (const Error& e) {
    throw Error(source_name + ": " + e.what());
  } catch (const json::exception& e) {  // a field of an unexpected JSON type
    throw Error(source_name + ": " + e.what());
  }
}

void set_read_policy(const ReadPolicy& policy) { policy_storage() = policy; }
const ReadPolicy& read_policy() { return policy_storage(); }

Document load(const std::string& path) {
  std::error_code ec;
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) throw Error(path + ": cannot open: " + ec.message());
  std::ifstream in(path, std::ios::binary);
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  if (!in || !in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(bytes.size())))
    throw Error(path + ": cannot read");
  return parse(bytes.data(), bytes.size(), fs::path(path).parent_path().string(), path);
}

void merge_buffers(Document& doc) {
  std::vector<uint8_t> merged;
  auto views = doc.json.find("bufferViews");
  if (views != doc.json.end() && views->is_array()) {
    for (size_t i = 0; i < views->size(); ++i) {
      const std::string where = item_name("bufferViews", i);
      json& view = (*views)[i];
      const uint64_t buffer = get_uint(view, "buffer", where);
      const uint64_t offset = get_uint_or(view, "byteOffset", 0, where);
      const uint64_t length = get_uint(view, "byteLength", where);
      if (buffer >= doc.buffers.size() || offset > doc.buffers[buffer].size() ||
          length > doc.buffers[buffer].size() - offset)
        throw Error(where + ": range exceeds its buffer");
      pad_to_4(merged, 0);
      const uint8_t* begin = doc.buffers[buffer].data() + offset;
      view["buffer"] = 0;
      view["byteOffset"] = merged.size();
      merged.insert(merged.end(), begin, begin + length);
    }
  }
  if (merged.empty()) {
    doc.json.erase("buffers");
    doc.buffers.clear();
    return;
  }
  // Keep buffer 0's own fields (name, extras); the data location is rewritten on save.
  json buffer = doc.json.contains("buffers") && doc.json["buffers"].is_array() && !doc.json["buffers"].empty()
                    ? doc.json["buffers"][0]
                    : json::object();
  buffer.erase("uri");
  buffer["byteLength"] = merged.size();
  doc.json["buffers"] = json::array({std::move(buffer)});
  doc.buffers.assign(1, std::move(merged));
}

std::vector<uint8_t> to_glb_bytes(const Document& source) {
  Document doc = source;
  merge_buffers(doc);
  const std::string text = dump_json(doc.json);
  std::vector<uint8_t> json_chunk(text.begin(), text.end());
  pad_to_4(json_chunk, ' ');
  std::vector<uint8_t> bin_chunk = doc.buffers.empty() ? std::vector<uint8_t>() : std::move(doc.buffers[0]);
  pad_to_4(bin_chunk, 0);

  const size_t total = kGlbHeaderSize + kChunkHeaderSize + json_chunk.size() +
                       (bin_chunk.empty() ? 0 : kChunkHeaderSize + bin_chunk.size());
  if (total > UINT32_MAX) throw Error("the GLB would exceed 4 GiB");
  std::vector<uint8_t> out;
  out.reserve(total);
  append_u32(out, kGlbMagic);
  append_u32(out, kGlbVersion);
  append_u32(out, uint32_t(total));
  append_u32(out, uint32_t(json_chunk.size()));
  append_u32(out, kChunkJson);
  out.insert(out.end(), json_chunk.begin(), json_chunk.end());
  if (!bin_chunk.empty()) {
    append_u32(out, uint32_t(bin_chunk.size()));
    append_u32(out, kChunkBin);
    out.insert(out.end(), bin_chunk.begin(), bin_chunk.end());
  }
  return out;
}

std::vector<OutputFile> serialize(const Document& source, const std::string& path, const SaveOptions& options,
                                  json* written_json) {
  const fs::path out_path(path);
  if (same_file(out_path, options.input_path))
    throw Error(path + ": refusing to overwrite the input file");
  Document doc = source;
  rebase_image_uris(doc.json, doc.base_dir, out_path.parent_path());
  std::vector<OutputFile> files;
  if (ends_with_glb(path)) {
    files.push_back({path, std::string(as_chars(to_glb_bytes(doc)))});
    if (written_json) *written_json = std::move(doc.json);
    return files;
  }
  merge_buffers(doc);
  if (!doc.buffers.empty()) {
    json& buffer = doc.json["buffers"][0];
    if (options.embed_buffer) {
      buffer["uri"] = "data:application/octet-stream;base64," + base64_encode(doc.buffers[0]);
    } else {
      const std::string bin_name = out_path.stem().string() + ".bin";
      const fs::path bin_path = out_path.parent_path() / bin_name;
      if (same_file(bin_path, options.input_path))
        throw Error(bin_path.string() + ": refusing to overwrite the input file");
      files.push_back({bin_path.string(), std::string(as_chars(doc.buffers[0]))});
      buffer["uri"] = percent_encode(bin_name);
    }
  }
  files.push_back({path, dump_json(doc.json, 2)});
  if (written_json) *written_json = std::move(doc.json);
  return files;
}

void write_files(const std::vector<OutputFile>& files) {
  for (const OutputFile& file : files) write_file_atomically(fs::path(file.path), file.bytes);
}

void save(const Document& doc, const std::string& path, const SaveOptions& options) {
  write_files(serialize(doc, path, options));
}

void save_bytes(const std::vector<uint8_t>& bytes, const std::string& path, const std::string& input_path) {
  if (same_file(fs::path(path), input_path)) throw Error(path + ": refusing to overwrite the input file");
  write_file_atomically(fs::path(path), as_chars(bytes));
}

int add_buffer_view(Document& doc, const void* data, size_t bytes) {
  if (bytes == 0) throw Error("add_buffer_view: a bufferView needs at least one byte");
  json& buffers = doc.json["buffers"];
  if (!buffers.is_array() || buffers.empty()) {
    buffers = json::array({json{{"byteLength", 0}}});
    doc.buffers.assign(1, {});
  }
  std::vector<uint8_t>& buffer = doc.buffers.at(0);
  pad_to_4(buffer, 0);
  const size_t offset = buffer.size();
  const auto* begin = static_cast<const uint8_t*>(data);
  buffer.insert(buffer.end(), begin, begin + bytes);
  buffers[0]["byteLength"] = buffer.size();

  json& views = doc.json["bufferViews"];
  if (!views.is_array()) views = json::array();
  views.push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes}});
  return int(views.size() - 1);
}

void compact(Document& doc) {
  auto views = doc.json.find("bufferViews");
  if (views == doc.json.end() || !views->is_array()) return;
  const size_t view_count = views->size();
  auto check_reference = [&](const json& value) {
    if (!value.is_number_integer() || value.get<int64_t>() < 0 || value.get<uint64_t>() >= view_count)
      throw Error("compact: a \"bufferView\" reference " + value.dump() + " is not a valid index");
    return size_t(value.get<uint64_t>());
  };
  std::vector<bool> used(view_count, false);
  for_each_buffer_view_reference(doc.json, [&](json& value) { used[check_reference(value)] = true; });

  std::vector<size_t> new_index(view_count);
  json kept = json::array();
  for (size_t i = 0; i < view_count; ++i) {
    if (!used[i]) continue;
    new_index[i] = kept.size();
    kept.push_back(std::move((*views)[i]));
  }
  *views = std::move(kept);
  for_each_buffer_view_reference(doc.json, [&](json& value) { value = new_index[value.get<size_t>()]; });
  if (views->empty()) doc.json.erase("bufferViews");
  merge_buffers(doc);
}

}  // namespace tdct::gltf
