// Quad mean value coordinates (core/coordinates/quad_mean_value_coordinates): fast path vs the plain
// reference inside, near (1e-8..1e-4 of the diagonal) and outside tri, quad and mixed cages; partition of
// unity and linear precision; MVC on triangles; the accuracy of the default integration against a
// converged one; symmetry and smoothness across a quad's diagonal where triangulated MVC has neither;
// errors through bind_cage.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "core/base/error.h"
#include "core/coordinates/cage_binding.h"
#include "core/coordinates/mean_value_coordinates.h"
#include "core/coordinates/quad_mean_value_coordinates.h"
#include "core/geometry/box_cage.h"
#include "core/geometry/winding_number.h"
#include "core/geometry/mesh.h"
#include "core/weights/weight_matrix.h"
#include "tests/cage_samples.h"
#include "tests/test_meshes.h"
#include "tests/test_util.h"

namespace {

using cw::Mesh;
using cw_test::near_surface_points;
using cw_test::sample_points;
using cw_test::twisted_cube;
using cw_test::expect_coordinates;
using cw_test::test_cages;
using Eigen::MatrixXd;
using Eigen::Vector3d;

TEST(Qmvc, FastMatchesReferenceInsideNearAndOutside) {
  for (const Mesh& cage : test_cages()) {
    SCOPED_TRACE(cage.path);
    const MatrixXd inside = sample_points(cage, 60, true, 1), outside = sample_points(cage, 30, false, 2);
    for (const MatrixXd* P : {&inside, &outside}) {
      const MatrixXd W = cw::quad_mean_value_coordinates(cage.V, cage.F, *P);
      const MatrixXd R = cw::quad_mean_value_coordinates_reference(cage.V, cage.F, *P);
      EXPECT_LT((W - R).cwiseAbs().maxCoeff(), 1e-11);
      expect_coordinates(W, cage.V, *P, 1e-12, P == &inside ? "inside" : "outside");
    }
    for (double offset : {1e-8, 1e-6, 1e-4}) {
      MatrixXd expected;
      const MatrixXd P = near_surface_points(cage, offset, &expected);
      const MatrixXd W = cw::quad_mean_value_coordinates(cage.V, cage.F, P);
      const MatrixXd R = cw::quad_mean_value_coordinates_reference(cage.V, cage.F, P);
      EXPECT_LT((W - R).cwiseAbs().maxCoeff(), 1e-13 / offset) << "offset " << offset;
      expect_coordinates(W, cage.V, P, 1e-10, "near surface");
      // Continuity: the weights approach the face's bilinear / barycentric coordinates.
      EXPECT_LT((W - expected).cwiseAbs().maxCoeff(), 50 * offset) << "offset " << offset;
    }
  }
}

TEST(Qmvc, OnVerticesAndFacesInterpolates) {
  const Mesh cage = twisted_cube();
  MatrixXd expected;
  const MatrixXd P = near_surface_points(cage, 0.0, &expected);
  const MatrixXd W = cw::quad_mean_value_coordinates(cage.V, cage.F, P);
  EXPECT_LT((W - expected).cwiseAbs().maxCoeff(), 1e-9);
  const MatrixXd Wv = cw::quad_mean_value_coordinates(cage.V, cage.F, cage.V);
  EXPECT_LT((Wv - MatrixXd::Identity(8, 8)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Qmvc, IsMeanValueOnTriangleCages) {
  const Mesh cage = cw_test::octahedron_cage();
  const MatrixXd P = sample_points(cage, 50, true, 3);
  const MatrixXd W = cw::quad_mean_value_coordinates(cage.V, cage.F, P);
  const MatrixXd M = cw::mean_value_coordinates_reference(cage.V, cw::triangulate(cage.F), P);
  EXPECT_LT((W - M).cwiseAbs().maxCoeff(), 1e-12);
}

// The default integration against a converged one (32 intervals per side, settled against 64); the figure is printed for
// the README.
TEST(Qmvc, DefaultAccuracyAgainstConverged) {
  for (const Mesh& cage : {cw_test::cube_cage(), twisted_cube(), cw_test::l_prism_cage()}) {
    const MatrixXd P = sample_points(cage, 200, true, 4);
    const MatrixXd converged = cw::quad_mean_value_coordinates_reference(cage.V, cage.F, P, 32);
    const MatrixXd finer = cw::quad_mean_value_coordinates_reference(cage.V, cage.F, P, 64);
    const double settled = (converged - finer).cwiseAbs().maxCoeff();
    double previous = 1;
    for (int samples : {1, 2, 4, 8, 16}) {
      const double err = (cw::quad_mean_value_coordinates(cage.V, cage.F, P, samples) - converged).cwiseAbs().maxCoeff();
      std::printf("qmvc %s: %d samples per side: max |W - W_converged| = %.3g (converged to %.1g)\n", cage.path.c_str(),
                  samples, err, settled);
      EXPECT_LE(err, previous * 1.01) << "more samples must not be worse";
      previous = err;
      if (samples == cw::kQmvcDefaultSamples) EXPECT_LT(err, 6e-3) << cage.path;
    }
    EXPECT_LT(settled, 1e-5);
  }
}

// A box cage subdivided 3 x 3 x 3 (54 quads, as in bench_polygon_coords): most (point, quad) pairs are
// far enough for the far-field rule (a fixed Gauss rule without the projection); the fast path still
// matches the reference and keeps the default accuracy against a converged evaluation, and that
// accuracy is the near quads' (the same bound as on single-quad faces).
TEST(Qmvc, FarRuleKeepsTheDefaultAccuracyOnASubdividedBoxCage) {
  const Mesh cage = cw::make_box_cage(Eigen::AlignedBox3d(Vector3d(0, 0, 0), Vector3d(2, 1, 1.5)), 3);
  ASSERT_EQ(cage.F.size(), 54u);
  const MatrixXd P = sample_points(cage, 150, true, 7);
  const MatrixXd W = cw::quad_mean_value_coordinates(cage.V, cage.F, P);
  EXPECT_LT((W - cw::quad_mean_value_coordinates_reference(cage.V, cage.F, P)).cwiseAbs().maxCoeff(), 1e-11);
  expect_coordinates(W, cage.V, P, 1e-12, "box cage");
  cw::set_simd_baseline_only(true);  // the SSE2 fallback of the AVX2 kernels gives the same W
  const MatrixXd baseline = cw::quad_mean_value_coordinates(cage.V, cage.F, P);
  cw::set_simd_baseline_only(false);
  EXPECT_LT((W - baseline).cwiseAbs().maxCoeff(), 1e-13);
  const MatrixXd converged = cw::quad_mean_value_coordinates_reference(cage.V, cage.F, P, 32);
  const double err = (W - converged).cwiseAbs().maxCoeff();
  const double err4 = (cw::quad_mean_value_coordinates(cage.V, cage.F, P, 4) - converged).cwiseAbs().maxCoeff();
  std::printf("qmvc 54-quad box: max |W - W_converged| = %.3g (2 samples), %.3g (4 samples)\n", err, err4);
  EXPECT_LT(err, 2.85e-3);  // 2.69e-3 without the far rule; 2.91e-3 with it from 0.02 diagonals
  EXPECT_LT(err4, 4.3e-4);  // 4.01e-4 without the far rule
}

// Planar rectangles (the unit cube): triangulated MVC and QMVC satisfy the same per-face mean vector
// equation, so each face's weights differ only along that face's null direction (+1, -1, +1, -1), and
// both reproduce linear functions. They are not equal: MVC depends on the diagonals, QMVC keeps the
// cube's symmetries.
TEST(Qmvc, PlanarRectanglesMatchMvcUpToTheNullDirection) {
  const Mesh cube = cw_test::cube_cage();
  const MatrixXd P = sample_points(cube, 100, true, 5);
  const MatrixXd Q = cw::quad_mean_value_coordinates(cube.V, cube.F, P);
  const MatrixXd M = cw::mean_value_coordinates(cube.V, cw::triangulate(cube.F), P);
  expect_coordinates(Q, cube.V, P, 1e-12, "qmvc");
  const double diff = (Q - M).cwiseAbs().maxCoeff();
  EXPECT_GT(diff, 1e-4) << "MVC depends on the diagonals, QMVC does not";
  EXPECT_LT(diff, 0.3);
  // Mirror x -> 1 - x maps vertex i to mirror[i]; QMVC weights follow exactly, MVC's do not.
  const int mirror[8] = {1, 0, 3, 2, 5, 4, 7, 6};
  MatrixXd Pm = P;
  Pm.col(0) = 1.0 - P.col(0).array();
  const MatrixXd Qm = cw::quad_mean_value_coordinates(cube.V, cube.F, Pm);
  const MatrixXd Mm = cw::mean_value_coordinates(cube.V, cw::triangulate(cube.F), Pm);
  double q_asym = 0, m_asym = 0;
  for (Eigen::Index r = 0; r < P.rows(); ++r)
    for (int i = 0; i < 8; ++i) {
      q_asym = std::max(q_asym, std::abs(Q(r, i) - Qm(r, mirror[i])));
      m_asym = std::max(m_asym, std::abs(M(r, i) - Mm(r, mirror[i])));
    }
  EXPECT_LT(q_asym, 1e-12);
  EXPECT_GT(m_asym, 1e-4);
  // At the centre every vertex is alike: 1/8 each.
  const MatrixXd centre = cw::quad_mean_value_coordinates(cube.V, cube.F, MatrixXd::Constant(1, 3, 0.5));
  EXPECT_LT((centre.array() - 0.125).abs().maxCoeff(), 1e-13);
}

// Deform the cube's top face non-planarly (two opposite corners up, on the fan diagonal 4-6) and follow
// the deformed height along a line just under the face, across that diagonal: triangulated MVC creases
// there, QMVC stays smooth.
TEST(Qmvc, SmoothAcrossAQuadDiagonalWhereTriangulatedMvcIsNot) {
  const Mesh cube = cw_test::cube_cage();
  MatrixXd posed = cube.V;
  posed(4, 2) += 0.3;
  posed(6, 2) += 0.3;
  const int n = 61;
  MatrixXd P(n, 3);
  for (int i = 0; i < n; ++i) {
    const double s = 0.2 + 0.6 * i / (n - 1);
    P.row(i) << s, 1 - s, 0.995;
  }
  auto crease = [&](const MatrixXd& W) {
    const Eigen::VectorXd z = (W * posed).col(2);
    double at_diagonal = 0, elsewhere = 0;
    for (int i = 1; i + 1 < n; ++i) {
      const double second = std::abs(z[i - 1] - 2 * z[i] + z[i + 1]);
      (std::abs(i - n / 2) <= 1 ? at_diagonal : elsewhere) =
          std::max(std::abs(i - n / 2) <= 1 ? at_diagonal : elsewhere, second);
    }
    return at_diagonal / elsewhere;
  };
  const double mvc = crease(cw::mean_value_coordinates(cube.V, cw::triangulate(cube.F), P));
  const double qmvc = crease(cw::quad_mean_value_coordinates(cube.V, cube.F, P));
  std::printf("second difference at the diagonal / elsewhere: mvc %.2f, qmvc %.2f\n", mvc, qmvc);
  EXPECT_GT(mvc, 3.0);
  EXPECT_LT(qmvc, 1.5);
}

TEST(Qmvc, BindCageKeepsQuadsAndReportsBadCages) {
  const Mesh cube = cw_test::cube_cage();
  const MatrixXd P = sample_points(cube, 20, true, 6);
  const cw::CageBinding b = cw::bind_cage(P, cube, cw::CoordMethod::QuadMeanValue);
  EXPECT_EQ(cw::parse_coord_method("qmvc"), cw::CoordMethod::QuadMeanValue);
  EXPECT_EQ(cw::coord_method_name(cw::CoordMethod::QuadMeanValue), "qmvc");
  EXPECT_TRUE(b.warnings.empty());
  EXPECT_EQ(b.outside_count, 0);
  EXPECT_LT((b.W.to_dense() - cw::quad_mean_value_coordinates(cube.V, cube.F, P)).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((b.deform(cube.V) - P).cwiseAbs().maxCoeff(), 1e-6);  // W.apply works in float
  // Triangle-only methods split the quads, and say so.
  const cw::CageBinding m = cw::bind_cage(P, cube, cw::CoordMethod::MeanValue);
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_NE(m.warnings[0].find("6 polygon faces"), std::string::npos) << m.warnings[0];

  Mesh folded = cube;
  std::swap(folded.F[2][1], folded.F[2][2]);  // a bow-tie quad
  EXPECT_EQ(cw_test::error_of([&] { cw::bind_cage(P, folded, cw::CoordMethod::QuadMeanValue); }),
            "cube.obj: qmvc: cage face 3 is not convex");
  cw::BindOptions bad;
  bad.qmvc_samples = 0;
  EXPECT_NE(cw_test::error_of([&] { cw::bind_cage(P, cube, cw::CoordMethod::QuadMeanValue, bad); })
                .find("samples must be in [1, 256]"),
            std::string::npos);
  EXPECT_NE(cw_test::error_of([&] {
              cw::bind_cage(P, cw_test::l_polygon_cage(), cw::CoordMethod::QuadMeanValue);
            }).find("qmvc needs a closed 3D cage"),
            std::string::npos);
}

}  // namespace
