#include "scene_evaluator.h"

#include <algorithm>
#include <cmath>

#include "common/parallel.h"
#include "gltf/accessor.h"

namespace tdct::scene {
namespace {

using nlohmann::json;
using gltf::Error;

const json& member(const json& j, const char* key) {
  static const json kEmpty = json::array();
  const auto it = j.find(key);
  return it == j.end() ? kEmpty : *it;
}

Matrix4 identity() { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; }

Matrix4 multiply(const Matrix4& a, const Matrix4& b) {
  Matrix4 r{};
  for (int col = 0; col < 4; ++col)
    for (int row = 0; row < 4; ++row) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += a[k * 4 + row] * b[col * 4 + k];
      r[col * 4 + row] = s;
    }
  return r;
}

Matrix4 trs_matrix(const std::array<double, 3>& t, std::array<double, 4> q, const std::array<double, 3>& s) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (n > 0)
    for (double& c : q) c /= n;
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  const double rotation[9] = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w),     2 * (x * z - y * w),
                              2 * (x * y - z * w),     1 - 2 * (x * x + z * z), 2 * (y * z + x * w),
                              2 * (x * z + y * w),     2 * (y * z - x * w),     1 - 2 * (x * x + y * y)};
  Matrix4 m = identity();
  for (int col = 0; col < 3; ++col)
    for (int row = 0; row < 3; ++row) m[col * 4 + row] = rotation[col * 3 + row] * s[size_t(col)];
  for (int row = 0; row < 3; ++row) m[12 + row] = t[size_t(row)];
  return m;
}

// The inverse transpose of m's upper 3x3 (the cofactor matrix over the determinant); zeros when singular.
std::array<double, 9> normal_matrix(const Matrix4& m) {
  auto a = [&](int row, int col) { return m[size_t(col * 4 + row)]; };
  std::array<double, 9> c{};  // column-major cofactors
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) {
      const int r1 = (row + 1) % 3, r2 = (row + 2) % 3, c1 = (col + 1) % 3, c2 = (col + 2) % 3;
      c[size_t(col * 3 + row)] = a(r1, c1) * a(r2, c2) - a(r1, c2) * a(r2, c1);
    }
  const double det = a(0, 0) * c[0] + a(0, 1) * c[3] + a(0, 2) * c[6];
  for (double& x : c) x = det != 0 ? x / det : 0;
  return c;
}

void transform_normal(const std::array<double, 9>& m, const double n[3], double out[3]) {
  for (int row = 0; row < 3; ++row) out[row] = m[size_t(row)] * n[0] + m[size_t(3 + row)] * n[1] + m[size_t(6 + row)] * n[2];
}

void transform_point(const Matrix4& m, const double p[3], double out[3]) {
  for (int row = 0; row < 3; ++row) out[row] = m[row] * p[0] + m[4 + row] * p[1] + m[8 + row] * p[2] + m[12 + row];
}

std::vector<double> slerp(const float* a, const float* b, double s) {
  double dot = 0;
  for (int i = 0; i < 4; ++i) dot += double(a[i]) * b[i];
  const double sign = dot < 0 ? -1 : 1;  // the shorter arc
  dot = std::abs(dot);
  double wa = 1 - s, wb = s;
  if (dot < 1 - 1e-9) {
    const double angle = std::acos(std::min(1.0, dot));
    wa = std::sin((1 - s) * angle) / std::sin(angle);
    wb = std::sin(s * angle) / std::sin(angle);
  }
  std::vector<double> r(4);
  for (int i = 0; i < 4; ++i) r[size_t(i)] = wa * a[i] + sign * wb * b[i];
  return r;
}

}  // namespace

SceneEvaluator::SceneEvaluator(const gltf::Document& doc) {
  const json& root = doc.json;
  for (const json& mesh : member(root, "meshes")) {
    std::vector<Primitive> primitives;
    for (const json& prim : member(mesh, "primitives")) {
      Primitive p;
      const json& attributes = prim.at("attributes");
      if (!attributes.contains("POSITION")) throw Error("a mesh primitive has no POSITION");
      p.positions = gltf::read_accessor_floats(doc, attributes["POSITION"].get<int>());
      const size_t vertices = p.positions.size() / 3;
      for (const json& target : member(prim, "targets")) {
        p.targets.push_back(target.contains("POSITION") ? gltf::read_accessor_floats(doc, target["POSITION"].get<int>())
                                                        : std::vector<float>(vertices * 3, 0.0f));
        if (p.targets.back().size() != vertices * 3) throw Error("a morph target's POSITION count differs from the base");
      }
      // Normals are optional for every caller that only needs positions: an unusable NORMAL is ignored, not an error.
      if (attributes.contains("NORMAL")) {
        p.normals = gltf::read_accessor_floats(doc, attributes["NORMAL"].get<int>());
        for (const json& target : member(prim, "targets")) {
          p.normal_targets.push_back(target.contains("NORMAL") ? gltf::read_accessor_floats(doc, target["NORMAL"].get<int>())
                                                               : std::vector<float>(vertices * 3, 0.0f));
          if (p.normal_targets.back().size() != vertices * 3) p.normals.clear();
        }
        if (p.normals.size() != vertices * 3) {
          p.normals.clear();
          p.normal_targets.clear();
        }
      }
      auto all_finite = [](const std::vector<float>& v) {
        return std::all_of(v.begin(), v.end(), [](float x) { return std::isfinite(x); });
      };
      for (const std::vector<float>& t : p.targets) p.target_finite.push_back(all_finite(t));
      for (const std::vector<float>& t : p.normal_targets) p.normal_target_finite.push_back(all_finite(t));
      for (int set = 0; attributes.contains("JOINTS_" + std::to_string(set)); ++set) {
        const std::string index = std::to_string(set);
        if (!attributes.contains("WEIGHTS_" + index)) break;
        p.joints.push_back(gltf::read_accessor_floats(doc, attributes["JOINTS_" + index].get<int>()));
        p.skin_weights.push_back(gltf::read_accessor_floats(doc, attributes["WEIGHTS_" + index].get<int>()));
        if (p.joints.back().size() != vertices * 4 || p.skin_weights.back().size() != vertices * 4)
          throw Error("JOINTS_" + index + "/WEIGHTS_" + index + " are not VEC4 of the vertex count");
      }
      primitives.push_back(std::move(p));
    }
    meshes_.push_back(std::move(primitives));
  }

  const json& nodes = member(root, "nodes");
  nodes_.resize(nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) {
    const json& n = nodes[i];
    Node& node = nodes_[i];
    node.mesh = n.value("mesh", -1);
    node.skin = n.value("skin", -1);
    if (node.mesh >= int(meshes_.size())) throw Error("nodes[" + std::to_string(i) + "].mesh does not exist");
    if (n.contains("matrix")) {
      node.has_matrix = true;
      for (size_t k = 0; k < 16; ++k) node.matrix[k] = n["matrix"].at(k).get<double>();
    }
    for (size_t k = 0; k < 3 && n.contains("translation"); ++k) node.translation[k] = n["translation"].at(k).get<double>();
    for (size_t k = 0; k < 4 && n.contains("rotation"); ++k) node.rotation[k] = n["rotation"].at(k).get<double>();
    for (size_t k = 0; k < 3 && n.contains("scale"); ++k) node.scale[k] = n["scale"].at(k).get<double>();
    for (const json& child : member(n, "children")) {
      const size_t c = child.get<size_t>();
      if (c >= nodes.size() || nodes_[c].parent >= 0) throw Error("the node hierarchy is not a forest");
      nodes_[c].parent = int(i);
    }
    if (node.mesh >= 0) {
      size_t targets = 0;
      for (const Primitive& p : meshes_[size_t(node.mesh)]) targets = std::max(targets, p.targets.size());
      const json& defaults = n.contains("weights") ? n["weights"] : member(root["meshes"][size_t(node.mesh)], "weights");
      node.weights.assign(targets, 0.0);
      for (size_t k = 0; k < targets && k < defaults.size(); ++k) node.weights[k] = defaults[k].get<double>();
    }
  }

  for (const json& s : member(root, "skins")) {
    Skin skin;
    for (const json& j : member(s, "joints")) {
      skin.joints.push_back(j.get<int>());
      if (skin.joints.back() < 0 || size_t(skin.joints.back()) >= nodes_.size()) throw Error("a skin joint does not exist");
    }
    skin.inverse_bind.assign(skin.joints.size(), identity());
    if (s.contains("inverseBindMatrices")) {
      const std::vector<float> m = gltf::read_accessor_floats(doc, s["inverseBindMatrices"].get<int>());
      if (m.size() < skin.joints.size() * 16) throw Error("a skin has fewer inverseBindMatrices than joints");
      for (size_t j = 0; j < skin.joints.size(); ++j) std::copy_n(m.begin() + long(j * 16), 16, skin.inverse_bind[j].begin());
    }
    skins_.push_back(std::move(skin));
  }

  for (const json& a : member(root, "animations")) {
    Animation animation;
    animation.name = a.value("name", std::string());
    const json& samplers = member(a, "samplers");
    for (const json& c : member(a, "channels")) {
      const json& target = c.at("target");
      if (!target.contains("node")) continue;  // e.g. KHR_animation_pointer targets: not geometry
      Channel channel;
      channel.node = target["node"].get<int>();
      if (channel.node < 0 || size_t(channel.node) >= nodes_.size()) throw Error("an animation channel targets no node");
      const std::string path = target.at("path").get<std::string>();
      if (path == "translation") channel.path = Path::Translation;
      else if (path == "rotation") channel.path = Path::Rotation;
      else if (path == "scale") channel.path = Path::Scale;
      else if (path == "weights") channel.path = Path::Weights;
      else continue;
      const json& sampler = samplers.at(c.at("sampler").get<size_t>());
      const std::string interpolation = sampler.value("interpolation", std::string("LINEAR"));
      channel.interpolation = interpolation == "STEP"          ? Interpolation::Step
                              : interpolation == "CUBICSPLINE" ? Interpolation::CubicSpline
                                                               : Interpolation::Linear;
      channel.input_accessor = sampler.at("input").get<int>();
      channel.output_accessor = sampler.at("output").get<int>();
      channel.times = gltf::read_accessor_floats(doc, channel.input_accessor);
      channel.values = gltf::read_accessor_floats(doc, channel.output_accessor);
      const size_t per_key = channel.interpolation == Interpolation::CubicSpline ? 3 : 1;
      if (channel.times.empty() || channel.values.size() % (channel.times.size() * per_key) != 0)
        throw Error("an animation sampler's output does not match its input count");
      channel.components = channel.values.size() / (channel.times.size() * per_key);
      animation.channels.push_back(std::move(channel));
    }
    animations_.push_back(std::move(animation));
  }

  std::vector<int> roots;
  const json& scenes = member(root, "scenes");
  if (!scenes.empty()) {
    for (const json& n : member(scenes.at(root.value("scene", size_t(0))), "nodes")) roots.push_back(n.get<int>());
  } else {
    for (size_t i = 0; i < nodes_.size(); ++i)
      if (nodes_[i].parent < 0) roots.push_back(int(i));
  }
  // Depth-first, children in order, with an explicit stack: hierarchies may be arbitrarily deep.
  std::vector<int> stack(roots.rbegin(), roots.rend());
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    if (n < 0 || size_t(n) >= nodes_.size()) throw Error("a scene refers to a node that does not exist");
    if (nodes_[size_t(n)].mesh >= 0)
      for (size_t p = 0; p < meshes_[size_t(nodes_[size_t(n)].mesh)].size(); ++p)
        instances_.push_back({n, nodes_[size_t(n)].mesh, int(p)});
    const json& children = member(nodes[size_t(n)], "children");
    for (auto child = children.rbegin(); child != children.rend(); ++child) stack.push_back(child->get<int>());
  }

  // Parents before children, so world matrices are one pass (no recursion); a cycle leaves nodes unordered.
  std::vector<std::vector<int>> children_of(nodes_.size());
  for (size_t n = 0; n < nodes_.size(); ++n)
    if (nodes_[n].parent >= 0) children_of[size_t(nodes_[n].parent)].push_back(int(n));
  for (size_t n = 0; n < nodes_.size(); ++n)
    if (nodes_[n].parent < 0) parents_first_.push_back(int(n));
  for (size_t i = 0; i < parents_first_.size(); ++i)
    for (int c : children_of[size_t(parents_first_[i])]) parents_first_.push_back(c);
  if (parents_first_.size() != nodes_.size()) throw Error("the node hierarchy has a cycle");
}

size_t SceneEvaluator::vertex_count(const PrimitiveInstance& p) const {
  return meshes_[size_t(p.mesh)][size_t(p.primitive)].positions.size() / 3;
}

size_t SceneEvaluator::target_count(const PrimitiveInstance& p) const {
  return meshes_[size_t(p.mesh)][size_t(p.primitive)].targets.size();
}

std::vector<double> SceneEvaluator::keyframe_times(int animation) const {
  std::vector<double> times;
  for (const Channel& c : animations_[size_t(animation)].channels) times.insert(times.end(), c.times.begin(), c.times.end());
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  return times;
}

void SceneEvaluator::add_channel_times(const Animation& animation, int node, bool with_weights,
                                       std::vector<double>& times) const {
  for (const Channel& c : animation.channels)
    if (c.node == node && (with_weights || c.path != Path::Weights)) times.insert(times.end(), c.times.begin(), c.times.end());
}

std::vector<double> SceneEvaluator::driving_times(int animation, const PrimitiveInstance& p) const {
  const Animation& a = animations_[size_t(animation)];
  std::vector<double> times;
  add_channel_times(a, p.node, true, times);
  const int skin = nodes_[size_t(p.node)].skin;
  std::vector<int> movers;  // nodes whose transform moves the vertices
  std::vector<char> seen(nodes_.size(), 0);
  // Each walk up stops at a node already collected: linear in the nodes however many joints share ancestors.
  auto add_with_ancestors = [&](int node) {
    for (int n = node; n >= 0 && !seen[size_t(n)]; n = nodes_[size_t(n)].parent) {
      seen[size_t(n)] = 1;
      movers.push_back(n);
    }
  };
  if (skin >= 0) {
    for (int joint : skins_[size_t(skin)].joints) add_with_ancestors(joint);
  } else {
    add_with_ancestors(p.node);
  }
  std::sort(movers.begin(), movers.end());
  for (int n : movers)
    if (n != p.node || skin >= 0) add_channel_times(a, n, false, times);
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  return times;
}

namespace {

// The channel's value at `t` (clamped to its key range), per glTF 2.0 Appendix C.
template <class ChannelT>
std::vector<double> sample(const ChannelT& c, double t, bool is_rotation, bool cubic, bool step) {
  const size_t n = c.times.size(), k = c.components, per_key = cubic ? 3 : 1;
  auto value = [&](size_t key) { return c.values.data() + (key * per_key + (cubic ? 1 : 0)) * k; };
  std::vector<double> out(k);
  size_t i = 0;
  double s = 0;
  if (t <= c.times[0]) {
    i = 0;
  } else if (t >= c.times[n - 1]) {
    i = n - 1;
  } else {
    i = size_t(std::upper_bound(c.times.begin(), c.times.end(), float(t)) - c.times.begin()) - 1;
    while (i + 1 < n && c.times[i + 1] <= t) ++i;
    while (i > 0 && c.times[i] > t) --i;
    s = (t - c.times[i]) / (double(c.times[i + 1]) - c.times[i]);
  }
  if (s == 0 || step) {
    for (size_t j = 0; j < k; ++j) out[j] = value(i)[j];
    return out;
  }
  if (cubic) {
    const double dt = double(c.times[i + 1]) - c.times[i];
    const float* out_tangent = c.values.data() + (i * 3 + 2) * k;
    const float* in_tangent = c.values.data() + ((i + 1) * 3) * k;
    const double s2 = s * s, s3 = s2 * s;
    for (size_t j = 0; j < k; ++j)
      out[j] = (2 * s3 - 3 * s2 + 1) * value(i)[j] + (s3 - 2 * s2 + s) * dt * out_tangent[j] +
               (-2 * s3 + 3 * s2) * value(i + 1)[j] + (s3 - s2) * dt * in_tangent[j];
  } else if (is_rotation && k == 4) {
    out = slerp(value(i), value(i + 1), s);
  } else {
    for (size_t j = 0; j < k; ++j) out[j] = (1 - s) * value(i)[j] + s * value(i + 1)[j];
  }
  return out;
}

}  // namespace

SceneEvaluator::PoseState SceneEvaluator::pose_state(const Pose& pose) const {
  std::vector<Node> nodes = nodes_;
  if (pose.animation >= 0)
    for (const Channel& c : animations_[size_t(pose.animation)].channels) {
      const std::vector<double> v = sample(c, pose.time, c.path == Path::Rotation,
                                           c.interpolation == Interpolation::CubicSpline, c.interpolation == Interpolation::Step);
      Node& node = nodes[size_t(c.node)];
      if (c.path == Path::Weights) {
        for (size_t k = 0; k < v.size() && k < node.weights.size(); ++k) node.weights[k] = v[k];
        continue;
      }
      node.has_matrix = false;  // animated nodes use TRS (glTF forbids animating a node with a matrix)
      if (c.path == Path::Translation && v.size() == 3) std::copy(v.begin(), v.end(), node.translation.begin());
      else if (c.path == Path::Rotation && v.size() == 4) std::copy(v.begin(), v.end(), node.rotation.begin());
      else if (c.path == Path::Scale && v.size() == 3) std::copy(v.begin(), v.end(), node.scale.begin());
    }
  PoseState state;
  state.world.resize(nodes.size());
  for (int index : parents_first_) {
    const Node& node = nodes[size_t(index)];
    const Matrix4 local = node.has_matrix ? node.matrix : trs_matrix(node.translation, node.rotation, node.scale);
    state.world[size_t(index)] = node.parent >= 0 ? multiply(state.world[size_t(node.parent)], local) : local;
  }
  for (Node& node : nodes) state.weights.push_back(std::move(node.weights));
  return state;
}

bool SceneEvaluator::replace_accessor_values(int accessor, const std::vector<float>& values) {
  bool found = false;
  for (Animation& a : animations_)
    for (Channel& c : a.channels) {
      for (auto [index, data] : {std::pair{c.input_accessor, &c.times}, std::pair{c.output_accessor, &c.values}}) {
        if (index != accessor) continue;
        if (data->size() != values.size())
          throw Error("accessor " + std::to_string(accessor) + ": " + std::to_string(values.size()) +
                      " replacement values for " + std::to_string(data->size()));
        *data = values;
        found = true;
      }
    }
  return found;
}

void SceneEvaluator::replace_base(int mesh, int primitive, const std::vector<float>& positions,
                                  const std::vector<std::vector<float>>& skin_weights) {
  const std::string where = "meshes[" + std::to_string(mesh) + "].primitives[" + std::to_string(primitive) + "]";
  if (mesh < 0 || size_t(mesh) >= meshes_.size() || primitive < 0 || size_t(primitive) >= meshes_[size_t(mesh)].size())
    throw Error(where + ": no such primitive to replace");
  Primitive& p = meshes_[size_t(mesh)][size_t(primitive)];
  if (positions.size() != p.positions.size() || (!skin_weights.empty() && skin_weights.size() != p.skin_weights.size()))
    throw Error(where + ": replacement base of another size");
  for (size_t set = 0; set < skin_weights.size(); ++set)
    if (skin_weights[set].size() != p.skin_weights[set].size()) throw Error(where + ": replacement weights of another size");
  p.positions = positions;
  if (!skin_weights.empty()) p.skin_weights = skin_weights;
}

namespace {

// world = the skin-weighted sum of joint_transforms[joint] applied to x over every JOINTS_n/WEIGHTS_n set of
// vertex v (linear blend skinning). Positions pass their joint matrices and transform_point, normals their normal
// matrices and transform_normal; the weights and joint indices are read, and checked, in one place.
template <class Primitive, class JointTransform, class Apply>
void blend_skinned(const Primitive& prim, size_t v, const std::vector<JointTransform>& joint_transforms,
                   Apply apply, const double x[3], double world[3]) {
  world[0] = world[1] = world[2] = 0;
  for (size_t set = 0; set < prim.joints.size(); ++set)
    for (size_t k = 0; k < 4; ++k) {
      const double w = prim.skin_weights[set][v * 4 + k];
      if (w == 0) continue;
      const size_t joint = size_t(prim.joints[set][v * 4 + k]);
      if (joint >= joint_transforms.size()) throw Error("a JOINTS value exceeds the skin's joint count");
      double moved[3];
      apply(joint_transforms[joint], x, moved);
      for (int c = 0; c < 3; ++c) world[c] += w * moved[c];
    }
}

// out[i] = base[i] + the weighted deltas (morph targets in order, each added in double as the glTF formula
// reads), or + the one delta of a key-frame pose. A target of zero weight with finite deltas adds +-0: skipping
// it can change at most the sign of a zero coordinate, which compares equal (and squares to the same error).
void morph(const std::vector<float>& base, const std::vector<std::vector<float>>& deltas,
           const std::vector<char>& finite, const std::vector<double>& weights, int keyframe, double* out) {
  const size_t n = base.size();
  for (size_t i = 0; i < n; ++i) out[i] = base[i];
  if (keyframe > 0 && size_t(keyframe) <= deltas.size()) {
    const float* d = deltas[size_t(keyframe - 1)].data();
    for (size_t i = 0; i < n; ++i) out[i] += d[i];
  } else if (keyframe < 0) {
    for (size_t t = 0; t < deltas.size() && t < weights.size(); ++t) {
      const double w = weights[t];
      if (w == 0 && finite[t]) continue;
      const float* d = deltas[t].data();
      for (size_t i = 0; i < n; ++i) out[i] += w * d[i];
    }
  }
}

}  // namespace

std::vector<double> SceneEvaluator::trajectories(const PrimitiveInstance& p, const std::vector<Pose>& poses) const {
  std::vector<double> out;
  trajectories(p, poses, out);
  return out;
}

void SceneEvaluator::trajectories(const PrimitiveInstance& p, const std::vector<Pose>& poses,
                                  std::vector<double>& out) const {
  const Primitive& prim = meshes_[size_t(p.mesh)][size_t(p.primitive)];
  const size_t V = prim.positions.size() / 3, F = poses.size();
  const int skin = nodes_[size_t(p.node)].skin;
  out.resize(V * F * 3);
  // Poses in parallel: each output value depends on its pose alone. Poses go in tiles of kTile: a tile's
  // positions are computed frame-major, then stored vertex by vertex (kTile consecutive poses of a vertex are
  // contiguous in `out`), instead of one scattered 24-byte store per vertex and pose.
  const size_t kTile = F >= 64 ? 8 : 1;  // few poses: one per task, as many tasks as poses
  parallel_for((F + kTile - 1) / kTile, 1, [&](size_t t_begin, size_t t_end) {
    std::vector<Matrix4> joint_matrices;
    std::vector<double> local(V * 3), tile(kTile * V * 3);
    for (size_t t = t_begin; t < t_end; ++t) {
      const size_t f0 = t * kTile, f1 = std::min(F, f0 + kTile);
      for (size_t f = f0; f < f1; ++f) {
        const PoseState state = pose_state(poses[f]);
        if (skin >= 0) {
          const Skin& s = skins_[size_t(skin)];
          joint_matrices.resize(s.joints.size());
          for (size_t j = 0; j < s.joints.size(); ++j)
            joint_matrices[j] = multiply(state.world[size_t(s.joints[j])], s.inverse_bind[j]);
        }
        morph(prim.positions, prim.targets, prim.target_finite, state.weights[size_t(p.node)], poses[f].keyframe,
              local.data());
        for (size_t v = 0; v < V; ++v) {
          const double* x = &local[v * 3];
          double* world = &tile[((f - f0) * V + v) * 3];
          if (skin < 0 || prim.joints.empty()) {
            transform_point(state.world[size_t(p.node)], x, world);
            continue;
          }
          blend_skinned(prim, v, joint_matrices, transform_point, x, world);
        }
      }
      for (size_t v = 0; v < V; ++v)
        for (size_t f = f0; f < f1; ++f)
          for (int c = 0; c < 3; ++c) out[(v * F + f) * 3 + c] = tile[((f - f0) * V + v) * 3 + c];
    }
  });
}

bool SceneEvaluator::has_normals(const PrimitiveInstance& p) const {
  return !meshes_[size_t(p.mesh)][size_t(p.primitive)].normals.empty();
}

std::vector<Matrix4> SceneEvaluator::world_matrices(const Pose& pose) const { return pose_state(pose).world; }

std::vector<std::vector<double>> SceneEvaluator::morph_weights(const Pose& pose) const { return pose_state(pose).weights; }

SceneEvaluator::Reach SceneEvaluator::reach(const Pose& pose, const std::vector<double>& instance_scale) const {
  const PoseState state = pose_state(pose);
  Reach r{std::vector<double>(nodes_.size(), 0.0), std::vector<double>(nodes_.size(), 0.0),
          std::vector<double>(nodes_.size(), 0.0)};
  auto scale_of = [&](size_t i) { return i < instance_scale.size() ? instance_scale[i] : 1.0; };
  // Every vertex extends the lever of each ancestor of the node that moves it (its mesh node, or each joint that
  // weighs on it). Walking up per vertex costs vertices x depth; past kExactSteps (only hostile hierarchies get
  // there) each node's lever is bounded instead by the farthest corner of the box of the vertices its subtree
  // moves: linear, and an over-estimate, so track caps get tighter and the vertex error never larger.
  constexpr uint64_t kExactSteps = uint64_t(1) << 26;
  std::vector<uint64_t> depth(nodes_.size(), 1);
  for (int n : parents_first_)
    if (nodes_[size_t(n)].parent >= 0) depth[size_t(n)] = depth[size_t(nodes_[size_t(n)].parent)] + 1;
  std::vector<std::vector<double>> positions(instances_.size());
  for (size_t i = 0; i < instances_.size(); ++i) positions[i] = trajectories(instances_[i], {pose});
  // Calls visit(node, x, the instance's factor) for every (moving node, vertex position) pair.
  auto for_each_mover = [&](auto&& visit) {
    for (size_t i = 0; i < instances_.size(); ++i) {
      const PrimitiveInstance& p = instances_[i];
      const double factor = scale_of(i);
      const Primitive& prim = meshes_[size_t(p.mesh)][size_t(p.primitive)];
      const size_t V = prim.positions.size() / 3;
      const int skin = nodes_[size_t(p.node)].skin;
      for (size_t v = 0; v < V; ++v) {
        const double* x = &positions[i][v * 3];
        if (skin < 0 || prim.joints.empty()) {
          visit(p.node, x, factor);
          continue;
        }
        const Skin& s = skins_[size_t(skin)];
        for (size_t set = 0; set < prim.joints.size(); ++set)
          for (size_t k = 0; k < 4; ++k) {
            const size_t joint = size_t(prim.joints[set][v * 4 + k]);
            if (prim.skin_weights[set][v * 4 + k] == 0 || joint >= s.joints.size()) continue;
            visit(s.joints[joint], x, factor);
          }
      }
    }
  };
  uint64_t steps = 0;
  for_each_mover([&](int node, const double*, double factor) {
    steps += depth[size_t(node)];
    r.scale[size_t(node)] = std::max(r.scale[size_t(node)], factor);
  });
  for (auto n = parents_first_.rbegin(); n != parents_first_.rend(); ++n)  // children before parents
    if (nodes_[size_t(*n)].parent >= 0)
      r.scale[size_t(nodes_[size_t(*n)].parent)] = std::max(r.scale[size_t(nodes_[size_t(*n)].parent)], r.scale[size_t(*n)]);
  auto distance_to_origin = [&](size_t n, const double* x) {
    const Matrix4& m = state.world[n];
    return std::sqrt((x[0] - m[12]) * (x[0] - m[12]) + (x[1] - m[13]) * (x[1] - m[13]) + (x[2] - m[14]) * (x[2] - m[14]));
  };
  if (steps <= kExactSteps) {
    for_each_mover([&](int node, const double* x, double factor) {
      for (int n = node; n >= 0; n = nodes_[size_t(n)].parent)
        r.lever[size_t(n)] = std::max(r.lever[size_t(n)], factor * distance_to_origin(size_t(n), x));
    });
  } else {
    std::vector<std::array<double, 6>> box(nodes_.size(), {INFINITY, INFINITY, INFINITY, -INFINITY, -INFINITY, -INFINITY});
    auto extend = [&](std::array<double, 6>& b, const double* lo, const double* hi) {
      for (int c = 0; c < 3; ++c) {
        b[size_t(c)] = std::min(b[size_t(c)], lo[c]);
        b[size_t(c + 3)] = std::max(b[size_t(c + 3)], hi[c]);
      }
    };
    for_each_mover([&](int node, const double* x, double) { extend(box[size_t(node)], x, x); });
    for (auto n = parents_first_.rbegin(); n != parents_first_.rend(); ++n)  // children before parents
      if (nodes_[size_t(*n)].parent >= 0)
        extend(box[size_t(nodes_[size_t(*n)].parent)], box[size_t(*n)].data(), box[size_t(*n)].data() + 3);
    for (size_t n = 0; n < nodes_.size(); ++n) {
      if (!(box[n][0] <= box[n][3])) continue;  // moves no vertex
      const Matrix4& m = state.world[n];
      double far[3];
      for (int c = 0; c < 3; ++c)
        far[c] = std::fabs(box[n][size_t(c)] - m[size_t(12 + c)]) > std::fabs(box[n][size_t(c + 3)] - m[size_t(12 + c)])
                     ? box[n][size_t(c)]
                     : box[n][size_t(c + 3)];
      r.lever[n] = r.scale[n] * distance_to_origin(n, far);  // with the largest factor: an over-estimate too
    }
  }
  for (size_t i = 0; i < instances_.size(); ++i) {
    const PrimitiveInstance& p = instances_[i];
    const Primitive& prim = meshes_[size_t(p.mesh)][size_t(p.primitive)];
    const double factor = scale_of(i);
    // Morph targets: the longest displacement, scaled by the largest axis scale of the node's world matrix.
    const Matrix4& m = state.world[size_t(p.node)];
    double scale = 0;
    for (int col = 0; col < 3; ++col)
      scale = std::max(scale, std::sqrt(m[size_t(col * 4)] * m[size_t(col * 4)] + m[size_t(col * 4 + 1)] * m[size_t(col * 4 + 1)] +
                                        m[size_t(col * 4 + 2)] * m[size_t(col * 4 + 2)]));
    for (const std::vector<float>& t : prim.targets)
      for (size_t j = 0; j + 3 <= t.size(); j += 3)
        r.morph_reach[size_t(p.node)] = std::max(
            r.morph_reach[size_t(p.node)],
            factor * scale * std::sqrt(double(t[j]) * t[j] + double(t[j + 1]) * t[j + 1] + double(t[j + 2]) * t[j + 2]));
  }
  return r;
}

std::vector<double> SceneEvaluator::normal_trajectories(const PrimitiveInstance& p, const std::vector<Pose>& poses) const {
  const Primitive& prim = meshes_[size_t(p.mesh)][size_t(p.primitive)];
  if (prim.normals.empty()) return {};
  const size_t V = prim.normals.size() / 3, F = poses.size();
  const int skin = nodes_[size_t(p.node)].skin;
  std::vector<double> out(V * F * 3);
  parallel_for(F, 1, [&](size_t f_begin, size_t f_end) {
    std::vector<std::array<double, 9>> joint_normal_matrices;
    std::vector<double> local(V * 3);
    for (size_t f = f_begin; f < f_end; ++f) {
      const PoseState state = pose_state(poses[f]);
      if (skin >= 0) {
        const Skin& s = skins_[size_t(skin)];
        joint_normal_matrices.resize(s.joints.size());
        for (size_t j = 0; j < s.joints.size(); ++j)
          joint_normal_matrices[j] = normal_matrix(multiply(state.world[size_t(s.joints[j])], s.inverse_bind[j]));
      }
      const std::array<double, 9> node_normal_matrix = normal_matrix(state.world[size_t(p.node)]);
      morph(prim.normals, prim.normal_targets, prim.normal_target_finite, state.weights[size_t(p.node)],
            poses[f].keyframe, local.data());
      for (size_t v = 0; v < V; ++v) {
        const double* x = &local[v * 3];
        double* world = &out[(v * F + f) * 3];
        if (skin < 0 || prim.joints.empty()) {
          transform_normal(node_normal_matrix, x, world);
        } else {
          blend_skinned(prim, v, joint_normal_matrices, transform_normal, x, world);
        }
        const double length = std::sqrt(world[0] * world[0] + world[1] * world[1] + world[2] * world[2]);
        for (int c = 0; c < 3; ++c) world[c] = length > 0 ? world[c] / length : (c == 2 ? 1.0 : 0.0);
      }
    }
  });
  return out;
}

}  // namespace tdct::scene
