// Helpers shared by the glTF layer tests.
#pragma once
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "gltf/accessor.h"
#include "gltf/document.h"

namespace tdct::gltf::testing {

// A fresh directory under the system temp dir, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "tdct_gltf_test.XXXXXX").string();
    if (!::mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& entry : std::filesystem::directory_iterator(path_)) names.push_back(entry.path().filename().string());
    return names;
  }

 private:
  std::filesystem::path path_;
};

inline std::filesystem::path corpus_dir() { return TDCT_CORPUS_DIR; }

// Every .gltf/.glb under the shared corpus, sorted; empty when the corpus is absent.
inline std::vector<std::filesystem::path> corpus_files() {
  std::vector<std::filesystem::path> files;
  if (!std::filesystem::is_directory(corpus_dir())) return files;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(corpus_dir())) {
    const std::string ext = entry.path().extension().string();
    if (entry.is_regular_file() && (ext == ".gltf" || ext == ".glb")) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// One triangle with POSITION (min/max) and uint16 indices: a small valid document.
inline Document make_triangle_document() {
  Document doc;
  doc.json = {{"asset", {{"version", "2.0"}}}};
  const float positions[] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint32_t indices[] = {0, 1, 2};
  nlohmann::json primitive;
  primitive["attributes"]["POSITION"] = add_float_accessor(doc, positions, 3, "VEC3", true, true);
  primitive["indices"] = add_index_accessor(doc, indices, 3);
  doc.json["meshes"] = nlohmann::json::array({{{"primitives", nlohmann::json::array({primitive})}}});
  return doc;
}

}  // namespace tdct::gltf::testing
