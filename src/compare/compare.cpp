#include "compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>

#include "common/metrics.h"
#include "gltf/document.h"
#include "gltf_util.h"
#include "meshopt_buffers.h"
#include "scene_evaluator.h"
#include "tdct_gltf.h"
#include "vertex_matching.h"

namespace tdct::compare {
using scene::SceneEvaluator;
using scene::PrimitiveInstance;
using scene::Pose;
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A directory under the system temp dir for decompressed copies, removed on destruction.
class ScratchDir {
 public:
  ScratchDir() {
    std::string pattern = (fs::temp_directory_path() / "gltf-tdct-compare.XXXXXX").string();
    if (!::mkdtemp(pattern.data())) throw gltf::Error("cannot create a temp directory for decompression");
    path_ = pattern;
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

// The document with every compressed geometry expanded into plain accessors. Draco and TDCT primitives go
// through the converter's own decompressor; meshopt bufferViews are decoded in place.
gltf::Document load_decoded(const std::string& path, uint64_t* bytes) {
  gltf::Document doc = gltf::load_input(path);
  *bytes = gltf::asset_size(path, doc);
  if (gltf::extension_listed(doc.json, gltf::kExtensionName) ||
      gltf::any_primitive_uses(doc.json, gltf::kExtensionName) ||
      gltf::any_primitive_uses(doc.json, gltf::kDracoExtensionName)) {
    if (decode_meshopt_buffer_views(doc) > 0)
      throw gltf::ConvertError(gltf::kExitUnsupported,
                               path + ": EXT_meshopt_compression together with Draco or TDCT primitives is not supported");
    const ScratchDir scratch;
    const std::string decoded = scratch.file("decoded.glb");
    gltf::decompress_file(path, decoded, {});
    return gltf::load_input(decoded);
  }
  decode_meshopt_buffer_views(doc);
  return doc;
}

bool same_times(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (std::abs(a[i] - b[i]) > 1e-5 * std::max(1.0, std::abs(a[i]))) return false;
  return true;
}

// B's animations paired with A's: by name when the name is unique in both, else by index.
std::vector<AnimationComparison> pair_animations(const SceneEvaluator& a, const SceneEvaluator& b) {
  auto unique_index = [](const SceneEvaluator& e, const std::string& name) {
    int found = -1;
    for (size_t i = 0; i < e.animation_count(); ++i)
      if (e.animation_name(int(i)) == name) {
        if (found >= 0) return -1;
        found = int(i);
      }
    return found;
  };
  std::vector<AnimationComparison> pairs;
  for (size_t i = 0; i < a.animation_count(); ++i) {
    AnimationComparison p;
    p.index_a = int(i);
    p.name = a.animation_name(int(i));
    const int by_name = p.name.empty() || unique_index(a, p.name) < 0 ? -1 : unique_index(b, p.name);
    p.index_b = by_name >= 0 ? by_name : i < b.animation_count() ? int(i) : -1;
    p.channels_a = a.channel_count(int(i));
    const std::vector<double> times_a = a.keyframe_times(int(i));
    p.keys_a = times_a.size();
    if (p.index_b >= 0) {
      const std::vector<double> times_b = b.keyframe_times(p.index_b);
      p.channels_b = b.channel_count(p.index_b);
      p.keys_b = times_b.size();
      p.resampled = !same_times(times_a, times_b);
    }
    pairs.push_back(p);
  }
  return pairs;
}

// Primitives correspond one to one when B kept A's meshes and their primitives.
bool same_mesh_layout(const SceneEvaluator& a, const SceneEvaluator& b) {
  if (a.mesh_count() != b.mesh_count()) return false;
  for (size_t m = 0; m < a.mesh_count(); ++m)
    if (a.primitive_count(int(m)) != b.primitive_count(int(m))) return false;
  return true;
}

std::vector<Pose> animated_poses(const SceneEvaluator& e, const PrimitiveInstance& p) {
  std::vector<Pose> poses;
  for (size_t a = 0; a < e.animation_count(); ++a)
    for (double t : e.driving_times(int(a), p)) poses.push_back({int(a), t, -1});
  if (poses.empty()) poses.push_back({});  // not animated: the static pose
  return poses;
}

std::vector<Pose> keyframe_poses(size_t targets) {
  std::vector<Pose> poses;
  for (size_t k = 0; k <= targets; ++k) poses.push_back({-1, 0, int(k)});
  return poses;
}

ErrorStats error_stats(const Trajectories& a, const Trajectories& b, const std::vector<uint32_t>& match) {
  ErrorStats s;
  const size_t V = a.vertices, F = a.frames;
  s.vertices = V;
  s.frames = F;
  s.vertex_frames = uint64_t(V) * F;
  std::vector<double> centroid(F * 3, 0.0);
  for (size_t v = 0; v < V; ++v)
    for (size_t f = 0; f < F; ++f)
      for (int c = 0; c < 3; ++c) centroid[f * 3 + size_t(c)] += a.xyz[(v * F + f) * 3 + size_t(c)] / double(V);
  // Vertex-major trajectories: frame 0 of vertex v is at v * F * 3.
  s.diagonal = metrics::bbox_diagonal(a.xyz.data(), V, F * 3);
  metrics::PositionErrors errors(V, F);
  for (size_t v = 0; v < V; ++v)
    for (size_t f = 0; f < F; ++f) {
      const double* x = &a.xyz[(v * F + f) * 3];
      const double* y = &b.xyz[(size_t(match[v]) * F + f) * 3];
      double error = 0, spread = 0;
      for (size_t c = 0; c < 3; ++c) {
        error += (x[c] - y[c]) * (x[c] - y[c]);
        spread += (x[c] - centroid[f * 3 + c]) * (x[c] - centroid[f * 3 + c]);
      }
      errors.add(f, error, spread);
    }
  s.rmse = errors.rmse();
  s.max_error = errors.max_error();
  s.squared_error = errors.squared_error();
  s.squared_spread = errors.squared_spread();
  s.rmse_percent = s.diagonal > 0 ? 100 * s.rmse / s.diagonal : 0;
  s.max_percent = s.diagonal > 0 ? 100 * s.max_error / s.diagonal : 0;
  s.kg = errors.kg_percent();
  return s;
}

ErrorStats overall_stats(const std::vector<PrimitiveComparison>& primitives) {
  ErrorStats s;
  double rmse_percent = 0, rmse = 0;
  for (const PrimitiveComparison& p : primitives) {
    if (!p.compared) continue;
    const double weight = double(p.stats.vertex_frames);
    s.vertices += p.stats.vertices;
    s.vertex_frames += p.stats.vertex_frames;
    rmse += weight * p.stats.rmse;
    rmse_percent += weight * p.stats.rmse_percent;
    s.max_error = std::max(s.max_error, p.stats.max_error);
    s.max_percent = std::max(s.max_percent, p.stats.max_percent);
    s.squared_error += p.stats.squared_error;
    s.squared_spread += p.stats.squared_spread;
  }
  if (s.vertex_frames > 0) {
    s.rmse = rmse / double(s.vertex_frames);
    s.rmse_percent = rmse_percent / double(s.vertex_frames);
  }
  s.kg = metrics::PositionErrors::kg_percent(s.squared_error, s.squared_spread);
  return s;
}

// Evaluates B's primitive instances, remembering each (instance, poses) result: A's primitives of one node
// share their poses, and when B is matched as a whole every A primitive uses every B instance.
class TrajectoryCache {
 public:
  explicit TrajectoryCache(const SceneEvaluator& e) : e_(e) {}
  const std::vector<double>& get(size_t instance, const std::vector<Pose>& poses) {
    std::vector<double> key{double(instance)};
    for (const Pose& p : poses) key.insert(key.end(), {double(p.animation), p.time, double(p.keyframe)});
    auto it = cache_.find(key);
    if (it == cache_.end()) it = cache_.emplace(key, e_.trajectories(e_.instances()[instance], poses)).first;
    return it->second;
  }

 private:
  const SceneEvaluator& e_;
  std::map<std::vector<double>, std::vector<double>> cache_;
};

enum class Form { Animated, Keyframes };

FormComparison compare_form(Form form, const SceneEvaluator& a, const SceneEvaluator& b, CompareReport& report,
                            TrajectoryCache& cache_b) {
  FormComparison result;
  for (const PrimitiveInstance& instance : a.instances()) {
    PrimitiveComparison cmp;
    cmp.node = instance.node;
    cmp.mesh = instance.mesh;
    cmp.primitive = instance.primitive;
    cmp.targets_a = a.target_count(instance);
    std::vector<size_t> candidates;  // B instances that may hold this primitive's vertices
    for (size_t i = 0; i < b.instances().size(); ++i) {
      const PrimitiveInstance& other = b.instances()[i];
      if (report.matched_by_primitive && (other.mesh != instance.mesh || other.primitive != instance.primitive)) continue;
      cmp.targets_b = std::max(cmp.targets_b, b.target_count(other));
      if (form == Form::Keyframes && b.target_count(other) != cmp.targets_a) continue;
      candidates.push_back(i);
    }
    std::vector<Pose> poses_a = form == Form::Animated ? animated_poses(a, instance) : keyframe_poses(cmp.targets_a);
    std::vector<Pose> poses_b = poses_a;
    for (Pose& p : poses_b)
      if (p.animation >= 0) p = report.animations[size_t(p.animation)].index_b >= 0
                                    ? Pose{report.animations[size_t(p.animation)].index_b, p.time, -1}
                                    : Pose{};  // B lost the animation: it shows the static pose
    Trajectories traj_b{0, poses_b.size(), {}};
    for (size_t i : candidates) {
      const std::vector<double>& t = cache_b.get(i, poses_b);
      traj_b.xyz.insert(traj_b.xyz.end(), t.begin(), t.end());
      traj_b.vertices += b.vertex_count(b.instances()[i]);
    }
    if (traj_b.vertices == 0) {
      cmp.note = form == Form::Keyframes ? "no B primitive with the same number of morph targets" : "no B vertices";
    } else {
      const Trajectories traj_a{a.vertex_count(instance), poses_a.size(), a.trajectories(instance, poses_a)};
      cmp.stats = error_stats(traj_a, traj_b, match_trajectories(traj_a, traj_b));
      cmp.compared = true;
    }
    result.primitives.push_back(std::move(cmp));
  }
  result.overall = overall_stats(result.primitives);
  if (result.overall.vertex_frames > 0) result.bpfv_file = 8.0 * double(report.bytes_b) / double(result.overall.vertex_frames);
  return result;
}

json stats_json(const ErrorStats& s) {
  return {{"V", s.vertices},           {"F", s.frames},
          {"vertexFrames", s.vertex_frames}, {"bboxDiagonal", s.diagonal},
          {"rmse", s.rmse},            {"maxError", s.max_error},
          {"rmsePercent", s.rmse_percent}, {"maxErrorPercent", s.max_percent},
          {"kgPercent", s.kg}};
}

json form_json(const FormComparison& form) {
  json primitives = json::array();
  for (const PrimitiveComparison& p : form.primitives) {
    json entry = {{"node", p.node}, {"mesh", p.mesh}, {"primitive", p.primitive}, {"targetsA", p.targets_a},
                  {"targetsB", p.targets_b}, {"compared", p.compared}};
    if (p.compared) entry["error"] = stats_json(p.stats);
    if (!p.note.empty()) entry["note"] = p.note;
    primitives.push_back(std::move(entry));
  }
  return {{"primitives", primitives}, {"overall", stats_json(form.overall)}, {"bpfvFile", form.bpfv_file}};
}

void print_form(std::ostringstream& s, const char* title, const FormComparison& form) {
  char line[512];
  s << title << "\n";
  s << "  node mesh.prim      V     F  targets A/B   rmse %     max %       rmse abs    max abs     KG %\n";
  for (const PrimitiveComparison& p : form.primitives) {
    std::snprintf(line, sizeof line, "  %4d %4d.%-4d %6llu %5llu  %5zu/%-5zu", p.node, p.mesh, p.primitive,
                  (unsigned long long)p.stats.vertices, (unsigned long long)p.stats.frames, p.targets_a, p.targets_b);
    s << line;
    if (p.compared) {
      std::snprintf(line, sizeof line, "  %8.5f  %8.5f  %11.5g  %11.5g  %8.4f\n", p.stats.rmse_percent,
                    p.stats.max_percent, p.stats.rmse, p.stats.max_error, p.stats.kg);
      s << line;
    } else {
      s << "  not compared: " << p.note << "\n";
    }
  }
  const ErrorStats& o = form.overall;
  std::snprintf(line, sizeof line,
                "  overall: V*F %llu, rmse %.5f %%, max %.5f %% of the bbox diagonal (%.5g / %.5g units), KG %.4f %%, "
                "%.3f bpfv file\n",
                (unsigned long long)o.vertex_frames, o.rmse_percent, o.max_percent, o.rmse, o.max_error, o.kg,
                form.bpfv_file);
  s << line;
}

}  // namespace

CompareReport compare_files(const std::string& path_a, const std::string& path_b) {
  CompareReport report;
  report.path_a = path_a;
  report.path_b = path_b;
  const gltf::Document doc_a = load_decoded(path_a, &report.bytes_a);
  const gltf::Document doc_b = load_decoded(path_b, &report.bytes_b);
  const SceneEvaluator a(doc_a), b(doc_b);
  report.animations = pair_animations(a, b);
  for (const AnimationComparison& p : report.animations) {
    report.channels_dropped += p.channels_b < p.channels_a ? p.channels_a - p.channels_b : 0;
    report.keyframes_resampled |= p.resampled;
  }
  report.matched_by_primitive = same_mesh_layout(a, b);
  TrajectoryCache cache_b(b);
  report.animated = compare_form(Form::Animated, a, b, report, cache_b);
  report.keyframes = compare_form(Form::Keyframes, a, b, report, cache_b);
  for (const PrimitiveComparison& p : report.keyframes.primitives) report.targets_dropped += p.targets_b < p.targets_a;
  return report;
}

nlohmann::json to_json(const CompareReport& r) {
  json animations = json::array();
  for (const AnimationComparison& p : r.animations)
    animations.push_back({{"name", p.name}, {"indexA", p.index_a}, {"indexB", p.index_b}, {"channelsA", p.channels_a},
                          {"channelsB", p.channels_b}, {"keysA", p.keys_a}, {"keysB", p.keys_b},
                          {"resampled", p.resampled}});
  return {{"a", {{"path", r.path_a}, {"bytes", r.bytes_a}}},
          {"b", {{"path", r.path_b}, {"bytes", r.bytes_b}}},
          {"matchedByPrimitive", r.matched_by_primitive},
          {"flags",
           {{"targetsDropped", r.targets_dropped},
            {"channelsDropped", r.channels_dropped},
            {"keyframesResampled", r.keyframes_resampled}}},
          {"animations", animations},
          {"animated", form_json(r.animated)},
          {"keyframes", form_json(r.keyframes)}};
}

std::string format_table(const CompareReport& r) {
  std::ostringstream s;
  s << "A: " << r.path_a << " (" << r.bytes_a << " B)\nB: " << r.path_b << " (" << r.bytes_b << " B)\n";
  s << "vertex matching: "
    << (r.matched_by_primitive ? "per primitive (same meshes and primitives)" : "against all of B's vertices (B restructured the meshes)")
    << ", nearest trajectory\n";
  print_form(s, "animated (as a glTF loader shows it, at A's keyframe times):", r.animated);
  print_form(s, "key-frame form (frame 0 = base, frame t+1 = base + target t):", r.keyframes);
  s << "flags: targets dropped " << r.targets_dropped << ", channels dropped " << r.channels_dropped
    << ", keyframes resampled " << (r.keyframes_resampled ? "yes" : "no") << "\n";
  for (const AnimationComparison& p : r.animations)
    if (p.index_b < 0 || p.resampled || p.channels_b != p.channels_a)
      s << "  animation " << p.index_a << " \"" << p.name << "\": "
        << (p.index_b < 0 ? std::string("missing in B")
                          : "channels " + std::to_string(p.channels_a) + " -> " + std::to_string(p.channels_b) +
                                ", keys " + std::to_string(p.keys_a) + " -> " + std::to_string(p.keys_b) +
                                (p.resampled ? " (resampled)" : ""))
        << "\n";
  return s.str();
}

}  // namespace tdct::compare
