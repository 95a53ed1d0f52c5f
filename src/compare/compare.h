// `gltf-tdct compare A B`: how far B's vertex positions are from A's, evaluated as a glTF loader shows
// them (docs METRICS.md), and in the converter's key-frame form (frame 0 = base, frame t + 1 = base +
// target t). Reads plain glTF, KHR_mesh_quantization, KHR_draco_mesh_compression, EXT_meshopt_compression
// and EXT_tdct_compression; B's vertices may be reordered, split or merged.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace tdct::compare {

struct ErrorStats {
  uint64_t vertices = 0, frames = 0;  // for an overall row: vertices summed over primitives, frames = 0
  uint64_t vertex_frames = 0;
  double diagonal = 0;                // frame-0 bounding-box diagonal of A (0 in overall rows)
  double rmse = 0, max_error = 0;     // model units: mean over frames of the frame rmse; largest vertex error
  double rmse_percent = 0, max_percent = 0;  // the same in % of the diagonal
  double kg = 0;                      // Karni-Gotsman error, %
  double squared_error = 0, squared_spread = 0;  // ||A - B||_F^2 and ||A - E(A)||_F^2, KG's terms
};

struct PrimitiveComparison {
  int node = 0, mesh = 0, primitive = 0;  // A's
  size_t targets_a = 0, targets_b = 0;    // B's: the most targets among the matched B primitives
  bool compared = false;                  // false: no B geometry to compare with (see note)
  std::string note;
  ErrorStats stats;
};

struct FormComparison {
  std::vector<PrimitiveComparison> primitives;
  ErrorStats overall;  // rmse weighted by V * F, max over primitives, KG from the summed terms
  double bpfv_file = 0;  // 8 * bytes_b / (V * F) over the compared primitives
};

struct AnimationComparison {
  int index_a = 0, index_b = -1;  // -1: B has no such animation
  std::string name;
  size_t channels_a = 0, channels_b = 0, keys_a = 0, keys_b = 0;
  bool resampled = false;  // B's keyframe times are not A's
};

struct CompareReport {
  std::string path_a, path_b;
  uint64_t bytes_a = 0, bytes_b = 0;  // file + external buffers and images
  bool matched_by_primitive = true;   // false: B's meshes are restructured, matched against all of B's vertices
  FormComparison animated, keyframes;
  std::vector<AnimationComparison> animations;
  size_t targets_dropped = 0;   // A primitives whose matched B primitives have fewer morph targets
  size_t channels_dropped = 0;  // channels A has and B lacks, over all animations
  bool keyframes_resampled = false;
};

// Throws gltf::Error (or tdct::gltf::ConvertError from the decompression of B) on unreadable input.
CompareReport compare_files(const std::string& path_a, const std::string& path_b);

std::string format_table(const CompareReport& report);
nlohmann::json to_json(const CompareReport& report);

}  // namespace tdct::compare
