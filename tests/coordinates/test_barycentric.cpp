// Barycentric coordinates: the lecture's area ratios on a triangle (2D and 3D), and the piecewise-linear
// map of an ear-clipped 2D polygon cage through bind_cage; bad input.
#include <gtest/gtest.h>

#include "tests/test_meshes.h"

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "core/coordinates/barycentric_coordinates.h"
#include "core/geometry/cage_2d.h"
#include "core/coordinates/cage_binding.h"
#include "core/base/error.h"

using namespace cw;

namespace {

double tri_area(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  return 0.5 * (b - a).cross(c - a).norm();
}


std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Barycentric, LectureAreaRatiosOnATriangle) {
  // t1 : t2 : t3 = area(A2 A3 P) : area(A1 A3 P) : area(A1 A2 P), t1 + t2 + t3 = 1, all > 0 inside.
  const Eigen::Vector3d A1(0, 0, 0), A2(4, 0, 0), A3(0, 3, 0), P(1, 1, 0);
  const Eigen::Vector3d t = triangle_barycentric(P, A1, A2, A3);
  const double total = tri_area(A1, A2, A3);  // 6
  EXPECT_DOUBLE_EQ(total, 6.0);
  EXPECT_NEAR(t(0), tri_area(A2, A3, P) / total, 1e-15);  // 2.5 / 6
  EXPECT_NEAR(t(1), tri_area(A1, A3, P) / total, 1e-15);  // 1.5 / 6
  EXPECT_NEAR(t(2), tri_area(A1, A2, P) / total, 1e-15);  // 2 / 6
  EXPECT_NEAR(t(0), 2.5 / 6, 1e-15);
  EXPECT_NEAR(t(1), 1.5 / 6, 1e-15);
  EXPECT_NEAR(t(2), 2.0 / 6, 1e-15);
  EXPECT_NEAR(t.sum(), 1.0, 1e-15);
  EXPECT_GT(t.minCoeff(), 0);
  EXPECT_LT((t(0) * A1 + t(1) * A2 + t(2) * A3 - P).norm(), 1e-14);
}

TEST(Barycentric, TriangleIn3DProjectsOntoItsPlaneAndIsSignedOutside) {
  const Eigen::Vector3d a(1, 0, 0), b(0, 1, 0), c(0, 0, 1);
  const Eigen::Vector3d n = Eigen::Vector3d(1, 1, 1).normalized();
  const Eigen::Vector3d inside = 0.2 * a + 0.3 * b + 0.5 * c;
  const Eigen::Vector3d t = triangle_barycentric(inside + 0.7 * n, a, b, c);  // off-plane: projected
  EXPECT_LT((t - Eigen::Vector3d(0.2, 0.3, 0.5)).norm(), 1e-14);
  const Eigen::Vector3d outside = 1.5 * a - 0.25 * b - 0.25 * c;
  const Eigen::Vector3d s = triangle_barycentric(outside, a, b, c);
  EXPECT_LT((s - Eigen::Vector3d(1.5, -0.25, -0.25)).norm(), 1e-14);
  EXPECT_TRUE(triangle_barycentric(a, a, a, b).hasNaN());  // degenerate triangle
}

TEST(Barycentric, TriangleCageThroughBindCageIsAffine) {
  Mesh tri;
  tri.V.resize(3, 3);
  tri.V << 0, 0, 1, 2, 0, 2, 0, 3, 0;
  tri.F = {{0, 1, 2}};
  Eigen::MatrixXd P(3, 3);
  P.row(0) = tri.V.row(0) + 0.25 * (tri.V.row(1) - tri.V.row(0)) + (1.0 / 6) * (tri.V.row(2) - tri.V.row(0));
  P.row(1) << 5, 5, 0;    // outside the triangle
  const Eigen::Vector3d e1 = (tri.V.row(1) - tri.V.row(0)).transpose(), e2 = (tri.V.row(2) - tri.V.row(0)).transpose();
  const Eigen::RowVector3d normal = e1.cross(e2).normalized().transpose();
  P.row(2) = tri.V.row(0) + 0.1 * (tri.V.row(1) - tri.V.row(0)) + 0.1 * (tri.V.row(2) - tri.V.row(0)) + 2 * normal;
  const CageBinding binding = bind_cage(P, tri, CoordMethod::Barycentric);
  EXPECT_EQ(binding.outside_count, 1);
  const Eigen::MatrixXd W = binding.W.to_dense();
  for (Eigen::Index i = 0; i < P.rows(); ++i) EXPECT_NEAR(W.row(i).sum(), 1.0, 1e-14);
  // An affine map of the cage moves the in-plane points by the same map.
  Eigen::Matrix3d A;
  A << 1, 0.3, 0, -0.2, 1.5, 0.1, 0, 0.4, 0.8;
  const Eigen::MatrixXd posed = tri.V * A.transpose();
  const Eigen::MatrixXd X = binding.W.apply_exact(binding.controls(posed));
  EXPECT_LT((X.row(0) - P.row(0) * A.transpose()).norm(), 1e-12);  // P0 lies in the triangle's plane
}

TEST(Barycentric, EarClippingCoversTheNonConvexPolygon) {
  const Cage2D cage = make_cage_2d(cw_test::l_polygon_cage(0.5));
  const Eigen::MatrixXi T = ear_clip_triangulate(cage.P, cage.loop);
  ASSERT_EQ(T.rows(), 4);
  double area = 0;
  for (Eigen::Index t = 0; t < T.rows(); ++t) {
    const Eigen::Vector2d a = cage.P.row(T(t, 0)), b = cage.P.row(T(t, 1)), c = cage.P.row(T(t, 2));
    const double signed_area = 0.5 * ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
    EXPECT_GT(signed_area, 0) << "triangle " << t;
    area += signed_area;
  }
  EXPECT_NEAR(area, 3.0, 1e-14);  // the L has area 3
}

TEST(Barycentric, PolygonCageIsPiecewiseLinearInterpolation) {
  const Mesh L = cw_test::l_polygon_cage(0.5);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(0.001, 0.999);
  Eigen::MatrixXd P(30 + 6 + 1, 3);
  for (int i = 0; i < 30; ++i) P.row(i) << U(rng) + (i % 3 == 1), U(rng) + (i % 3 == 2), 0.5;
  for (int i = 0; i < 6; ++i) P.row(30 + i) = L.V.row(i);  // cage vertices
  P.row(36) << 1.5, 0, 0.5;                                  // midpoint of edge (0,1)-(2,0)... on edge 0-1
  const CageBinding binding = bind_cage(P, L, CoordMethod::Barycentric);
  EXPECT_EQ(binding.outside_count, 0);
  EXPECT_EQ(binding.cage_edges.rows(), 6);
  const Eigen::MatrixXd W = binding.W.to_dense();
  const Eigen::MatrixXd X = W * L.V;
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    EXPECT_NEAR(W.row(i).sum(), 1.0, 1e-12);
    EXPECT_GE(W.row(i).minCoeff(), -1e-12);
    EXPECT_LT((X.row(i) - P.row(i)).norm(), 1e-12);
    EXPECT_LE((W.row(i).array() > 1e-12).count(), 3);  // one containing triangle
  }
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(W(30 + i, i), 1.0, 1e-12);  // Lagrange property
  EXPECT_NEAR(W(36, 0), 0.25, 1e-12);
  EXPECT_NEAR(W(36, 1), 0.75, 1e-12);
}

TEST(Barycentric, OutsidePointsClampToTheClosestBoundaryPoint) {
  const Mesh L = cw_test::l_polygon_cage(0.5);
  Eigen::MatrixXd P(2, 3);
  P << 1.5, 1.2, 0.5, 3, 0.5, 0.5;  // the L's notch above edge (2,1)-(1,1); right of edge (2,0)-(2,1)
  const CageBinding binding = bind_cage(P, L, CoordMethod::Barycentric);
  EXPECT_EQ(binding.outside_count, 2);
  const Eigen::MatrixXd W = binding.W.to_dense();
  EXPECT_NEAR(W(1, 1), 0.5, 1e-12);
  EXPECT_NEAR(W(1, 2), 0.5, 1e-12);
  EXPECT_NEAR(W(0, 2), 0.5, 1e-12);  // closest boundary point (1.5, 1): midpoint of edge 2-3
  EXPECT_NEAR(W(0, 3), 0.5, 1e-12);
}

TEST(Barycentric, ClockwisePolygonIsReversed) {
  Mesh L = cw_test::l_polygon_cage(0.5);
  std::reverse(L.F[0].begin(), L.F[0].end());
  const Cage2D cage = make_cage_2d(L);
  EXPECT_TRUE(cage.reversed);
  EXPECT_GT(polygon_signed_area2(cage.P, cage.loop), 0);
  Eigen::MatrixXd P(1, 3);
  P << 0.5, 1.5, 0.5;
  const Eigen::MatrixXd W = bind_cage(P, L, CoordMethod::Barycentric).W.to_dense();
  EXPECT_LT((W * L.V - P).norm(), 1e-12);
}

TEST(BarycentricBadInput, ClosedCageSelfIntersectionAndDegeneratePolygons) {
  Mesh cube;
  cube.V.resize(8, 3);
  cube.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1;
  cube.F = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  cube.path = "cube.obj";
  Eigen::MatrixXd P(1, 3);
  P << 0.5, 0.5, 0.5;
  std::string e = error_of([&] { bind_cage(P, cube, CoordMethod::Barycentric); });
  EXPECT_NE(e.find("cube.obj"), std::string::npos) << e;
  EXPECT_NE(e.find("mvc"), std::string::npos) << e;

  Mesh bowtie;
  bowtie.V.resize(4, 3);
  bowtie.V << 0, 0, 0, 2, 1, 0, 2, 0, 0, 0, 1.5, 0;
  bowtie.F = {{0, 1, 2, 3}};
  bowtie.path = "bowtie.obj";
  e = error_of([&] { bind_cage(P, bowtie, CoordMethod::Barycentric); });
  EXPECT_NE(e.find("bowtie.obj: 2D cage edges"), std::string::npos) << e;
  EXPECT_NE(e.find("intersect"), std::string::npos) << e;

  Mesh line;
  line.V.resize(3, 3);
  line.V << 0, 0, 0, 1, 0, 0, 2, 0, 0;
  line.F = {{0, 1, 2}};
  line.path = "line.obj";
  e = error_of([&] { bind_cage(P, line, CoordMethod::Barycentric); });
  EXPECT_NE(e.find("line.obj"), std::string::npos) << e;
  EXPECT_NE(e.find("zero area"), std::string::npos) << e;

  Mesh repeated = bowtie;
  repeated.F = {{0, 1, 2, 1}};
  e = error_of([&] { bind_cage(P, repeated, CoordMethod::MeanValue2D); });
  EXPECT_NE(e.find("twice"), std::string::npos) << e;
  e = error_of([&] { bind_cage(P, cube, CoordMethod::MeanValue2D); });
  EXPECT_NE(e.find("2D cage"), std::string::npos) << e;
}
