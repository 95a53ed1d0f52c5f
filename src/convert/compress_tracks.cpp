#include "compress_tracks.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <tuple>
#include <utility>

#include "common/parallel.h"
#include "error_split.h"
#include "gltf/accessor.h"
#include "gltf_util.h"
#include "scene_evaluator.h"
#include "share_key_times.h"
#include "tdct_decoder.h"
#include "tdct_gltf.h"
#include "track_encoder.h"

namespace tdct::gltf {
namespace {

using nlohmann::json;
namespace format = tdct::format;

enum class Path { Times, Translation, Rotation, Scale, Weights };

// One accessor the codec takes, and how.
struct Track {
  int accessor = -1;
  Path path = Path::Times;
  bool cubic = false;
  uint32_t keys = 0, components = 1;
  double parent_scale = 1;    // translations: the largest world scale of a target node's parent at rest
  std::set<int> nodes;        // outputs: the nodes the channels target
  bool moves_morph = false;   // animating those nodes moves a primitive with morph targets (see morph_movers)
  double reach = 0;           // vertex displacement (world units) per unit of this track's error; 0 = unknown
  double moved_size = 0;      // the smallest bbox diagonal of the animated primitives its nodes move; 0 = unknown
  // A limit on its cap where the largest-error refinement (refine_largest_errors) made it finer (INFINITY: none);
  // the searches' alpha and cap growth do not loosen it.
  double cap_limit = INFINITY;
  double fitted_cap = 0;  // the cap of its last fit (fit_all)
  std::vector<float> values;  // as coded: rotations sign-continuous
  std::vector<float> original;
  uint64_t input_bytes = 0;
  // What the decoder reconstructs at each step code tried (empty: the step is too fine for the format). The
  // stream depends on the step's code alone, and the vertex-target bisection refits every track many times.
  std::map<int32_t, std::vector<float>> reconstructed;
};

struct AnimationTracks {
  int animation = 0;
  std::vector<Track> tracks;
};

int component_size(int component_type) {
  switch (component_type) {
    case 5120: case 5121: return 1;
    case 5122: case 5123: return 2;
    default: return 4;
  }
}

Path path_of(const std::string& s) {
  if (s == "translation") return Path::Translation;
  if (s == "rotation") return Path::Rotation;
  if (s == "scale") return Path::Scale;
  if (s == "weights") return Path::Weights;
  return Path::Times;  // not a path the codec takes
}

// World scale of each node's parent at rest (the largest column norm of the product of the ancestors' local
// matrices): translations are in the parent's space, and exporters often scale a skeleton by 100 or 0.01.
std::vector<double> parent_world_scales(const Document& doc) {
  const json& nodes = array_member(doc.json, "nodes");
  std::vector<int> parent(nodes.size(), -1);
  for (size_t n = 0; n < nodes.size(); ++n)
    for (const json& c : array_member(nodes[n], "children"))
      if (c.is_number_integer() && c.get<long long>() >= 0 && size_t(c.get<long long>()) < nodes.size())
        parent[size_t(c.get<long long>())] = int(n);
  auto local_scale = [&](size_t n) {
    const json& node = nodes[n];
    double s = 1;
    if (node.contains("matrix") && node["matrix"].is_array() && node["matrix"].size() == 16) {
      s = 0;
      for (int col = 0; col < 3; ++col) {
        double c2 = 0;
        for (int row = 0; row < 3; ++row) c2 += std::pow(node["matrix"][size_t(col * 4 + row)].get<double>(), 2);
        s = std::max(s, std::sqrt(c2));
      }
    } else if (node.contains("scale") && node["scale"].is_array()) {
      s = 0;
      for (const json& v : node["scale"]) s = std::max(s, v.is_number() ? std::fabs(v.get<double>()) : 1.0);
    }
    return s;
  };
  // Parents before children (the loader validated the hierarchy is a forest), so each node's product is its
  // parent's times one factor: linear however deep the hierarchy.
  std::vector<std::vector<size_t>> children(nodes.size());
  std::vector<size_t> order;
  for (size_t n = 0; n < nodes.size(); ++n) {
    if (parent[n] >= 0) children[size_t(parent[n])].push_back(n);
    else order.push_back(n);
  }
  for (size_t i = 0; i < order.size(); ++i)
    for (size_t c : children[order[i]]) order.push_back(c);
  std::vector<double> product(nodes.size(), 1.0), result(nodes.size(), 1.0);
  for (size_t n : order) {
    if (parent[n] < 0) continue;
    const size_t p = size_t(parent[n]);
    product[n] = product[p] * local_scale(p);
    result[n] = product[n] > 0 ? product[n] : 1.0;
  }
  return result;
}

// The nodes whose animation moves a primitive with morph targets: the nodes showing such a mesh, the joints of
// their skins, and every ancestor of those.
std::vector<bool> morph_movers(const Document& doc) {
  const json& nodes = array_member(doc.json, "nodes");
  const json& meshes = array_member(doc.json, "meshes");
  const json& skins = array_member(doc.json, "skins");
  std::vector<int> parent(nodes.size(), -1);
  for (size_t n = 0; n < nodes.size(); ++n)
    for (const json& c : array_member(nodes[n], "children"))
      if (c.is_number_integer() && c.get<long long>() >= 0 && size_t(c.get<long long>()) < nodes.size())
        parent[size_t(c.get<long long>())] = int(n);
  std::vector<bool> moves(nodes.size(), false);
  auto mark_with_ancestors = [&](long long n) {
    // The loader validated the hierarchy is a forest; the step bound guards a cycle all the same.
    for (size_t steps = 0; n >= 0 && size_t(n) < nodes.size() && !moves[size_t(n)] && steps <= nodes.size(); ++steps) {
      moves[size_t(n)] = true;
      n = parent[size_t(n)];
    }
  };
  for (size_t n = 0; n < nodes.size(); ++n) {
    const json& m = nodes[n].value("mesh", json());
    if (!m.is_number_integer() || m.get<long long>() < 0 || size_t(m.get<long long>()) >= meshes.size()) continue;
    bool morphed = false;
    for (const json& prim : array_member(meshes[size_t(m.get<long long>())], "primitives"))
      morphed |= !array_member(prim, "targets").empty();
    if (!morphed) continue;
    mark_with_ancestors((long long)n);
    const json& skin = nodes[n].value("skin", json());
    if (skin.is_number_integer() && skin.get<long long>() >= 0 && size_t(skin.get<long long>()) < skins.size())
      for (const json& j : array_member(skins[size_t(skin.get<long long>())], "joints"))
        if (j.is_number_integer()) mark_with_ancestors(j.get<long long>());
  }
  return moves;
}

// Every accessor each animation could have coded, with the reason others are left alone.
std::vector<AnimationTracks> find_tracks(const Document& doc, uint32_t& skipped) {
  const std::vector<double> parent_scale = parent_world_scales(doc);
  const std::vector<bool> movers = morph_movers(doc);
  const std::vector<int> uses = accessor_use_counts(doc);
  const json& accessors = array_member(doc.json, "accessors");
  std::vector<AnimationTracks> result;
  const json& animations = array_member(doc.json, "animations");
  for (size_t a = 0; a < animations.size(); ++a) {
    const json& samplers = array_member(animations[a], "samplers");
    // The path each sampler drives (a sampler driving two different paths, or a path we do not know, is left).
    std::vector<std::set<std::string>> paths(samplers.size());
    std::vector<double> largest_parent_scale(samplers.size(), 1.0);
    std::vector<std::set<int>> target_nodes(samplers.size());
    for (const json& channel : array_member(animations[a], "channels")) {
      const int s = channel.value("sampler", -1);
      if (s < 0 || size_t(s) >= samplers.size()) continue;
      const json& target = object_member(channel, "target");
      paths[size_t(s)].insert(target.value("path", std::string("?")));
      const int node = target.value("node", -1);
      if (node >= 0 && size_t(node) < parent_scale.size()) {
        largest_parent_scale[size_t(s)] = std::max(largest_parent_scale[size_t(s)], parent_scale[size_t(node)]);
        target_nodes[size_t(s)].insert(node);
      }
    }
    struct Role {
      int as_input = 0, as_output = 0;
      Path path = Path::Times;
      bool cubic = false, conflict = false;
      uint32_t keys = 0;
      double parent_scale = 1;
      std::set<int> nodes;
    };
    std::map<int, Role> roles;
    for (size_t s = 0; s < samplers.size(); ++s) {
      const int in = samplers[s].value("input", -1), out = samplers[s].value("output", -1);
      if (in < 0 || out < 0 || size_t(in) >= accessors.size() || size_t(out) >= accessors.size()) continue;
      const bool cubic = samplers[s].value("interpolation", std::string("LINEAR")) == "CUBICSPLINE";
      const uint32_t keys = accessors[size_t(in)].value("count", 0u);
      Role& ri = roles[in];
      ri.as_input++;
      if (ri.keys && ri.keys != keys) ri.conflict = true;
      ri.keys = keys;
      Role& ro = roles[out];
      const Path p = paths[s].size() == 1 ? path_of(*paths[s].begin()) : Path::Times;
      if (p == Path::Times || (ro.as_output && (ro.path != p || ro.cubic != cubic || ro.keys != keys))) ro.conflict = true;
      ro.as_output++;
      ro.parent_scale = std::max(ro.parent_scale, largest_parent_scale[s]);
      ro.nodes.insert(target_nodes[s].begin(), target_nodes[s].end());
      ro.path = p;
      ro.cubic = cubic;
      ro.keys = keys;
    }
    AnimationTracks at;
    at.animation = int(a);
    for (const auto& [index, role] : roles) {
      const json& acc = accessors[size_t(index)];
      // Sparse outputs (e.g. the one-hot STEP weights of --bake-skin) already store only what changes; the
      // transform would smear them.
      const bool has_data = acc.contains("bufferView") && !acc.contains("sparse");
      const std::string type = acc.value("type", std::string());
      const uint32_t count = acc.value("count", 0u);
      bool ok = has_data && !role.conflict && (role.as_input == 0 || role.as_output == 0) &&
                role.as_input + role.as_output == uses[size_t(index)] && count > 0 &&
                acc.value("componentType", 0) != 5125;
      Track t;
      t.accessor = index;
      if (ok && role.as_input) {
        t.path = Path::Times;
        t.keys = count;
        ok = type == "SCALAR" && acc.value("componentType", 0) == 5126;
      } else if (ok) {
        t.path = role.path;
        t.cubic = role.cubic;
        t.keys = role.keys;
        const uint32_t groups = role.cubic ? 3 : 1;
        if (t.path == Path::Weights) {
          ok = type == "SCALAR" && t.keys > 0 && count % (t.keys * groups) == 0;
          t.components = ok ? count / (t.keys * groups) : 1;
        } else {
          t.components = t.path == Path::Rotation ? 4 : 3;
          ok = type == (t.path == Path::Rotation ? "VEC4" : "VEC3") && count == t.keys * groups;
        }
        t.parent_scale = role.parent_scale;
        t.nodes = role.nodes;
        for (int n : t.nodes) t.moves_morph = t.moves_morph || (n >= 0 && size_t(n) < movers.size() && movers[size_t(n)]);
      }
      if (!ok) {
        ++skipped;
        continue;
      }
      t.original = read_accessor_floats(doc, index);
      bool finite = true;
      // Values beyond what the coarsest step of the format can code (2^30 steps of ~2^40) are left as they are;
      // no real animation comes near (a fuzzer found 7e22 morph weights).
      constexpr double kLargestCodable = 1e15;
      for (float f : t.original) finite &= std::isfinite(f) && std::fabs(f) <= kLargestCodable;
      if (t.path == Path::Times)
        for (size_t i = 1; i < t.original.size() && finite; ++i) finite = t.original[i] > t.original[i - 1];
      if (!finite) {  // invalid glTF (not ours to repair) or out of the codec's range
        ++skipped;
        continue;
      }
      t.values = t.original;
      if (t.path == Path::Rotation && !t.cubic) make_quaternions_continuous(t.values);
      t.input_bytes = uint64_t(count) * uint64_t(component_count(type)) * uint64_t(component_size(acc.value("componentType", 5126)));
      at.tracks.push_back(std::move(t));
    }
    // An animation whose sampler times are all that is left gains nothing: keep it only if it has values.
    bool any_values = false;
    for (const Track& t : at.tracks) any_values |= t.path != Path::Times;
    if (any_values) result.push_back(std::move(at));
  }
  return result;
}

TrackInput track_input(const Track& t, float step) {
  TrackInput in;
  in.kind = t.path == Path::Times ? format::kTrackTimes
            : t.path == Path::Rotation ? format::kTrackQuaternions
                                       : format::kTrackValues;
  in.groups = t.cubic ? 3 : 1;
  in.components = t.components;
  in.values = t.values;
  in.step = t.path == Path::Times ? 0.0f : step;
  // The key-error limit is for the node transforms, whose largest error a bone shows (and an object attached to
  // it); morph weights are held to their share of the vertex error, and Cow's 204 weights of 203 keys took 0.4 s
  // more with it.
  in.limit_key_errors = t.path != Path::Weights;
  return in;
}

double angle_degrees(const float* a, const float* b) {
  double dot = 0, na = 0, nb = 0;
  for (int i = 0; i < 4; ++i) {
    dot += double(a[i]) * b[i];
    na += double(a[i]) * a[i];
    nb += double(b[i]) * b[i];
  }
  const double c = std::min(1.0, std::fabs(dot) / std::sqrt(std::max(na * nb, 1e-300)));
  return 2.0 * std::acos(c) * 180.0 / M_PI;
}

// A track's error in the unit of its cap: degrees for rotation values, absolute otherwise (rotation tangents
// count in quaternion units against the cap's half angle in radians).
double track_error(const Track& t, const std::vector<float>& decoded, double rotation_cap_degrees) {
  double worst = 0;
  const uint32_t groups = t.cubic ? 3 : 1;
  if (t.path == Path::Rotation) {
    const double tangent_scale = rotation_cap_degrees / (0.5 * rotation_cap_degrees * M_PI / 180.0);
    for (uint32_t k = 0; k < t.keys; ++k)
      for (uint32_t g = 0; g < groups; ++g) {
        const size_t at = (size_t(k) * groups + g) * 4;
        if (g == (t.cubic ? 1u : 0u)) {
          worst = std::max(worst, angle_degrees(&t.values[at], &decoded[at]));
        } else {
          for (int i = 0; i < 4; ++i)
            worst = std::max(worst, tangent_scale * std::fabs(double(t.values[at + i]) - decoded[at + i]));
        }
      }
    return worst;
  }
  for (size_t i = 0; i < decoded.size(); ++i) worst = std::max(worst, std::fabs(double(t.values[i]) - decoded[i]));
  return worst;
}

// The largest step whose decoded error stays within `cap` (doubling from a first guess, then halving, then
// bisecting between the last pass and the first failure). Returns the decoded values at that step.
std::vector<float> fit_step(Track& t, double cap, double rotation_cap_degrees, float* chosen_step) {
  if (t.path == Path::Times) {
    *chosen_step = 0;
    return reconstruct_track(track_input(t, 0));
  }
  // float32 itself cannot follow a cap below a few ulps of the values: floor it there.
  double magnitude = 0;
  for (float v : t.values) magnitude = std::max(magnitude, double(std::fabs(v)));
  cap = std::max(cap, t.path == Path::Rotation ? 1e-4 : std::ldexp(std::max(magnitude, 1e-30), -20));
  const double guess = t.path == Path::Rotation ? 0.5 * cap * M_PI / 180.0 : cap;
  auto passes = [&](double step, std::vector<float>& out) {
    int32_t code = 0;
    try {
      code = track_step_code(float(step));
    } catch (const std::invalid_argument&) {  // below the format's finest step
      out.clear();
      return false;
    }
    auto known = t.reconstructed.find(code);
    if (known == t.reconstructed.end()) {
      std::vector<float> decoded;
      try {
        decoded = reconstruct_track(track_input(t, float(step)));
      } catch (const std::invalid_argument&) {  // a step too fine for the format's coefficient range
        decoded.clear();
      }
      known = t.reconstructed.emplace(code, std::move(decoded)).first;
    }
    out = known->second;
    return !out.empty() && track_error(t, out, rotation_cap_degrees) <= cap;
  };
  std::vector<float> best, trial;
  double pass = 0, fail = 0;
  if (passes(guess, trial)) {
    pass = guess;
    best = trial;
    for (int i = 0; i < 4; ++i) {
      if (!passes(pass * 2, trial)) {
        fail = pass * 2;
        break;
      }
      pass *= 2;
      best = trial;
    }
  } else {
    fail = guess;
    for (int i = 0; i < 24 && pass == 0; ++i) {
      const double step = fail / 2;
      if (passes(step, trial)) {
        pass = step;
        best = trial;
      } else {
        fail = step;
      }
    }
    if (pass == 0) {
      // No step met the cap (values spanning ~40 binary orders, as a fuzzer found, defeat the floor above): keep
      // the finest step the format's coefficient range can code, doubling up from the finest one tried.
      for (double step = fail; pass == 0; step *= 2) {
        try {
          best = reconstruct_track(track_input(t, float(step)));
          pass = step;
        } catch (const std::invalid_argument&) {
          if (!(step < 1e30)) throw;  // finite float data always codes below this step
        }
      }
    }
  }
  for (int i = 0; i < 3 && fail > 0; ++i) {
    const double step = std::sqrt(pass * fail);
    if (passes(step, trial)) {
      pass = step;
      best = trial;
    } else {
      fail = step;
    }
  }
  *chosen_step = float(pass);
  return best;
}

// Writes decoded values into an accessor of a copy used for evaluation (or of the output on decompression).
void replace_accessor_data(Document& doc, int accessor, const std::vector<float>& values, bool min_max) {
  json& a = doc.json["accessors"][size_t(accessor)];
  const int components = component_count(a.value("type", std::string("SCALAR")));
  const size_t count = a.value("count", size_t(0));
  make_dataless(a, count);
  a["bufferView"] = add_buffer_view(doc, values.data(), values.size() * sizeof(float));
  if (min_max) set_min_max(a, values.data(), count, components);
}

// The animated vertex error as `gltf-tdct compare` reports it (METRICS.md): per primitive instance, every
// animation's key times in turn; rmse = mean over frames of the frame rmse, in % of the instance's frame-0 bbox
// diagonal; the overall figure is the mean of those percentages weighted by V * F.
struct Fitted;

struct VertexErrors {
  double rmse = 0, max = 0;  // overall rmse (weighted mean), largest max error
  // Per VertexCheck case, per pose of the case: the largest error (% of the case's diagonal) and its vertex.
  struct Worst {
    double percent = 0;
    size_t vertex = 0;
  };
  std::vector<std::vector<Worst>> worst;
  double morph = 0;          // the largest rmse of a primitive with morph targets
  // The overall rmse of the primitives without morph targets (of all when every one has some): what the target
  // controls, as the motion codec brings the morph-target primitives to the target itself.
  double controlled = 0;
  bool any_unmorphed = false;  // some primitive without morph targets moves
};

struct VertexCheck {
  struct Case {
    scene::PrimitiveInstance instance;
    std::vector<scene::Pose> poses;
    std::vector<double> reference;  // vertex-major: (v * poses + f) * 3 + c
    double diagonal = 0;
    bool morph = false;  // the primitive has morph targets (the motion codec adds its own error)
    size_t instance_index = 0;  // in evaluator.instances()
  };
  // The input's scene; measure() replaces the coded tracks' data in it (every coded track, every time).
  scene::SceneEvaluator evaluator;
  std::vector<Case> cases;
  double scene_size = 0;  // bbox diagonal of every animated position
  std::vector<double> got;  // measure()'s evaluation, its storage kept from one call to the next

  explicit VertexCheck(const Document& doc) : evaluator(doc) {
    const scene::SceneEvaluator& e = evaluator;
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t instance = 0; instance < e.instances().size(); ++instance) {
      const scene::PrimitiveInstance& p = e.instances()[instance];
      Case c{p, {}, {}, 0, e.target_count(p) > 0, instance};
      for (size_t a = 0; a < e.animation_count(); ++a)
        for (double t : e.driving_times(int(a), p)) c.poses.push_back(scene::Pose{int(a), t, -1});
      if (c.poses.empty()) continue;  // not animated: no track moves it
      c.reference = e.trajectories(p, c.poses);
      const size_t F = c.poses.size();
      double flo[3] = {INFINITY, INFINITY, INFINITY}, fhi[3] = {-INFINITY, -INFINITY, -INFINITY};
      for (size_t i = 0; i < c.reference.size(); ++i) {
        const size_t k = i % 3;
        lo[k] = std::min(lo[k], c.reference[i]);
        hi[k] = std::max(hi[k], c.reference[i]);
        if ((i / 3) % F == 0) {
          flo[k] = std::min(flo[k], c.reference[i]);
          fhi[k] = std::max(fhi[k], c.reference[i]);
        }
      }
      double d2 = 0;
      for (int k = 0; k < 3; ++k) d2 += (fhi[k] - flo[k]) * (fhi[k] - flo[k]);
      c.diagonal = std::sqrt(d2);
      if (c.diagonal > 0) cases.push_back(std::move(c));
    }
    if (lo[0] <= hi[0])
      scene_size = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                             (hi[2] - lo[2]) * (hi[2] - lo[2]));
  }

  // The errors, % of the diagonals, with the tracks decoded as in `fitted`.
  VertexErrors measure(const std::vector<AnimationTracks>& all, const Fitted& fitted);
  // Makes the evaluator read the tracks as `fitted` decodes them.
  void load(const std::vector<AnimationTracks>& all, const Fitted& fitted);
};

// The user's cap for a track, in the track's unit (degrees for rotations).
double user_cap(const Track& t, const TrackOptions& o, double scene_size) {
  switch (t.path) {
    case Path::Rotation: return o.rotation_degrees;
    // Relative to what it moves: a finger's translation error shows against the finger (RobotExpressive: 0.4
    // units across in a 13-unit scene), as compare measures each primitive against its own diagonal.
    case Path::Translation:
      return o.translation_relative * (t.moved_size > 0 ? std::min(t.moved_size, scene_size) : scene_size) / t.parent_scale;
    case Path::Scale: return o.scale_absolute;
    case Path::Weights: return o.weights_absolute;
    default: return 0;
  }
}

// The cap a track gets when the vertices may move by `displacement` (world units) from its error: error where it
// shows. A hip rotation moves the whole body, a finger's a few vertices a short way; equal angles would waste
// bits on the finger. Never above the user's cap (which also guards what the file's vertices cannot show, such as
// objects an engine attaches to a bone).
double cap_of(const Track& t, const TrackOptions& o, double scene_size, double displacement) {
  const double cap = user_cap(t, o, scene_size);
  if (!(displacement > 0) || !(t.reach > 0)) return cap;
  double sensitive = displacement / t.reach;
  if (t.path == Path::Rotation) sensitive *= 180.0 / M_PI;
  return std::min(cap, sensitive);
}

// `o` with its growable caps multiplied by `growth`.
TrackOptions grown_caps(const TrackOptions& o, double growth) {
  TrackOptions g = o;
  if (o.growable_caps.rotation) g.rotation_degrees *= growth;
  if (o.growable_caps.translation) g.translation_relative *= growth;
  if (o.growable_caps.scale) g.scale_absolute *= growth;
  if (o.growable_caps.weights) g.weights_absolute *= growth;
  return g;
}

struct Fitted {
  std::vector<std::vector<std::vector<float>>> decoded;  // [animation][track]
  std::vector<std::vector<float>> steps;
  // VertexCheck::measure()'s results for these decodings, once measured.
  bool measured = false;
  VertexErrors errors;
  // The search's parameters that gave them (log2: alpha, the morph movers' alpha or NAN, the caps' growth).
  double log2_alpha = 0, log2_morph_alpha = NAN, log2_growth = 0;
};

// Fits every track for the vertex displacement `displacement` (0: the user's caps alone), those that move a
// primitive with morph targets for `morph_displacement` (negative: the same). Each track's fit depends on that
// track alone, so the result does not depend on the threads.
Fitted fit_all(std::vector<AnimationTracks>& all, const TrackOptions& o, double scene_size, double displacement,
               double morph_displacement = -1, const TrackOptions* morph_o = nullptr) {
  Fitted f;
  std::vector<std::function<void()>> tasks;
  f.decoded.resize(all.size());
  f.steps.resize(all.size());
  for (size_t a = 0; a < all.size(); ++a) {
    f.decoded[a].resize(all[a].tracks.size());
    f.steps[a].resize(all[a].tracks.size());
    for (size_t i = 0; i < all[a].tracks.size(); ++i)
      tasks.emplace_back([&, a, i] {
        Track& t = all[a].tracks[i];
        const bool mover = t.moves_morph && morph_displacement >= 0;
        const TrackOptions& to = mover && morph_o ? *morph_o : o;
        const double cap = std::min(t.cap_limit, cap_of(t, to, scene_size, mover ? morph_displacement : displacement));
        t.fitted_cap = cap;
        f.decoded[a][i] = fit_step(t, cap, t.path == Path::Rotation ? cap : to.rotation_degrees, &f.steps[a][i]);
      });
  }
  // Few tracks (a morph animation: times and one weights track): one after the other, each using the threads
  // inside (its block lengths); many (a skeleton): the tracks themselves on the threads.
  if (tasks.size() > thread_count())
    parallel_invoke(tasks);
  else
    for (const std::function<void()>& task : tasks) task();
  return f;
}

void VertexCheck::load(const std::vector<AnimationTracks>& all, const Fitted& fitted) {
  for (size_t a = 0; a < all.size(); ++a)
    for (size_t i = 0; i < all[a].tracks.size(); ++i)
      evaluator.replace_accessor_values(all[a].tracks[i].accessor, fitted.decoded[a][i]);
}

VertexErrors VertexCheck::measure(const std::vector<AnimationTracks>& all, const Fitted& fitted) {
  if (fitted.measured) return fitted.errors;  // the same decodings give the same figures
  load(all, fitted);
  VertexErrors e;
  double weighted = 0, weights = 0, unmorphed = 0, unmorphed_weights = 0;
  for (const Case& c : cases) {
    evaluator.trajectories(c.instance, c.poses, got);
    const size_t F = c.poses.size(), V = got.size() / (3 * F);
    std::vector<double> frame_squared(F, 0.0);
    // Poses on threads: each pose's sum still adds the vertices in order, and its largest error is the first
    // vertex's of the largest, whatever the chunks (thread count).
    std::vector<VertexErrors::Worst> pose_worst(F);  // squared distance in `percent` until the end
    const size_t chunks = std::min<size_t>(F, 4 * thread_count());
    parallel_for(chunks, 1, [&](size_t chunk_begin, size_t chunk_end) {
      for (size_t chunk = chunk_begin; chunk < chunk_end; ++chunk) {
        const size_t f0 = F * chunk / chunks, f1 = F * (chunk + 1) / chunks;
        for (size_t v = 0; v < V; ++v)
          for (size_t f = f0; f < f1; ++f) {
            const size_t at = (v * F + f) * 3;
            double d2 = 0;
            for (int k = 0; k < 3; ++k) d2 += (got[at + k] - c.reference[at + k]) * (got[at + k] - c.reference[at + k]);
            frame_squared[f] += d2;
            if (d2 > pose_worst[f].percent) pose_worst[f] = {d2, v};
          }
      }
    });
    double worst = 0;
    for (VertexErrors::Worst& w : pose_worst) {
      w.percent = 100.0 * std::sqrt(w.percent) / c.diagonal;
      worst = std::max(worst, w.percent);
    }
    e.worst.push_back(std::move(pose_worst));
    double rmse = 0;
    for (double sq : frame_squared) rmse += std::sqrt(sq / double(V)) / double(F);
    const double percent = 100.0 * rmse / c.diagonal, weight = double(V * F);
    weighted += weight * percent;
    weights += weight;
    if (c.morph) {
      e.morph = std::max(e.morph, percent);
    } else {
      unmorphed += weight * percent;
      unmorphed_weights += weight;
    }
    e.max = std::max(e.max, worst);
  }
  e.rmse = weights > 0 ? weighted / weights : 0;
  e.any_unmorphed = unmorphed_weights > 0;
  e.controlled = e.any_unmorphed ? unmorphed / unmorphed_weights : e.rmse;
  return e;
}

// Largest errors (issue 11): a vertex far above the rmse shows as popping, and a few coarse tracks of a bone chain
// are enough to make one (RobotExpressive's largest error is 10.7 times its rmse, Fox's was 6.1). While a primitive
// without morph targets has a vertex above `cap` at some pose, the tracks of that pose's animation whose exact
// values would lower that vertex's error the most (at least half as much as the best one) get a cap limit of
// kFiner times their cap, and every track is refitted and measured (`refit`, at the search's parameters). Each
// round mends the worst pose of every animation of every primitive. Lowering every track's error instead (a
// smaller alpha, as --max-error does) lowers the rmse with the max: Fox at --max-error 0.19 came out at 6.4 times
// its rmse and 1.3 % larger, against 4.4 times here. (On RobotExpressive, whose worst vertices depend on most of its tracks, both gave 7.9 times, with half the
// rmse: the caller gives such a refinement up.)
// Stops when no vertex is above the cap, when two rounds did not lower the largest error by 1 % (what is left is
// the bases', or a step the format cannot refine), once the controlled rmse is below `rmse_floor`, or after
// kRounds. Returns the rounds that refitted.
template <class Refit>
int refine_largest_errors(std::vector<AnimationTracks>& all, Fitted& fitted, VertexCheck& check, double cap,
                          double rmse_floor, Refit&& refit) {
  constexpr int kRounds = 24;
  constexpr double kFiner = 0.5;  // 0.4 and 0.25: the same largest errors, more bytes (Fox +24, +84 B)
  std::vector<double> positions;  // one pose of one case
  std::set<std::pair<size_t, size_t>> refined;  // (animation, track) made finer this round: once each
  // Refines the tracks that make vertex `vertex`'s error at pose `f` of case `c`.
  auto refine_site = [&](const VertexCheck::Case& c, size_t f, size_t vertex) {
    const scene::Pose pose = c.poses[f];
    const size_t F = c.poses.size();
    auto error_now = [&] {
      check.evaluator.trajectories(c.instance, {pose}, positions);
      double d2 = 0;
      for (size_t k = 0; k < 3; ++k) {
        const double d = positions[vertex * 3 + k] - c.reference[(vertex * F + f) * 3 + k];
        d2 += d * d;
      }
      return std::sqrt(d2);
    };
    const double now = error_now();
    for (size_t a = 0; a < all.size(); ++a) {
      if (all[a].animation != pose.animation) continue;
      std::vector<double> gain(all[a].tracks.size(), 0.0);
      double best = 0;
      for (size_t i = 0; i < all[a].tracks.size(); ++i) {
        const Track& t = all[a].tracks[i];
        if (t.path == Path::Times || refined.count({a, i})) continue;
        check.evaluator.replace_accessor_values(t.accessor, t.values);  // this track exact, the others as fitted
        gain[i] = now - error_now();
        check.evaluator.replace_accessor_values(t.accessor, fitted.decoded[a][i]);
        best = std::max(best, gain[i]);
      }
      if (!(best > 0)) continue;
      for (size_t i = 0; i < gain.size(); ++i)
        if (gain[i] >= 0.5 * best) {
          Track& t = all[a].tracks[i];
          t.cap_limit = kFiner * t.fitted_cap;
          refined.insert({a, i});
        }
    }
  };
  int rounds = 0, stalled = 0;
  while (rounds < kRounds && stalled < 2) {
    check.load(all, fitted);
    refined.clear();
    for (size_t ci = 0; ci < check.cases.size() && ci < fitted.errors.worst.size(); ++ci) {
      const VertexCheck::Case& c = check.cases[ci];
      if (c.morph) continue;  // the motion codec caps those (EncoderParams::max_error_ratio), its error on top
      const std::vector<VertexErrors::Worst>& pose_worst = fitted.errors.worst[ci];
      std::map<int, size_t> worst_pose;  // animation -> its worst pose (the first of equals)
      for (size_t f = 0; f < c.poses.size(); ++f) {
        auto [it, added] = worst_pose.emplace(c.poses[f].animation, f);
        if (!added && pose_worst[f].percent > pose_worst[it->second].percent) it->second = f;
      }
      for (const auto& [animation, f] : worst_pose)
        if (pose_worst[f].percent > cap) refine_site(c, f, pose_worst[f].vertex);
    }
    if (refined.empty()) break;
    Fitted f = refit();
    stalled = f.errors.max > 0.99 * fitted.errors.max ? stalled + 1 : 0;
    fitted = std::move(f);
    ++rounds;
    if (fitted.errors.controlled < rmse_floor) break;  // the caller gives it up
  }
  return rounds;
}

const uint8_t* view_bytes(const Document& doc, int view, size_t* size) {
  const json& views = array_member(doc.json, "bufferViews");
  if (view < 0 || size_t(view) >= views.size()) throw ConvertError(kExitBadInput, "bufferView out of range");
  const json& v = views[size_t(view)];
  const size_t buffer = v.value("buffer", size_t(0)), offset = v.value("byteOffset", size_t(0)),
               length = v.value("byteLength", size_t(0));
  if (buffer >= doc.buffers.size() || offset + length > doc.buffers[buffer].size() || offset + length < offset)
    throw ConvertError(kExitBadInput, "bufferView " + std::to_string(view) + " exceeds its buffer");
  *size = length;
  return doc.buffers[buffer].data() + offset;
}

}  // namespace

double expected_bases_vertex_rmse_percent(const Document& doc, const std::vector<ExpectedBase>& bases) {
  VertexCheck check(doc);
  if (check.cases.empty()) return 0;
  for (const ExpectedBase& b : bases) check.evaluator.replace_base(b.mesh, b.primitive, b.positions, b.skin_weights);
  return check.measure({}, Fitted{}).rmse;
}

TrackReport compress_animation_tracks(Document& doc, const TrackOptions& requested, std::vector<std::string>& warnings,
                                      const std::vector<ExpectedBase>& bases) {
  TrackReport report;
  if (!requested.enabled) return report;
  TrackOptions options = requested;
  if (!(options.morph_share > 0)) options.morph_share = morph_error_split(doc).weights_share;
  report.morph_share = options.morph_share;
  // Samplers with the same key times share one accessor first: the JSON loses the duplicates and the stream
  // codes each set of times once.
  report.shared_time_accessors = share_identical_key_times(doc).removed_accessors;
  std::vector<AnimationTracks> all = find_tracks(doc, report.skipped_accessors);
  if (all.empty()) return report;

  std::unique_ptr<VertexCheck> check;
  try {
    check = std::make_unique<VertexCheck>(doc);  // the reference: the input's bases
  } catch (const Error& e) {
    warnings.push_back(std::string("animation tracks: vertex error not checked (") + e.what() + ")");
  }
  for (const ExpectedBase& b : bases) {
    if (!check) break;
    try {
      check->evaluator.replace_base(b.mesh, b.primitive, b.positions, b.skin_weights);
    } catch (const Error& e) {  // a base the evaluator reads otherwise (e.g. weights without joints)
      warnings.push_back(std::string("animation tracks: the vertex check leaves out a Draco base's rounding (") + e.what() + ")");
    }
  }
  // Translation caps are relative to the scene: the animated vertices' extent, else the translations' own.
  double scene_size = check ? check->scene_size : 0;
  if (!(scene_size > 0)) {
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (const AnimationTracks& at : all)
      for (const Track& t : at.tracks)
        if (t.path == Path::Translation)
          for (size_t i = 0; i < t.values.size(); ++i) {
            lo[i % 3] = std::min(lo[i % 3], double(t.values[i]));
            hi[i % 3] = std::max(hi[i % 3], double(t.values[i]));
          }
    scene_size = lo[0] <= hi[0] ? std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                            (hi[2] - lo[2]) * (hi[2] - lo[2]))
                                : 0;
    if (!(scene_size > 0)) scene_size = 1;
  }
  report.scene_size = scene_size;

  // Error where it shows: each track's reach (vertex displacement per unit of its error) at the rest pose.
  if (check) {
    const scene::SceneEvaluator::Reach r = check->evaluator.reach(scene::Pose{});
    for (AnimationTracks& at : all)
      for (Track& t : at.tracks)
        for (int n : t.nodes) {
          if (n < 0 || size_t(n) >= r.lever.size()) continue;
          const double lever = r.lever[size_t(n)];
          const double reach = t.path == Path::Weights       ? r.morph_reach[size_t(n)]
                               : t.path == Path::Translation ? (lever > 0 ? t.parent_scale : 0.0)
                                                             : lever;  // rotation (per radian), scale
          t.reach = std::max(t.reach, reach);
        }
    // The smallest diagonal each node's tracks move: 1 / the largest factor 1 / diagonal among those primitives.
    std::vector<double> inverse_diagonal(check->evaluator.instances().size(), 0.0);
    for (const VertexCheck::Case& c : check->cases) inverse_diagonal[c.instance_index] = 1.0 / c.diagonal;
    const std::vector<double> largest_inverse = check->evaluator.reach(scene::Pose{}, inverse_diagonal).scale;
    for (AnimationTracks& at : all)
      for (Track& t : at.tracks)
        for (int n : t.nodes)
          if (n >= 0 && size_t(n) < largest_inverse.size() && largest_inverse[size_t(n)] > 0) {
            const double size = 1.0 / largest_inverse[size_t(n)];
            t.moved_size = t.moved_size > 0 ? std::min(t.moved_size, size) : size;
          }
  }
  // The displacement each track may cause is alpha * target * scene size; alpha is the largest (bisected in log2
  // over [2^-12, 2^8]) whose animated vertices meet the target. Without a target, the user's caps alone apply.
  const bool vertex_target = check && !check->cases.empty() && options.target_vertex_rmse_percent > 0;
  const double target = options.target_vertex_rmse_percent;
  const double unit = target / 100.0 * scene_size;
  Fitted fitted;  // with a vertex target, the searches below fit them
  if (!vertex_target) fitted = fit_all(all, options, scene_size, 0.0);
  if (vertex_target) {
    // How far a trial is from its limit: > 1 fails (the controlled rmse above the target, or the morph-target
    // primitives' rmse above their share).
    const double max_cap = options.max_vertex_error_percent;
    auto excess = [&](const VertexErrors& e) {
      const double x = std::max(e.controlled / target, e.morph / (options.morph_share * target));
      return max_cap > 0 ? std::max(x, e.max / max_cap) : x;
    };
    // Of the trials that meet the target, the one closest to it is kept (the error is not quite monotonic in
    // alpha and the caps: a track's fit jumps between steps); the nearest error above the target says how far
    // the error jumps when the kept one falls short.
    bool found = false;
    double nearest_above = INFINITY;
    Fitted failed;  // the last trial that failed: kept when none meets the target
    bool morph_bound = false;  // a trial failed on the morph-target primitives' share alone
    bool max_bound = false;    // a trial failed on the largest-error cap alone
    double last_controlled_ratio = 0;  // the last trial's controlled rmse / target
    bool only_morph_primitives = false;  // the last trial moved only primitives with morph targets
    // log2_morph_alpha: the alpha of the tracks that move morph-target primitives (NAN: the same as the others').
    // Every track fitted at these search parameters, and measured.
    auto fit_measured = [&](double log2_alpha, double log2_morph_alpha, double log2_growth) {
      // The tracks that move morph-target primitives, at their own alpha, keep the caps ungrown: their share of
      // the target binds them (RobotExpressive's head), and growing them made it bind the others' growth too.
      Fitted f = fit_all(all, grown_caps(options, std::exp2(log2_growth)), scene_size, std::exp2(log2_alpha) * unit,
                         std::isnan(log2_morph_alpha) ? -1.0 : std::exp2(log2_morph_alpha) * unit, &options);
      f.errors = check->measure(all, f);
      f.measured = true;
      f.log2_alpha = log2_alpha, f.log2_morph_alpha = log2_morph_alpha, f.log2_growth = log2_growth;
      return f;
    };
    auto trial = [&](double log2_alpha, double log2_morph_alpha, double log2_growth) {
      Fitted f = fit_measured(log2_alpha, log2_morph_alpha, log2_growth);
      const double x = excess(f.errors);
      last_controlled_ratio = f.errors.controlled / target;
      only_morph_primitives = !f.errors.any_unmorphed;
      const bool ok = x <= 1;  // false for NaN too (a scene whose evaluation is not finite)
      // Ties go to the later trial: the larger alpha or growth, whose caps bind less when the next stage grows them.
      if (ok && (!found || f.errors.controlled >= fitted.errors.controlled)) {
        fitted = std::move(f);
        found = true;
      } else if (!ok) {
        // Which limit it failed on: the one it passes by the most.
        const double over_target = f.errors.controlled / target, over_morph = f.errors.morph / (options.morph_share * target),
                     over_max = max_cap > 0 ? f.errors.max / max_cap : 0;
        if (over_max >= over_target && over_max >= over_morph) max_bound = true;
        else if (over_target >= over_morph) nearest_above = std::min(nearest_above, f.errors.controlled);
        else morph_bound = true;
        failed = std::move(f);
      }
      return ok ? x : std::isnan(x) ? INFINITY : x;
    };
    // The largest x in [lo, hi] whose trial meets the target, given lo's excess (<= 1): false position on
    // log(excess) (the errors grow about as a power of alpha and of the caps), kept inside the middle 80 % of the
    // bracket so that it always shrinks, stopping once a passing trial is within 2 % of its limit. Fox at
    // 0.002 %: 5 trials where bisection to the same accuracy took 9; bisection after a failure as far over as
    // the one before (caps that bind give the same error over a range of alpha, where false position would creep
    // down from hi by a tenth of the bracket at a time). Returns {x, its excess}.
    // (`known_hi`: hi's excess when it was already tried.) Until the error is within `close_enough` of the limit,
    // or alpha within 1 % (the steps' jumps make finer pointless).
    auto largest_passing = [](double lo, double excess_lo, double hi, int iterations, double close_enough,
                              auto&& excess_at, double known_hi = NAN) {
      double excess_hi = std::isnan(known_hi) ? excess_at(hi) : known_hi;
      if (excess_hi <= 1) return std::pair{hi, excess_hi};
      bool flat = false;  // the last failure had the same excess as the one before: where caps bind, not alpha
      for (int i = 0; i < iterations && excess_lo < close_enough && hi - lo > 0.015; ++i) {
        double t = 0.5;
        if (!flat && excess_lo > 0 && excess_hi > excess_lo)
          t = std::clamp(-std::log(excess_lo) / (std::log(excess_hi) - std::log(excess_lo)), 0.1, 0.9);
        const double mid = lo + t * (hi - lo), e = excess_at(mid);
        flat = false;
        if (e <= 1) lo = mid, excess_lo = e;
        else flat = e == excess_hi, hi = mid, excess_hi = e;
      }
      return std::pair{lo, excess_lo};
    };
    // Where the morph share binds and stays (the stages below), the searches follow the controlled rmse, which
    // is what can still grow: a trial's excess as that ratio, failing (just above 1) on the morph share alone.
    auto controlled_excess = [&](double trial_excess) {
      if (!(trial_excess <= 1)) return std::isnan(last_controlled_ratio) ? INFINITY : std::max(last_controlled_ratio, std::nextafter(1.0, 2.0));
      return last_controlled_ratio;
    };
    // Within 2 % of the limit; where only morph-target primitives move, any error from a tenth of the weights'
    // share up: the motion stream takes what the weights leave of the target (compress_document), so a closer
    // split only costs trials (Cow: 20-50 ms each to fit 41,412 weights, whose error jumps from 0.1 to 3.9 times
    // the share between two steps). Known once a trial ran (which primitives the tracks move).
    auto close_enough = [&only_morph_primitives] { return only_morph_primitives ? 0.1 : 0.98; };
    // From alpha = 1, which usually meets the target: the feasibility trial at 2^-12 (the finest fits, the
    // costliest: 0.11 s of Cow's 0.37 s of trials) only where it fails.
    double log2_alpha = 0, excess_alpha = trial(0, NAN, 0);
    const double unit_alpha_excess = excess_alpha;
    const bool unit_alpha_passes = excess_alpha <= 1;
    if (!unit_alpha_passes && std::isfinite(excess_alpha)) {
      // The error grows about linearly with alpha: just below where that puts the target.
      log2_alpha = std::max(-12.0, -std::log2(excess_alpha) - 0.25);
      excess_alpha = trial(log2_alpha, NAN, 0);
    }
    if (!(excess_alpha <= 1) && log2_alpha > -12) {
      log2_alpha = -12;
      excess_alpha = trial(-12, NAN, 0);
    }
    if (!(excess_alpha <= 1)) {
      fitted = std::move(failed);
      char line[300];
      std::snprintf(line, sizeof line,
                    "animation tracks: the vertex target%s is not met even with 2^-12 of its displacement per track "
                    "(rmse %.4g %%, max %.4g %%: the Draco bases' own error, most of it)",
                    max_cap > 0 ? " or --max-error" : "", fitted.errors.controlled, fitted.errors.max);
      warnings.push_back(line);
    } else {
      std::tie(log2_alpha, excess_alpha) =
          largest_passing(log2_alpha, excess_alpha, unit_alpha_passes ? 8 : 0, 12, close_enough(),
                          [&](double x) { return trial(x, NAN, 0); },
                          unit_alpha_passes || std::isnan(unit_alpha_excess) ? NAN : unit_alpha_excess);
    }
    // The morph primitives' tighter share (morph_share) often binds first (RobotExpressive's morphed head held
    // its whole skeleton, arms and legs too, to a third of its vertex budget): with the tracks that move those
    // primitives kept at that alpha, the others get the largest alpha of their own that meets both conditions.
    bool movers = false, others = false;
    for (const AnimationTracks& at : all)
      for (const Track& t : at.tracks) (t.moves_morph ? movers : others) |= t.path != Path::Times;
    if (movers && others && log2_alpha > -12 && log2_alpha < 8) {
      const double log2_morph_alpha = log2_alpha;
      largest_passing(log2_alpha, fitted.errors.controlled / target, 8, 12, close_enough(),
                      [&](double x) { return controlled_excess(trial(x, log2_morph_alpha, 0)); });
    }
    // Where the caps bind before the vertex target (every track of Fox at 0.05 %), the growable ones grow
    // together, at the kept trial's alphas, to the largest factor that still meets the target: error where it
    // shows, up to the target the user asked for. Growing a cap only loosens the tracks it binds.
    // (Growing the caps to their limit and searching alpha instead gave Fox 0.5 % fewer bytes and a 19 % lower
    // largest vertex error, but a 0.76 degree largest rotation error against 0.21: angles are what an object
    // attached to a bone shows, and what gltfpack's users compare.)
    // Only where primitives without morph targets move: on the others the tracks keep within morph_share of the
    // target and the motion codec takes the rest.
    if (found && options.growable_caps.any() && fitted.errors.any_unmorphed && fitted.errors.controlled < 0.97 * target)
      largest_passing(0, fitted.errors.controlled / target, std::log2(TrackOptions::kMaxCapGrowth), 12, close_enough(),
                      [&, a = fitted.log2_alpha, m = fitted.log2_morph_alpha](double x) {
                        return controlled_excess(trial(a, m, x));
                      });
    // The largest error within max_error_ratio of the controlled rmse where tracks make it (not with --max-error,
    // whose cap the searches above meet). The rmse falls below the target with it (Fox 0.050 -> 0.042 %); searching
    // the stages above again with that cap, for the other tracks to grow back, gave Fox 84 B (0.2 %) and
    // RobotExpressive nothing, for 1.2 s more of RobotExpressive's 2.2 s.
    double ratio_cap = 0;
    if (found && max_cap <= 0 && options.max_error_ratio > 0 && fitted.errors.any_unmorphed &&
        fitted.errors.max > options.max_error_ratio * fitted.errors.controlled) {
      ratio_cap = options.max_error_ratio * fitted.errors.controlled;
      Fitted unrefined = fitted;
      constexpr double kRmseKept = 0.7;
      report.refine_rounds = refine_largest_errors(
          all, fitted, *check, ratio_cap, kRmseKept * unrefined.errors.controlled,
          [&, a = fitted.log2_alpha, m = fitted.log2_morph_alpha, g = fitted.log2_growth] { return fit_measured(a, m, g); });
      // Kept only where it mends outliers, so that the rmse stays within 30 % of where the search put it. Where
      // most tracks make the worst vertices, the refinement lowers every error alike: it is then only a finer
      // target, with coarse angles left where no vertex shows them. RobotExpressive: its rmse fell to 0.55 of
      // the search's, and its largest rotation error at gltfpack's vertex rmse went from 1.28 to 3.5 times
      // gltfpack's (tracks.md); Fox: 0.83, and 0.89 -> 1.23 times.
      if (!(fitted.errors.controlled >= kRmseKept * unrefined.errors.controlled)) {
        fitted = std::move(unrefined);
        for (AnimationTracks& at : all)
          for (Track& t : at.tracks) t.cap_limit = INFINITY;
        report.refine_rounds = 0;
        ratio_cap = 0;
      }
    }
    // Short of the target: say why, in the target-error mode (growable caps; elsewhere the target is not what the
    // user asked for).
    if (found && options.growable_caps.any() && fitted.errors.any_unmorphed && fitted.errors.controlled < 0.95 * target) {
      char line[400];
      if (ratio_cap > 0)
        std::snprintf(line, sizeof line,
                      "animation tracks: target error %.4g %% not reached (%.4g %%): the largest vertex errors are kept "
                      "within %.3g x the rmse (%.4g %%)", target, fitted.errors.controlled, options.max_error_ratio, ratio_cap);
      else if (max_bound)
        std::snprintf(line, sizeof line,
                      "animation tracks: target error %.4g %% not reached (%.4g %%): --max-error %.4g %% binds first",
                      target, fitted.errors.controlled, max_cap);
      else if (std::isfinite(nearest_above))
        std::snprintf(line, sizeof line,
                      "animation tracks: target error %.4g %% falls between two steps of the tracks (the error jumps "
                      "from %.4g %% to %.4g %%): reached %.4g %%", target, fitted.errors.controlled, nearest_above,
                      fitted.errors.controlled);
      else if (morph_bound)
        std::snprintf(line, sizeof line,
                      "animation tracks: target error %.4g %% not reached (%.4g %%): the morph-target primitives' "
                      "share of it (%.0f %%) binds first", target, fitted.errors.controlled, 100 * options.morph_share);
      else
        std::snprintf(line, sizeof line,
                      "animation tracks: target error %.4g %% not reached (%.4g %%): the tracks' error caps bind at "
                      "%.0f x their default", target, fitted.errors.controlled, TrackOptions::kMaxCapGrowth);
      if (ratio_cap > 0 && !options.warn_when_finer) report.rate_control = line;
      else warnings.push_back(line);
    }
  }
  if (vertex_target && options.max_vertex_error_percent > 0 && fitted.errors.max > options.max_vertex_error_percent) {
    report.max_error_met = false;
    char line[200];
    std::snprintf(line, sizeof line, "animation tracks: --max-error %.4g %% not met: the largest vertex error is %.4g %%",
                  options.max_vertex_error_percent, fitted.errors.max);
    warnings.push_back(line);
  }
  const TrackOptions grown = grown_caps(options, std::exp2(fitted.log2_growth));
  report.alpha = vertex_target ? std::exp2(fitted.log2_alpha) : 0;
  report.morph_alpha = std::isnan(fitted.log2_morph_alpha) ? 0 : std::exp2(fitted.log2_morph_alpha);
  report.cap_growth = std::exp2(fitted.log2_growth);
  if (check) {
    const VertexErrors e = check->measure(all, fitted);
    report.vertex_rmse_percent = e.rmse;
    report.vertex_max_percent = e.max;
    report.morph_vertex_rmse_percent = e.morph;
    report.vertex_checked = !check->cases.empty();
  }

  // Write one stream per animation, and take the accessors' data away; an animation whose stream does not make the
  // file smaller is put back as it was (its keys stay exact, so the vertex error measured above only falls).
  uint64_t file_bytes = estimated_file_bytes(doc);
  for (size_t a = 0; a < all.size(); ++a) {
    const DocumentCheckpoint checkpoint(doc, "/animations/" + std::to_string(all[a].animation));
    const TrackReport report_before = report;
    std::vector<TrackInput> inputs;
    for (size_t i = 0; i < all[a].tracks.size(); ++i) inputs.push_back(track_input(all[a].tracks[i], fitted.steps[a][i]));
    EncodedTracks encoded = encode_tracks(inputs);
    json accessor_list = json::array();
    for (size_t i = 0; i < all[a].tracks.size(); ++i) {
      const Track& t = all[a].tracks[i];
      const std::vector<float>& d = encoded.decoded[i];
      if (d != fitted.decoded[a][i]) throw std::logic_error("track stream decodes differently from its fit");
      json& acc = doc.json["accessors"][size_t(t.accessor)];
      const int components = component_count(acc.value("type", std::string("SCALAR")));
      const size_t count = acc.value("count", size_t(0));
      make_dataless(acc, count);
      // Sampler inputs must have min/max; on outputs they are optional and only cost JSON.
      if (t.path == Path::Times) set_min_max(acc, d.data(), count, components);
      accessor_list.push_back(t.accessor);
      report.accessor_bytes += t.input_bytes;
      ++report.tracks;
      if (encoded.records[i].kind == format::kTrackTimes) {
        report.uniform_times += encoded.records[i].coding == format::kTimesUniform;
        continue;
      }
      report.constant_tracks += encoded.records[i].coding == format::kValuesConstant;
      const double e = track_error(t, d, grown.rotation_degrees) * (t.path == Path::Translation ? t.parent_scale : 1.0);
      double& worst = t.path == Path::Rotation      ? report.max_rotation_degrees
                      : t.path == Path::Translation ? report.max_translation_error
                      : t.path == Path::Scale       ? report.max_scale_error
                                                    : report.max_weight_error;
      worst = std::max(worst, e);
    }
    json ext;
    ext["bufferView"] = add_buffer_view(doc, encoded.stream.data(), encoded.stream.size());
    ext["accessors"] = accessor_list;
    doc.json["animations"][size_t(all[a].animation)]["extensions"][kExtensionName] = ext;
    report.stream_bytes += encoded.stream.size();
    ++report.animations;
    add_extension_name(doc.json, "extensionsUsed", kExtensionName);  // the first coded animation pays for them
    add_extension_name(doc.json, "extensionsRequired", kExtensionName);
    const uint64_t after = estimated_file_bytes(doc);
    if (after < file_bytes) {
      file_bytes = after;
      continue;
    }
    checkpoint.restore(doc);
    report = report_before;
    ++report.kept_animations;
    warnings.push_back("animations[" + std::to_string(all[a].animation) + "] kept as it was: its " +
                       std::to_string(encoded.stream.size()) + " B track stream would make the file " +
                       std::to_string(after - file_bytes) + " B larger");
  }
  return report;
}

namespace {

// The role an accessor plays in one animation, from its samplers and channels (the spec's rules 1, 2 and 4).
struct ListedRole {
  int inputs = 0, outputs = 0;
  std::set<std::string> paths, interpolations;
};

std::map<int, ListedRole> sampler_roles(const json& animation) {
  std::map<int, ListedRole> roles;
  const json& samplers = array_member(animation, "samplers");
  std::vector<std::set<std::string>> paths(samplers.size());
  for (const json& c : array_member(animation, "channels")) {
    const int s = c.value("sampler", -1);
    if (s >= 0 && size_t(s) < samplers.size()) paths[size_t(s)].insert(object_member(c, "target").value("path", std::string()));
  }
  for (size_t s = 0; s < samplers.size(); ++s) {
    const int in = samplers[s].value("input", -1), out = samplers[s].value("output", -1);
    if (in >= 0) roles[in].inputs++;
    if (out >= 0) {
      ListedRole& r = roles[out];
      r.outputs++;
      r.paths.insert(paths[s].begin(), paths[s].end());
      r.interpolations.insert(samplers[s].value("interpolation", std::string("LINEAR")));
    }
  }
  return roles;
}

}  // namespace

uint32_t decode_animation_tracks(Document& doc) {
  uint32_t decoded = 0;
  if (!doc.json.contains("animations") || !doc.json["animations"].is_array()) return 0;
  json& animations = doc.json["animations"];
  const size_t accessor_count = array_member(doc.json, "accessors").size();
  const std::vector<int> uses = accessor_use_counts(doc);
  for (size_t a = 0; a < animations.size(); ++a) {
    json& animation = animations[a];
    if (!animation.is_object() || !animation.contains("extensions") || !animation["extensions"].is_object() ||
        !animation["extensions"].contains(kExtensionName))
      continue;
    const std::string where = "animations[" + std::to_string(a) + "]";
    const json ext = animation["extensions"][kExtensionName];
    if (!ext.is_object() || !ext.contains("accessors") || !ext["accessors"].is_array() ||
        !ext.contains("bufferView") || !ext["bufferView"].is_number_integer())
      throw ConvertError(kExitBadInput, where + ": malformed " + kExtensionName);
    size_t size = 0;
    const uint8_t* bytes = view_bytes(doc, ext["bufferView"].get<int>(), &size);
    tdct_tracks_info info;
    int r = tdct_read_tracks_info(bytes, size, &info);
    if (r != TDCT_OK) throw ConvertError(kExitBadInput, where + ": track stream: " + tdct_result_string(r));
    if (info.track_count != ext["accessors"].size())
      throw ConvertError(kExitBadInput, where + ": the track stream holds " + std::to_string(info.track_count) +
                                            " tracks, the extension lists " + std::to_string(ext["accessors"].size()));
    std::vector<std::vector<float>> values(info.track_count);
    std::vector<float*> outputs;
    std::vector<size_t> sizes;
    std::vector<int> targets;
    std::vector<tdct_track_info> infos(info.track_count);
    r = tdct_read_track_infos(bytes, size, infos.data(), info.track_count);
    if (r != TDCT_OK) throw ConvertError(kExitBadInput, where + ": track stream: " + tdct_result_string(r));
    const std::map<int, ListedRole> roles = sampler_roles(animation);
    std::set<int> listed;
    for (uint32_t i = 0; i < info.track_count; ++i) {
      const json& index = ext["accessors"][i];
      if (!index.is_number_integer() || index.get<long long>() < 0 || size_t(index.get<long long>()) >= accessor_count)
        throw ConvertError(kExitBadInput, where + ": accessor index out of range");
      const int accessor = index.get<int>();
      const json& acc = doc.json["accessors"][size_t(accessor)];
      const tdct_track_info& t = infos[i];
      const std::string which = where + ": accessor " + std::to_string(accessor) + " (track " + std::to_string(i) + ")";
      // The spec's rules for listed accessors: each once, a sampler input or output of this animation only, no
      // data of its own, and a track of its role's kind and groups.
      if (!listed.insert(accessor).second) throw ConvertError(kExitBadInput, which + " is listed twice");
      const auto role = roles.find(accessor);
      if (role == roles.end() || (role->second.inputs > 0) == (role->second.outputs > 0) ||
          role->second.inputs + role->second.outputs != uses[size_t(accessor)])
        throw ConvertError(kExitBadInput, which + " is not a sampler input or output of this animation alone");
      if (acc.contains("bufferView") || acc.contains("sparse"))
        throw ConvertError(kExitBadInput, which + " has data of its own");
      const ListedRole& rl = role->second;
      const bool rotation = rl.paths.size() == 1 && *rl.paths.begin() == "rotation";
      const uint32_t kind = rl.inputs ? TDCT_TRACK_TIMES : rotation ? TDCT_TRACK_QUATERNIONS : TDCT_TRACK_VALUES;
      const uint32_t groups = rl.outputs && rl.interpolations.count("CUBICSPLINE") ? 3 : 1;
      if (t.kind != kind || t.groups != groups || (rl.outputs && rl.interpolations.size() != 1))
        throw ConvertError(kExitBadInput, which + ": the track's kind or groups do not match the accessor's role");
      const uint64_t expected = uint64_t(acc.value("count", 0u)) * component_count(acc.value("type", std::string("SCALAR")));
      if (t.value_count != expected)
        throw ConvertError(kExitBadInput, where + ": track " + std::to_string(i) + " has " +
                                              std::to_string(t.value_count) + " values, accessor " +
                                              std::to_string(accessor) + " needs " + std::to_string(expected));
      values[i].resize(t.value_count);
      outputs.push_back(values[i].data());
      sizes.push_back(values[i].size() * sizeof(float));
      targets.push_back(accessor);
    }
    std::vector<uint8_t> scratch(info.scratch_size);
    r = tdct_decode_tracks(bytes, size, outputs.data(), sizes.data(), info.track_count, scratch.data(), scratch.size());
    if (r != TDCT_OK) throw ConvertError(kExitBadInput, where + ": track stream: " + tdct_result_string(r));
    for (uint32_t i = 0; i < info.track_count; ++i) {
      const json& acc = doc.json["accessors"][size_t(targets[i])];
      replace_accessor_data(doc, targets[i], values[i], acc.contains("min") && acc.contains("max"));
    }
    animation["extensions"].erase(kExtensionName);
    if (animation["extensions"].empty()) animation.erase("extensions");
    ++decoded;
  }
  return decoded;
}

std::string describe_animation_tracks(const Document& doc) {
  std::ostringstream s;
  const json& animations = array_member(doc.json, "animations");
  for (size_t a = 0; a < animations.size(); ++a) {
    const json& ext = object_member(object_member(animations[a], "extensions"), kExtensionName);
    if (ext.empty()) continue;
    s << "  animations[" << a << "]";
    if (animations[a].contains("name") && animations[a]["name"].is_string())
      s << " \"" << animations[a]["name"].get<std::string>() << "\"";
    size_t size = 0;
    const uint8_t* bytes = view_bytes(doc, ext.value("bufferView", -1), &size);
    tdct_tracks_info info;
    int r = tdct_read_tracks_info(bytes, size, &info);
    if (r != TDCT_OK) {
      s << ": track stream unreadable: " << tdct_result_string(r) << "\n";
      continue;
    }
    uint32_t times = 0, constant = 0, dct = 0;
    uint64_t values = 0;
    std::vector<tdct_track_info> infos(info.track_count);
    tdct_read_track_infos(bytes, size, infos.data(), info.track_count);
    for (const tdct_track_info& t : infos) {
      values += t.value_count;
      if (t.kind == TDCT_TRACK_TIMES)
        ++times;
      else if (t.coding == format::kValuesConstant)
        ++constant;
      else
        ++dct;
    }
    s << ": TDCT tracks v" << info.version_major << "." << info.version_minor << ", " << info.track_count
      << " tracks (" << times << " key times, " << dct << " DCT, " << constant << " constant), " << values
      << " floats in " << size << " B (" << 8.0 * double(size) / double(std::max<uint64_t>(values, 1))
      << " bits per value)\n";
  }
  return s.str();
}

}  // namespace tdct::gltf
