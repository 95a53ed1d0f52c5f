// validate.h and the read policy: structural checks that need more than a one-change file of
// tests/fuzz/must_fail_gltf (deep hierarchies, confined external reads, symlinks).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "../corpus_skip.h"
#include "gltf/validate.h"
#include "test_util.h"

namespace tdct::gltf {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::TempDir;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// A triangle on the leaf of a chain of `depth` nodes.
Document chain_document(size_t depth) {
  Document doc = testing::make_triangle_document();
  json nodes = json::array();
  for (size_t i = 0; i + 1 < depth; ++i) nodes.push_back({{"children", {i + 1}}});
  nodes.push_back({{"mesh", 0}});
  doc.json["nodes"] = std::move(nodes);
  doc.json["scenes"] = json::array({{{"nodes", {0}}}});
  return doc;
}

TEST(Validate, AMillionNodeChainValidatesWithoutRecursion) {
  // Recursion per level would overflow the stack long before a million levels.
  Document doc = chain_document(1000000);
  EXPECT_NO_THROW(validate_document(doc));
  doc.json["nodes"][999999]["children"] = {0};  // close the chain into a cycle
  doc.json["scenes"][0]["nodes"] = json::array();
  EXPECT_EQ(error_of([&] { validate_document(doc); }),
            "nodes[999999].children: nodes[0] is its own ancestor (the node hierarchy has a cycle)");
}

TEST(Validate, ParseRefusesDeepJsonBeforeBuildingIt) {
  const std::string text = "{\"asset\":{\"version\":\"2.0\"},\"extras\":" + std::string(100000, '[') +
                           std::string(100000, ']') + "}";
  const std::string error = error_of([&] {
    parse(reinterpret_cast<const uint8_t*>(text.data()), text.size(), ".", "deep.gltf");
  });
  EXPECT_EQ(error, "deep.gltf: the JSON nests objects and arrays deeper than 512 levels");
  // Brackets inside strings do not count.
  const std::string quoted = "{\"a\":\"" + std::string(1000, '[') + "\"}";
  EXPECT_EQ(json_nesting_depth(reinterpret_cast<const uint8_t*>(quoted.data()), quoted.size()), 1u);
}

TEST(Validate, EveryValidatedSampleStillLoads) {
  const auto files = testing::corpus_files();
  if (files.empty()) TDCT_SKIP_WITHOUT_CORPUS("shared corpus not found at " << testing::corpus_dir());
  for (const auto& file : files) EXPECT_NO_THROW(load(file.string())) << file;
}

// A .gltf in `dir` whose buffer 0 is the external `uri` (12 bytes: one float VEC3 accessor).
void write_external_gltf(const fs::path& gltf, const std::string& uri) {
  const json doc = {{"asset", {{"version", "2.0"}}},
                    {"buffers", {{{"byteLength", 12}, {"uri", uri}}}},
                    {"bufferViews", {{{"buffer", 0}, {"byteLength", 12}}}},
                    {"accessors", {{{"bufferView", 0}, {"componentType", 5126}, {"count", 1}, {"type", "VEC3"}}}}};
  std::ofstream(gltf) << doc.dump();
}

void write_bytes(const fs::path& path, size_t n) { std::ofstream(path, std::ios::binary) << std::string(n, '\1'); }

// Restores the process-wide policy whatever a test does.
struct PolicyGuard {
  ~PolicyGuard() { set_read_policy(ReadPolicy()); }
};

TEST(ReadPolicy, RootConfinesExternalBuffersAndFollowsSymlinks) {
  PolicyGuard guard;
  TempDir tmp;
  const fs::path root = tmp.path() / "upload";
  fs::create_directories(root / "sub");
  write_bytes(root / "inside.bin", 12);
  write_bytes(tmp.path() / "outside.bin", 12);
  fs::create_symlink(tmp.path() / "outside.bin", root / "link_out.bin");
  fs::create_symlink(root / "inside.bin", root / "sub" / "link_in.bin");
  write_external_gltf(root / "in.gltf", "inside.bin");
  write_external_gltf(root / "climb.gltf", "../outside.bin");
  write_external_gltf(root / "link_out.gltf", "link_out.bin");
  write_external_gltf(root / "sub" / "link_in.gltf", "link_in.bin");
  write_external_gltf(root / "sub" / "up.gltf", "../inside.bin");

  // Without a root, relative paths may climb (an asset's ../textures is common) and links are followed.
  EXPECT_NO_THROW(load((root / "climb.gltf").string()));
  EXPECT_NO_THROW(load((root / "link_out.gltf").string()));

  ReadPolicy policy;
  policy.root = root.string();
  set_read_policy(policy);
  EXPECT_NO_THROW(load((root / "in.gltf").string()));
  EXPECT_NO_THROW(load((root / "sub" / "up.gltf").string()));      // climbs, but stays inside the root
  EXPECT_NO_THROW(load((root / "sub" / "link_in.gltf").string()));  // a link to a file inside the root
  const std::string canonical_outside = fs::canonical(tmp.path() / "outside.bin").string();
  EXPECT_NE(error_of([&] { load((root / "climb.gltf").string()); })
                .find("buffers[0]: ../outside.bin resolves to " + canonical_outside + ", outside --root"),
            std::string::npos);
  EXPECT_NE(error_of([&] { load((root / "link_out.gltf").string()); })
                .find("buffers[0]: link_out.bin resolves to " + canonical_outside + ", outside --root"),
            std::string::npos);
  // A root given with a trailing separator or through ".." means the same directory.
  policy.root = (tmp.path() / "upload" / "sub" / ".." / "").string();
  set_read_policy(policy);
  EXPECT_NO_THROW(load((root / "in.gltf").string()));
  EXPECT_NE(error_of([&] { load((root / "climb.gltf").string()); }).find("outside --root"), std::string::npos);
  // A sibling whose name starts like the root is outside it.
  fs::create_directories(tmp.path() / "upload2");
  write_bytes(tmp.path() / "upload2" / "x.bin", 12);
  write_external_gltf(root / "sibling.gltf", "../upload2/x.bin");
  EXPECT_NE(error_of([&] { load((root / "sibling.gltf").string()); }).find("outside --root"), std::string::npos);
}

TEST(ReadPolicy, AbsolutePathsFileUrisAndNonRegularFilesAreAlwaysRefused) {
  TempDir tmp;
  write_bytes(tmp.path() / "data.bin", 12);
  const std::string absolute = (tmp.path() / "data.bin").string();
  const std::pair<std::string, std::string> cases[] = {
      {absolute, "buffers[0]: absolute path " + absolute + " is refused"},
      {"file://" + absolute, "buffers[0]: file: URI file://" + absolute + " is refused"},
      {"FILE:data.bin", "buffers[0]: file: URI FILE:data.bin is refused"},
      {"%2Fetc%2Fhostname", "buffers[0]: absolute path %2Fetc%2Fhostname is refused"},
      {"C:/data.bin", "buffers[0]: absolute path C:/data.bin is refused"},
      {"ftp://host/data.bin", "buffers[0]: URI ftp://host/data.bin is not supported"},
      {".", "is not a regular file"},
  };
  for (const auto& [uri, message] : cases) {
    write_external_gltf(tmp.path() / "in.gltf", uri);
    const std::string error = error_of([&] { load(tmp.file("in.gltf")); });
    EXPECT_NE(error.find(message), std::string::npos) << uri << ": " << error;
  }
  // The same file by a relative path loads.
  write_external_gltf(tmp.path() / "in.gltf", "data.bin");
  EXPECT_NO_THROW(load(tmp.file("in.gltf")));
}

}  // namespace
}  // namespace tdct::gltf
