#include "testgen/animation_generator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tdct::testgen {
namespace {

constexpr double kPi = 3.14159265358979323846;

// ---------------------------------------------------------------------------------------------
// Small math kit (double precision; positions are rounded to float only when stored).

struct Vec3 {
  double x = 0, y = 0, z = 0;
};

Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec3 operator*(Vec3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3 cross(Vec3 a, Vec3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
double length(Vec3 a) { return std::sqrt(dot(a, a)); }
Vec3 normalized(Vec3 a) { return a * (1.0 / length(a)); }

struct Mat3 {
  std::array<std::array<double, 3>, 3> m{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};  // identity
};

Vec3 operator*(const Mat3& a, Vec3 v) {
  return {a.m[0][0] * v.x + a.m[0][1] * v.y + a.m[0][2] * v.z,
          a.m[1][0] * v.x + a.m[1][1] * v.y + a.m[1][2] * v.z,
          a.m[2][0] * v.x + a.m[2][1] * v.y + a.m[2][2] * v.z};
}

Mat3 operator*(const Mat3& a, const Mat3& b) {
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = a.m[i][0] * b.m[0][j] + a.m[i][1] * b.m[1][j] + a.m[i][2] * b.m[2][j];
  return r;
}

// Rodrigues' formula; axis must be unit length.
Mat3 rotation(Vec3 axis, double angle) {
  const double c = std::cos(angle), s = std::sin(angle), k = 1 - c;
  Mat3 r;
  r.m = {{{c + k * axis.x * axis.x, k * axis.x * axis.y - s * axis.z, k * axis.x * axis.z + s * axis.y},
          {k * axis.y * axis.x + s * axis.z, c + k * axis.y * axis.y, k * axis.y * axis.z - s * axis.x},
          {k * axis.z * axis.x - s * axis.y, k * axis.z * axis.y + s * axis.x, c + k * axis.z * axis.z}}};
  return r;
}

struct Affine {
  Mat3 linear;
  Vec3 offset;
  Vec3 apply(Vec3 p) const { return linear * p + offset; }
};

Affine operator*(const Affine& a, const Affine& b) { return {a.linear * b.linear, a.linear * b.offset + a.offset}; }

// The map p -> pivot + linear * (p - pivot).
Affine about_pivot(const Mat3& linear, Vec3 pivot) { return {linear, pivot - linear * pivot}; }

double smoothstep(double x) {
  if (x <= 0) return 0;
  if (x >= 1) return 1;
  return x * x * (3 - 2 * x);
}

// C1 bump: 1 at distance 0, falling to 0 (with zero slope) at distance `radius`.
double bump(Vec3 p, Vec3 center, double radius) {
  const Vec3 d = p - center;
  const double q = dot(d, d) / (radius * radius);
  return q >= 1 ? 0 : (1 - q) * (1 - q);
}

double sinc(double x) { return std::fabs(x) < 1e-4 ? 1 - x * x / 6 : std::sin(x) / x; }

uint32_t rounded_count(double x, uint32_t minimum) { return std::max(minimum, uint32_t(x + 0.5)); }

// ---------------------------------------------------------------------------------------------
// Deterministic randomness: splitmix64, identical on every platform.

class Random {
 public:
  explicit Random(uint64_t seed) : state_(seed) {}

  uint64_t next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  uint32_t below(uint32_t n) { return uint32_t(next() % n); }
  double sign() { return (next() & 1) ? 1.0 : -1.0; }
  // Magnitude in [lo, hi), random sign. (Draws are sequenced here: the evaluation order of
  // operands within one expression is unspecified in C++, so never combine two draws in one.)
  double signed_uniform(double lo, double hi) {
    const double magnitude = uniform(lo, hi);
    return sign() * magnitude;
  }
  Vec3 unit_vector() {
    for (;;) {  // rejection sampling keeps the direction uniform
      const Vec3 v{uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)};
      const double n2 = dot(v, v);
      if (n2 > 0.01 && n2 <= 1) return v * (1.0 / std::sqrt(n2));
    }
  }

 private:
  uint64_t state_;
};

// A smooth scalar motion curve that is exactly 0 at t = 0: two sinusoids, a main one and a
// weaker one, so that the motion is not perfectly periodic.
class Wiggle {
 public:
  Wiggle() = default;
  Wiggle(Random& rng, double amplitude, double min_hz, double max_hz) {
    const double relative_amplitude[2] = {rng.uniform(0.6, 1.0), rng.uniform(0.2, 0.4)};
    for (int i = 0; i < 2; ++i) {
      amplitude_[i] = amplitude * relative_amplitude[i] * rng.sign();
      omega_[i] = 2 * kPi * rng.uniform(min_hz, max_hz);
      phase_[i] = rng.uniform(0, 2 * kPi);
      sin_phase_[i] = std::sin(phase_[i]);
    }
  }
  double at(double t) const {
    double v = 0;
    for (int i = 0; i < 2; ++i) v += amplitude_[i] * (std::sin(omega_[i] * t + phase_[i]) - sin_phase_[i]);
    return v;
  }

 private:
  double amplitude_[2] = {0, 0}, omega_[2] = {0, 0}, phase_[2] = {0, 0}, sin_phase_[2] = {0, 0};
};

struct WiggleVec3 {
  Wiggle x, y, z;
  WiggleVec3() = default;
  WiggleVec3(Random& rng, Vec3 amplitude, double min_hz, double max_hz)
      : x(rng, amplitude.x, min_hz, max_hz), y(rng, amplitude.y, min_hz, max_hz), z(rng, amplitude.z, min_hz, max_hz) {}
  Vec3 at(double t) const { return {x.at(t), y.at(t), z.at(t)}; }
};

// ---------------------------------------------------------------------------------------------
// Rest-pose surfaces. Every primitive is a closed (or, for the grid, bordered) manifold whose
// triangles are counter-clockwise seen from outside.

struct Surface {
  std::vector<Vec3> points;
  std::vector<uint32_t> triangles;

  uint32_t vertex_count() const { return uint32_t(points.size()); }
  uint32_t add_point(Vec3 p) {
    points.push_back(p);
    return uint32_t(points.size() - 1);
  }
  void add_triangle(uint32_t a, uint32_t b, uint32_t c) { triangles.insert(triangles.end(), {a, b, c}); }
  void add_quad(uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
    add_triangle(a, b, c);
    add_triangle(a, c, d);
  }
};

// Right-handed orthonormal frame whose z axis points from start to end.
struct Frame {
  Vec3 origin, ex, ey, ez;
  Vec3 to_world(Vec3 local) const { return origin + ex * local.x + ey * local.y + ez * local.z; }
};

Frame frame_along(Vec3 start, Vec3 end) {
  const Vec3 ez = normalized(end - start);
  const Vec3 reference = std::fabs(ez.z) < 0.9 ? Vec3{0, 0, 1} : Vec3{1, 0, 0};
  const Vec3 ex = normalized(reference - ez * dot(reference, ez));
  return {start, ex, cross(ez, ex), ez};
}

struct TubeSpec {
  Vec3 start, end;
  double radius_start = 0, radius_end = 0;
  double ex_scale = 1;  // elliptic cross-section: radius factor along the frame's x axis
  uint32_t min_segments = 5, min_rings = 3;
};

// Tapered tube with flat fan caps. axis_params receives, per new vertex, its position along the
// axis (0 at start, 1 at end).
void append_tube(Surface& surface, const TubeSpec& spec, double density, std::vector<double>& axis_params) {
  const Frame frame = frame_along(spec.start, spec.end);
  const double mean_radius = 0.5 * (spec.radius_start + spec.radius_end) * 0.5 * (1 + spec.ex_scale);
  const uint32_t segments = rounded_count(2 * kPi * mean_radius * density, spec.min_segments);
  const uint32_t rings = rounded_count(length(spec.end - spec.start) * density + 1, spec.min_rings);
  const double axis_length = length(spec.end - spec.start);

  const uint32_t first = surface.vertex_count();
  for (uint32_t ring = 0; ring < rings; ++ring) {
    const double s = double(ring) / double(rings - 1);
    const double radius = spec.radius_start + (spec.radius_end - spec.radius_start) * s;
    for (uint32_t seg = 0; seg < segments; ++seg) {
      const double angle = 2 * kPi * double(seg) / double(segments);
      surface.add_point(frame.to_world({radius * spec.ex_scale * std::cos(angle), radius * std::sin(angle), axis_length * s}));
      axis_params.push_back(s);
    }
  }
  const uint32_t start_center = surface.add_point(spec.start);
  axis_params.push_back(0);
  const uint32_t end_center = surface.add_point(spec.end);
  axis_params.push_back(1);

  auto at = [&](uint32_t ring, uint32_t seg) { return first + ring * segments + seg % segments; };
  for (uint32_t seg = 0; seg < segments; ++seg) {
    for (uint32_t ring = 0; ring + 1 < rings; ++ring)
      surface.add_quad(at(ring, seg), at(ring, seg + 1), at(ring + 1, seg + 1), at(ring + 1, seg));
    surface.add_triangle(start_center, at(0, seg + 1), at(0, seg));
    surface.add_triangle(end_center, at(rings - 1, seg), at(rings - 1, seg + 1));
  }
}

// UV sphere scaled to an ellipsoid (poles on z). unit_directions receives, per new vertex, its
// point on the unit sphere, which callers use as a smooth surface parameter.
void append_ellipsoid(Surface& surface, Vec3 center, Vec3 radii, double density, std::vector<Vec3>& unit_directions) {
  const double mean_radius = (radii.x + radii.y + radii.z) / 3;
  const uint32_t bands = rounded_count(kPi * mean_radius * density, 3);
  const uint32_t segments = rounded_count(2 * kPi * mean_radius * density, 4);

  auto add = [&](Vec3 n) {
    unit_directions.push_back(n);
    return surface.add_point(center + Vec3{n.x * radii.x, n.y * radii.y, n.z * radii.z});
  };
  const uint32_t north = add({0, 0, 1});
  const uint32_t first = surface.vertex_count();
  for (uint32_t band = 1; band < bands; ++band) {
    const double polar = kPi * double(band) / double(bands);
    for (uint32_t seg = 0; seg < segments; ++seg) {
      const double azimuth = 2 * kPi * double(seg) / double(segments);
      add({std::sin(polar) * std::cos(azimuth), std::sin(polar) * std::sin(azimuth), std::cos(polar)});
    }
  }
  const uint32_t south = add({0, 0, -1});

  auto at = [&](uint32_t ring, uint32_t seg) { return first + ring * segments + seg % segments; };
  const uint32_t last_ring = bands - 2;
  for (uint32_t seg = 0; seg < segments; ++seg) {
    surface.add_triangle(north, at(0, seg), at(0, seg + 1));
    for (uint32_t ring = 0; ring < last_ring; ++ring)
      surface.add_quad(at(ring, seg), at(ring + 1, seg), at(ring + 1, seg + 1), at(ring, seg + 1));
    surface.add_triangle(south, at(last_ring, seg + 1), at(last_ring, seg));
  }
}

// Axis-aligned box whose faces are subdivided into near-square cells, with shared edge vertices.
void append_box(Surface& surface, Vec3 center, Vec3 half_extents, double density) {
  const double half[3] = {half_extents.x, half_extents.y, half_extents.z};
  uint32_t cells[3];
  for (int a = 0; a < 3; ++a) cells[a] = rounded_count(2 * half[a] * density, 1);

  // Lattice points (i, j, k) on the box surface get an index the first time a face uses them.
  constexpr uint32_t kUnassigned = ~0u;
  std::vector<uint32_t> lattice_index(size_t(cells[0] + 1) * (cells[1] + 1) * (cells[2] + 1), kUnassigned);
  auto vertex = [&](const uint32_t (&ijk)[3]) {
    uint32_t& index = lattice_index[(size_t(ijk[2]) * (cells[1] + 1) + ijk[1]) * (cells[0] + 1) + ijk[0]];
    if (index == kUnassigned) {
      double p[3];
      for (int a = 0; a < 3; ++a) p[a] = -half[a] + 2 * half[a] * double(ijk[a]) / double(cells[a]);
      index = surface.add_point(center + Vec3{p[0], p[1], p[2]});
    }
    return index;
  };

  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;  // e_b x e_c = e_a
    for (uint32_t side = 0; side < 2; ++side) {
      for (uint32_t ib = 0; ib < cells[b]; ++ib) {
        for (uint32_t ic = 0; ic < cells[c]; ++ic) {
          uint32_t corner[4][3];
          const uint32_t offsets[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
          for (int q = 0; q < 4; ++q) {
            corner[q][a] = side * cells[a];
            corner[q][b] = ib + offsets[q][0];
            corner[q][c] = ic + offsets[q][1];
          }
          const uint32_t v0 = vertex(corner[0]), v1 = vertex(corner[1]), v2 = vertex(corner[2]), v3 = vertex(corner[3]);
          if (side == 1)
            surface.add_quad(v0, v1, v2, v3);
          else
            surface.add_quad(v0, v3, v2, v1);
        }
      }
    }
  }
}

// Finds the tessellation density (cells per unit length) whose vertex count is closest to the
// target. count_at(density) must be non-decreasing in density.
template <class CountAt>
double fit_density(uint32_t target, CountAt&& count_at) {
  double low = 0, high = 1;
  while (count_at(high) < target) high *= 2;
  while (high - low > 1e-4 * high) {
    const double mid = 0.5 * (low + high);
    const uint32_t count = count_at(mid);
    if (std::fabs(double(count) - double(target)) <= 0.002 * target) return mid;  // close enough
    (count < target ? low : high) = mid;
  }
  const double miss_low = double(target) - double(count_at(low));
  const double miss_high = double(count_at(high)) - double(target);
  return miss_low <= miss_high ? low : high;
}

// Stored positions are floats; rounding the rest pose first makes every later frame an exact
// function (e.g. an exact affine map) of the stored frame 0. The volatile is needed: g++ 12.2's
// SLP vectorizer at -O2 folds double(float(x)) back to x for vectorized lanes (wrong code).
double rounded_to_float(double x) {
  volatile float stored = float(x);
  return stored;
}

void round_to_float(Surface& surface) {
  for (Vec3& p : surface.points) p = {rounded_to_float(p.x), rounded_to_float(p.y), rounded_to_float(p.z)};
}

// Samples pose(t, rest_points, posed_points) at t = f / 30 s for f >= 1; frame 0 is the rest pose.
template <class Pose>
MeshSequence sample_frames(const Surface& rest, uint32_t frames, Pose&& pose) {
  MeshSequence sequence;
  sequence.vertex_count = rest.vertex_count();
  sequence.frame_count = frames;
  sequence.triangles = rest.triangles;
  sequence.positions.resize(size_t(frames) * sequence.vertex_count * 3);
  std::vector<Vec3> posed(rest.points.size());
  for (uint32_t f = 0; f < frames; ++f) {
    if (f == 0)
      posed = rest.points;
    else
      pose(double(f) / kFramesPerSecond, rest.points, posed);
    float* out = sequence.frame(f);
    for (const Vec3& p : posed) {
      *out++ = float(p.x);
      *out++ = float(p.y);
      *out++ = float(p.z);
    }
  }
  return sequence;
}

// ---------------------------------------------------------------------------------------------
// ArticulatedLimbs: an 11-bone skeleton skinning a torso, a head and two-segment limbs.

enum BoneId : uint32_t {
  kPelvis, kChest, kHead,
  kLeftUpperArm, kLeftForearm, kRightUpperArm, kRightForearm,
  kLeftThigh, kLeftShin, kRightThigh, kRightShin,
  kBoneCount
};
constexpr uint32_t kNoParent = ~0u;

struct Bone {
  uint32_t parent = kNoParent;
  Vec3 pivot;
  Vec3 axes[2];
  Wiggle angles[2];
};

// A tube skinned by a chain of bones: bone i dominates between joints i-1 and i.
struct SkinnedTube {
  TubeSpec tube;
  std::vector<uint32_t> bones;
  std::vector<double> joints;  // axis parameters of the joints between consecutive bones
  Vec3 point_at(double s) const { return tube.start + (tube.end - tube.start) * s; }
};

struct Influences {
  uint32_t count = 0;
  std::array<uint32_t, 3> bones{};
  std::array<double, 3> weights{};
};

// Smooth partition of unity along a chain: smoothstep blends over +-half_width around each joint.
// Wide blends overlap, so vertices between two joints can follow three bones.
Influences chain_influences(const SkinnedTube& part, double half_width, double s) {
  Influences result;
  double previous = 1;  // share of the weight not yet taken by earlier bones
  for (size_t i = 0; i < part.bones.size(); ++i) {
    const double beyond = i < part.joints.size() ? smoothstep((s - part.joints[i] + half_width) / (2 * half_width)) : 0;
    const double weight = previous - beyond;
    if (weight > 0) {
      result.bones[result.count] = part.bones[i];
      result.weights[result.count] = weight;
      ++result.count;
    }
    previous = beyond;
  }
  return result;
}

struct Body {
  std::vector<SkinnedTube> tubes;
  Vec3 head_center, head_radii;
  std::array<Bone, kBoneCount> bones;
};

Body make_body(Random& rng) {
  constexpr double kScale = 0.7;  // the layout below is a 2-unit figure; scale it to ~1.4
  auto at = [](double x, double y, double z) { return Vec3{x * kScale, y * kScale, z * kScale}; };
  Body body;

  SkinnedTube torso{{at(0, 1.0, 0), at(0, 1.68, 0), 0.19 * kScale, 0.21 * kScale, 0.65, 6, 2}, {kPelvis, kChest}, {0.4}};
  body.tubes.push_back(torso);
  for (double side : {1.0, -1.0}) {
    const Vec3 shoulder = at(0.13 * side, 1.62, 0);
    const Vec3 hand = shoulder + Vec3{0.55 * side, -0.50, 0.05} * kScale;
    body.tubes.push_back({{shoulder, hand, 0.055 * kScale, 0.04 * kScale, 1, 5, 3},
                          {kChest, side > 0 ? kLeftUpperArm : kRightUpperArm, side > 0 ? kLeftForearm : kRightForearm},
                          {0.12, 0.55}});
    const Vec3 hip = at(0.1 * side, 1.1, 0);
    const Vec3 foot = at(0.12 * side, 0.0, 0.02);
    body.tubes.push_back({{hip, foot, 0.085 * kScale, 0.055 * kScale, 1, 5, 3},
                          {kPelvis, side > 0 ? kLeftThigh : kRightThigh, side > 0 ? kLeftShin : kRightShin},
                          {0.08, 0.52}});
  }
  body.head_center = at(0, 1.84, 0);
  body.head_radii = Vec3{0.1, 0.13, 0.115} * kScale;

  const Vec3 kX{1, 0, 0}, kY{0, 1, 0}, kZ{0, 0, 1};
  auto set_bone = [&](uint32_t id, uint32_t parent, Vec3 pivot, Vec3 axis0, double amplitude0, Vec3 axis1,
                      double amplitude1, double max_hz) {
    Bone& bone = body.bones[id];
    bone.parent = parent;
    bone.pivot = pivot;
    bone.axes[0] = axis0;
    bone.axes[1] = axis1;
    bone.angles[0] = Wiggle(rng, amplitude0, 0.3, max_hz);
    bone.angles[1] = Wiggle(rng, amplitude1, 0.3, max_hz);
  };
  set_bone(kPelvis, kNoParent, at(0, 1.1, 0), kY, 0.3, kZ, 0.08, 0.5);
  set_bone(kChest, kPelvis, torso.point_at(torso.joints[0]), kX, 0.2, kZ, 0.15, 0.7);
  set_bone(kHead, kChest, torso.tube.end, kX, 0.25, kY, 0.4, 0.7);
  for (size_t t = 1; t < body.tubes.size(); ++t) {
    const SkinnedTube& limb = body.tubes[t];
    const bool is_arm = limb.bones[0] == kChest;
    set_bone(limb.bones[1], limb.bones[0], limb.point_at(limb.joints[0]), kZ, is_arm ? 0.6 : 0.25, kX,
             is_arm ? 0.6 : 0.45, 0.8);
    set_bone(limb.bones[2], limb.bones[1], limb.point_at(limb.joints[1]), kX, is_arm ? 0.7 : 0.5, kY, 0.2, 0.8);
  }
  return body;
}

MeshSequence generate_articulated_limbs(const GeneratorOptions& options, Random& rng) {
  const Body body = make_body(rng);
  const WiggleVec3 root_translation(rng, Vec3{0.06, 0.025, 0.05}, 0.2, 1.0);
  constexpr double kBlendHalfWidth = 0.25;

  std::vector<Influences> influences;
  auto build = [&](double density) {
    Surface surface;
    influences.clear();
    for (const SkinnedTube& part : body.tubes) {
      std::vector<double> axis_params;
      append_tube(surface, part.tube, density, axis_params);
      for (double s : axis_params) influences.push_back(chain_influences(part, kBlendHalfWidth, s));
    }
    std::vector<Vec3> directions;
    append_ellipsoid(surface, body.head_center, body.head_radii, density, directions);
    Influences head;
    head.count = 1;
    head.bones[0] = kHead;
    head.weights[0] = 1;
    influences.resize(surface.points.size(), head);
    return surface;
  };
  Surface rest = build(fit_density(options.target_vertices, [&](double d) { return build(d).vertex_count(); }));
  round_to_float(rest);

  std::array<Affine, kBoneCount> world;
  return sample_frames(rest, options.frames, [&](double t, const std::vector<Vec3>& in, std::vector<Vec3>& out) {
    for (uint32_t b = 0; b < kBoneCount; ++b) {  // parents precede children in BoneId order
      const Bone& bone = body.bones[b];
      const Affine local = about_pivot(rotation(bone.axes[0], bone.angles[0].at(t)) * rotation(bone.axes[1], bone.angles[1].at(t)), bone.pivot);
      world[b] = bone.parent == kNoParent ? Affine{Mat3{}, root_translation.at(t)} * local : world[bone.parent] * local;
    }
    for (size_t v = 0; v < in.size(); ++v) {
      const Influences& inf = influences[v];
      Vec3 p;
      for (uint32_t i = 0; i < inf.count; ++i) p = p + world[inf.bones[i]].apply(in[v]) * inf.weights[i];
      out[v] = p;
    }
  });
}

// ---------------------------------------------------------------------------------------------
// ClothWave: a flag fixed along its left edge, waving in travelling waves, slowly drifting.

MeshSequence generate_cloth_wave(const GeneratorOptions& options, Random& rng) {
  constexpr double kWidth = 1.4, kHeight = 1.0, kLeft = -0.5 * kWidth;
  struct Wave {
    Vec3 direction;  // in the cloth plane
    double wave_number, omega, phase, amplitude;
  };
  std::vector<Wave> waves(3);
  for (Wave& wave : waves) {
    const double angle = rng.uniform(-0.5, 0.5);
    wave.direction = {std::cos(angle), std::sin(angle), 0};
    wave.wave_number = 2 * kPi / rng.uniform(0.4, 1.0);
    wave.omega = 2 * kPi * rng.uniform(0.6, 1.4);
    wave.phase = rng.uniform(0, 2 * kPi);
    wave.amplitude = rng.uniform(0.025, 0.06);
  }
  const WiggleVec3 drift(rng, Vec3{0.12, 0.06, 0.1}, 0.03, 0.1);
  const Wiggle yaw(rng, 0.25, 0.05, 0.12);
  constexpr double kWindRampSeconds = 0.6;  // the wind picks up smoothly from the flat rest pose

  auto build = [&](double density) {
    Surface surface;
    const uint32_t nx = rounded_count(kWidth * density, 2), ny = rounded_count(kHeight * density, 2);
    for (uint32_t j = 0; j <= ny; ++j)
      for (uint32_t i = 0; i <= nx; ++i)
        surface.add_point({kLeft + kWidth * double(i) / double(nx), kHeight * (double(j) / double(ny) - 0.5), 0});
    auto at = [&](uint32_t i, uint32_t j) { return j * (nx + 1) + i; };
    for (uint32_t j = 0; j < ny; ++j)
      for (uint32_t i = 0; i < nx; ++i) {
        // Alternate the diagonals so the grid has no preferred shear direction.
        if ((i + j) % 2 == 0) {
          surface.add_quad(at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
        } else {
          surface.add_quad(at(i + 1, j), at(i + 1, j + 1), at(i, j + 1), at(i, j));
        }
      }
    return surface;
  };
  Surface rest = build(fit_density(options.target_vertices, [&](double d) { return build(d).vertex_count(); }));
  round_to_float(rest);

  return sample_frames(rest, options.frames, [&](double t, const std::vector<Vec3>& in, std::vector<Vec3>& out) {
    const double wind = smoothstep(t / kWindRampSeconds);
    const Affine global = Affine{Mat3{}, drift.at(t)} * about_pivot(rotation({0, 1, 0}, yaw.at(t)), {kLeft, 0, 0});
    for (size_t v = 0; v < in.size(); ++v) {
      const Vec3 p = in[v];
      const double free_share = wind * (p.x - kLeft) / kWidth;  // 0 on the fixed edge
      Vec3 displaced = p;
      for (const Wave& wave : waves) {
        // Gerstner-like: out-of-plane sine plus a small in-plane cosine along the travel direction.
        const double phase = wave.wave_number * dot(wave.direction, p) - wave.omega * t + wave.phase;
        const double a = wave.amplitude * free_share;
        displaced = displaced + Vec3{0, 0, a * std::sin(phase)} - wave.direction * (0.3 * a * std::cos(phase));
      }
      out[v] = global.apply(displaced);
    }
  });
}

// ---------------------------------------------------------------------------------------------
// RigidParts: separate spheres and boxes on a ring, each with its own rigid motion.

MeshSequence generate_rigid_parts(const GeneratorOptions& options, Random& rng, std::vector<uint32_t>* labels) {
  struct Part {
    bool is_sphere;
    Vec3 center, size;  // radii or half extents
    Vec3 spin_axis, wobble_axis;
    double spin_rate;
    Wiggle wobble;
    WiggleVec3 translation;
  };
  const uint32_t part_count = 3 + rng.below(4);
  std::vector<Part> parts(part_count);
  for (uint32_t i = 0; i < part_count; ++i) {
    Part& part = parts[i];
    part.is_sphere = rng.below(2) == 0;
    const double angle = 2 * kPi * (double(i) + rng.uniform(-0.15, 0.15)) / double(part_count);
    part.center = {0.45 * std::cos(angle), rng.uniform(-0.15, 0.15), 0.45 * std::sin(angle)};
    part.size = {rng.uniform(0.1, 0.2), rng.uniform(0.1, 0.2), rng.uniform(0.1, 0.2)};
    part.spin_axis = rng.unit_vector();
    part.wobble_axis = rng.unit_vector();
    part.spin_rate = rng.signed_uniform(0.4, 1.5);  // rad/s
    part.wobble = Wiggle(rng, 0.3, 0.2, 0.8);
    part.translation = WiggleVec3(rng, Vec3{0.12, 0.12, 0.12}, 0.15, 0.6);
  }

  std::vector<uint32_t> part_of_vertex;
  auto build = [&](double density) {
    Surface surface;
    part_of_vertex.clear();
    for (uint32_t i = 0; i < part_count; ++i) {
      if (parts[i].is_sphere) {
        std::vector<Vec3> directions;
        append_ellipsoid(surface, parts[i].center, parts[i].size, density, directions);
      } else {
        append_box(surface, parts[i].center, parts[i].size, density);
      }
      part_of_vertex.resize(surface.points.size(), i);
    }
    return surface;
  };
  Surface rest = build(fit_density(options.target_vertices, [&](double d) { return build(d).vertex_count(); }));
  round_to_float(rest);
  if (labels) *labels = part_of_vertex;

  std::vector<Affine> motions(part_count);
  return sample_frames(rest, options.frames, [&](double t, const std::vector<Vec3>& in, std::vector<Vec3>& out) {
    for (uint32_t i = 0; i < part_count; ++i) {
      const Part& part = parts[i];
      const Mat3 turn = rotation(part.spin_axis, part.spin_rate * t) * rotation(part.wobble_axis, part.wobble.at(t));
      motions[i] = Affine{Mat3{}, part.translation.at(t)} * about_pivot(turn, part.center);
    }
    for (size_t v = 0; v < in.size(); ++v) out[v] = motions[part_of_vertex[v]].apply(in[v]);
  });
}

// ---------------------------------------------------------------------------------------------
// TwistingBar: a bar along x, fixed at its left end, twisted and bent more and more towards its
// free end, the amount of both rising and falling over a few seconds.

MeshSequence generate_twisting_bar(const GeneratorOptions& options, Random& rng) {
  constexpr double kLength = 1.6, kHalfThickness = 0.12, kLeft = -0.5 * kLength;
  const double max_twist = rng.signed_uniform(1.5, 3.0);          // radians at the free end
  const double twist_omega = 2 * kPi * rng.uniform(0.1, 0.25);
  const double max_curvature = rng.signed_uniform(0.5, 1.2);      // 1 / units
  const double bend_omega = 2 * kPi * rng.uniform(0.1, 0.25);
  const double bend_direction = rng.uniform(0, 2 * kPi);                // bend plane around x
  const double cos_dir = std::cos(bend_direction), sin_dir = std::sin(bend_direction);

  auto build = [&](double density) {
    Surface surface;
    append_box(surface, {0, 0, 0}, {0.5 * kLength, kHalfThickness, kHalfThickness}, density);
    return surface;
  };
  Surface rest = build(fit_density(options.target_vertices, [&](double d) { return build(d).vertex_count(); }));
  round_to_float(rest);

  return sample_frames(rest, options.frames, [&](double t, const std::vector<Vec3>& in, std::vector<Vec3>& out) {
    const double twist = max_twist * 0.5 * (1 - std::cos(twist_omega * t));
    const double curvature = max_curvature * 0.5 * (1 - std::cos(bend_omega * t));
    for (size_t v = 0; v < in.size(); ++v) {
      const Vec3 p = in[v];
      const double arc = p.x - kLeft;  // distance from the fixed end along the axis
      const double angle = twist * arc / kLength;
      const double c = std::cos(angle), s = std::sin(angle);
      const double y = c * p.y - s * p.z, z = s * p.y + c * p.z;
      // Cross-section coordinates in (bend direction, its perpendicular), then bend the axis into a
      // circular arc of the given curvature (stable formulas for curvature near 0).
      const double along = y * cos_dir + z * sin_dir, across = -y * sin_dir + z * cos_dir;
      const double bend = curvature * arc;
      const double bent_x = kLeft + arc * sinc(bend) - along * std::sin(bend);
      const double bent_along = arc * std::sin(0.5 * bend) * sinc(0.5 * bend) + along * std::cos(bend);
      out[v] = {bent_x, bent_along * cos_dir - across * sin_dir, bent_along * sin_dir + across * cos_dir};
    }
  });
}

// ---------------------------------------------------------------------------------------------
// FacialBlendShapes: a head (deformed ellipsoid, face towards +y, up +z) driven by localized
// blend shapes with free weights: positions = base + sum_k weight_k(t) * shape_k.

MeshSequence generate_facial_blend_shapes(const GeneratorOptions& options, Random& rng) {
  const Vec3 kHeadRadii{0.42, 0.5, 0.6};
  struct BlendShape {
    Vec3 center;  // on the unit sphere
    double radius, normal_amplitude;
    Vec3 tangential;
    Wiggle weight;
  };
  std::vector<BlendShape> shapes(6 + rng.below(7));
  for (BlendShape& shape : shapes) {
    const Vec3 u = rng.unit_vector();
    shape.center = normalized({u.x, 0.4 + std::fabs(u.y), u.z});  // mostly on the face side
    shape.radius = rng.uniform(0.3, 0.7);
    shape.normal_amplitude = rng.signed_uniform(0.05, 0.12);
    const Vec3 w = rng.unit_vector();
    shape.tangential = normalized(w - shape.center * dot(w, shape.center)) * rng.uniform(0.0, 0.06);
    shape.weight = Wiggle(rng, rng.uniform(0.45, 0.7), 0.2, 1.2);  // reaches below 0 and above 1
  }

  std::vector<Vec3> directions;
  auto build = [&](double density) {
    Surface surface;
    directions.clear();
    append_ellipsoid(surface, {0, 0, 0}, kHeadRadii, density, directions);
    return surface;
  };
  Surface rest = build(fit_density(options.target_vertices, [&](double d) { return build(d).vertex_count(); }));
  // Shape the head: narrower jaw, a nose and a chin.
  for (size_t v = 0; v < rest.points.size(); ++v) {
    const Vec3 n = directions[v];
    Vec3& p = rest.points[v];
    p.x *= 0.9 + 0.1 * n.z;
    p = p + n * (0.08 * bump(n, {0, 1, 0}, 0.35) + 0.04 * bump(n, normalized({0, 0.7, -0.7}), 0.5));
  }
  round_to_float(rest);

  std::vector<double> weights(shapes.size());
  return sample_frames(rest, options.frames, [&](double t, const std::vector<Vec3>& in, std::vector<Vec3>& out) {
    for (size_t k = 0; k < shapes.size(); ++k) weights[k] = shapes[k].weight.at(t);
    for (size_t v = 0; v < in.size(); ++v) {
      const Vec3 n = directions[v];
      Vec3 p = in[v];
      for (size_t k = 0; k < shapes.size(); ++k) {
        const double falloff = bump(n, shapes[k].center, shapes[k].radius);
        if (falloff > 0) p = p + (n * shapes[k].normal_amplitude + shapes[k].tangential) * (weights[k] * falloff);
      }
      out[v] = p;
    }
  });
}

// ---------------------------------------------------------------------------------------------
// PiecewiseAffine: an ellipsoid cut into Voronoi regions of random directions; every region moves
// by its own affine map (rotation times a varying stretch/shear, plus translation).

MeshSequence generate_piecewise_affine(const GeneratorOptions& options, Random& rng, std::vector<uint32_t>* labels) {
  struct Group {
    Vec3 seed_direction, rotation_axis;
    Wiggle angle;
    std::array<Wiggle, 9> stretch;  // added to the identity, row-major
    WiggleVec3 translation;
  };
  std::vector<Group> groups(3 + rng.below(4));
  for (Group& group : groups) {
    group.seed_direction = rng.unit_vector();
    group.rotation_axis = rng.unit_vector();
    group.angle = Wiggle(rng, 0.3, 0.15, 0.7);
    for (Wiggle& entry : group.stretch) entry = Wiggle(rng, 0.07, 0.15, 0.7);
    group.translation = WiggleVec3(rng, Vec3{0.08, 0.08, 0.08}, 0.15, 0.7);
  }

  std::vector<Vec3> directions;
  auto build = [&](double density) {
    Surface surface;
    directions.clear();
    append_ellipsoid(surface, {0, 0, 0}, {0.7, 0.45, 0.35}, density, directions);
    return surface;
  };
  Surface rest = build(fit_density(options.target_vertices, [&](double d) { return build(d).vertex_count(); }));
  round_to_float(rest);

  // Nearest seed direction, then renumber in order of first use so that every label is used.
  std::vector<uint32_t> group_of_vertex(rest.points.size());
  std::vector<uint32_t> label_of_group(groups.size(), kNoParent);
  uint32_t used_groups = 0;
  for (size_t v = 0; v < rest.points.size(); ++v) {
    uint32_t nearest = 0;
    for (uint32_t g = 1; g < groups.size(); ++g)
      if (dot(directions[v], groups[g].seed_direction) > dot(directions[v], groups[nearest].seed_direction)) nearest = g;
    if (label_of_group[nearest] == kNoParent) label_of_group[nearest] = used_groups++;
    group_of_vertex[v] = nearest;
  }
  if (labels) {
    labels->resize(rest.points.size());
    for (size_t v = 0; v < rest.points.size(); ++v) (*labels)[v] = label_of_group[group_of_vertex[v]];
  }

  // Each group's map pivots on its centroid so that rotations do not fling far regions away.
  std::vector<Vec3> centroids(groups.size());
  std::vector<double> sizes(groups.size(), 0);
  for (size_t v = 0; v < rest.points.size(); ++v) {
    centroids[group_of_vertex[v]] = centroids[group_of_vertex[v]] + rest.points[v];
    sizes[group_of_vertex[v]] += 1;
  }
  for (size_t g = 0; g < groups.size(); ++g)
    if (sizes[g] > 0) centroids[g] = centroids[g] * (1.0 / sizes[g]);

  std::vector<Affine> maps(groups.size());
  return sample_frames(rest, options.frames, [&](double t, const std::vector<Vec3>& in, std::vector<Vec3>& out) {
    for (size_t g = 0; g < groups.size(); ++g) {
      const Group& group = groups[g];
      Mat3 stretch;
      for (int i = 0; i < 9; ++i) stretch.m[i / 3][i % 3] += group.stretch[i].at(t);
      maps[g] = Affine{Mat3{}, group.translation.at(t)} * about_pivot(rotation(group.rotation_axis, group.angle.at(t)) * stretch, centroids[g]);
    }
    for (size_t v = 0; v < in.size(); ++v) out[v] = maps[group_of_vertex[v]].apply(in[v]);
  });
}

struct KindInfo {
  Kind kind;
  const char* name;
};
constexpr KindInfo kKinds[] = {
    {Kind::ArticulatedLimbs, "articulated-limbs"}, {Kind::ClothWave, "cloth-wave"},
    {Kind::RigidParts, "rigid-parts"},             {Kind::TwistingBar, "twisting-bar"},
    {Kind::FacialBlendShapes, "facial-blend-shapes"}, {Kind::PiecewiseAffine, "piecewise-affine"},
};

}  // namespace

MeshSequence generate(const GeneratorOptions& options, std::vector<uint32_t>* out_labels) {
  if (options.target_vertices < kMinTargetVertices || options.target_vertices > kMaxTargetVertices)
    throw std::invalid_argument("tdct::testgen::generate: target_vertices must be in [" +
                                std::to_string(kMinTargetVertices) + ", " + std::to_string(kMaxTargetVertices) +
                                "], got " + std::to_string(options.target_vertices));
  if (options.frames < 1 || options.frames > kMaxFrames)
    throw std::invalid_argument("tdct::testgen::generate: frames must be in [1, " + std::to_string(kMaxFrames) +
                                "], got " + std::to_string(options.frames));
  if (out_labels) out_labels->clear();

  Random rng(options.seed);
  switch (options.kind) {
    case Kind::ArticulatedLimbs: return generate_articulated_limbs(options, rng);
    case Kind::ClothWave: return generate_cloth_wave(options, rng);
    case Kind::RigidParts: return generate_rigid_parts(options, rng, out_labels);
    case Kind::TwistingBar: return generate_twisting_bar(options, rng);
    case Kind::FacialBlendShapes: return generate_facial_blend_shapes(options, rng);
    case Kind::PiecewiseAffine: return generate_piecewise_affine(options, rng, out_labels);
  }
  throw std::invalid_argument("tdct::testgen::generate: unknown kind " + std::to_string(int(options.kind)));
}

const char* kind_name(Kind kind) {
  for (const KindInfo& info : kKinds)
    if (info.kind == kind) return info.name;
  return "unknown";
}

bool parse_kind(const std::string& name, Kind* kind) {
  for (const KindInfo& info : kKinds)
    if (name == info.name) {
      *kind = info.kind;
      return true;
    }
  return false;
}

const std::vector<Kind>& all_kinds() {
  static const std::vector<Kind> kinds = [] {
    std::vector<Kind> result;
    for (const KindInfo& info : kKinds) result.push_back(info.kind);
    return result;
  }();
  return kinds;
}

}  // namespace tdct::testgen
