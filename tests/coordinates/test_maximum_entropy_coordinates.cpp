// Maximum entropy coordinates (core/coordinates/maximum_entropy_coordinates): non-negative, partition
// of unity and linear precision inside tri, quad and mixed cages with the QMVC prior (and MVC as the
// option); fast path vs reference inside and near (1e-8..1e-4 of the diagonal) the surface; points
// outside the prior's hull counted as not converged and given the prior's row (never NaN or zeros);
// errors through bind_cage.
#include <gtest/gtest.h>

#include <cstdio>

#include "core/coordinates/cage_binding.h"
#include "core/coordinates/maximum_entropy_coordinates.h"
#include "core/base/resources.h"
#include "core/coordinates/mean_value_coordinates.h"
#include "core/coordinates/quad_mean_value_coordinates.h"
#include "core/io/obj_io.h"
#include "tests/cage_samples.h"
#include "tests/test_util.h"

namespace {

using cw::Mesh;
using Eigen::MatrixXd;

MatrixXd qmvc_prior(const Mesh& cage, const MatrixXd& P) { return cw::quad_mean_value_coordinates(cage.V, cage.F, P); }

void expect_mec(const MatrixXd& W, const Mesh& cage, const MatrixXd& P, const char* what) {
  cw_test::expect_coordinates(W, cage.V, P, 1e-10, what);
  EXPECT_GE(W.minCoeff(), 0.0) << what << ": non-negative";
}

TEST(Mec, NonNegativeWithLinearPrecisionInsideAndNearTheSurface) {
  for (const Mesh& cage : cw_test::test_cages()) {
    SCOPED_TRACE(cage.path);
    const MatrixXd P = cw_test::sample_points(cage, 100, true, 21);
    cw::MecReport report, ref_report;
    const MatrixXd prior = qmvc_prior(cage, P);
    const MatrixXd W = cw::maximum_entropy_coordinates(cage.V, P, prior, &report);
    const MatrixXd R = cw::maximum_entropy_coordinates_reference(cage.V, P, prior, &ref_report);
    EXPECT_EQ(report.failed, 0);
    EXPECT_EQ(ref_report.failed, 0);
    expect_mec(W, cage, P, "inside");
    EXPECT_LT((W - R).cwiseAbs().maxCoeff(), 1e-9);
    std::printf("mec %s: Newton iterations mean %.2f, max %d\n", cage.path.c_str(), report.mean_iterations(),
                report.max_iterations);
    EXPECT_LT(report.max_iterations, cw::kMecMaxIterations);  // every point converged (on a retry: that try)
    for (double offset : {1e-8, 1e-6, 1e-4}) {
      MatrixXd expected;
      const MatrixXd Q = cw_test::near_surface_points(cage, offset, &expected);
      cw::MecReport near;
      const MatrixXd prior_q = qmvc_prior(cage, Q);
      const MatrixXd Wq = cw::maximum_entropy_coordinates(cage.V, Q, prior_q, &near);
      EXPECT_EQ(near.failed, 0) << "offset " << offset;
      expect_mec(Wq, cage, Q, "near surface");
      EXPECT_LT((Wq - cw::maximum_entropy_coordinates_reference(cage.V, Q, prior_q)).cwiseAbs().maxCoeff(), 1e-7);
    }
  }
}

// The creature in its concave cage (the default scene) with the MVC prior: where a few MVC weights are
// slightly negative, Newton ends with predicted decreases below the dual's rounding. Armijo alone then
// stalled just above the tolerance (319 of its 22,884 vertices kept the prior's row, with negative
// weights). Every vertex must converge, non-negative, in a few iterations.
TEST(Mec, ConvergesOnTheDefaultSceneWhereArmijoSeesOnlyRounding) {
  const Mesh mesh = cw::read_obj(cw::resource_path("assets/creature.obj"));
  const Mesh cage = cw::read_obj(cw::resource_path("assets/creature_cage.obj"));
  MatrixXd P(3 + mesh.V.rows() / 40, 3);
  P.row(0) = mesh.V.row(160);  // vertices that stalled
  P.row(1) = mesh.V.row(175);
  P.row(2) = mesh.V.row(284);
  for (Eigen::Index i = 3; i < P.rows(); ++i) P.row(i) = mesh.V.row(40 * (i - 3));
  const MatrixXd prior = cw::mean_value_coordinates(cage.V, cw::triangulate(cage.F), P);
  ASSERT_LT(prior.topRows(3).minCoeff(), 0.0) << "the test needs points with negative prior weights";
  cw::MecReport report, ref_report;
  const MatrixXd W = cw::maximum_entropy_coordinates(cage.V, P, prior, &report);
  const MatrixXd R = cw::maximum_entropy_coordinates_reference(cage.V, P, prior, &ref_report);
  EXPECT_EQ(report.failed, 0);
  EXPECT_EQ(ref_report.failed, 0);
  EXPECT_LE(report.max_iterations, 10);
  expect_mec(W, cage, P, "creature");
  EXPECT_LT((W - R).cwiseAbs().maxCoeff(), 1e-9);
}

// The prior matters (MEC is the closest distribution to it), the symmetric centre does not move.
TEST(Mec, PriorChoiceAndSymmetry) {
  const Mesh cube = cw_test::cube_cage();
  const MatrixXd P = cw_test::sample_points(cube, 50, true, 22);
  cw::BindOptions mvc_prior;
  mvc_prior.mec_prior = cw::CoordMethod::MeanValue;
  const cw::CageBinding a = cw::bind_cage(P, cube, cw::CoordMethod::MaximumEntropy);
  const cw::CageBinding b = cw::bind_cage(P, cube, cw::CoordMethod::MaximumEntropy, mvc_prior);
  EXPECT_EQ(a.mec.failed, 0);
  EXPECT_EQ(b.mec.failed, 0);
  EXPECT_GT((a.W.to_dense() - b.W.to_dense()).cwiseAbs().maxCoeff(), 1e-4);
  const MatrixXd centre = MatrixXd::Constant(1, 3, 0.5);
  const MatrixXd W = cw::maximum_entropy_coordinates(cube.V, centre, qmvc_prior(cube, centre));
  EXPECT_LT((W.array() - 0.125).abs().maxCoeff(), 1e-12);
}

// Outside the cube (the convex hull of every vertex) there is no solution: counted, prior row kept.
TEST(Mec, OutsideTheHullIsCountedAndKeepsThePrior) {
  const Mesh cube = cw_test::cube_cage();
  MatrixXd P(3, 3);
  P << 0.5, 0.5, 0.5, 1.5, 0.5, 0.5, 0.2, -0.4, 0.3;
  const cw::CageBinding b = cw::bind_cage(P, cube, cw::CoordMethod::MaximumEntropy);
  EXPECT_EQ(b.mec.points, 3);
  EXPECT_EQ(b.mec.failed, 2);
  ASSERT_EQ(b.warnings.size(), 1u);
  EXPECT_EQ(b.warnings[0], "mec: Newton did not converge for 2 of 3 points (outside the convex hull of their prior's "
                           "support); they keep the qmvc coordinates");
  const MatrixXd W = b.W.to_dense(), prior = qmvc_prior(cube, P);
  ASSERT_TRUE(W.allFinite());
  EXPECT_LT((W.bottomRows(2) - prior.bottomRows(2)).cwiseAbs().maxCoeff(), 1e-6);  // W is stored in float too
  EXPECT_GT(W.bottomRows(2).cwiseAbs().rowwise().sum().minCoeff(), 0.99);
}

TEST(Mec, ReportsCagesAndOptionsItCannotTake) {
  Mesh folded = cw_test::cube_cage();
  std::swap(folded.F[2][1], folded.F[2][2]);
  const MatrixXd P = MatrixXd::Constant(1, 3, 0.5);
  EXPECT_EQ(cw_test::error_of([&] { cw::bind_cage(P, folded, cw::CoordMethod::MaximumEntropy); }),
            "cube.obj: mec: cage face 3 is not convex");
  cw::BindOptions bad;
  bad.mec_prior = cw::CoordMethod::Harmonic;
  EXPECT_EQ(cw_test::error_of([&] { cw::bind_cage(P, cw_test::cube_cage(), cw::CoordMethod::MaximumEntropy, bad); }),
            "mec: the prior must be qmvc or mvc, not hc");
  EXPECT_NE(cw_test::error_of([&] { cw::maximum_entropy_coordinates(cw_test::cube_cage().V, P, MatrixXd::Ones(2, 8)); })
                .find("mec: the prior has 2 x 8 weights for 1 points"),
            std::string::npos);
}

}  // namespace
