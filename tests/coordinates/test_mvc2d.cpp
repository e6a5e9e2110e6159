// 2D mean value coordinates (Floater 2003; Hormann & Floater 2006 for non-convex polygons and points
// outside): the tan-half-angle formula, partition of unity, linear reproduction (inside and outside),
// Lagrange property, linear interpolation on edges, positivity in convex polygons, bind_cage path.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/geometry/cage_2d.h"
#include "core/coordinates/cage_binding.h"
#include "core/base/error.h"
#include "core/coordinates/mean_value_coordinates_2d.h"

using namespace cw;

namespace {

constexpr double kPi = 3.14159265358979323846;

Mesh polygon_mesh(const std::vector<Eigen::Vector2d>& pts, double z = 0) {
  Mesh m;
  m.V.resize(static_cast<Eigen::Index>(pts.size()), 3);
  m.F.emplace_back();
  for (size_t i = 0; i < pts.size(); ++i) {
    m.V.row(static_cast<Eigen::Index>(i)) << pts[i].x(), pts[i].y(), z;
    m.F[0].push_back(static_cast<int>(i));
  }
  m.path = "poly.obj";
  return m;
}

Mesh l_polygon() { return polygon_mesh({{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}}, 0.25); }

// Floater's formula written directly with angles: w_i = (tan(a_{i-1}/2) + tan(a_i/2)) / |v_i - x|.
Eigen::VectorXd mvc_by_angles(const Eigen::Vector2d& x, const Eigen::MatrixXd& poly) {
  const Eigen::Index n = poly.rows();
  Eigen::VectorXd a(n), w(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector2d d1 = poly.row(i).transpose() - x, d2 = poly.row((i + 1) % n).transpose() - x;
    a(i) = std::atan2(d1.x() * d2.y() - d1.y() * d2.x(), d1.dot(d2));
  }
  for (Eigen::Index i = 0; i < n; ++i)
    w(i) = (std::tan(a((i + n - 1) % n) / 2) + std::tan(a(i) / 2)) / (poly.row(i).transpose() - x).norm();
  return w / w.sum();
}

}  // namespace

TEST(MeanValue2D, MatchesTheAngleFormula) {
  const Mesh L = l_polygon();
  const Eigen::MatrixXd poly = L.V.leftCols(2);
  for (const Eigen::Vector2d x : {Eigen::Vector2d(0.3, 0.4), Eigen::Vector2d(1.6, 0.5), Eigen::Vector2d(0.5, 1.8),
                                  Eigen::Vector2d(1.5, 1.5) /* outside, in the notch */}) {
    const Eigen::VectorXd l = mean_value_coordinates_2d(x, poly);
    EXPECT_LT((l - mvc_by_angles(x, poly)).cwiseAbs().maxCoeff(), 1e-12) << x.transpose();
  }
}

TEST(MeanValue2D, RegularPolygonCentreHasEqualWeights) {
  for (int n : {3, 4, 7}) {
    std::vector<Eigen::Vector2d> pts;
    for (int i = 0; i < n; ++i) pts.emplace_back(std::cos(2 * kPi * i / n), std::sin(2 * kPi * i / n));
    const Eigen::VectorXd l = mean_value_coordinates_2d(Eigen::Vector2d::Zero(), polygon_mesh(pts).V.leftCols(2));
    for (int i = 0; i < n; ++i) EXPECT_NEAR(l(i), 1.0 / n, 1e-14);
  }
}

TEST(MeanValue2D, PartitionOfUnityLinearReproductionAndPositivity) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-0.5, 2.5);
  const Mesh L = l_polygon();
  const Mesh hexagon = polygon_mesh({{0, 0}, {2, 0}, {3, 1}, {2, 2}, {0, 2}, {-1, 1}});
  for (const Mesh* cage : {&L, &hexagon}) {
    const Cage2D c = make_cage_2d(*cage);
    Eigen::MatrixXd P(200, 2);
    for (Eigen::Index i = 0; i < P.rows(); ++i) P.row(i) << U(rng), U(rng);
    const Eigen::MatrixXd W = mean_value_coordinates_2d(P, c);
    const Eigen::MatrixXd X = W * c.P;
    for (Eigen::Index i = 0; i < P.rows(); ++i) {
      EXPECT_NEAR(W.row(i).sum(), 1.0, 1e-10);
      EXPECT_LT((X.row(i) - P.row(i)).norm(), 1e-9) << P.row(i);  // holds inside AND outside
      const bool inside = polygon_winding_number(c.P, c.loop, P.row(i).transpose()) != 0;
      if (inside && cage == &hexagon) EXPECT_GT(W.row(i).minCoeff(), 0);  // convex: positive inside
    }
  }
}

TEST(MeanValue2D, LagrangeAtVerticesAndLinearOnEdges) {
  const Mesh L = l_polygon();
  const Cage2D c = make_cage_2d(L);
  Eigen::MatrixXd P(6 + 2, 2);
  P.topRows(6) = c.P;
  P.row(6) << 2, 0.25;  // on edge (2,0)-(2,1), a quarter of the way
  P.row(7) << 1, 1.5;   // on edge (1,1)-(1,2) next to the reflex corner
  const Eigen::MatrixXd W = mean_value_coordinates_2d(P, c);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) EXPECT_DOUBLE_EQ(W(i, j), i == j ? 1.0 : 0.0);
  EXPECT_NEAR(W(6, 1), 0.75, 1e-14);
  EXPECT_NEAR(W(6, 2), 0.25, 1e-14);
  EXPECT_NEAR(W(7, 3), 0.5, 1e-14);
  EXPECT_NEAR(W(7, 4), 0.5, 1e-14);
  // Continuity: a point very close to the edge has nearly the edge's coordinates.
  Eigen::MatrixXd Q(1, 2);
  Q << 2 - 1e-9, 0.25;
  const Eigen::MatrixXd Wq = mean_value_coordinates_2d(Q, c);
  EXPECT_NEAR(Wq(0, 1), 0.75, 1e-6);
  EXPECT_NEAR(Wq(0, 2), 0.25, 1e-6);
}

TEST(MeanValue2D, BindCageDeformsAPlanarMeshAffinelyUnderAnAffineCageMap) {
  const Mesh L = l_polygon();
  Eigen::MatrixXd P(4, 3);
  P << 0.5, 0.5, 0.25, 1.5, 0.5, 0.25, 0.5, 1.5, 0.25, 3, 3, 0.25;
  const CageBinding binding = bind_cage(P, L, CoordMethod::MeanValue2D);
  EXPECT_EQ(binding.W.cols(), 6);
  EXPECT_EQ(binding.outside_count, 1);
  Eigen::Matrix3d A;
  A << 1.2, 0.4, 0, -0.3, 0.9, 0, 0, 0, 1;
  const Eigen::RowVector3d t(2, -1, 0);
  const Eigen::MatrixXd posed = (L.V * A.transpose()).rowwise() + t;
  const Eigen::MatrixXd X = binding.W.apply_exact(binding.controls(posed));
  const Eigen::MatrixXd expected = (P * A.transpose()).rowwise() + t;
  EXPECT_LT((X - expected).cwiseAbs().maxCoeff(), 1e-10);
  // Moving one cage vertex changes the deformation smoothly, most near that vertex.
  Eigen::MatrixXd bent = L.V;
  bent.row(2) += Eigen::RowVector3d(0.5, 0, 0);
  const Eigen::MatrixXd Y = binding.W.apply_exact(binding.controls(bent));
  EXPECT_GT((Y.row(1) - P.row(1)).norm(), (Y.row(2) - P.row(2)).norm());
}

TEST(MeanValue2D, ClockwiseCageIsUsedReversedWithAWarningAndTheSameWeights) {
  const Mesh ccw = l_polygon();
  Mesh cw_cage = ccw;
  std::reverse(cw_cage.F[0].begin(), cw_cage.F[0].end());
  Eigen::MatrixXd P(3, 3);
  P << 0.5, 0.5, 0.25, 1.5, 0.5, 0.25, 0.3, 1.7, 0.25;
  for (CoordMethod method : {CoordMethod::MeanValue2D, CoordMethod::Green, CoordMethod::Barycentric}) {
    const CageBinding a = bind_cage(P, ccw, method), b = bind_cage(P, cw_cage, method);
    EXPECT_TRUE(a.warnings.empty());
    ASSERT_EQ(b.warnings.size(), 1u);
    EXPECT_NE(b.warnings[0].find("clockwise"), std::string::npos) << b.warnings[0];
    // Vertex weights are per cage vertex, so the loop order does not change them (Green's edge
    // columns follow the loop, which is counter-clockwise in both bindings).
    EXPECT_LT((a.W.to_dense() - b.W.to_dense()).cwiseAbs().maxCoeff(), 1e-12) << coord_method_name(method);
  }
}
