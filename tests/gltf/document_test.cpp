#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "../corpus_skip.h"
#include "gltf/accessor.h"
#include "gltf/document.h"
#include "test_util.h"

namespace tdct::gltf {
namespace {

using nlohmann::json;
using testing::TempDir;

// The JSON minus what save() is allowed to change: the buffers, where each bufferView lives, and
// relative image URIs (compared as the absolute file they name).
json without_buffer_layout(json j, const std::string& base_dir) {
  j.erase("buffers");
  if (j.contains("images"))
    for (json& image : j["images"])
      if (image.contains("uri"))
        image["uri"] = std::filesystem::weakly_canonical(std::filesystem::path(base_dir) / image["uri"].get<std::string>()).string();
  if (j.contains("bufferViews"))
    for (json& view : j["bufferViews"]) {
      view.erase("buffer");
      view.erase("byteOffset");
    }
  return j;
}

void expect_same_content(const Document& expected, const Document& actual, const std::string& label) {
  EXPECT_EQ(without_buffer_layout(expected.json, expected.base_dir), without_buffer_layout(actual.json, actual.base_dir))
      << label;
  const size_t accessors = expected.json.value("accessors", json::array()).size();
  for (size_t i = 0; i < accessors; ++i) {
    const std::vector<float> a = read_accessor_floats(expected, int(i));
    const std::vector<float> b = read_accessor_floats(actual, int(i));
    ASSERT_EQ(a.size(), b.size()) << label << " accessor " << i;
    EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(float))) << label << " accessor " << i;
  }
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(Document, CorpusSurvivesGlbAndGltfRoundTrips) {
  const auto files = testing::corpus_files();
  if (files.empty()) TDCT_SKIP_WITHOUT_CORPUS("shared corpus not found at " << testing::corpus_dir());
  for (const auto& file : files) {
    SCOPED_TRACE(file.string());
    const Document original = load(file.string());
    TempDir dir;
    save(original, dir.file("out.glb"));
    save(original, dir.file("out.gltf"));
    save(original, dir.file("embedded.gltf"), {true, ""});
    const Document glb = load(dir.file("out.glb"));
    EXPECT_TRUE(glb.was_glb);
    expect_same_content(original, glb, "glb");
    expect_same_content(original, load(dir.file("out.gltf")), "gltf + bin");
    expect_same_content(original, load(dir.file("embedded.gltf")), "embedded gltf");
    ASSERT_LE(glb.buffers.size(), 1u);
    for (const json& view : glb.json.value("bufferViews", json::array()))
      EXPECT_EQ(0u, view.value("byteOffset", 0u) % 4);
  }
}

TEST(Document, GlbFollowsTheContainerLayout) {
  const std::vector<uint8_t> glb = to_glb_bytes(testing::make_triangle_document());
  uint32_t header[5];
  std::memcpy(header, glb.data(), sizeof header);
  EXPECT_EQ(0x46546C67u, header[0]);
  EXPECT_EQ(2u, header[1]);
  EXPECT_EQ(glb.size(), header[2]);
  const uint32_t json_length = header[3];
  EXPECT_EQ(0u, json_length % 4);
  EXPECT_EQ(' ', char(glb[20 + json_length - 1]));  // JSON padded with spaces
  uint32_t bin_header[2];
  std::memcpy(bin_header, glb.data() + 20 + json_length, sizeof bin_header);
  EXPECT_EQ(0x004E4942u, bin_header[1]);
  EXPECT_EQ(0u, bin_header[0] % 4);
  EXPECT_EQ(glb.size(), 20 + json_length + 8 + bin_header[0]);
  // 36 position bytes, then 6 index bytes padded with zeros to 44.
  EXPECT_EQ(44u, bin_header[0]);
  EXPECT_EQ(0, glb.back());
}

TEST(Document, EveryTruncatedGlbPrefixIsRejected) {
  const std::vector<uint8_t> glb = to_glb_bytes(testing::make_triangle_document());
  ASSERT_NO_THROW(parse(glb.data(), glb.size(), "", "whole.glb"));
  for (size_t size = 0; size < glb.size(); ++size) {
    const std::vector<uint8_t> prefix(glb.begin(), glb.begin() + long(size));
    EXPECT_THROW(parse(prefix.data(), prefix.size(), "", "prefix.glb"), Error) << "prefix " << size;
  }
}

TEST(Document, CorruptGlbChunksAreRejected) {
  std::vector<uint8_t> glb = to_glb_bytes(testing::make_triangle_document());
  auto with_u32 = [&](size_t offset, uint32_t value) {
    std::vector<uint8_t> copy = glb;
    std::memcpy(copy.data() + offset, &value, 4);
    return copy;
  };
  uint32_t json_length;
  std::memcpy(&json_length, glb.data() + 12, 4);
  const auto expect_rejected = [](const std::vector<uint8_t>& bytes, const char* problem) {
    try {
      parse(bytes.data(), bytes.size(), "", "bad.glb");
      ADD_FAILURE() << "accepted: " << problem;
    } catch (const Error& e) {
      EXPECT_NE(std::string::npos, std::string(e.what()).find("bad.glb")) << e.what();
    }
  };
  expect_rejected(with_u32(8, uint32_t(glb.size() + 4)), "header length too long");
  expect_rejected(with_u32(12, 0xFFFFFFF0u), "JSON chunk past the end");
  expect_rejected(with_u32(20 + json_length, 0xFFFFFFF0u), "BIN chunk past the end");
  expect_rejected(with_u32(20 + json_length, 4), "BIN chunk shorter than the buffer");
  expect_rejected(with_u32(4, 1), "version 1");
}

TEST(Document, BadJsonAndBuffersAreRejectedWithTheFileName) {
  TempDir dir;
  const auto expect_error = [&](const std::string& name, const std::string& text, const std::string& needle) {
    write_bytes(dir.file(name), text);
    try {
      load(dir.file(name));
      ADD_FAILURE() << name << " was accepted";
    } catch (const Error& e) {
      const std::string message = e.what();
      EXPECT_NE(std::string::npos, message.find(name)) << message;
      EXPECT_NE(std::string::npos, message.find(needle)) << message;
    }
  };
  expect_error("truncated.gltf", R"({"asset":{"version":"2.0"})", "invalid JSON");
  expect_error("array.gltf", "[1,2]", "not an object");
  expect_error("missing.gltf", R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"nowhere.bin"}]})",
               "nowhere.bin");
  write_bytes(dir.file("short.bin"), "abc");
  expect_error("short.gltf", R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"short.bin"}]})",
               "byteLength is 4");
  expect_error("base64.gltf",
               R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"data:application/octet-stream;base64,AAA="}]})",
               "byteLength is 4");
  const std::string buffer = R"("buffers":[{"byteLength":8,"uri":"data:application/octet-stream;base64,AAAAAAAAAAA="}])";
  expect_error("view.gltf",
               R"({"asset":{"version":"2.0"},)" + buffer + R"(,"bufferViews":[{"buffer":0,"byteOffset":4,"byteLength":8}]})",
               "bufferViews[0]");
  expect_error("accessor.gltf",
               R"({"asset":{"version":"2.0"},)" + buffer +
                   R"(,"bufferViews":[{"buffer":0,"byteLength":8}],"accessors":[{"bufferView":0,"componentType":5126,"count":1,"type":"VEC3"}]})",
               "accessors[0]");
  expect_error("huge.gltf",
               R"({"asset":{"version":"2.0"},"accessors":[{"componentType":5126,"count":1000000000000,"type":"VEC3"}]})",
               "accessors[0]");
  expect_error("type.gltf", R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":"4"}]})", "byteLength");
}

TEST(Document, MeshoptFallbackBufferWithoutUriLoadsAsZeros) {
  TempDir dir;
  // As gltfpack writes it: the compressed bytes in buffer 0, the uncompressed layout in a URI-less buffer 1.
  const std::string views =
      R"("bufferViews":[{"buffer":0,"byteLength":4},{"buffer":1,"byteLength":12,"byteStride":12,)"
      R"("extensions":{"EXT_meshopt_compression":{"buffer":0,"byteLength":4,"byteStride":12,"count":1,"mode":"ATTRIBUTES"}}}])";
  const std::string buffers =
      R"("buffers":[{"byteLength":4,"uri":"data:application/octet-stream;base64,AQIDBA=="},)"
      R"({"byteLength":12,"extensions":{"EXT_meshopt_compression":{"fallback":true}}}])";
  write_bytes(dir.file("meshopt.gltf"), R"({"asset":{"version":"2.0"},)" + buffers + "," + views +
                                            R"(,"accessors":[{"bufferView":1,"componentType":5126,"count":1,"type":"VEC3"}]})");
  const Document doc = load(dir.file("meshopt.gltf"));
  ASSERT_EQ(2u, doc.buffers.size());
  EXPECT_EQ(std::vector<uint8_t>(12, 0), doc.buffers[1]);
  EXPECT_EQ((std::vector<float>{0, 0, 0}), read_accessor_floats(doc, 0));

  // Without a meshopt bufferView, a URI-less buffer other than the GLB BIN chunk is still an error.
  write_bytes(dir.file("plain.gltf"), R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":12}]})");
  EXPECT_THROW(load(dir.file("plain.gltf")), Error);
}

TEST(Document, SaveIsAtomicAndRefusesToOverwriteTheInput) {
  TempDir dir;
  const std::string input = dir.file("input.glb");
  save(testing::make_triangle_document(), input);
  const std::string before = read_bytes(input);
  const Document doc = load(input);
  EXPECT_THROW(save(doc, input, {false, input}), Error);
  EXPECT_THROW(save(doc, dir.file("./input.glb"), {false, input}), Error);
  EXPECT_EQ(before, read_bytes(input));
  EXPECT_THROW(save(doc, dir.file("no/such/dir/out.glb")), Error);
  save(doc, dir.file("out.gltf"), {false, input});
  auto names = dir.entries();
  std::sort(names.begin(), names.end());
  EXPECT_EQ((std::vector<std::string>{"input.glb", "out.bin", "out.gltf"}), names) << "temp files left behind";
}

TEST(Document, AddBufferViewAlignsToFourBytes) {
  Document doc;
  const uint8_t three[3] = {1, 2, 3};
  const uint8_t four[4] = {4, 5, 6, 7};
  EXPECT_EQ(0, add_buffer_view(doc, three, 3));
  EXPECT_EQ(1, add_buffer_view(doc, four, 4));
  EXPECT_EQ(4u, doc.json["bufferViews"][1]["byteOffset"].get<size_t>());
  EXPECT_EQ(8u, doc.json["buffers"][0]["byteLength"].get<size_t>());
  EXPECT_EQ((std::vector<uint8_t>{1, 2, 3, 0, 4, 5, 6, 7}), doc.buffers[0]);
}

TEST(Document, CompactDropsUnreferencedViewsAndRenumbers) {
  Document doc = testing::make_triangle_document();  // views 0 (positions) and 1 (indices)
  const std::vector<uint8_t> junk(1000, 0xAB);
  const int unused = add_buffer_view(doc, junk.data(), junk.size());
  const uint8_t image[8] = {9, 9, 9, 9, 9, 9, 9, 9};
  const uint8_t draco[4] = {7, 7, 7, 7};
  const int image_view = add_buffer_view(doc, image, sizeof image);
  const int draco_view = add_buffer_view(doc, draco, sizeof draco);
  doc.json["images"] = json::array({{{"bufferView", image_view}, {"mimeType", "image/png"}}});
  doc.json["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"] = {
      {"bufferView", draco_view}, {"attributes", {{"POSITION", 0}}}};
  doc.json["meshes"][0]["extras"] = {{"note", "kept"}};
  const std::vector<float> positions = read_accessor_floats(doc, 0);
  ASSERT_EQ(2, unused);

  compact(doc);
  ASSERT_EQ(4u, doc.json["bufferViews"].size());
  EXPECT_EQ(2, doc.json["images"][0]["bufferView"].get<int>());
  EXPECT_EQ(3, doc.json["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"]["bufferView"].get<int>());
  EXPECT_EQ("kept", doc.json["meshes"][0]["extras"]["note"].get<std::string>());
  EXPECT_EQ(positions, read_accessor_floats(doc, 0));
  EXPECT_EQ((std::vector<uint32_t>{0, 1, 2}), read_indices(doc, 1));
  EXPECT_EQ(56u, doc.buffers[0].size());  // 36 + 6 (+2 padding) + 8 + 4: the 1000 junk bytes are gone
  EXPECT_EQ(56u, doc.json["buffers"][0]["byteLength"].get<size_t>());
  const std::vector<uint8_t> glb = to_glb_bytes(doc);
  EXPECT_EQ(glb.end(), std::search(glb.begin(), glb.end(), junk.begin(), junk.begin() + 16));
}

}  // namespace
}  // namespace tdct::gltf
