// Draco mesh coding for KHR_draco_mesh_compression, on Draco's core codec only (never draco/io, see
// docs/TOOLCHAIN.md). The encoder reports exactly which input vertex every decoded point came from,
// so per-vertex data that is not in the Draco stream (morph targets) can follow the decoded order.
#pragma once
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace tdct::gltf {

struct DracoInput {
  uint32_t vertex_count = 0;
  std::vector<uint32_t> indices;  // triangle list, 3 per face, each < vertex_count
  struct Attribute {
    std::string gltf_name;  // "POSITION", "NORMAL", "TEXCOORD_0", "COLOR_0", "JOINTS_0", ...
    int components = 0;
    std::vector<float> values;  // vertex_count * components
  };
  std::vector<Attribute> attributes;  // must contain POSITION with 3 components
};

// A bit count `compress` chooses per primitive from the error budget (see CompressOptions); encode_draco() itself
// needs every count resolved.
constexpr int kBitsFromBudget = -1;

// Quantization bits per attribute kind; 0 keeps that kind lossless (unquantized float). JOINTS_n
// attributes are always coded as lossless uint16.
struct DracoSettings {
  int position_bits = 12;
  int normal_bits = 10;
  int texcoord_bits = 12;
  int tangent_bits = 12;  // TANGENT (a generic attribute to Draco)
  int generic_bits = 12;  // COLOR_n, _CUSTOM and the rest
  // Skin weights become unsigned normalized integers of 8 or 16 bits (glTF's unorm8 / unorm16 WEIGHTS_n), rounded
  // so that every vertex's weights sum exactly to the maximum (glTF requires normalised weights), and are coded
  // losslessly as Draco integers; 0 keeps them float32 and exact (large: Draco stores unquantised floats raw).
  int weights_bits = 16;
  // For meshes without morph targets (nothing else indexes their vertices): equal attribute values and equal
  // vertices are merged first, so Edgebreaker connects the surface across normal and texture seams and through
  // flat-shaded (unwelded) faces, and predicts across them. The decoded vertex count and order then follow the
  // merged mesh and decoded_to_input is left empty.
  bool connect_seams = false;
  int encode_speed = 5;   // Draco speed, 0 (smallest) .. 10 (fastest)
  int decode_speed = 5;

  // Position, normal, tangent, texture-coordinate and weight bits left to the error budget.
  static DracoSettings from_budget() {
    DracoSettings s;
    s.position_bits = s.normal_bits = s.tangent_bits = s.texcoord_bits = s.weights_bits = kBitsFromBudget;
    return s;
  }
};

struct DracoOutput {
  std::vector<uint8_t> bytes;
  std::map<std::string, int> attribute_ids;  // glTF name -> Draco unique id (the extension's "attributes")
  uint32_t decoded_vertex_count = 0;
  std::vector<uint32_t> decoded_to_input;  // per decoded point: the input vertex it came from (not with connect_seams)
  std::vector<uint32_t> decoded_indices;   // the decoded triangle list
  std::vector<float> decoded_positions;    // decoded_vertex_count * 3, exactly what a decoder yields
  int weights_component_type = 5126;       // glTF componentType of WEIGHTS_n: 5121 / 5123 (normalized) or 5126
};

// The glTF componentType of WEIGHTS_n for a weights_bits setting (5121 unorm8, 5123 unorm16, 5126 float).
int weights_component_type(int weights_bits);

// What a loader reads back, without coding anything: WEIGHTS_n values (`components` per vertex) as coded with
// `weights_bits` (8 or 16: the normalized integers encode_draco writes; 0: the values), and POSITION values
// (xyz) as Draco quantises them with `bits` (a grid of 2^bits - 1 steps over the largest extent, from the
// per-axis minimum). The converter's track error control measures the animation with them.
std::vector<float> coded_skin_weights(const std::vector<float>& weights, int components, int weights_bits);
std::vector<float> quantised_positions(const std::vector<float>& xyz, int bits);

// Encodes with Edgebreaker in valence mode (Touma-Gotsman-like, forced), then decodes the bytes to
// fill the decoded_* fields.
//
// Mesh construction: every glTF vertex becomes its own Draco point with identity attribute mapping
// and no value or point deduplication, so vertices sharing a position stay distinct points (their
// morph deltas may differ). Edgebreaker builds connectivity from position value indices, so such
// vertices are not connected across a seam; an ordinary mesh decodes to exactly vertex_count points.
// The decoded count differs when Edgebreaker splits non-manifold vertices (more points, several
// mapping to one input vertex) or drops vertices no triangle references (fewer points).
// Degenerate triangles (a repeated index) are dropped, and so are vertices used only by them.
// Measured on the corpus: cow 2904 -> 2904, horse 8431 -> 8431, MorphStressTest 1504 -> 1504,
// AnimatedMorphSphere 1876 -> 1896 and CesiumMan 3273 -> 3572 (non-manifold splits), two
// RobotExpressive primitives 64 -> 62 (degenerate triangles).
// Throws Error on invalid input or when Draco fails.
DracoOutput encode_draco(const DracoInput& input, const DracoSettings& settings = {});

struct DracoDecoded {
  uint32_t vertex_count = 0;
  std::vector<uint32_t> indices;                    // triangle list
  std::map<int, std::vector<float>> attributes_by_id;  // Draco unique id -> vertex_count * components
  std::map<int, int> components_by_id;
};

// Decodes a Draco mesh stream; throws Error on corrupt input.
DracoDecoded decode_draco(const uint8_t* data, size_t size);

}  // namespace tdct::gltf
