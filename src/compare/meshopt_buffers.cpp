#include "meshopt_buffers.h"

#include <meshoptimizer.h>

#include <string>

#include "gltf/json_util.h"

namespace tdct::compare {
namespace {

using nlohmann::json;
using gltf::Error;
using gltf::detail::get_uint;
using gltf::detail::get_uint_or;

// The byte range [offset, offset + length) of buffer `buffer`, or Error when it does not fit.
uint8_t* checked_range(gltf::Document& doc, uint64_t buffer, uint64_t offset, uint64_t length, const std::string& where) {
  if (buffer >= doc.buffers.size() || offset > doc.buffers[buffer].size() ||
      length > doc.buffers[buffer].size() - offset)
    throw Error(where + ": range " + std::to_string(offset) + "+" + std::to_string(length) + " exceeds buffer " +
                std::to_string(buffer));
  return doc.buffers[buffer].data() + offset;
}

void apply_filter(const std::string& filter, void* data, size_t count, size_t stride, const std::string& where) {
  if (filter == "NONE") return;
  if (filter == "OCTAHEDRAL" && (stride == 4 || stride == 8)) meshopt_decodeFilterOct(data, count, stride);
  else if (filter == "QUATERNION" && stride == 8) meshopt_decodeFilterQuat(data, count, stride);
  else if (filter == "EXPONENTIAL" && stride % 4 == 0) meshopt_decodeFilterExp(data, count, stride);
  else throw Error(where + ": filter " + filter + " with byteStride " + std::to_string(stride) + " is not valid");
}

}  // namespace

int decode_meshopt_buffer_views(gltf::Document& doc) {
  const auto views = doc.json.find("bufferViews");
  if (views == doc.json.end() || !views->is_array()) return 0;
  int decoded = 0;
  for (size_t i = 0; i < views->size(); ++i) {
    const json& view = (*views)[i];
    const auto extensions = view.find("extensions");
    if (extensions == view.end() || !extensions->contains("EXT_meshopt_compression")) continue;
    const std::string where = "bufferViews[" + std::to_string(i) + "].extensions.EXT_meshopt_compression";
    const json& ext = (*extensions)["EXT_meshopt_compression"];
    const uint64_t count = get_uint(ext, "count", where), stride = get_uint(ext, "byteStride", where);
    const std::string mode = ext.value("mode", std::string());
    const std::string filter = ext.value("filter", std::string("NONE"));
    const uint64_t source_length = get_uint(ext, "byteLength", where);
    const uint8_t* source =
        checked_range(doc, get_uint(ext, "buffer", where), get_uint_or(ext, "byteOffset", 0, where), source_length, where);
    const std::string view_where = "bufferViews[" + std::to_string(i) + "]";
    const uint64_t view_length = get_uint(view, "byteLength", view_where);
    if (stride == 0 || count > view_length / stride)
      throw Error(where + ": count * byteStride exceeds the bufferView's byteLength");
    uint8_t* target = checked_range(doc, get_uint(view, "buffer", view_where),
                                    get_uint_or(view, "byteOffset", 0, view_where), count * stride, view_where);
    int result = -1;
    if (mode == "ATTRIBUTES") {
      if (stride % 4 != 0 || stride > 256) throw Error(where + ": ATTRIBUTES byteStride must be 4..256, a multiple of 4");
      result = meshopt_decodeVertexBuffer(target, count, stride, source, source_length);
      if (result == 0) apply_filter(filter, target, count, stride, where);
    } else if (mode == "TRIANGLES" || mode == "INDICES") {
      if (stride != 2 && stride != 4) throw Error(where + ": index byteStride must be 2 or 4");
      if (mode == "TRIANGLES" && count % 3 != 0) throw Error(where + ": TRIANGLES count is not a multiple of 3");
      result = mode == "TRIANGLES" ? meshopt_decodeIndexBuffer(target, count, stride, source, source_length)
                                   : meshopt_decodeIndexSequence(target, count, stride, source, source_length);
    } else {
      throw Error(where + ": unknown mode \"" + mode + "\"");
    }
    if (result != 0) throw Error(where + ": the compressed stream is malformed (meshopt error " + std::to_string(result) + ")");
    ++decoded;
  }
  return decoded;
}

}  // namespace tdct::compare
