// The editor's binding: W kept in single precision only, bound block by block
// (bind_cage_single_precision, WeightMatrix::single_precision_from_blocks). Every row of W depends on
// its own vertex only and the float copy and row sums are taken from the same doubles, so apply()
// must equal that of the stored double W bit for bit, and the memory must be the float W alone.
#include <gtest/gtest.h>

#include "core/base/error.h"
#include "core/coordinates/single_precision_binding.h"
#include "core/coordinates/streamed_cage_deformation.h"
#include "tests/test_meshes.h"

using namespace cw;

namespace {

using cw_test::points_around_cube;
using cw_test::posed_cube;

void expect_same_as_double(const Eigen::MatrixXd& P, const Mesh& cage, const Eigen::MatrixXd& posed,
                           CoordMethod method) {
  SCOPED_TRACE(coord_method_name(method));
  const CageBinding stored = bind_cage(P, cage, method);
  const Eigen::MatrixXd C = stored.controls(posed);
  for (int threads : {1, 2}) {
    BindOptions options;
    options.threads = threads;
    const CageBinding single = bind_cage_single_precision(P, cage, method, options);
    ASSERT_TRUE(single.W.is_single_precision());
    ASSERT_EQ(single.W.rows(), P.rows());
    ASSERT_EQ(single.W.cols(), stored.W.cols());
    EXPECT_EQ(single.method, stored.method);
    EXPECT_EQ(single.outside_count, stored.outside_count);
    EXPECT_EQ(single.cage_triangles, stored.cage_triangles);
    EXPECT_EQ(single.warnings, stored.warnings);  // mec's counts every block, not the first one only
    EXPECT_EQ(single.mec.failed, stored.mec.failed);
    EXPECT_EQ(single.mec.total_iterations, stored.mec.total_iterations);
    EXPECT_EQ((single.W.apply(C) - stored.W.apply(C)).cwiseAbs().maxCoeff(), 0.0) << threads << " threads";
    // The weights are W rounded to float, no more: apply_exact is within float rounding of the double's.
    const Eigen::MatrixXd exact = stored.W.apply_exact(C);
    EXPECT_LT((single.W.apply_exact(C) - exact).cwiseAbs().maxCoeff(), 1e-5);
    EXPECT_EQ(single.W.to_dense(), stored.W.dense().cast<float>().cast<double>().eval());
    EXPECT_EQ(single.W.column(5), stored.W.dense().col(5).cast<float>().cast<double>().eval());
    // Only the float W and the row sums are held: the stored binding less its whole double W.
    const std::size_t weights = std::size_t(P.rows()) * std::size_t(stored.W.cols());
    EXPECT_EQ(single.W.memory_bytes(), weights * sizeof(float) + std::size_t(P.rows()) * sizeof(double));
    EXPECT_EQ(single.W.memory_bytes() + weights * sizeof(double), stored.W.memory_bytes());
    // The pose moves the mesh: equality is not that of two unmoved meshes.
    EXPECT_GT((single.W.apply(C) - P).cwiseAbs().maxCoeff(), 0.01);
  }
}

}  // namespace

TEST(SinglePrecisionBinding, MeanValueAppliesLikeTheDoubleW) {
  const Mesh cage = cw_test::cube_cage();
  expect_same_as_double(points_around_cube(3 * kStreamBlockRows + 17, 11), cage, posed_cube(cage), CoordMethod::MeanValue);
}

TEST(SinglePrecisionBinding, GreenAppliesLikeTheDoubleW) {
  const Mesh cage = cw_test::cube_cage();
  expect_same_as_double(points_around_cube(2 * kStreamBlockRows + 3), cage, posed_cube(cage), CoordMethod::Green);
}

TEST(SinglePrecisionBinding, NewMethodsApplyLikeTheDoubleW) {
  const Mesh cage = cw_test::cube_cage();
  const Eigen::MatrixXd P = points_around_cube(2 * kStreamBlockRows + 3);
  for (CoordMethod m : {CoordMethod::QuadMeanValue, CoordMethod::MaximumEntropy, CoordMethod::Somigliana})
    expect_same_as_double(P, cage, posed_cube(cage), m);
  EXPECT_GT(bind_cage_single_precision(P, cage, CoordMethod::MaximumEntropy).mec.failed, kStreamBlockRows / 4);
}

TEST(SinglePrecisionBinding, SmallMeshAndPlanarCage) {
  const Mesh cube = cw_test::cube_cage();
  expect_same_as_double(points_around_cube(100), cube, posed_cube(cube), CoordMethod::MeanValue);
  const Mesh polygon = cw_test::l_polygon_cage();
  Eigen::MatrixXd P = 2.2 * points_around_cube(2 * kStreamBlockRows + 5).array() - 0.1;
  P.col(2).setZero();
  Eigen::MatrixXd posed = polygon.V;
  posed.row(4) += Eigen::RowVector3d(0.5, 0.3, 0);
  expect_same_as_double(P, polygon, posed, CoordMethod::MeanValue2D);
}

// top_k of the float W is top_k of W rounded to float (the editor's fast GPU weights).
TEST(SinglePrecisionBinding, TopKOfTheFloatWeights) {
  const Mesh cage = cw_test::cube_cage();
  const Eigen::MatrixXd P = points_around_cube(kStreamBlockRows + 200);
  const CageBinding stored = bind_cage(P, cage, CoordMethod::MeanValue);
  const WeightMatrix single = stored.W.single_precision();
  ASSERT_TRUE(single.is_single_precision());
  const WeightMatrix rounded = WeightMatrix::from_dense(stored.W.dense().cast<float>().cast<double>());
  const Eigen::MatrixXd a = single.top_k(4).to_dense(), b = rounded.top_k(4).to_dense();
  EXPECT_EQ(a, b);
  EXPECT_EQ((a.array() != 0).rowwise().count().maxCoeff(), 4);
}

TEST(SinglePrecisionBinding, CancelAndBadInputThrow) {
  const Mesh cage = cw_test::cube_cage();
  const Eigen::MatrixXd P = points_around_cube(4 * kStreamBlockRows);
  BindOptions options;
  options.threads = 1;
  double last = 0;
  try {
    bind_cage_single_precision(P, cage, CoordMethod::MeanValue, options, [&](double f) {
      last = f;
      return f < 0.5;
    });
    ADD_FAILURE() << "a cancelled bind must throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cancelled"), std::string::npos) << e.what();
  }
  EXPECT_GE(last, 0.5);
  EXPECT_LT(last, 1.0);
  Eigen::MatrixXd bad = P;
  bad(3000, 1) = std::nan("");
  try {
    bind_cage_single_precision(bad, cage, CoordMethod::MeanValue);
    ADD_FAILURE() << "a NaN vertex must throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("vertex 3001"), std::string::npos) << e.what();
  }
  // A block of the wrong shape is an error, not a corrupt matrix.
  EXPECT_THROW(WeightMatrix::single_precision_from_blocks(
                   10, 3, [](Eigen::Index b, Eigen::Index e) { return Eigen::MatrixXd::Zero(e - b, 2).eval(); }, 4),
               Error);
  EXPECT_THROW(WeightMatrix::single_precision_from_blocks(10, 3, nullptr, 4), Error);
}
