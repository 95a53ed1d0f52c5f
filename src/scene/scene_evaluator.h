// Vertex positions of a glTF scene as a loader would show them: node hierarchy, animation channels
// (translation/rotation/scale/weights; LINEAR, STEP, CUBICSPLINE), default mesh.weights / node.weights,
// morph targets and skinning (joints' world matrices times inverseBindMatrices).
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "gltf/document.h"

namespace tdct::scene {

using Matrix4 = std::array<double, 16>;  // column-major, as glTF stores matrices

// One primitive of one node that draws a mesh.
struct PrimitiveInstance {
  int node = 0, mesh = 0, primitive = 0;
};

// What to evaluate. `animation` < 0 is the static pose (no channel applied). `keyframe` >= 0 selects the
// key-frame form instead of the mesh's weights: 0 = the base shape, t + 1 = base + target t, at the pose.
struct Pose {
  int animation = -1;
  double time = 0;
  int keyframe = -1;
};

class SceneEvaluator {
 public:
  // Reads every accessor it needs up front; throws gltf::Error on an inconsistent animation or skin.
  explicit SceneEvaluator(const gltf::Document& doc);

  // Every primitive of every mesh node in the default scene (all root nodes when there is no scene).
  const std::vector<PrimitiveInstance>& instances() const { return instances_; }
  size_t vertex_count(const PrimitiveInstance& p) const;
  size_t target_count(const PrimitiveInstance& p) const;
  size_t mesh_count() const { return meshes_.size(); }
  size_t primitive_count(int mesh) const { return meshes_[size_t(mesh)].size(); }

  size_t animation_count() const { return animations_.size(); }
  const std::string& animation_name(int animation) const { return animations_[size_t(animation)].name; }
  size_t channel_count(int animation) const { return animations_[size_t(animation)].channels.size(); }
  // Sorted union of the input times of every channel of the animation.
  std::vector<double> keyframe_times(int animation) const;
  // Sorted union of the input times of the channels that move `p`: its node's weights, the TRS of the node
  // and its ancestors and, when skinned, of every joint and the joints' ancestors. Empty if none does.
  std::vector<double> driving_times(int animation, const PrimitiveInstance& p) const;

  // World-space positions of `p` (vertex_count * 3) in every pose, vertex-major: out[(v * poses + f) * 3 + c].
  // Poses are evaluated on the threads of parallel.h; each value is computed the same way whatever their number.
  std::vector<double> trajectories(const PrimitiveInstance& p, const std::vector<Pose>& poses) const;
  // The same into `out`, whose storage is reused when it already has the size (every value is overwritten): a
  // caller that evaluates many times saves allocating and zeroing megabytes each time.
  void trajectories(const PrimitiveInstance& p, const std::vector<Pose>& poses, std::vector<double>& out) const;

  // Evaluates as if sampler accessor `accessor` (an input or output of some channel) held `values` as floats:
  // the converter's track error control measures candidate decodings without copying and rereading the document.
  // Returns false if no channel reads the accessor; throws gltf::Error if the value count differs from its data.
  bool replace_accessor_values(int accessor, const std::vector<float>& values);
  // Evaluates mesh `mesh`'s primitive `primitive` as if its base held `positions` (vertices * 3) and, per
  // JOINTS_n/WEIGHTS_n set, `skin_weights` (vertices * 4; empty: unchanged): the converter's track error control
  // measures with the values its Draco bases will decode to. Throws gltf::Error on a count mismatch.
  void replace_base(int mesh, int primitive, const std::vector<float>& positions,
                    const std::vector<std::vector<float>>& skin_weights);

  // True when `p` has a NORMAL attribute of its vertex count (else normal_trajectories() is empty).
  bool has_normals(const PrimitiveInstance& p) const;
  // World-space unit normals of `p` in every pose, laid out like trajectories(): base NORMAL plus the weighted
  // NORMAL target deltas, then skinned with the weighted joint matrices' inverse transposes (sum_j w_j M_j^-T n,
  // as the Khronos sample viewer does) or the node's world inverse transpose, then renormalised.
  std::vector<double> normal_trajectories(const PrimitiveInstance& p, const std::vector<Pose>& poses) const;
  // Every node's world matrix at `pose` (index = node).
  std::vector<Matrix4> world_matrices(const Pose& pose) const;
  // Every node's morph weights at `pose` (index = node; node.weights, else mesh.weights, else zeros, animated).
  std::vector<std::vector<double>> morph_weights(const Pose& pose) const;

  // How far each node's channels reach, at a pose: lever[n] is the largest distance from node n's world origin
  // to a vertex n moves (skinned through a joint in n's subtree, or a mesh on n or below it), i.e. the vertex
  // displacement per radian of rotation of n; morph_reach[n] is, for a node drawing a mesh with morph targets,
  // the largest world-space length of a target displacement (the displacement per unit of weight).
  // With `instance_scale` (one factor per instances() entry), every displacement of an instance's vertices counts
  // multiplied by its factor, and scale[n] is the largest factor among the instances whose vertices n moves (0
  // where it moves none); without it, every factor is 1.
  struct Reach {
    std::vector<double> lever, morph_reach, scale;
  };
  Reach reach(const Pose& pose, const std::vector<double>& instance_scale = {}) const;

 private:
  enum class Path { Translation, Rotation, Scale, Weights };
  enum class Interpolation { Linear, Step, CubicSpline };
  struct Channel {
    int node = 0;
    Path path = Path::Translation;
    Interpolation interpolation = Interpolation::Linear;
    std::vector<float> times, values;
    size_t components = 0;  // floats per key (per value, tangents excluded)
    int input_accessor = -1, output_accessor = -1;
  };
  struct Animation {
    std::string name;
    std::vector<Channel> channels;
  };
  struct Node {
    int parent = -1, mesh = -1, skin = -1;
    bool has_matrix = false;
    Matrix4 matrix{};
    std::array<double, 3> translation{0, 0, 0}, scale{1, 1, 1};
    std::array<double, 4> rotation{0, 0, 0, 1};
    std::vector<double> weights;  // node.weights, else mesh.weights, else zeros
  };
  struct Primitive {
    std::vector<float> positions;                // vertices * 3
    std::vector<std::vector<float>> targets;     // per target: vertices * 3 POSITION deltas (zeros if absent)
    // Per target: every POSITION delta is finite, so a zero weight adds exactly nothing (0 * delta = 0) and
    // the target can be skipped (one-hot key-frame weights touch one target per pose, not all of them).
    std::vector<char> target_finite, normal_target_finite;
    std::vector<float> normals;                  // vertices * 3, empty without a usable NORMAL
    std::vector<std::vector<float>> normal_targets;  // per target: NORMAL deltas (zeros if absent)
    std::vector<std::vector<float>> joints, skin_weights;  // per JOINTS_n/WEIGHTS_n set: vertices * 4
  };
  struct Skin {
    std::vector<int> joints;
    std::vector<Matrix4> inverse_bind;
  };
  // Node world matrices and morph weights at one pose.
  struct PoseState {
    std::vector<Matrix4> world;
    std::vector<std::vector<double>> weights;
  };

  PoseState pose_state(const Pose& pose) const;
  void add_channel_times(const Animation& animation, int node, bool with_weights, std::vector<double>& times) const;

  std::vector<Node> nodes_;
  std::vector<std::vector<Primitive>> meshes_;
  std::vector<Skin> skins_;
  std::vector<Animation> animations_;
  std::vector<PrimitiveInstance> instances_;
  std::vector<int> parents_first_;  // every node, each after its parent (world matrices in one pass)
};

}  // namespace tdct::scene
