// Picking and pulling: the slide's falloff S(i), ring BFS, accumulation and the linear (W) form.
#include <gtest/gtest.h>

#include <cmath>

#include "core/base/error.h"
#include "core/deformers/pick_and_pull.h"

using namespace cw;

namespace {

// A rows x cols grid of quads in the xy plane; vertex (r, c) has index r * cols + c.
void grid(int rows, int cols, Eigen::MatrixXd& V, Polygons& F) {
  V.resize(rows * cols, 3);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) V.row(r * cols + c) << c, r, 0;
  F.clear();
  for (int r = 0; r + 1 < rows; ++r)
    for (int c = 0; c + 1 < cols; ++c)
      F.push_back({r * cols + c, r * cols + c + 1, (r + 1) * cols + c + 1, (r + 1) * cols + c});
}

double slide_S(int i, int n, int k) {
  const double x = double(i) / (n + 1);
  return k >= 0 ? 1.0 - std::pow(x, k + 1) : std::pow(1.0 - x, -k + 1);
}

}  // namespace

TEST(PickAndPull, FalloffMatchesSlide) {
  for (int n : {1, 4})
    for (int k : {-2, -1, 0, 1, 3}) {
      for (int i = 0; i <= n; ++i) EXPECT_NEAR(pick_falloff(i, n, k), slide_S(i, n, k), 1e-15) << n << " " << k << " " << i;
      EXPECT_EQ(pick_falloff(n + 1, n, k), 0.0);
      EXPECT_EQ(pick_falloff(0, n, k), 1.0);
    }
  // A few values by hand: n = 4, i = 2 -> i/(n+1) = 0.4.
  EXPECT_NEAR(pick_falloff(2, 4, 0), 0.6, 1e-15);
  EXPECT_NEAR(pick_falloff(2, 4, 1), 1 - 0.16, 1e-15);
  EXPECT_NEAR(pick_falloff(2, 4, 3), 1 - 0.0256, 1e-15);
  EXPECT_NEAR(pick_falloff(2, 4, -1), 0.36, 1e-15);
  EXPECT_NEAR(pick_falloff(2, 4, -2), 0.216, 1e-15);
  EXPECT_NEAR(pick_falloff(1, 1, 0), 0.5, 1e-15);
}

TEST(PickAndPull, AdjacencyIsUniqueAndSymmetric) {
  Eigen::MatrixXd V;
  Polygons F;
  grid(3, 4, V, F);
  const VertexAdjacency a = vertex_adjacency(V.rows(), F);
  ASSERT_EQ(a.num_vertices(), 12);
  // Corner has 2 neighbours, edge vertex 3, interior 4 (quad edges only, no diagonals).
  EXPECT_EQ(a.offsets[1] - a.offsets[0], 2);
  EXPECT_EQ(a.offsets[2] - a.offsets[1], 3);
  EXPECT_EQ(a.offsets[6] - a.offsets[5], 4);
  for (int v = 0; v < 12; ++v)
    for (int e = a.offsets[v]; e < a.offsets[v + 1]; ++e) {
      const int w = a.neighbors[e];
      bool back = false;
      for (int f = a.offsets[w]; f < a.offsets[w + 1]; ++f) back |= a.neighbors[f] == v;
      EXPECT_TRUE(back);
    }
}

TEST(PickAndPull, RingsAreGraphDistanceAndLimitedToN) {
  Eigen::MatrixXd V;
  Polygons F;
  grid(15, 15, V, F);
  const int seed = 7 * 15 + 7;
  const VertexAdjacency a = vertex_adjacency(V.rows(), F);
  Pick p;
  p.vertex = seed;
  p.n = 3;
  p.k = 1;
  p.delta = Eigen::Vector3d(0, 0, 1);
  const PickBinding b = bind_pick(a, V, p);
  // On a quad grid the ring index is the Manhattan distance; rings <= 3 form a diamond of 25 vertices.
  ASSERT_EQ(b.vertices.size(), 25u);
  for (size_t j = 0; j < b.vertices.size(); ++j) {
    const int v = b.vertices[j];
    const int ring = std::abs(v / 15 - 7) + std::abs(v % 15 - 7);
    EXPECT_LE(ring, 3);
    EXPECT_NEAR(b.weights[j], slide_S(ring, 3, 1), 1e-15);
  }
}

TEST(PickAndPull, PullMovesByFalloffTimesDeltaAndAccumulates) {
  Eigen::MatrixXd V;
  Polygons F;
  grid(11, 11, V, F);
  PickAndPull pp(V, F);
  Pick p;
  p.vertex = 5 * 11 + 5;
  p.n = 4;
  p.k = -1;
  p.delta = Eigen::Vector3d(0, 0, 2);
  pp.add_pick(p);
  for (int v = 0; v < V.rows(); ++v) {
    const int ring = std::abs(v / 11 - 5) + std::abs(v % 11 - 5);
    const double expected = ring <= 4 ? 2 * slide_S(ring, 4, -1) : 0.0;
    EXPECT_NEAR(pp.deformed()(v, 2), expected, 1e-12);
    EXPECT_NEAR(pp.falloff()[v], ring <= 4 ? slide_S(ring, 4, -1) : 0.0, 1e-12);
  }
  // A second pick accumulates; changing its delta updates incrementally and matches V + W D.
  Pick q = p;
  q.vertex = 2 * 11 + 2;
  q.n = 2;
  q.k = 0;
  q.delta = Eigen::Vector3d(1, 0, 0);
  const int qi = pp.add_pick(q);
  pp.set_delta(qi, Eigen::Vector3d(0.5, -1, 0.25));
  pp.set_delta(0, Eigen::Vector3d(0, 0.3, 1));
  const Eigen::MatrixXd linear = V + pp.weights().sparse() * pp.deltas();
  EXPECT_LT((pp.deformed() - linear).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(pp.deformed()(2 * 11 + 2, 1), 2.0 - 1.0, 1e-12);  // ring 6 from pick 0: untouched by it
  pp.remove_last_pick();
  pp.remove_last_pick();
  EXPECT_LT((pp.deformed() - V).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(PickAndPull, EuclideanModeReachesDisconnectedParts) {
  // Two separate triangles: rings cannot cross, distance can.
  Eigen::MatrixXd V(6, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0.5, 0.5, 0.1, 1.5, 0.5, 0.1, 0.5, 1.5, 0.1;
  Polygons F = {{0, 1, 2}, {3, 4, 5}};
  const VertexAdjacency a = vertex_adjacency(6, F);
  Pick p;
  p.vertex = 0;
  p.n = 5;
  p.delta = Eigen::Vector3d(0, 0, 1);
  PickBinding rings = bind_pick(a, V, p);
  EXPECT_EQ(rings.vertices.size(), 3u);
  p.mode = PickMode::Euclidean;
  p.radius = 1.2;
  p.k = 1;
  PickBinding dist = bind_pick(a, V, p);
  bool found3 = false;
  for (size_t j = 0; j < dist.vertices.size(); ++j) {
    const double t = V.row(dist.vertices[j]).norm() / 1.2;
    EXPECT_NEAR(dist.weights[j], 1 - t * t, 1e-12);
    found3 |= dist.vertices[j] == 3;
  }
  EXPECT_TRUE(found3);
}

TEST(PickAndPull, BadPicksThrow) {
  Eigen::MatrixXd V;
  Polygons F;
  grid(3, 3, V, F);
  const VertexAdjacency a = vertex_adjacency(9, F);
  Pick p;
  p.vertex = 9;
  EXPECT_THROW(bind_pick(a, V, p), Error);
  p.vertex = -1;
  EXPECT_THROW(bind_pick(a, V, p), Error);
  p.vertex = 0;
  p.n = -1;
  EXPECT_THROW(bind_pick(a, V, p), Error);
  p.n = 2;
  p.delta.x() = std::nan("");
  EXPECT_THROW(bind_pick(a, V, p), Error);
  p.delta.setZero();
  p.mode = PickMode::Euclidean;
  p.radius = 0;
  EXPECT_THROW(bind_pick(a, V, p), Error);
  PickAndPull pp(V, F);
  EXPECT_THROW(pp.set_delta(0, Eigen::Vector3d::Zero()), Error);
  EXPECT_THROW(vertex_adjacency(9, Polygons{{0, 1, 9}}), Error);
}
