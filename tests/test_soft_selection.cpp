// Soft selection (core/deformers/soft_selection.h): ring distances over a cage's polygon edges (a
// quad's diagonal is no shortcut), the weights against the seed's S(r), the Euclidean mode, the
// lattice / polyline adjacencies and the errors.
#include <gtest/gtest.h>

#include <cmath>

#include "core/base/error.h"
#include "core/base/resources.h"
#include "core/deformers/soft_selection.h"
#include "core/geometry/box_cage.h"
#include "core/io/mesh_io.h"

namespace {

// S(r) as the issue writes it.
double seed_falloff(int r, int n, double k) {
  if (r > n) return 0.0;
  const double t = double(r) / (n + 1);
  return k >= 0 ? 1.0 - std::pow(t, k + 1) : std::pow(1.0 - t, -k + 1);
}

// A 2 x 2 x 2 quad box cage around [0, 2]^3.
cw::Mesh unit_box_cage() {
  return cw::make_box_cage(Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(2.0)), 2, 0.0);
}

}  // namespace

TEST(RingDistances, CountQuadEdgesNotDiagonals) {
  const cw::Mesh cage = unit_box_cage();
  ASSERT_EQ(cage.V.rows(), 26);
  // Grid coordinates 0..2 from the cage's own corner (the box cage may pad the box).
  const Eigen::RowVector3d lo = cage.V.colwise().minCoeff(), hi = cage.V.colwise().maxCoeff();
  const Eigen::MatrixXd grid = ((cage.V.rowwise() - lo).array().rowwise() / ((hi - lo) / 2.0).array()).matrix();
  int corner = -1;
  for (Eigen::Index i = 0; i < cage.V.rows(); ++i)
    if (grid.row(i).norm() < 1e-9) corner = int(i);
  ASSERT_GE(corner, 0);
  const auto ring = cw::ring_distances(cw::vertex_adjacency(int(cage.V.rows()), cage.F), {corner}, 100);
  // From a corner of the cube, the shortest path along the grid lines of the surface has as many
  // edges as the L1 distance; a diagonal of a quad would make some of them shorter.
  for (Eigen::Index i = 0; i < cage.V.rows(); ++i) {
    const int l1 = int(std::lround(grid.row(i).cwiseAbs().sum()));
    EXPECT_EQ(ring[size_t(i)], l1) << "vertex " << i << " at " << grid.row(i);
  }
}

TEST(RingDistances, NearestOfSeveralSeedsAndTheLimit) {
  const cw::VertexAdjacency chain = cw::chain_adjacency(10);
  const auto ring = cw::ring_distances(chain, {2, 7}, 1);
  const std::vector<int> expected = {-1, 1, 0, 1, -1, -1, 1, 0, 1, -1};
  EXPECT_EQ(ring, expected);
  const auto all = cw::ring_distances(chain, {2, 7}, 100);
  EXPECT_EQ(all, (std::vector<int>{2, 1, 0, 1, 2, 2, 1, 0, 1, 2}));
}

TEST(SoftSelectionWeights, FollowTheSeedsFalloffOnTheBarCage) {
  const cw::Mesh cage = cw::load_mesh(cw::resource_path("assets/bar_cage.obj"));
  const cw::VertexAdjacency adj = cw::vertex_adjacency(int(cage.V.rows()), cage.F);
  const std::vector<int> seeds = {0, 5};
  const auto ring = cw::ring_distances(adj, seeds, 1000);
  for (const auto& [n, k] : std::vector<std::pair<int, double>>{{3, 1.0}, {2, 0.0}, {4, -2.0}, {1, 3.5}}) {
    const Eigen::VectorXd w = cw::soft_selection_weights(adj, seeds, n, k);
    ASSERT_EQ(w.size(), cage.V.rows());
    int affected = 0;
    for (Eigen::Index i = 0; i < w.size(); ++i) {
      EXPECT_NEAR(w[i], seed_falloff(ring[size_t(i)], n, k), 1e-15) << "n " << n << " k " << k << " vertex " << i;
      affected += w[i] > 0;
    }
    EXPECT_EQ(w[0], 1.0);
    EXPECT_EQ(w[5], 1.0);
    EXPECT_GT(affected, 2) << "the falloff reaches the neighbours";
    EXPECT_LT(affected, int(w.size())) << "and stops after n rings";
  }
}

TEST(SoftSelectionWeights, EuclideanModeUsesDistanceOverRadius) {
  Eigen::MatrixXd P(4, 3);
  P << 0, 0, 0, 1, 0, 0, 0, 3, 0, 5, 5, 5;
  const Eigen::VectorXd w = cw::soft_selection_weights_euclidean(P, {0}, 4.0, 1.0);
  EXPECT_EQ(w[0], 1.0);
  EXPECT_NEAR(w[1], 1.0 - std::pow(1.0 / 4.0, 2), 1e-15);
  EXPECT_NEAR(w[2], 1.0 - std::pow(3.0 / 4.0, 2), 1e-15);
  EXPECT_EQ(w[3], 0.0);
}

TEST(SoftSelectionWeights, LatticeAndChainAdjacency) {
  const cw::VertexAdjacency lattice = cw::lattice_adjacency(2, 3, 4);
  ASSERT_EQ(lattice.num_vertices(), 24);
  auto degree = [&](int v) { return lattice.offsets[size_t(v) + 1] - lattice.offsets[size_t(v)]; };
  EXPECT_EQ(degree(0), 3);                   // a corner
  EXPECT_EQ(degree((0 * 3 + 1) * 4 + 1), 5);  // on the i = 0 face, inside it
  const auto ring = cw::ring_distances(lattice, {0}, 100);
  EXPECT_EQ(ring[size_t((1 * 3 + 2) * 4 + 3)], 1 + 2 + 3);  // the far corner: grid steps
  const cw::VertexAdjacency chain = cw::chain_adjacency(3);
  EXPECT_EQ(chain.neighbors, (std::vector<int>{1, 0, 2, 1}));
}

TEST(SoftSelectionWeights, BadInputIsAnError) {
  const cw::VertexAdjacency chain = cw::chain_adjacency(4);
  EXPECT_THROW(cw::soft_selection_weights(chain, {4}, 2, 1.0), cw::Error);
  EXPECT_THROW(cw::soft_selection_weights(chain, {0}, -1, 1.0), cw::Error);
  EXPECT_THROW(cw::soft_selection_weights(chain, {0}, 2, NAN), cw::Error);
  EXPECT_THROW(cw::soft_selection_weights_euclidean(Eigen::MatrixXd::Zero(2, 3), {0}, 0.0, 1.0), cw::Error);
}
