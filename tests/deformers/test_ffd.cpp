// FFD: the lecture's 2D bilinear grid (worked example) and 3D lattices (trilinear, Bernstein, B-spline).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "core/base/error.h"
#include "core/deformers/ffd_grid_2d.h"
#include "core/deformers/ffd_lattice.h"

using namespace cw;

namespace {

Eigen::MatrixXd random_points(int count, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, unsigned seed = 7) {
  std::srand(seed);
  Eigen::MatrixXd U = (Eigen::MatrixXd::Random(count, 3).array() + 1) / 2;  // [0,1]
  for (int c = 0; c < 3; ++c) U.col(c) = (lo[c] + (hi[c] - lo[c]) * U.col(c).array()).matrix();
  return U;
}

double binomial(int n, int k) {
  double r = 1;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return r;
}

const LatticeInterpolation kAll[] = {LatticeInterpolation::Trilinear, LatticeInterpolation::Bernstein,
                                     LatticeInterpolation::BSpline};

}  // namespace

TEST(FfdGrid2D, WorkedExampleFromTheSlide) {
  const Eigen::Vector2d P00(0, 0), P01(0.5, 3), P10(4, -0.5), P11(5, 4);
  // The general formula at (u, v) = (0.6, 0.7).
  const double u = 0.6, v = 0.7;
  const Eigen::Vector2d general = (1 - u) * (1 - v) * P00 + (1 - u) * v * P01 + u * (1 - v) * P10 + u * v * P11;
  EXPECT_LT((bilinear(P00, P01, P10, P11, u, v) - general).norm(), 1e-14);
  // The slide's worked example, term by term: P = 0.6*0.7 P00 + 0.6*(1-0.7) P01 + (1-0.6)*0.7 P10 +
  // (1-0.6)*(1-0.7) P11. Its weights are the general formula's with u, v measured from the P11 corner,
  // i.e. at (1 - 0.6, 1 - 0.7).
  const Eigen::Vector2d slide = (0.6) * (0.7) * P00 + (0.6) * (1.0 - 0.7) * P01 + (1.0 - 0.6) * (0.7) * P10 +
                                (1.0 - 0.6) * (1.0 - 0.7) * P11;
  EXPECT_LT((bilinear(P00, P01, P10, P11, 1 - 0.6, 1 - 0.7) - slide).norm(), 1e-14);
  // The two-step form of the slide (P_u0, P_u1, then along v) gives the same point.
  const Eigen::Vector2d Pu0 = (1 - u) * P00 + u * P10, Pu1 = (1 - u) * P01 + u * P11;
  EXPECT_LT((bilinear(P00, P01, P10, P11, u, v) - ((1 - v) * Pu0 + v * Pu1)).norm(), 1e-14);
}

TEST(FfdGrid2D, GridBindingDeformsByBilinearCells) {
  FfdGrid2D g;
  g.nu = 3;
  g.nv = 2;
  g.origin = Eigen::Vector2d(-1, 0);
  g.size = Eigen::Vector2d(2, 1);
  Eigen::MatrixXd pts(4, 2);
  pts << -0.8, 0.7,  // cell 0 at (u, v) = (0.2, 0.7)
      0.6, 0.7,      // cell 1 at (0.6, 0.7)
      0.0, 0.0,      // a grid point
      3.0, 3.0;      // outside: stays put
  const FfdGrid2DBinding b = bind_ffd_grid_2d(pts, g);
  EXPECT_EQ(b.outside_count, 1);
  const Eigen::MatrixXd rest = g.rest_points();
  EXPECT_LT((b.deform(rest) - pts).cwiseAbs().maxCoeff(), 1e-12);  // rest grid = identity
  Eigen::MatrixXd posed = rest;
  posed.row(g.index(2, 1)) += Eigen::RowVector2d(0.5, 1.0);  // move P11 of cell 1
  const Eigen::MatrixXd d = b.deform(posed);
  const Eigen::Vector2d expected =
      bilinear(posed.row(g.index(1, 0)), posed.row(g.index(1, 1)), posed.row(g.index(2, 0)), posed.row(g.index(2, 1)), 0.6, 0.7);
  EXPECT_LT((d.row(1).transpose() - expected).norm(), 1e-12);
  EXPECT_LT((d.row(0) - pts.row(0)).norm(), 1e-12);  // other cell untouched
  EXPECT_LT((d.row(3) - pts.row(3)).norm(), 1e-12);
  g.nu = 1;
  EXPECT_THROW(bind_ffd_grid_2d(pts, g), Error);
}

TEST(FfdLattice, BasisMatchesDefinitions) {
  double w[8];
  int first;
  // Bernstein degree 4 at t = 0.3.
  lattice_basis(LatticeInterpolation::Bernstein, 5, 0.3, first, w);
  EXPECT_EQ(first, 0);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(w[i], binomial(4, i) * std::pow(0.3, i) * std::pow(0.7, 4 - i), 1e-15);
  // Trilinear: 4 points, t = 0.5 -> cell 1 at f = 0.5.
  lattice_basis(LatticeInterpolation::Trilinear, 4, 0.5, first, w);
  EXPECT_EQ(first, 1);
  EXPECT_NEAR(w[0], 0.5, 1e-15);
  EXPECT_NEAR(w[1], 0.5, 1e-15);
  // Uniform cubic B-spline, interior span: 7 points, t = 0.5 -> s = 3 -> span 3 at f = 0 -> 1/6, 4/6, 1/6.
  lattice_basis(LatticeInterpolation::BSpline, 7, 0.5, first, w);
  EXPECT_EQ(first, 2);
  EXPECT_NEAR(w[0], 1.0 / 6, 1e-15);
  EXPECT_NEAR(w[1], 4.0 / 6, 1e-15);
  EXPECT_NEAR(w[2], 1.0 / 6, 1e-15);
  EXPECT_NEAR(w[3], 0.0, 1e-15);
  // Every basis is a partition of unity.
  for (auto interp : kAll)
    for (int count : {2, 3, 4, 6})
      for (double t : {0.0, 0.13, 0.5, 0.77, 1.0}) {
        lattice_basis(interp, count, t, first, w);
        double sum = 0;
        for (int i = 0; i < lattice_basis_span(interp, count); ++i) sum += w[i];
        EXPECT_NEAR(sum, 1.0, 1e-14);
      }
}

TEST(FfdLattice, RestLatticeIsIdentityForAllInterpolations) {
  const Eigen::MatrixXd V = random_points(500, Eigen::Vector3d(-1, 0, 2), Eigen::Vector3d(1, 3, 2.5));
  for (auto interp : kAll)
    for (std::array<int, 3> dims : {std::array<int, 3>{2, 2, 2}, std::array<int, 3>{3, 4, 5}, std::array<int, 3>{5, 5, 5}}) {
      const Lattice L = fit_lattice(V, dims, interp);
      const LatticeBinding b = bind_lattice(V, L);
      EXPECT_TRUE(b.outside.empty());
      const Eigen::MatrixXd P = L.rest_points();
      EXPECT_LT((b.deform(P) - V).cwiseAbs().maxCoeff(), 1e-6) << lattice_interpolation_name(interp);
      EXPECT_LT((b.W.apply_exact(b.controls(P)) - V).cwiseAbs().maxCoeff(), 1e-9);
      EXPECT_LT((b.W.apply(b.controls(P)) - V).cwiseAbs().maxCoeff(), 1e-5);  // float fast path
      EXPECT_EQ(b.W.is_sparse(), interp != LatticeInterpolation::Bernstein);
    }
}

TEST(FfdLattice, FitsFlatPointSetsAndTheExactBounds) {
  Eigen::MatrixXd V = random_points(40, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(2, 1, 0));
  V.col(2).setConstant(0.5);  // planar
  for (double margin : {0.0, 0.05}) {
    const Lattice L = fit_lattice(V, {3, 3, 2}, LatticeInterpolation::Bernstein, margin);
    EXPECT_GT(L.size.z(), 0.0);
    const LatticeBinding b = bind_lattice(V, L);
    EXPECT_TRUE(b.outside.empty());  // bounding points lie on the lattice boundary and count as inside
    EXPECT_LT((b.deform(L.rest_points()) - V).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(FfdLattice, ReproducesAffineMapsOfItsPoints) {
  const Eigen::MatrixXd V = random_points(300, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(2, 1, 1));
  Eigen::Matrix3d A;
  A << 1.2, 0.3, -0.1, 0.0, 0.8, 0.4, 0.2, -0.3, 1.1;
  const Eigen::RowVector3d t(0.5, -2, 1);
  for (auto interp : kAll) {
    const Lattice L = fit_lattice(V, {4, 3, 5}, interp);
    const LatticeBinding b = bind_lattice(V, L);
    const Eigen::MatrixXd P = (L.rest_points() * A.transpose()).rowwise() + t;
    const Eigen::MatrixXd expected = (V * A.transpose()).rowwise() + t;
    EXPECT_LT((b.deform(P) - expected).cwiseAbs().maxCoeff(), 1e-9) << lattice_interpolation_name(interp);
    EXPECT_LT((b.W.apply_exact(b.controls(P)) - expected).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((b.W.apply(b.controls(P)) - expected).cwiseAbs().maxCoeff(), 1e-5);  // float fast path
  }
}

TEST(FfdLattice, BernsteinMatchesSederbergParrySum) {
  const Eigen::MatrixXd V = random_points(50, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1));
  Lattice L = fit_lattice(V, {3, 4, 2}, LatticeInterpolation::Bernstein);
  const LatticeBinding b = bind_lattice(V, L);
  Eigen::MatrixXd P = L.rest_points() + 0.2 * Eigen::MatrixXd::Random(L.num_points(), 3);
  const Eigen::MatrixXd d = b.deform(P);
  for (int v = 0; v < V.rows(); ++v) {
    const Eigen::Vector3d stu = L.local(V.row(v).transpose());
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 4; ++j)
        for (int k = 0; k < 2; ++k)
          x += binomial(2, i) * std::pow(stu[0], i) * std::pow(1 - stu[0], 2 - i) * binomial(3, j) *
               std::pow(stu[1], j) * std::pow(1 - stu[1], 3 - j) * binomial(1, k) * std::pow(stu[2], k) *
               std::pow(1 - stu[2], 1 - k) * P.row(L.index(i, j, k)).transpose();
    EXPECT_LT((d.row(v).transpose() - x).norm(), 1e-12);
  }
  EXPECT_LT((b.W.apply_exact(b.controls(P)) - d).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((b.W.apply(b.controls(P)) - d).cwiseAbs().maxCoeff(), 1e-5);
}

// The Bernstein bind fills W from per-axis basis columns and deform() runs SIMD kernels over vertex
// blocks on several threads: check both against the textbook tensor-product formula entry by entry,
// on a rotated lattice with points outside, a vertex count that is no multiple of any SIMD width and
// large enough for the threaded path, with the wide (AVX2/AVX-512) and the baseline (SSE2) kernels.
TEST(FfdLattice, BernsteinBindAndDeformMatchReferenceFormula) {
  Lattice L;
  L.dims = {5, 4, 6};
  L.interpolation = LatticeInterpolation::Bernstein;
  L.origin = Eigen::Vector3d(-0.5, 0.2, 0.1);
  L.rotation = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  L.size = Eigen::Vector3d(1.5, 1.0, 2.0);
  const Eigen::MatrixXd U = random_points(5003, Eigen::Vector3d::Constant(-0.1), Eigen::Vector3d::Constant(1.1), 11);
  Eigen::MatrixXd V(U.rows(), 3);  // lattice coordinates -> world, about 1 in 2 points outside
  for (int v = 0; v < U.rows(); ++v)
    V.row(v) = (L.origin + L.rotation * U.row(v).transpose().cwiseProduct(L.size)).transpose();
  const LatticeBinding b = bind_lattice(V, L);
  const int np = L.num_points();
  ASSERT_EQ(b.W.cols(), np + 4);
  ASSERT_FALSE(b.W.is_sparse());
  const Eigen::MatrixXd& W = b.W.dense();
  Eigen::MatrixXd P = L.rest_points() + 0.3 * Eigen::MatrixXd::Random(np, 3);
  Eigen::MatrixXd expected(V.rows(), 3);
  double max_weight_error = 0;
  int outside = 0;
  for (int v = 0; v < V.rows(); ++v) {
    const Eigen::Vector3d stu = L.local(V.row(v).transpose());
    if ((stu.array() < 0).any() || (stu.array() > 1).any()) {
      ++outside;
      Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(np + 4);
      row.segment(np, 3) = V.row(v);
      row(np + 3) = 1;
      max_weight_error = std::max(max_weight_error, (W.row(v) - row).cwiseAbs().maxCoeff());
      expected.row(v) = V.row(v);
      continue;
    }
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 4; ++j)
        for (int k = 0; k < 6; ++k) {
          const double w = binomial(4, i) * std::pow(stu[0], i) * std::pow(1 - stu[0], 4 - i) * binomial(3, j) *
                           std::pow(stu[1], j) * std::pow(1 - stu[1], 3 - j) * binomial(5, k) *
                           std::pow(stu[2], k) * std::pow(1 - stu[2], 5 - k);
          max_weight_error = std::max(max_weight_error, std::abs(W(v, L.index(i, j, k)) - w));
          x += w * P.row(L.index(i, j, k)).transpose();
        }
    max_weight_error = std::max(max_weight_error, W.row(v).tail(4).cwiseAbs().maxCoeff());
    expected.row(v) = x.transpose();
  }
  EXPECT_GT(outside, 1000);
  EXPECT_LT(outside, 4500);
  EXPECT_EQ(static_cast<int>(b.outside.size()), outside);
  EXPECT_LT(max_weight_error, 1e-12);
  EXPECT_LT((b.W.apply_exact(b.controls(P)) - expected).cwiseAbs().maxCoeff(), 1e-12);
  for (bool baseline : {false, true}) {
    set_simd_baseline_only(baseline);
    EXPECT_LT((b.deform(P) - expected).cwiseAbs().maxCoeff(), 1e-12) << (baseline ? "baseline" : "wide") << " SIMD";
  }
  set_simd_baseline_only(false);
  // One thread gives the same matrix and factors bit for bit.
  LatticeBindOptions one_thread;
  one_thread.threads = 1;
  const LatticeBinding b1 = bind_lattice(V, L, one_thread);
  EXPECT_EQ((b1.W.dense() - W).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((b1.deform(P) - b.deform(P)).cwiseAbs().maxCoeff(), 0.0);
  // W, its float copy and row sums are written in one pass: apply() (float copy + row sums) matches
  // the generic from_dense of the same doubles bit for bit.
  const Eigen::MatrixXd C = b.controls(P);
  EXPECT_EQ((b.W.apply(C) - WeightMatrix::from_dense(W).apply(C)).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((b1.W.apply(C) - b.W.apply(C)).cwiseAbs().maxCoeff(), 0.0);
}

TEST(FfdLattice, PlacedRotatedLatticeAndOutsidePointsStayPut) {
  Lattice L;
  L.dims = {3, 3, 3};
  L.interpolation = LatticeInterpolation::BSpline;
  L.origin = Eigen::Vector3d(1, 1, 1);
  L.rotation = Eigen::AngleAxisd(0.5, Eigen::Vector3d(0, 0, 1)).toRotationMatrix();
  L.size = Eigen::Vector3d(2, 1, 1);
  Eigen::MatrixXd V(3, 3);
  V.row(0) = (L.origin + L.rotation * Eigen::Vector3d(1, 0.5, 0.5)).transpose();  // centre
  V.row(1) = (L.origin + L.rotation * Eigen::Vector3d(2.5, 0.5, 0.5)).transpose();  // outside along local x
  V.row(2) = Eigen::RowVector3d(-5, 0, 0);
  const LatticeBinding b = bind_lattice(V, L);
  ASSERT_EQ(b.outside.size(), 2u);
  Eigen::MatrixXd P = L.rest_points();
  P.row(L.index(1, 1, 1)) += Eigen::RowVector3d(0, 0, 0.3);  // lift the centre point
  const Eigen::MatrixXd d = b.deform(P);
  EXPECT_GT(d(0, 2) - V(0, 2), 0.05);
  EXPECT_LT((d.row(1) - V.row(1)).norm(), 1e-15);
  EXPECT_LT((d.row(2) - V.row(2)).norm(), 1e-15);
  EXPECT_LT((b.W.apply_exact(b.controls(P)) - d).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(FfdLattice, BadLatticesThrow) {
  const Eigen::MatrixXd V = random_points(10, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1));
  EXPECT_THROW(fit_lattice(V, {1, 3, 3}, LatticeInterpolation::Trilinear), Error);
  EXPECT_THROW(fit_lattice(V, {200, 200, 200}, LatticeInterpolation::Trilinear), Error);  // 8e6 points
  Lattice L;
  L.size = Eigen::Vector3d(1, 0, 1);
  EXPECT_THROW(bind_lattice(V, L), Error);
  L.size = Eigen::Vector3d(1, 1, 1);
  L.origin.x() = std::nan("");
  EXPECT_THROW(bind_lattice(V, L), Error);
  // A dense Bernstein matrix of 100 x 100 x 100 points for 300 rows is over the entry limit.
  Lattice big = fit_lattice(V, {100, 100, 100}, LatticeInterpolation::Bernstein);
  EXPECT_THROW(bind_lattice(random_points(300, Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()), big), Error);
  const LatticeBinding ok = bind_lattice(V, fit_lattice(V, {2, 2, 2}, LatticeInterpolation::Trilinear));
  EXPECT_THROW(ok.deform(Eigen::MatrixXd::Zero(7, 3)), Error);
  EXPECT_THROW(parse_lattice_interpolation("cubic"), Error);
}
