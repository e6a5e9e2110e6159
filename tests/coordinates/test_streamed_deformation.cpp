// deform_cage_streamed (W bound and applied block by block, never stored) against the stored-W path
// bind_cage(...).W.apply_exact(controls): every row of W depends on its own vertex only and both
// multiply in double, so the positions must agree bit for bit, for every method with per-row weights,
// with and without top-K, inside and outside the cage, on more rows than one block.
#include <gtest/gtest.h>

#include "core/base/error.h"
#include "core/coordinates/streamed_cage_deformation.h"
#include "tests/test_meshes.h"

using namespace cw;

namespace {

using cw_test::points_around_cube;
using cw_test::posed_cube;

void expect_same_as_stored(CoordMethod method, int topk) {
  const Mesh cage = cw_test::cube_cage();
  const Eigen::MatrixXd P = points_around_cube(3 * kStreamBlockRows + 17);
  const Eigen::MatrixXd posed = posed_cube(cage);
  CageBinding stored = bind_cage(P, cage, method);
  if (topk > 0)
    stored.W = stored.W.top_k(topk, true, method == CoordMethod::Green ? cage.V.rows() : Eigen::Index(-1));
  const Eigen::MatrixXd expected = stored.W.apply_exact(stored.controls(posed));
  for (int threads : {1, 2}) {
    BindOptions options;
    options.threads = threads;
    const StreamedDeformation streamed = deform_cage_streamed(P, cage, posed, method, options, topk);
    ASSERT_EQ(streamed.V.rows(), P.rows());
    EXPECT_EQ(streamed.outside_count, stored.outside_count);
    EXPECT_GT(streamed.outside_count, 0);
    // mec's report and its warning count every block, not the first one only
    EXPECT_EQ(streamed.mec.points, stored.mec.points);
    EXPECT_EQ(streamed.mec.failed, stored.mec.failed);
    EXPECT_EQ(streamed.mec.total_iterations, stored.mec.total_iterations);
    EXPECT_EQ(streamed.warnings, stored.warnings);
    EXPECT_EQ((streamed.V - expected).cwiseAbs().maxCoeff(), 0.0)
        << coord_method_name(method) << " top-" << topk << ", " << threads << " threads";
    // The pose moved the mesh: equality is not that of two unmoved meshes.
    EXPECT_GT((streamed.V - P).cwiseAbs().maxCoeff(), 0.01);
  }
}

}  // namespace

TEST(StreamedDeformation, MeanValueEqualsStoredW) { expect_same_as_stored(CoordMethod::MeanValue, 0); }
TEST(StreamedDeformation, MeanValueTopKEqualsStoredW) { expect_same_as_stored(CoordMethod::MeanValue, 4); }
TEST(StreamedDeformation, QuadMeanValueEqualsStoredW) { expect_same_as_stored(CoordMethod::QuadMeanValue, 0); }
TEST(StreamedDeformation, SomiglianaEqualsStoredW) { expect_same_as_stored(CoordMethod::Somigliana, 0); }
TEST(StreamedDeformation, MaximumEntropyEqualsStoredWAndCountsEveryBlock) {
  expect_same_as_stored(CoordMethod::MaximumEntropy, 0);
  // the points outside the cube's hull fail in every block: the count is theirs, over the whole mesh
  const Mesh cage = cw_test::cube_cage();
  const Eigen::MatrixXd P = points_around_cube(3 * kStreamBlockRows + 17);
  const StreamedDeformation streamed = deform_cage_streamed(P, cage, posed_cube(cage), CoordMethod::MaximumEntropy);
  EXPECT_EQ(streamed.mec.points, P.rows());
  EXPECT_GT(streamed.mec.failed, kStreamBlockRows / 4);
}
TEST(StreamedDeformation, GreenEqualsStoredW) { expect_same_as_stored(CoordMethod::Green, 0); }
TEST(StreamedDeformation, GreenTopKEqualsStoredW) { expect_same_as_stored(CoordMethod::Green, 6); }

TEST(StreamedDeformation, PlanarCageEqualsStoredW) {
  const Mesh cage = cw_test::l_polygon_cage();
  Eigen::MatrixXd P = 2.2 * points_around_cube(2 * kStreamBlockRows + 5).array() - 0.1;
  P.col(2).setZero();
  Eigen::MatrixXd posed = cage.V;
  posed.row(4) += Eigen::RowVector3d(0.5, 0.3, 0);
  for (CoordMethod method : {CoordMethod::MeanValue2D, CoordMethod::Green}) {
    const CageBinding stored = bind_cage(P, cage, method);
    const StreamedDeformation streamed = deform_cage_streamed(P, cage, posed, method);
    EXPECT_EQ(streamed.method, stored.method);
    EXPECT_EQ(streamed.outside_count, stored.outside_count);
    EXPECT_EQ((streamed.V - stored.W.apply_exact(stored.controls(posed))).cwiseAbs().maxCoeff(), 0.0)
        << coord_method_name(method);
  }
}

TEST(StreamedDeformation, CancelAndBadInputThrow) {
  const Mesh cage = cw_test::cube_cage();
  const Eigen::MatrixXd P = points_around_cube(4 * kStreamBlockRows);
  BindOptions options;
  options.threads = 1;
  EXPECT_THROW(deform_cage_streamed(P, cage, cage.V, CoordMethod::MeanValue, options, 0,
                                    [](double f) { return f < 0.5; }),
               Error);
  EXPECT_THROW(deform_cage_streamed(P, cage, cage.V.topRows(5), CoordMethod::MeanValue), Error);
  Eigen::MatrixXd bad = P;
  bad(3000, 1) = std::nan("");
  EXPECT_THROW(deform_cage_streamed(bad, cage, cage.V, CoordMethod::MeanValue), Error);
}
