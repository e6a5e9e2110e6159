// Harmonic coordinates (Joshi et al. 2007) on small grids: against the exact harmonic functions of a
// square / cube cage (bilinear / trilinear hats), partition of unity, non-negativity, Lagrange property,
// approximate linear reproduction on non-convex cages, outside points, memory refusal, cache,
// progress and cancellation.
#include <gtest/gtest.h>

#include "tests/test_meshes.h"

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/geometry/cage_2d.h"
#include "core/coordinates/cage_binding.h"
#include "core/base/error.h"
#include "core/coordinates/harmonic_coordinates.h"

using namespace cw;
using cw_test::cube_cage;
using cw_test::l_prism_cage;
namespace fs = std::filesystem;

namespace {



Mesh square_cage() {
  Mesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  m.F = {{0, 1, 2, 3}};
  m.path = "square.obj";
  return m;
}


Eigen::MatrixXd random_points(int n, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  Eigen::MatrixXd P(n, 3);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) P(i, c) = lo(c) + U(rng) * (hi(c) - lo(c));
  return P;
}

BindOptions grid(int cells) {
  BindOptions o;
  o.grid = cells;
  return o;
}

}  // namespace

TEST(Harmonic2D, SquareCageGivesTheBilinearHats) {
  // (1-x)(1-y) etc. are harmonic and linear on every edge of the unit square: they ARE its harmonic
  // coordinates; the grid solution must approach them.
  const Eigen::MatrixXd P = random_points(200, {0.02, 0.02, 0}, {0.98, 0.98, 0}, 1);
  const CageBinding b = bind_cage(P, square_cage(), CoordMethod::Harmonic, grid(32));
  const Eigen::MatrixXd W = b.W.to_dense();
  double worst = 0;
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    const double x = P(i, 0), y = P(i, 1);
    const Eigen::RowVector4d exact((1 - x) * (1 - y), x * (1 - y), x * y, (1 - x) * y);
    worst = std::max(worst, (W.row(i) - exact).cwiseAbs().maxCoeff());
    EXPECT_NEAR(W.row(i).sum(), 1.0, 1e-12);
    EXPECT_GE(W.row(i).minCoeff(), 0.0);
  }
  EXPECT_LT(worst, 0.02);  // O(h) boundary-layer error at h = 1/32
  const double coarse_error = [&] {
    const Eigen::MatrixXd Wc = bind_cage(P, square_cage(), CoordMethod::Harmonic, grid(8)).W.to_dense();
    double e = 0;
    for (Eigen::Index i = 0; i < P.rows(); ++i) {
      const double x = P(i, 0), y = P(i, 1);
      e = std::max(e, std::abs(Wc(i, 0) - (1 - x) * (1 - y)));
    }
    return e;
  }();
  EXPECT_LT(worst, coarse_error);  // refining the grid converges
}

TEST(Harmonic3D, CubeCageReproducesLinearFunctions) {
  // x, y, z are harmonic and equal their piecewise-linear boundary data, so W * V = P.
  // (The trilinear hats are NOT the 3D limit here: the cage's triangulated faces carry data that is
  // linear per triangle, not bilinear per quad.)
  const Eigen::MatrixXd P = random_points(100, {0.05, 0.05, 0.05}, {0.95, 0.95, 0.95}, 2);
  const Mesh cube = cube_cage();
  double error[2];
  const int grids[2] = {12, 24};
  for (int g = 0; g < 2; ++g) {
    const CageBinding b = bind_cage(P, cube, CoordMethod::Harmonic, grid(grids[g]));
    EXPECT_EQ(b.outside_count, 0);
    const Eigen::MatrixXd W = b.W.to_dense();
    for (Eigen::Index i = 0; i < P.rows(); ++i) {
      EXPECT_NEAR(W.row(i).sum(), 1.0, 1e-12);
      EXPECT_GE(W.row(i).minCoeff(), 0.0);
    }
    error[g] = (W * cube.V - P).rowwise().norm().maxCoeff();
  }
  // Boundary data = the cage's MVC (linear precision) and the grid Laplacian is exact on linear
  // functions, so the reproduction is exact up to the solver tolerance on this convex cage.
  EXPECT_LT(error[0], 1e-7);
  EXPECT_LT(error[1], 1e-7);
  // Symmetry: the centre of the cube weighs opposite corners of the same diagonal pair alike.
  Eigen::MatrixXd centre(1, 3);
  centre << 0.5, 0.5, 0.5;
  const Eigen::MatrixXd Wc = bind_cage(centre, cube, CoordMethod::Harmonic, grid(24)).W.to_dense();
  EXPECT_NEAR(Wc.sum(), 1.0, 1e-12);
  EXPECT_GT(Wc.minCoeff(), 0.05);
}

TEST(Harmonic3D, NonConvexCagePropertiesAndLagrange) {
  const Mesh L = l_prism_cage();
  Eigen::MatrixXd P = random_points(120, {0.02, 0.02, 0.02}, {1.98, 0.98, 0.98}, 3);
  const Eigen::MatrixXd Q = random_points(60, {0.02, 1.0, 0.02}, {0.98, 1.98, 0.98}, 4);
  P.conservativeResize(P.rows() + Q.rows() + 12, 3);
  P.block(120, 0, 60, 3) = Q;
  P.bottomRows(12) = L.V;  // cage vertices themselves
  const CageBinding b = bind_cage(P, L, CoordMethod::Harmonic, grid(28));
  EXPECT_EQ(b.outside_count, 0);
  const Eigen::MatrixXd W = b.W.to_dense();
  const Eigen::MatrixXd X = W * L.V;
  const double h = 2.0 / 28;
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    EXPECT_NEAR(W.row(i).sum(), 1.0, 1e-12);
    EXPECT_GE(W.row(i).minCoeff(), 0.0);
    EXPECT_LT((X.row(i) - P.row(i)).norm(), 1.5 * h) << "point " << i;  // linear reproduction up to O(h)
  }
  for (int k = 0; k < 12; ++k) EXPECT_NEAR(W(180 + k, k), 1.0, 1e-9) << "cage vertex " << k;
  // Interior locality: a point deep in the arm x in [1,2] barely depends on the far arm's tip (1,2,*).
  Eigen::MatrixXd far(1, 3);
  far << 1.9, 0.5, 0.5;
  const Eigen::MatrixXd Wf = bind_cage(far, L, CoordMethod::Harmonic, grid(28)).W.to_dense();
  EXPECT_LT(Wf(0, 4) + Wf(0, 10), 0.02);
}

TEST(Harmonic2D, LShapeThroughBindCageAndOutsidePoints) {
  const Mesh L = cw_test::l_polygon_cage();
  Eigen::MatrixXd P(5, 3);
  P << 0.5, 0.5, 0, 1.5, 0.5, 0, 0.5, 1.5, 0, 1.5, 1.5, 0 /* notch: outside */, 2, 0.5, 0 /* on edge */;
  const CageBinding b = bind_cage(P, L, CoordMethod::Harmonic, grid(40));
  EXPECT_EQ(b.outside_count, 1);
  const Eigen::MatrixXd W = b.W.to_dense();
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    EXPECT_NEAR(W.row(i).sum(), 1.0, 1e-12);
    EXPECT_GE(W.row(i).minCoeff(), 0.0);
  }
  // The outside point takes the boundary value of its closest cage point: (1.5,1) on edge 2-3 or
  // (1,1.5) on edge 3-4, both at distance 0.5 — either way half of vertex 3.
  EXPECT_NEAR(W(3, 3), 0.5, 1e-12);
  EXPECT_NEAR(W(4, 1), 0.5, 1e-9);  // on the boundary: linear along edge (2,0)-(2,1)
  EXPECT_NEAR(W(4, 2), 0.5, 1e-9);
  // Symmetry of the L about the diagonal x = y: swapping vertex roles swaps the coordinates.
  EXPECT_NEAR(W(1, 1), W(2, 5), 2e-3);
  EXPECT_NEAR(W(1, 3), W(2, 3), 2e-3);
}

TEST(HarmonicBadInput, TooLargeOrTooSmallGrid) {
  Eigen::MatrixXd P(1, 3);
  P << 0.5, 0.5, 0.5;
  try {
    bind_cage(P, cube_cage(), CoordMethod::Harmonic, grid(2048));
    FAIL() << "expected cw::Error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("harmonic grid 2048^3 needs ~"), std::string::npos) << msg;
    EXPECT_NE(msg.find("GiB; reduce --grid"), std::string::npos) << msg;
  }
  EXPECT_THROW(bind_cage(P, cube_cage(), CoordMethod::Harmonic, grid(2)), Error);
  EXPECT_GT(harmonic_memory_estimate(1ull << 33, 10, 8, 2), std::size_t(1) << 40);
}

TEST(Harmonic, CacheIsWrittenReusedAndValidated) {
  const fs::path dir = fs::path(CAGEWARP_BUILD_DIR) / "test_harmonic_cache";
  fs::remove_all(dir);
  BindOptions o = grid(16);
  o.cache_dir = dir.string();
  const Eigen::MatrixXd P = random_points(20, {0.1, 0.1, 0.1}, {0.9, 0.9, 0.9}, 5);
  const Eigen::MatrixXd W1 = bind_cage(P, cube_cage(), CoordMethod::Harmonic, o).W.to_dense();
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) files.push_back(e.path());
  ASSERT_EQ(files.size(), 1u);
  EXPECT_EQ(files[0].filename().string().rfind("hc_", 0), 0u);
  EXPECT_EQ(files[0].extension(), ".bin");
  // Second bind reads the cache (progress jumps straight to 1) and returns identical weights.
  int calls = 0;
  const Eigen::MatrixXd W2 =
      bind_cage(P, cube_cage(), CoordMethod::Harmonic, o, [&](double) { return ++calls, true; }).W.to_dense();
  EXPECT_EQ(calls, 1);
  EXPECT_EQ((W1 - W2).cwiseAbs().maxCoeff(), 0.0);
  // A truncated cache file is rejected and recomputed (and rewritten).
  fs::resize_file(files[0], fs::file_size(files[0]) / 2);
  const Eigen::MatrixXd W3 = bind_cage(P, cube_cage(), CoordMethod::Harmonic, o).W.to_dense();
  EXPECT_LT((W1 - W3).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(fs::file_size(files[0]), 40u + 20u * 8u * 8u);
  // A different grid is a different key.
  o.grid = 12;
  bind_cage(P, cube_cage(), CoordMethod::Harmonic, o);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 2);
  fs::remove_all(dir);
}

TEST(Harmonic, ProgressIsMonotoneAndCancellationThrows) {
  const Eigen::MatrixXd P = random_points(10, {0.1, 0.1, 0.1}, {0.9, 0.9, 0.9}, 6);
  std::vector<double> seen;
  bind_cage(P, cube_cage(), CoordMethod::Harmonic, grid(12), [&](double p) { return seen.push_back(p), true; });
  ASSERT_FALSE(seen.empty());
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_DOUBLE_EQ(seen.back(), 1.0);
  try {
    bind_cage(P, cube_cage(), CoordMethod::Harmonic, grid(12), [](double p) { return p < 0.5; });
    FAIL() << "expected cancellation";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cancelled"), std::string::npos);
  }
}
