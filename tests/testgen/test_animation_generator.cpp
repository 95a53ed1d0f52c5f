#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <unistd.h>

#include "testgen/animation_generator.h"
#include "testgen/sequence_file.h"

namespace tdct::testgen {
namespace {

GeneratorOptions make_options(Kind kind, uint32_t vertices, uint32_t frames, uint64_t seed = 7) {
  GeneratorOptions options;
  options.kind = kind;
  options.target_vertices = vertices;
  options.frames = frames;
  options.seed = seed;
  return options;
}

std::string name_of(const testing::TestParamInfo<Kind>& info) {
  std::string name = kind_name(info.param);
  std::replace(name.begin(), name.end(), '-', '_');
  return name;
}

Eigen::Vector3d point(const MeshSequence& s, uint32_t frame, uint32_t vertex) {
  const float* p = s.frame(frame) + size_t(vertex) * 3;
  return {p[0], p[1], p[2]};
}

double bounding_box_diagonal(const MeshSequence& s, uint32_t frame) {
  Eigen::Vector3d low = point(s, frame, 0), high = low;
  for (uint32_t v = 1; v < s.vertex_count; ++v) {
    low = low.cwiseMin(point(s, frame, v));
    high = high.cwiseMax(point(s, frame, v));
  }
  return (high - low).norm();
}

// Connected components of the triangle graph, as a component id per vertex.
std::vector<uint32_t> connected_components(const MeshSequence& s) {
  std::vector<uint32_t> parent(s.vertex_count);
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](uint32_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (size_t i = 0; i < s.triangles.size(); i += 3)
    for (int k = 1; k < 3; ++k) parent[find(s.triangles[i + k])] = find(s.triangles[i]);
  std::vector<uint32_t> component(s.vertex_count);
  for (uint32_t v = 0; v < s.vertex_count; ++v) component[v] = find(v);
  return component;
}

class EveryKind : public testing::TestWithParam<Kind> {};

TEST_P(EveryKind, SameOptionsGiveIdenticalBytesAndOtherSeedsDiffer) {
  const MeshSequence a = generate(make_options(GetParam(), 800, 12, 42));
  const MeshSequence b = generate(make_options(GetParam(), 800, 12, 42));
  const MeshSequence c = generate(make_options(GetParam(), 800, 12, 43));
  ASSERT_EQ(a.positions.size(), b.positions.size());
  EXPECT_EQ(0, std::memcmp(a.positions.data(), b.positions.data(), a.positions.size() * sizeof(float)));
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_FALSE(a.positions.size() == c.positions.size() &&
               std::memcmp(a.positions.data(), c.positions.data(), a.positions.size() * sizeof(float)) == 0);
}

// FNV-1a over the exact bytes of positions and triangles.
uint64_t fingerprint(const MeshSequence& s) {
  uint64_t hash = 0xcbf29ce484222325ull;
  auto mix = [&](const void* data, size_t bytes) {
    for (size_t i = 0; i < bytes; ++i) hash = (hash ^ static_cast<const unsigned char*>(data)[i]) * 0x100000001b3ull;
  };
  mix(s.positions.data(), s.positions.size() * sizeof(float));
  mix(s.triangles.data(), s.triangles.size() * sizeof(uint32_t));
  return hash;
}

// Output recorded with g++ 12 -O3, g++ 12 -O0 and clang++ 14 -O3 (all identical). A mismatch means
// the generator changed (update the values deliberately) or a compiler altered its arithmetic.
TEST(Generator, OutputMatchesRecordedFingerprints) {
  const std::pair<Kind, uint64_t> expected[] = {
      {Kind::ArticulatedLimbs, 3898770265288897120ull},  {Kind::ClothWave, 15412805899874421999ull},
      {Kind::RigidParts, 7843562843448041176ull},        {Kind::TwistingBar, 1815753819087443134ull},
      {Kind::FacialBlendShapes, 2155659862815122514ull}, {Kind::PiecewiseAffine, 3299568245654384975ull},
  };
  for (const auto& [kind, hash] : expected)
    EXPECT_EQ(fingerprint(generate(make_options(kind, 400, 20, 2024))), hash) << kind_name(kind);
}

TEST_P(EveryKind, FrameCountOnlyTruncatesTheSameAnimation) {
  const MeshSequence short_run = generate(make_options(GetParam(), 500, 5));
  const MeshSequence long_run = generate(make_options(GetParam(), 500, 40));
  ASSERT_EQ(short_run.vertex_count, long_run.vertex_count);
  EXPECT_EQ(0, std::memcmp(short_run.positions.data(), long_run.positions.data(),
                           short_run.positions.size() * sizeof(float)));
}

TEST_P(EveryKind, VertexCountIsWithinTenPercentOfTarget) {
  for (uint32_t target : {100u, 117u, 150u, 230u, 400u, 777u, 1000u, 2500u, 7061u, 15000u, 40000u, 100000u, 110000u}) {
    const MeshSequence s = generate(make_options(GetParam(), target, 1));
    EXPECT_NEAR(double(s.vertex_count), double(target), 0.1 * target) << "target " << target;
    EXPECT_EQ(s.frame_count, 1u);
    EXPECT_EQ(s.positions.size(), size_t(s.vertex_count) * 3);
  }
}

TEST_P(EveryKind, MeshIsAValidConsistentlyOrientedManifold) {
  for (uint32_t target : {100u, 3000u}) {
    const MeshSequence s = generate(make_options(GetParam(), target, 1));
    const double diagonal = bounding_box_diagonal(s, 0);
    ASSERT_EQ(s.triangles.size() % 3, 0u);
    std::vector<bool> referenced(s.vertex_count, false);
    std::map<std::pair<uint32_t, uint32_t>, int> directed_edges;
    std::vector<double> component_volume(s.vertex_count, 0.0);
    const std::vector<uint32_t> component = connected_components(s);
    for (size_t i = 0; i < s.triangles.size(); i += 3) {
      const uint32_t t[3] = {s.triangles[i], s.triangles[i + 1], s.triangles[i + 2]};
      for (uint32_t v : t) {
        ASSERT_LT(v, s.vertex_count);
        referenced[v] = true;
      }
      const Eigen::Vector3d a = point(s, 0, t[0]), b = point(s, 0, t[1]), c = point(s, 0, t[2]);
      EXPECT_GT((b - a).cross(c - a).norm(), 1e-9 * diagonal * diagonal) << "degenerate triangle " << i / 3;
      for (int k = 0; k < 3; ++k) ++directed_edges[{t[k], t[(k + 1) % 3]}];
      component_volume[component[t[0]]] += a.dot(b.cross(c)) / 6;
    }
    EXPECT_TRUE(std::all_of(referenced.begin(), referenced.end(), [](bool r) { return r; }));

    const bool has_border = GetParam() == Kind::ClothWave;
    size_t border_edges = 0;
    for (const auto& [edge, uses] : directed_edges) {
      EXPECT_EQ(uses, 1) << "edge used twice in the same direction: inconsistent orientation or non-manifold";
      if (!directed_edges.count({edge.second, edge.first})) ++border_edges;
    }
    if (has_border) {
      EXPECT_GT(border_edges, 0u);
    } else {
      EXPECT_EQ(border_edges, 0u) << "closed kinds must have no border";
      for (uint32_t v = 0; v < s.vertex_count; ++v)
        if (component[v] == v) {
          EXPECT_GT(component_volume[v], 0.0) << "component not oriented outwards";
        }
    }
  }
}

TEST_P(EveryKind, RestPoseHasUnitScale) {
  const MeshSequence s = generate(make_options(GetParam(), 2000, 1));
  const double diagonal = bounding_box_diagonal(s, 0);
  EXPECT_GE(diagonal, 1.0);
  EXPECT_LE(diagonal, 2.2);
}

// 3 seconds at 30 fps: frame steps must be small, yet the animation must move a lot overall.
TEST_P(EveryKind, MotionIsSmoothAndLarge) {
  const MeshSequence s = generate(make_options(GetParam(), 1500, 90));
  const double diagonal = bounding_box_diagonal(s, 0);
  double max_step = 0, max_acceleration = 0, max_excursion = 0;
  for (uint32_t f = 1; f < s.frame_count; ++f)
    for (uint32_t v = 0; v < s.vertex_count; ++v) {
      max_step = std::max(max_step, (point(s, f, v) - point(s, f - 1, v)).norm());
      max_excursion = std::max(max_excursion, (point(s, f, v) - point(s, 0, v)).norm());
      if (f >= 2)
        max_acceleration = std::max(
            max_acceleration, (point(s, f, v) - 2 * point(s, f - 1, v) + point(s, f - 2, v)).norm());
    }
  EXPECT_LT(max_step, 0.04 * diagonal);
  EXPECT_LT(max_acceleration, 0.006 * diagonal);
  EXPECT_GT(max_excursion, 0.05 * diagonal);
}

INSTANTIATE_TEST_SUITE_P(Generator, EveryKind, testing::ValuesIn(all_kinds()), name_of);

// Least-squares affine fit of frame `frame` from frame 0 over the given vertices; returns the
// largest residual and the fitted 3x4 map.
double affine_fit_residual(const MeshSequence& s, const std::vector<uint32_t>& vertices, uint32_t frame,
                           Eigen::Matrix<double, 3, 4>* map = nullptr) {
  Eigen::MatrixXd rest(vertices.size(), 4), posed(vertices.size(), 3);
  for (size_t i = 0; i < vertices.size(); ++i) {
    rest.row(long(i)) << point(s, 0, vertices[i]).transpose(), 1.0;
    posed.row(long(i)) = point(s, frame, vertices[i]).transpose();
  }
  const Eigen::MatrixXd solution = rest.colPivHouseholderQr().solve(posed);  // 4 x 3
  if (map) *map = solution.transpose();
  return (rest * solution - posed).cwiseAbs().maxCoeff();
}

std::vector<std::vector<uint32_t>> vertices_by_label(const std::vector<uint32_t>& labels) {
  std::vector<std::vector<uint32_t>> groups;
  for (uint32_t v = 0; v < labels.size(); ++v) {
    if (labels[v] >= groups.size()) groups.resize(labels[v] + 1);
    groups[labels[v]].push_back(v);
  }
  return groups;
}

TEST(PiecewiseAffine, EveryGroupMovesByAnExactAffineMap) {
  std::vector<uint32_t> labels;
  const MeshSequence s = generate(make_options(Kind::PiecewiseAffine, 3000, 60, 5), &labels);
  ASSERT_EQ(labels.size(), s.vertex_count);
  const auto groups = vertices_by_label(labels);
  ASSERT_GE(groups.size(), 3u);
  ASSERT_LE(groups.size(), 6u);
  std::vector<uint32_t> everything(s.vertex_count);
  std::iota(everything.begin(), everything.end(), 0u);
  for (uint32_t f = 1; f < s.frame_count; f += 7) {
    for (const auto& group : groups) {
      ASSERT_GE(group.size(), 4u) << "every label is used by enough vertices to define a map";
      EXPECT_LT(affine_fit_residual(s, group, f), 4e-7) << "frame " << f;  // float rounding only
    }
    // Sanity check of the check itself: the mesh as a whole is far from affine.
    if (f > 20) {
      EXPECT_GT(affine_fit_residual(s, everything, f), 1e-3);
    }
  }
}

TEST(RigidParts, EveryPartMovesByAnExactRigidMap) {
  std::vector<uint32_t> labels;
  const MeshSequence s = generate(make_options(Kind::RigidParts, 2000, 45, 9), &labels);
  ASSERT_EQ(labels.size(), s.vertex_count);
  const auto parts = vertices_by_label(labels);
  ASSERT_GE(parts.size(), 3u);
  const std::vector<uint32_t> component = connected_components(s);
  for (const auto& part : parts) {
    for (uint32_t v : part) ASSERT_EQ(component[v], component[part[0]]) << "a part is one connected component";
    for (uint32_t f = 1; f < s.frame_count; f += 11) {
      Eigen::Matrix<double, 3, 4> map;
      EXPECT_LT(affine_fit_residual(s, part, f, &map), 4e-7);
      const Eigen::Matrix3d linear = map.leftCols<3>();
      EXPECT_LT((linear.transpose() * linear - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-5);
      EXPECT_NEAR(linear.determinant(), 1.0, 1e-5);
    }
  }
}

TEST(Labels, AreClearedForKindsWithoutExactGroups) {
  std::vector<uint32_t> labels = {1, 2, 3};
  generate(make_options(Kind::ClothWave, 300, 2), &labels);
  EXPECT_TRUE(labels.empty());
}

// Positions are base + sum of at most 12 blend shapes: the displacements span <= 12 dimensions.
TEST(FacialBlendShapes, DisplacementsHaveTheRankOfTheBlendShapeCount) {
  const MeshSequence s = generate(make_options(Kind::FacialBlendShapes, 600, 80, 3));
  Eigen::MatrixXd displacements(s.frame_count - 1, size_t(s.vertex_count) * 3);
  for (uint32_t f = 1; f < s.frame_count; ++f)
    for (size_t i = 0; i < size_t(s.vertex_count) * 3; ++i)
      displacements(f - 1, long(i)) = double(s.frame(f)[i]) - double(s.frame(0)[i]);
  const Eigen::VectorXd singular = Eigen::JacobiSVD<Eigen::MatrixXd>(displacements).singularValues();
  const long rank = (singular.array() > 1e-4 * singular(0)).count();
  EXPECT_GE(rank, 6);
  EXPECT_LE(rank, 12);
}

TEST(Options, InvalidValuesThrow) {
  for (uint32_t vertices : {0u, 99u, 110001u})
    EXPECT_THROW(generate(make_options(Kind::ClothWave, vertices, 10)), std::invalid_argument) << vertices;
  for (uint32_t frames : {0u, 1001u})
    EXPECT_THROW(generate(make_options(Kind::ClothWave, 500, frames)), std::invalid_argument) << frames;
  EXPECT_THROW(generate(make_options(static_cast<Kind>(99), 500, 10)), std::invalid_argument);
}

TEST(Options, KindNamesRoundTrip) {
  for (Kind kind : all_kinds()) {
    Kind parsed = Kind::ClothWave;
    ASSERT_TRUE(parse_kind(kind_name(kind), &parsed)) << kind_name(kind);
    EXPECT_EQ(parsed, kind);
  }
  Kind untouched = Kind::RigidParts;
  EXPECT_FALSE(parse_kind("dance", &untouched));
  EXPECT_EQ(untouched, Kind::RigidParts);
}

class SequenceFile : public testing::Test {
 protected:
  void TearDown() override { std::remove(path_.c_str()); }

  std::vector<char> file_bytes() const {
    std::ifstream in(path_, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  void write_bytes(const std::vector<char>& bytes) const {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
  }
  void expect_read_error(const std::string& expected_fragment) const {
    try {
      read_sequence_file(path_);
      ADD_FAILURE() << "read_sequence_file accepted a bad file";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(expected_fragment), std::string::npos) << e.what();
    }
  }

  // One file per test and process: ctest -j runs the tests of this fixture as concurrent processes, and a shared
  // name let one test's file appear in another's "nothing is written" check (a flake under -j2).
  const std::string path_ = testing::TempDir() + "test_testgen_sequence_" +
                            testing::UnitTest::GetInstance()->current_test_info()->name() + "_" +
                            std::to_string(getpid()) + ".tdseq";
  const MeshSequence sequence_ = generate(make_options(Kind::TwistingBar, 300, 7));
};

TEST_F(SequenceFile, RoundTripsExactly) {
  write_sequence_file(sequence_, path_);
  EXPECT_FALSE(std::ifstream(path_ + ".tmp").good()) << "temporary file left behind";
  const std::vector<char> bytes = file_bytes();
  ASSERT_EQ(bytes.size(), 20 + sequence_.positions.size() * 4 + sequence_.triangles.size() * 4);
  EXPECT_EQ(std::string(bytes.data(), 4), "TDSQ");
  EXPECT_EQ(bytes[4], 1);  // little-endian version 1

  const MeshSequence read = read_sequence_file(path_);
  EXPECT_EQ(read.vertex_count, sequence_.vertex_count);
  EXPECT_EQ(read.frame_count, sequence_.frame_count);
  EXPECT_EQ(read.triangles, sequence_.triangles);
  ASSERT_EQ(read.positions.size(), sequence_.positions.size());
  EXPECT_EQ(0, std::memcmp(read.positions.data(), sequence_.positions.data(), read.positions.size() * 4));
}

TEST_F(SequenceFile, RejectsTruncatedAndPaddedFiles) {
  write_sequence_file(sequence_, path_);
  std::vector<char> bytes = file_bytes();
  write_bytes({bytes.begin(), bytes.end() - 4});
  expect_read_error("needs");
  write_bytes({bytes.begin(), bytes.begin() + 10});
  expect_read_error("header");
  bytes.push_back(0);
  write_bytes(bytes);
  expect_read_error("needs");
}

TEST_F(SequenceFile, RejectsBadMagicVersionAndIndices) {
  write_sequence_file(sequence_, path_);
  const std::vector<char> good = file_bytes();
  std::vector<char> bytes = good;
  bytes[0] = 'X';
  write_bytes(bytes);
  expect_read_error("magic");
  bytes = good;
  bytes[4] = 2;
  write_bytes(bytes);
  expect_read_error("version");
  bytes = good;
  const uint32_t out_of_range = sequence_.vertex_count;
  std::memcpy(bytes.data() + bytes.size() - 4, &out_of_range, 4);  // test hosts are little-endian
  write_bytes(bytes);
  expect_read_error("references vertex");
  EXPECT_THROW(read_sequence_file(path_ + ".missing"), std::runtime_error);
}

TEST_F(SequenceFile, WriterRejectsInconsistentSequences) {
  MeshSequence broken = sequence_;
  broken.positions.pop_back();
  EXPECT_THROW(write_sequence_file(broken, path_), std::invalid_argument);
  broken = sequence_;
  broken.triangles.push_back(0);
  EXPECT_THROW(write_sequence_file(broken, path_), std::invalid_argument);
  broken = sequence_;
  broken.triangles[0] = broken.vertex_count;
  EXPECT_THROW(write_sequence_file(broken, path_), std::invalid_argument);
  EXPECT_FALSE(std::ifstream(path_).good()) << "nothing is written for a rejected sequence";
}

}  // namespace
}  // namespace tdct::testgen
