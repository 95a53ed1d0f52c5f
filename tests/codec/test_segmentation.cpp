// Segmentation pieces: neighbourhoods, regularised affine fits, k-means.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "affine_fit.h"
#include "codec_test_util.h"
#include "segmentation.h"

namespace {

// A (n x n) grid of vertices triangulated into 2 (n-1)^2 triangles.
std::vector<uint32_t> grid_triangles(uint32_t n) {
  std::vector<uint32_t> t;
  for (uint32_t y = 0; y + 1 < n; ++y)
    for (uint32_t x = 0; x + 1 < n; ++x) {
      uint32_t a = y * n + x, b = a + 1, c = a + n, d = c + 1;
      t.insert(t.end(), {a, b, d, a, d, c});
    }
  return t;
}

TEST(KRing, GridNeighbourhoodsHaveTheExpectedSize) {
  const uint32_t n = 12;
  auto adj = tdct::Adjacency::from_triangles(n * n, grid_triangles(n));
  std::vector<uint32_t> stamp(n * n, 0), ring;
  // Interior vertex of this triangulation: 6 neighbours; k-ring sizes 1, 7, 19, 37 (hexagonal numbers).
  const uint32_t center = 6 * n + 6;
  uint32_t expected[] = {1, 7, 19, 37};
  for (uint32_t r = 0; r <= 3; ++r) {
    tdct::k_ring(adj, center, r, stamp, r + 1, ring);
    EXPECT_EQ(ring.size(), expected[r]) << "rings=" << r;
  }
  EXPECT_EQ(adj.degree(center), 6u);
}

TEST(AffineFit, RecoversAnExactAffineMap) {
  tdct::Affine34 truth;
  truth << 1.1, 0.2, -0.1, 0.3, -0.05, 0.9, 0.15, -0.2, 0.05, 0.1, 1.2, 0.7;
  tdct::AffineNormalMatrix normal;
  tdct::Affine34 b = tdct::Affine34::Zero();
  const double points[][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.3, 0.5, -0.2}, {-0.4, 0.1, 0.8}};
  for (auto& d : points) {
    normal.add(d);
    Eigen::Vector4d h(d[0], d[1], d[2], 1);
    b += (truth * h) * h.transpose();
  }
  tdct::AffineSolver solver(normal);
  EXPECT_LT((solver.solve(b) - truth).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(AffineFit, DegenerateSetsGiveFiniteMapsThatStillFitThePoints) {
  // A single point, two points (collinear), and a flat set: the fit must be finite and predict the points.
  std::vector<std::vector<std::array<double, 3>>> sets = {
      {{0.2, 0.3, 0.4}},
      {{0, 0, 0}, {1, 1, 0}},
      {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}},
  };
  for (auto& set : sets) {
    tdct::AffineNormalMatrix normal;
    tdct::Affine34 b = tdct::Affine34::Zero();
    for (auto& d : set) {
      normal.add(d.data());
      Eigen::Vector4d h(d[0], d[1], d[2], 1);
      Eigen::Vector3d y(d[0] + 0.5, 2 * d[1], d[2] - 0.25);
      b += y * h.transpose();
    }
    tdct::AffineSolver solver(normal);
    tdct::Affine34 h = solver.solve(b);
    ASSERT_TRUE(h.allFinite());
    for (auto& d : set) {
      Eigen::Vector3d y = h * Eigen::Vector4d(d[0], d[1], d[2], 1);
      EXPECT_NEAR(y[0], d[0] + 0.5, 1e-4);
      EXPECT_NEAR(y[1], 2 * d[1], 1e-4);
      EXPECT_NEAR(y[2], d[2] - 0.25, 1e-4);
    }
  }
  tdct::AffineSolver empty{tdct::AffineNormalMatrix{}};
  EXPECT_TRUE(empty.solve(tdct::Affine34::Zero()).allFinite());
}

TEST(KMeans, SeparatesWellSeparatedClusters) {
  const uint32_t k = 6, per = 50, dim = 24;
  std::vector<float> points;
  std::vector<uint32_t> truth;
  uint64_t s = 5;
  auto noise = [&]() {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return float(double(s >> 11) / 9007199254740992.0 - 0.5) * 0.1f;
  };
  for (uint32_t i = 0; i < k * per; ++i) {
    uint32_t c = (i * 7) % k;  // interleaved, so order does not give the answer away
    truth.push_back(c);
    for (uint32_t t = 0; t < dim; ++t) points.push_back(float((c * 5 + t * (c + 1)) % 11) + noise());
  }
  auto labels = tdct::kmeans(points.data(), k * per, dim, k, 100, 1);
  EXPECT_TRUE(tdct_test::same_partition(labels, truth));
  // Deterministic for a seed.
  EXPECT_EQ(labels, tdct::kmeans(points.data(), k * per, dim, k, 100, 1));
}

TEST(KMeans, HandlesMoreClustersThanPointsAndIdenticalPoints) {
  std::vector<float> points(5 * 3, 1.0f);
  auto labels = tdct::kmeans(points.data(), 5, 3, 20, 10, 3);
  ASSERT_EQ(labels.size(), 5u);
  for (uint32_t l : labels) EXPECT_LT(l, 5u);
  auto one = tdct::kmeans(points.data(), 1, 3, 4, 10, 3);
  EXPECT_EQ(one, std::vector<uint32_t>{0});
}

}  // namespace
