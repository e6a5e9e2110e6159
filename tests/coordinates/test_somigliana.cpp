// Somigliana coordinates (Chen, de Goes, Desbrun 2023): the closed forms against quadrature of the
// defining integrals, reproduction of the rest pose (the Somigliana identity) for every Poisson ratio on
// triangle, quad and mixed cages, exact similarity invariance of the corotated deformation, the Green
// coordinate part, the Poisson ratio as a control-only parameter, the fast path against the plain
// reference inside, within 1e-8..1e-4 diagonals of the surface and outside, finiteness at the cage, and
// bad input.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "core/base/error.h"
#include "core/coordinates/cage_binding.h"
#include "core/coordinates/green_coordinates.h"
#include "core/coordinates/somigliana_coordinates.h"
#include "core/weights/weight_matrix.h"  // set_simd_baseline_only
#include "tests/test_meshes.h"
#include "tests/test_util.h"

using namespace cw;
using cw_test::cube_cage;
using cw_test::l_prism_cage;
using cw_test::octahedron_cage;

namespace {

const std::vector<double> kRatios = {-0.5, 0.0, 0.3, 0.4, kMaxPoissonRatio};

Eigen::MatrixXd similarity(const Eigen::MatrixXd& X, double scale) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, 2, -0.5).normalized()).toRotationMatrix();
  return ((scale * X * R.transpose()).rowwise() + Eigen::RowVector3d(0.3, -1.2, 2.5)).eval();
}

// Points inside the L prism (both arms and the corner), away from the surface.
Eigen::MatrixXd l_prism_points() {
  Eigen::MatrixXd P(6, 3);
  P << 0.5, 0.5, 0.5, 1.5, 0.4, 0.3, 0.4, 1.6, 0.7, 0.9, 0.9, 0.5, 0.2, 0.2, 0.8, 1.8, 0.8, 0.1;
  return P;
}

// The cube with its top split into a 4-triangle fan and the other faces kept as quads (a mixed cage).
Mesh mixed_cube() {
  Mesh m = cube_cage();
  m.V.conservativeResize(9, 3);
  m.V.row(8) << 0.5, 0.5, 1.0;
  m.F[1] = {4, 5, 8};
  m.F.push_back({5, 6, 8});
  m.F.push_back({6, 7, 8});
  m.F.push_back({7, 4, 8});
  m.path = "mixed_cube.obj";
  return m;
}

double max_abs(const Eigen::MatrixXd& A) { return A.cwiseAbs().maxCoeff(); }

// W * C in double precision (WeightMatrix::apply multiplies a float copy of W, as the GPU does).
Eigen::MatrixXd exact(const CageBinding& b, const Eigen::MatrixXd& posed) { return b.W.apply_exact(b.controls(posed)); }

}  // namespace

TEST(Somigliana, ClosedFormsMatchQuadratureOfTheDefiningIntegrals) {
  // M_i = sum_t d int_t Gamma_i r r^T / r^5, w_i = sum_t n_t x int_t Gamma_i r / r^3, S_t = int_t r r^T / r^3
  // (r = y - x, d = r . n), by a 3-point edge-midpoint rule on 200^2 subtriangles of each cage triangle.
  const Mesh cube = cube_cage();
  const Eigen::MatrixXi T = triangulate(cube.F);
  const Eigen::Vector3d x(0.3, 0.4, 0.6);
  const Eigen::MatrixXd W = somigliana_coordinates_3d(x.transpose(), cube.V, T, nullptr, 1);
  const Eigen::Index nv = cube.V.rows(), nt = T.rows();
  std::vector<Eigen::Matrix3d> M(static_cast<size_t>(nv), Eigen::Matrix3d::Zero());
  std::vector<Eigen::Vector3d> w(static_cast<size_t>(nv), Eigen::Vector3d::Zero());
  std::vector<Eigen::Matrix3d> S(static_cast<size_t>(nt), Eigen::Matrix3d::Zero());
  const int N = 200;
  for (Eigen::Index t = 0; t < nt; ++t) {
    const Eigen::Vector3d a = cube.V.row(T(t, 0)), b = cube.V.row(T(t, 1)), c = cube.V.row(T(t, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    const double area = 0.5 * (b - a).cross(c - a).norm() / (N * N);
    auto sample = [&](double u, double v, double weight) {  // (u, v): barycentric of b and c
      const Eigen::Vector3d y = a + u * (b - a) + v * (c - a);
      const Eigen::Vector3d r = y - x;
      const double R = r.norm(), d = r.dot(n);
      const double gamma[3] = {1 - u - v, u, v};
      S[static_cast<size_t>(t)] += weight * r * r.transpose() / (R * R * R);
      for (int k = 0; k < 3; ++k) {
        M[static_cast<size_t>(T(t, k))] += weight * gamma[k] * d * r * r.transpose() / std::pow(R, 5);
        w[static_cast<size_t>(T(t, k))] += weight * gamma[k] * n.cross(r) / (R * R * R);
      }
    };
    for (int i = 0; i < N; ++i)
      for (int j = 0; i + j < N; ++j) {
        // Upright subtriangle (i, j), (i+1, j), (i, j+1) and, unless on the diagonal, the inverted one.
        const double h = 1.0 / N, u = i * h, v = j * h;
        for (const auto& m : {std::make_pair(u + h / 2, v), std::make_pair(u + h / 2, v + h / 2), std::make_pair(u, v + h / 2)})
          sample(m.first, m.second, area / 3);
        if (i + j + 1 < N)
          for (const auto& m : {std::make_pair(u + h, v + h / 2), std::make_pair(u + h / 2, v + h / 2),
                                std::make_pair(u + h / 2, v + h)})
            sample(m.first, m.second, area / 3);
      }
  }
  auto traceless = [](const Eigen::Matrix3d& A, const double* col) {
    const Eigen::Matrix3d B = A - A.trace() / 3 * Eigen::Matrix3d::Identity();
    return std::max({std::abs(B(0, 0) - col[0]), std::abs(B(1, 1) - col[1]), std::abs(B(0, 1) - col[2]),
                     std::abs(B(0, 2) - col[3]), std::abs(B(1, 2) - col[4])});
  };
  std::vector<double> row(W.data(), W.data() + W.cols());
  for (Eigen::Index i = 0; i < nv; ++i) {
    EXPECT_LT(traceless(M[static_cast<size_t>(i)], &row[static_cast<size_t>(nv + nt + 5 * i)]), 2e-5) << "vertex " << i;
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(row[static_cast<size_t>(nv + nt + 5 * nv + 3 * i + c)], w[static_cast<size_t>(i)](c), 2e-5)
          << "vertex " << i;
  }
  for (Eigen::Index t = 0; t < nt; ++t)
    EXPECT_LT(traceless(S[static_cast<size_t>(t)], &row[static_cast<size_t>(nv + nt + 8 * nv + 5 * t)]), 2e-5)
        << "face " << t;
}

TEST(Somigliana, ReproducesTheRestPoseForEveryPoissonRatio) {
  // The Somigliana identity applied to f(x) = x: linear precision, on triangle, quad and mixed cages.
  const std::vector<std::pair<Mesh, Eigen::MatrixXd>> cases = {
      {octahedron_cage(), (Eigen::MatrixXd(3, 3) << 0.1, 0.2, 0.3, -0.3, 0.1, -0.2, 0.05, -0.4, 0.1).finished()},
      {cube_cage(), (Eigen::MatrixXd(3, 3) << 0.5, 0.5, 0.5, 0.1, 0.8, 0.3, 0.9, 0.2, 0.95).finished()},
      {mixed_cube(), (Eigen::MatrixXd(3, 3) << 0.5, 0.5, 0.9, 0.2, 0.3, 0.4, 0.7, 0.6, 0.05).finished()},
      {l_prism_cage(), l_prism_points()}};
  for (const auto& [cage, P] : cases)
    for (double nu : kRatios) {
      BindOptions options;
      options.poisson_ratio = nu;
      const CageBinding binding = bind_cage(P, cage, CoordMethod::Somigliana, options);
      EXPECT_EQ(binding.outside_count, 0) << cage.path;
      EXPECT_LT(max_abs(exact(binding, cage.V) - P), 1e-10) << cage.path << " nu " << nu;
    }
}

TEST(Somigliana, CorotatedDeformationIsExactForSimilarities) {
  const Mesh cage = l_prism_cage();
  const Eigen::MatrixXd P = l_prism_points();
  for (double nu : kRatios)
    for (double scale : {1.0, 0.6, 2.5}) {
      BindOptions options;
      options.poisson_ratio = nu;
      const CageBinding binding = bind_cage(P, cage, CoordMethod::Somigliana, options);
      EXPECT_LT(max_abs(exact(binding, similarity(cage.V, scale)) - similarity(P, scale)), 1e-9 * scale)
          << "nu " << nu << " scale " << scale;
    }
}

TEST(Somigliana, ScalarPartIsGreenCoordinates) {
  // The identity's scalar double- and single-layer parts are exactly phi and psi of Green coordinates.
  const Mesh cage = l_prism_cage();
  const Eigen::MatrixXi T = triangulate(cage.F);
  const Eigen::MatrixXd P = l_prism_points();
  const Eigen::MatrixXd S = somigliana_coordinates_3d(P, cage.V, T);
  const Eigen::MatrixXd G = green_coordinates_3d_reference(P, cage.V, T);
  EXPECT_LT(max_abs(S.leftCols(G.cols()) - G), 1e-12);
  EXPECT_EQ(S.cols(), somigliana_columns(cage.V.rows(), T.rows()));
  // The matrix parts are what makes it differ from Green coordinates: not zero.
  EXPECT_GT(max_abs(S.rightCols(S.cols() - G.cols())), 1e-2);
}

TEST(Somigliana, PoissonRatioChangesOnlyTheControls) {
  // A non-similar pose (one end stretched and twisted): nu changes the result, and setting it on a bound
  // binding gives what a bind with that nu gives, from the same W.
  const Mesh cage = l_prism_cage();
  const Eigen::MatrixXd P = l_prism_points();
  Eigen::MatrixXd posed = cage.V;
  for (Eigen::Index i = 0; i < posed.rows(); ++i)
    if (posed(i, 0) > 1.5) posed.row(i) += Eigen::RowVector3d(0.6, 0.1 * posed(i, 2), -0.2 * posed(i, 1));
  CageBinding binding = bind_cage(P, cage, CoordMethod::Somigliana);
  EXPECT_EQ(binding.poisson_ratio, 0.3);
  const Eigen::MatrixXd at_default = binding.deform(posed);
  binding.poisson_ratio = 0.0;
  const Eigen::MatrixXd at_zero = binding.deform(posed);
  BindOptions options;
  options.poisson_ratio = 0.0;
  const CageBinding rebound = bind_cage(P, cage, CoordMethod::Somigliana, options);
  EXPECT_LT(max_abs(rebound.deform(posed) - at_zero), 1e-12);
  EXPECT_GT(max_abs(at_default - at_zero), 1e-3) << "the Poisson ratio must matter for a stretch";
  EXPECT_TRUE(at_default.allFinite() && at_zero.allFinite());
}

TEST(Somigliana, FastPathMatchesReferenceInsideNearAndOutside) {
  const Mesh cage = l_prism_cage();
  const Eigen::MatrixXi T = triangulate(cage.F);
  const double diag = bbox_diagonal(cage.V);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < l_prism_points().rows(); ++i) pts.push_back(l_prism_points().row(i).transpose());
  // Near the surface, both sides: a face interior (top cap), an edge (x = 2, y = 0) and a vertex (1, 1, 1).
  const Eigen::Vector3d on_face(0.4, 0.3, 1.0), on_edge(2.0, 0.0, 0.45), on_vertex(1.0, 1.0, 1.0);
  const Eigen::Vector3d out_face(0, 0, 1), out_edge = Eigen::Vector3d(1, -1, 0).normalized(),
                        out_vertex = Eigen::Vector3d(1, 1, 1).normalized();
  for (double eps : {1e-8, 1e-6, 1e-5, 1e-4})
    for (double side : {-1.0, 1.0}) {
      pts.push_back(on_face + side * eps * diag * out_face);
      pts.push_back(on_edge + side * eps * diag * out_edge);
      pts.push_back(on_vertex - side * eps * diag * out_vertex);  // the corner (1,1,1) is reflex: -out is outside
    }
  // Outside: near and far.
  pts.push_back(Eigen::Vector3d(2.5, 0.5, 0.5));
  pts.push_back(Eigen::Vector3d(1.5, 1.5, 0.5));  // in the L's notch
  pts.push_back(Eigen::Vector3d(-3, 4, 6));
  Eigen::MatrixXd P(static_cast<Eigen::Index>(pts.size()), 3);
  for (size_t i = 0; i < pts.size(); ++i) P.row(static_cast<Eigen::Index>(i)) = pts[i].transpose();
  int out_fast = 0, out_ref = 0, out_sse = 0;
  const Eigen::MatrixXd F = somigliana_coordinates_3d(P, cage.V, T, &out_fast, 2);
  const Eigen::MatrixXd R = somigliana_coordinates_3d_reference(P, cage.V, T, &out_ref);
  set_simd_baseline_only(true);  // the 2-lane SSE2 kernel, as on CPUs without AVX2
  const Eigen::MatrixXd F_sse = somigliana_coordinates_3d(P, cage.V, T, &out_sse, 2);
  set_simd_baseline_only(false);
  EXPECT_EQ(out_fast, out_ref);
  EXPECT_EQ(out_sse, out_ref);
  // The far points and the outward points 1e-5 and 1e-4 diagonals out; closer ones are evaluated from
  // inside (the near-cage band) and count as inside.
  EXPECT_EQ(out_ref, 3 + 2 * 3);
  ASSERT_TRUE(F.allFinite());
  ASSERT_TRUE(F_sse.allFinite());
  for (Eigen::Index r = 0; r < P.rows(); ++r) {
    const double scale = std::max(1.0, R.row(r).cwiseAbs().maxCoeff());
    EXPECT_LT((F.row(r) - R.row(r)).cwiseAbs().maxCoeff(), 1e-9 * scale) << "point " << P.row(r);
    EXPECT_LT((F_sse.row(r) - R.row(r)).cwiseAbs().maxCoeff(), 1e-9 * scale) << "SSE, point " << P.row(r);
  }
  // bind_cage's WeightMatrix (built block by block with its float copy) holds the same numbers.
  const CageBinding binding = bind_cage(P, cage, CoordMethod::Somigliana);
  EXPECT_EQ(binding.W.dense(), F);
  EXPECT_EQ(binding.outside_count, out_fast);
  // Linear precision holds at all of them (the exterior extension is affine), for every nu.
  for (double nu : kRatios) {
    const Eigen::MatrixXd D =
        WeightMatrix::from_dense(F).apply_exact(somigliana_controls_3d(cage.V, T, cage.V, nu));
    EXPECT_LT(max_abs(D - P), 1e-8 * diag) << "nu " << nu;
    EXPECT_LT(max_abs(exact(binding, similarity(cage.V, 1.7)) - similarity(P, 1.7)), 1e-8 * diag);
  }
}

TEST(Somigliana, FiniteAndContinuousAtTheCage) {
  // Points exactly on cage vertices, edges and faces, and a random cloud in and around the cube, posed
  // non-rigidly: finite everywhere, and (like Green coordinates, not interpolating) continuous across
  // the surface: on-cage points land where points 1e-7 inside and outside of them land (within 1e-4: the
  // near-cage band moves points 2e-6 diagonals inside and corrects the affine part exactly, the rest to
  // first order).
  const Mesh cage = cube_cage();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.2, 1.2);
  const Eigen::MatrixXd on = (Eigen::MatrixXd(4, 3) << 1, 1, 1, 0.5, 0, 0, 0.5, 0.5, 1, 1, 0.3, 0.7).finished();
  const Eigen::MatrixXd out_dir = (Eigen::MatrixXd(4, 3) << 1, 1, 1, 0, -1, -1, 0, 0, 1, 1, 0, 0).finished();
  Eigen::MatrixXd P(200 + 3 * 4, 3);
  for (int i = 0; i < 200; ++i) P.row(i) << u(rng), u(rng), u(rng);
  for (int k = 0; k < 4; ++k) {
    const Eigen::RowVector3d d = out_dir.row(k).normalized();
    P.row(200 + k) = on.row(k);
    P.row(204 + k) = on.row(k) - 1e-7 * d;
    P.row(208 + k) = on.row(k) + 1e-7 * d;
  }
  const CageBinding binding = bind_cage(P, cage, CoordMethod::Somigliana);
  Eigen::MatrixXd posed = cage.V;
  posed.row(6) += Eigen::RowVector3d(0.4, 0.3, 0.5);
  posed.row(0) += Eigen::RowVector3d(-0.1, 0.2, 0.0);
  for (double nu : kRatios) {
    const Eigen::MatrixXd D = binding.W.apply_exact(binding.controls(posed, nu));
    ASSERT_TRUE(D.allFinite()) << "nu " << nu;
    for (int k = 0; k < 4; ++k) {
      EXPECT_LT((D.row(200 + k) - D.row(204 + k)).norm(), 1e-4) << "point " << on.row(k) << " nu " << nu;
      EXPECT_LT((D.row(200 + k) - D.row(208 + k)).norm(), 1e-4) << "point " << on.row(k) << " nu " << nu;
    }
  }
}

TEST(Somigliana, BadInputIsRejectedWithOneLine) {
  const Mesh cube = cube_cage();
  const Eigen::MatrixXd P = (Eigen::MatrixXd(1, 3) << 0.5, 0.5, 0.5).finished();
  for (double nu : {0.5, 0.7, -1.0, std::nan("")}) {
    BindOptions options;
    options.poisson_ratio = nu;
    const std::string e = cw_test::error_of([&] { bind_cage(P, cube, CoordMethod::Somigliana, options); });
    EXPECT_NE(e.find("Poisson ratio"), std::string::npos) << e;
  }
  CageBinding binding = bind_cage(P, cube, CoordMethod::Somigliana);
  binding.poisson_ratio = 0.5;
  EXPECT_NE(cw_test::error_of([&] { binding.controls(cube.V); }).find("Poisson ratio"), std::string::npos);
  const std::string planar =
      cw_test::error_of([&] { bind_cage(P, cw_test::l_polygon_cage(), CoordMethod::Somigliana); });
  EXPECT_NE(planar.find("somig needs a closed 3D"), std::string::npos) << planar;
  Mesh flat = cube;
  flat.V.row(6) = flat.V.row(5);  // collapses triangles of two faces
  const std::string degenerate = cw_test::error_of([&] { bind_cage(P, flat, CoordMethod::Somigliana); });
  EXPECT_FALSE(degenerate.empty());
  EXPECT_EQ(parse_coord_method("somig"), CoordMethod::Somigliana);
  EXPECT_EQ(coord_method_name(CoordMethod::Somigliana), "somig");
}

TEST(Somigliana, ProgressAndCancel) {
  const Mesh cube = cube_cage();
  Eigen::MatrixXd P = Eigen::MatrixXd::Constant(500, 3, 0.5);
  std::vector<double> seen;
  bind_cage(P, cube, CoordMethod::Somigliana, {}, [&](double p) { return seen.push_back(p), true; });
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.back(), 1.0);
  EXPECT_THROW(bind_cage(P, cube, CoordMethod::Somigliana, {}, [](double) { return false; }), Error);
}
