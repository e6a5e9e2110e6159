// Spherical mean value coordinates (core/coordinates/spherical_mean_value_coordinates): fast path vs
// the plain reference inside, near (1e-8..1e-4 of the diagonal) and outside tri, quad, mixed and
// polygon (hexagon, non-convex L) cages; partition of unity and linear precision; MVC on triangles;
// 2D MVC on a planar face; errors through bind_cage.
#include <gtest/gtest.h>

#include <cmath>

#include "core/coordinates/cage_binding.h"
#include "core/coordinates/mean_value_coordinates.h"
#include "core/coordinates/mean_value_coordinates_2d.h"
#include "core/coordinates/spherical_mean_value_coordinates.h"
#include "tests/cage_samples.h"
#include "tests/test_util.h"

namespace {

using cw::Mesh;
using Eigen::MatrixXd;

// A prism over the polygon `xy` (counter-clockwise) with the two caps as single polygon faces.
Mesh polygon_prism(const std::vector<Eigen::Vector2d>& xy, const char* path) {
  Mesh m;
  const int n = static_cast<int>(xy.size());
  m.V.resize(2 * n, 3);
  std::vector<int> bottom, top;
  for (int i = 0; i < n; ++i) {
    m.V.row(i) << xy[static_cast<size_t>(i)].x(), xy[static_cast<size_t>(i)].y(), 0;
    m.V.row(i + n) << xy[static_cast<size_t>(i)].x(), xy[static_cast<size_t>(i)].y(), 1;
    bottom.insert(bottom.begin(), i);
    top.push_back(i + n);
  }
  m.F = {bottom, top};
  for (int i = 0; i < n; ++i) m.F.push_back({i, (i + 1) % n, (i + 1) % n + n, i + n});
  m.path = path;
  return m;
}

std::vector<Mesh> polygon_cages() {
  std::vector<Eigen::Vector2d> hexagon, ell = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  for (int i = 0; i < 6; ++i) hexagon.emplace_back(std::cos(i * M_PI / 3), std::sin(i * M_PI / 3));
  std::vector<Mesh> cages = cw_test::test_cages();
  cages.push_back(polygon_prism(hexagon, "hexagon_prism.obj"));
  cages.push_back(polygon_prism(ell, "l_polygon_prism.obj"));
  return cages;
}

TEST(Smvc, FastMatchesReferenceInsideNearAndOutside) {
  for (const Mesh& cage : polygon_cages()) {
    SCOPED_TRACE(cage.path);
    const MatrixXd inside = cw_test::sample_points(cage, 80, true, 11), outside = cw_test::sample_points(cage, 30, false, 12);
    for (const MatrixXd* P : {&inside, &outside}) {
      const MatrixXd W = cw::spherical_mean_value_coordinates(cage.V, cage.F, *P);
      const MatrixXd R = cw::spherical_mean_value_coordinates_reference(cage.V, cage.F, *P);
      EXPECT_LT((W - R).cwiseAbs().maxCoeff(), 1e-11);
      cw_test::expect_coordinates(W, cage.V, *P, 1e-12, P == &inside ? "inside" : "outside");
    }
    if (cage.F[0].size() > 4) continue;  // near_surface_points knows triangles and quads
    for (double offset : {1e-8, 1e-6, 1e-4}) {
      MatrixXd expected;
      const MatrixXd P = cw_test::near_surface_points(cage, offset, &expected);
      const MatrixXd W = cw::spherical_mean_value_coordinates(cage.V, cage.F, P);
      const MatrixXd R = cw::spherical_mean_value_coordinates_reference(cage.V, cage.F, P);
      EXPECT_LT((W - R).cwiseAbs().maxCoeff(), 1e-13 / offset) << "offset " << offset;
      cw_test::expect_coordinates(W, cage.V, P, 1e-10, "near surface");
    }
  }
}

TEST(Smvc, IsMeanValueOnTriangleCages) {
  const Mesh cage = cw_test::octahedron_cage();
  const MatrixXd P = cw_test::sample_points(cage, 60, true, 13);
  const MatrixXd W = cw::spherical_mean_value_coordinates(cage.V, cage.F, P);
  const MatrixXd M = cw::mean_value_coordinates_reference(cage.V, cw::triangulate(cage.F), P);
  EXPECT_LT((W - M).cwiseAbs().maxCoeff(), 1e-12);
}

// Near a planar face the weights approach that polygon's 2D mean value coordinates (Floater), also for
// the non-convex L cap.
TEST(Smvc, PlanarFaceLimitIsTwoDimensionalMvc) {
  const std::vector<Eigen::Vector2d> ell = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  const Mesh cage = polygon_prism(ell, "l.obj");
  Eigen::MatrixXd poly(6, 2);
  for (int i = 0; i < 6; ++i) poly.row(i) = ell[static_cast<size_t>(i)];
  const Eigen::Vector2d x(1.6, 0.3);
  const Eigen::VectorXd floater = cw::mean_value_coordinates_2d(x, poly);
  for (double z : {0.0, 1e-9, 1e-7}) {
    const MatrixXd P = (Eigen::MatrixXd(1, 3) << x.x(), x.y(), 1 - z).finished();
    const MatrixXd W = cw::spherical_mean_value_coordinates(cage.V, cage.F, P);
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(W(0, i + 6), floater[i], 1e-5 + 20 * z) << "z " << z << " vertex " << i;
    EXPECT_LT(W.leftCols(6).cwiseAbs().maxCoeff(), 1e-5 + 20 * z);
  }
}

TEST(Smvc, BindCageTakesPolygonFacesAndReportsBadCages) {
  const std::vector<Eigen::Vector2d> ell = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  const Mesh cage = polygon_prism(ell, "l.obj");
  const MatrixXd P = cw_test::sample_points(cage, 30, true, 14);
  EXPECT_EQ(cw::parse_coord_method("smvc"), cw::CoordMethod::SphericalMeanValue);
  const cw::CageBinding b = cw::bind_cage(P, cage, cw::CoordMethod::SphericalMeanValue);
  EXPECT_TRUE(b.warnings.empty());
  EXPECT_EQ(b.outside_count, 0);
  EXPECT_LT((b.W.to_dense() - cw::spherical_mean_value_coordinates(cage.V, cage.F, P)).cwiseAbs().maxCoeff(), 1e-15);
  Mesh flat = cage;
  flat.F.push_back({0, 1, 0});
  EXPECT_EQ(cw_test::error_of([&] { cw::bind_cage(P, flat, cw::CoordMethod::SphericalMeanValue); }),
            "smvc: cage face 9 has zero area");
}

}  // namespace
