// Generalized winding number: 1 inside, 0 outside closed outward meshes (convex and non-convex),
// 1/2 on the surface, -1 inside an inverted mesh, and thread-count independence.
#include <gtest/gtest.h>

#include <random>

#include "core/base/error.h"
#include "core/geometry/mesh.h"
#include "core/weights/weight_matrix.h"  // set_simd_baseline_only
#include "core/geometry/winding_number.h"

namespace {

using Eigen::MatrixXd;
using Eigen::MatrixXi;

void unit_cube(MatrixXd& V, MatrixXi& T) {
  V.resize(8, 3);
  for (int i = 0; i < 8; ++i) V.row(i) << (i & 1), ((i >> 1) & 1), ((i >> 2) & 1);
  T = cw::triangulate({{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}});
}

// Two unit cubes glued into an L (non-convex), as one closed surface: cube [0,2]x[0,1]x[0,1] plus
// [0,1]x[1,2]x[0,1], built on a 3x3x2 vertex grid with only the boundary quads.
void l_shape(MatrixXd& V, MatrixXi& T) {
  auto filled = [](int x, int y) { return x >= 0 && y >= 0 && ((x < 2 && y < 1) || (x < 1 && y < 2)); };
  auto id = [](int x, int y, int z) { return x + 3 * y + 9 * z; };
  V.resize(18, 3);
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 3; ++x) V.row(id(x, y, z)) << x, y, z;
  cw::Polygons quads;
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x) {
      if (!filled(x, y)) continue;
      quads.push_back({id(x, y, 0), id(x, y + 1, 0), id(x + 1, y + 1, 0), id(x + 1, y, 0)});  // bottom -z
      quads.push_back({id(x, y, 1), id(x + 1, y, 1), id(x + 1, y + 1, 1), id(x, y + 1, 1)});  // top +z
      if (!filled(x - 1, y)) quads.push_back({id(x, y, 0), id(x, y, 1), id(x, y + 1, 1), id(x, y + 1, 0)});
      if (!filled(x + 1, y))
        quads.push_back({id(x + 1, y, 0), id(x + 1, y + 1, 0), id(x + 1, y + 1, 1), id(x + 1, y, 1)});
      if (!filled(x, y - 1)) quads.push_back({id(x, y, 0), id(x + 1, y, 0), id(x + 1, y, 1), id(x, y, 1)});
      if (!filled(x, y + 1))
        quads.push_back({id(x, y + 1, 0), id(x, y + 1, 1), id(x + 1, y + 1, 1), id(x + 1, y + 1, 0)});
    }
  T = cw::triangulate(quads);
}

bool inside_l(double x, double y, double z) {
  return z > 0 && z < 1 && x > 0 && y > 0 && ((x < 2 && y < 1) || (x < 1 && y < 2));
}

TEST(WindingNumber, CubeInsideOneOutsideZero) {
  MatrixXd V;
  MatrixXi T;
  unit_cube(V, T);
  MatrixXd P(4, 3);
  P << 0.5, 0.5, 0.5, 0.01, 0.99, 0.5, 1.5, 0.5, 0.5, -3, 7, 2;
  const Eigen::VectorXd w = cw::winding_number(V, T, P);
  EXPECT_NEAR(w(0), 1.0, 1e-12);
  EXPECT_NEAR(w(1), 1.0, 1e-12);
  EXPECT_NEAR(w(2), 0.0, 1e-12);
  EXPECT_NEAR(w(3), 0.0, 1e-12);
  EXPECT_EQ(cw::count_outside(w), 2);
}

TEST(WindingNumber, OnFaceIsOneHalf) {
  MatrixXd V;
  MatrixXi T;
  unit_cube(V, T);
  MatrixXd P(2, 3);
  P << 0.3, 0.6, 0.0, 1.0, 0.25, 0.7;
  const Eigen::VectorXd w = cw::winding_number(V, T, P);
  EXPECT_NEAR(w(0), 0.5, 1e-12);
  EXPECT_NEAR(w(1), 0.5, 1e-12);
}

TEST(WindingNumber, NonConvexLRandomPoints) {
  MatrixXd V;
  MatrixXi T;
  l_shape(V, T);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.5, 2.5);
  MatrixXd P(2000, 3);
  for (int i = 0; i < P.size(); ++i) P.data()[i] = u(rng);
  const Eigen::VectorXd w = cw::winding_number(V, T, P);
  for (int i = 0; i < P.rows(); ++i) {
    const double expected = inside_l(P(i, 0), P(i, 1), P(i, 2)) ? 1.0 : 0.0;
    EXPECT_NEAR(w(i), expected, 1e-9) << P.row(i);
  }
}

TEST(WindingNumber, InvertedOrientationGivesMinusOne) {
  MatrixXd V;
  MatrixXi T;
  unit_cube(V, T);
  T.col(1).swap(T.col(2));
  const Eigen::VectorXd w = cw::winding_number(V, T, MatrixXd(Eigen::RowVector3d(0.4, 0.5, 0.6)));
  EXPECT_NEAR(w(0), -1.0, 1e-12);
}

TEST(WindingNumber, ThreadsAgreeAndBadInputThrows) {
  MatrixXd V;
  MatrixXi T;
  l_shape(V, T);
  const MatrixXd P = MatrixXd::Random(500, 3) * 2.0;
  const Eigen::VectorXd w1 = cw::winding_number(V, T, P, 1);
  EXPECT_EQ(w1, cw::winding_number(V, T, P, 3));
  cw::set_simd_baseline_only(true);  // the SSE kernel agrees with the AVX2 one
  const Eigen::VectorXd sse = cw::winding_number(V, T, P, 2);
  cw::set_simd_baseline_only(false);
  EXPECT_LE((sse - w1).cwiseAbs().maxCoeff(), 1e-13);
  MatrixXi bad = T;
  bad(0, 0) = 99;
  EXPECT_THROW(cw::winding_number(V, bad, P), cw::Error);
  EXPECT_EQ(cw::winding_number(V, T, MatrixXd(0, 3)).size(), 0);
}

}  // namespace
