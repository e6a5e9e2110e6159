// Green coordinates (Lipman, Levin, Cohen-Or 2008): closed forms against quadrature of the defining
// integrals, reproduction of the identity, shape preservation under similarities (2D and 3D, convex and
// non-convex cages), exterior extension, top-K on the vertex columns only, bad input, and the SIMD
// kernel (SSE2 and AVX2) against the plain scalar reference, inside and within 1e-4 of the surface.
#include <gtest/gtest.h>

#include "tests/test_meshes.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>

#include "core/coordinates/barycentric_coordinates.h"
#include "core/geometry/cage_2d.h"
#include "core/coordinates/cage_binding.h"
#include "core/base/error.h"
#include "core/coordinates/green_coordinates.h"
#include "core/weights/weight_matrix.h"  // set_simd_baseline_only

using namespace cw;
using cw_test::cube_cage;
using cw_test::l_prism_cage;
using cw_test::uv_sphere;

namespace {

constexpr double kPi = 3.14159265358979323846;




Eigen::MatrixXd face_normals(const Eigen::MatrixXd& V, const Eigen::MatrixXi& T) {
  Eigen::MatrixXd N(T.rows(), 3);
  for (Eigen::Index j = 0; j < T.rows(); ++j) {
    const Eigen::Vector3d a = V.row(T(j, 0)), b = V.row(T(j, 1)), c = V.row(T(j, 2));
    N.row(j) = (b - a).cross(c - a).normalized().transpose();
  }
  return N;
}

// A similarity: rotation about an oblique axis, uniform scale, translation.
Eigen::MatrixXd similarity(const Eigen::MatrixXd& X, double scale, bool planar) {
  const Eigen::Matrix3d R = planar ? Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix()
                                   : Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, 2, -0.5).normalized()).toRotationMatrix();
  const Eigen::RowVector3d t(0.3, -1.2, planar ? 0.0 : 2.5);
  return ((scale * X * R.transpose()).rowwise() + t).eval();
}

}  // namespace

TEST(Green3D, ClosedFormsMatchQuadratureOfTheDefiningIntegrals) {
  // psi_j = int_t 1/(4 pi r), phi_k = int_t Gamma_k (xi - eta).n / (4 pi r^3) on one triangle of the cube.
  const Mesh cube = cube_cage();
  const Eigen::MatrixXi T = triangulate(cube.F);
  const Eigen::Vector3d eta(0.3, 0.4, 0.6);
  const Eigen::MatrixXd W = green_coordinates_3d(eta.transpose(), cube.V, T, nullptr, false, 1);
  for (Eigen::Index j = 0; j < 2; ++j) {  // both triangles of the bottom face
    const Eigen::Vector3d a = cube.V.row(T(j, 0)), b = cube.V.row(T(j, 1)), c = cube.V.row(T(j, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    const double area = 0.5 * (b - a).cross(c - a).norm();
    const int steps = 300;
    double psi = 0;
    Eigen::Vector3d phi = Eigen::Vector3d::Zero();
    for (int i = 0; i < steps; ++i)
      for (int k = 0; k < steps - i; ++k)
        for (int up = 0; up < 2; ++up) {
          if (up && k == steps - i - 1) continue;
          const double u = (i + (up ? 2.0 : 1.0) / 3) / steps, v = (k + (up ? 2.0 : 1.0) / 3) / steps;
          const Eigen::Vector3d x = a + u * (b - a) + v * (c - a);
          const double r = (x - eta).norm(), dA = area / (double(steps) * steps);
          psi += dA / (4 * kPi * r);
          const double dG = (x - eta).dot(n) / (4 * kPi * r * r * r) * dA;
          phi += Eigen::Vector3d(1 - u - v, u, v) * dG;
        }
    EXPECT_NEAR(W(0, 8 + j), psi, 1e-5 * psi);
    // This triangle's share of each vertex weight (all other faces contribute too, so recompute alone).
    Eigen::MatrixXi one = T.row(j);
    const Eigen::MatrixXd Wj = green_coordinates_3d(eta.transpose(), cube.V, one, nullptr, false, 1);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(Wj(0, T(j, k)), phi(k), 1e-5) << "vertex " << k;
  }
}

TEST(Green3D, ReproducesIdentityAndPartitionOfUnityInside) {
  for (const Mesh& cage : {cube_cage(), l_prism_cage()}) {
    const Eigen::MatrixXi T = triangulate(cage.F);
    Eigen::MatrixXd P(5, 3);
    P << 0.3, 0.4, 0.6, 0.5, 0.5, 0.5, 0.9, 0.1, 0.2, 0.05, 0.95, 0.5, 0.5, 0.5, 0.01;
    int outside = -1;
    const Eigen::MatrixXd W = green_coordinates_3d(P, cage.V, T, &outside);
    EXPECT_EQ(outside, 0) << cage.path;
    Eigen::MatrixXd C(W.cols(), 3);
    C << cage.V, face_normals(cage.V, T);
    const Eigen::MatrixXd X = W * C;
    for (Eigen::Index i = 0; i < P.rows(); ++i) {
      EXPECT_NEAR(W.row(i).head(cage.V.rows()).sum(), 1.0, 1e-10) << cage.path;
      EXPECT_LT((X.row(i) - P.row(i)).norm(), 1e-10) << cage.path << " point " << i;
    }
  }
}

TEST(Green3D, SimilarityOfTheCageMovesTheMeshBySameSimilarity) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(0.02, 0.98);
  for (const Mesh& cage : {cube_cage(), l_prism_cage()}) {
    Eigen::MatrixXd P(60, 3);
    for (Eigen::Index i = 0; i < P.rows(); ++i) {
      P.row(i) << U(rng), U(rng), U(rng);
      if (cage.path == "l_prism.obj" && i % 2) P(i, 0) += 1.0;  // also the arm x in [1,2], y in [0,1]
    }
    const CageBinding binding = bind_cage(P, cage, CoordMethod::Green);
    EXPECT_EQ(binding.W.cols(), cage.V.rows() + binding.cage_triangles.rows());
    const Eigen::MatrixXd posed = similarity(cage.V, 1.7, false);
    const Eigen::MatrixXd expected = similarity(P, 1.7, false);
    const Eigen::MatrixXd X = binding.W.apply_exact(binding.controls(posed));
    EXPECT_LT((X - expected).cwiseAbs().maxCoeff(), 1e-6) << cage.path;
    // The float fast path agrees to its documented precision.
    EXPECT_LT((binding.deform(posed) - expected).cwiseAbs().maxCoeff(), 1e-5 * 4) << cage.path;
  }
}

TEST(Green3D, StretchFactorIsTheScaleOfASimilarity) {
  const Mesh cube = cube_cage();
  const Eigen::MatrixXi T = triangulate(cube.F);
  const Eigen::MatrixXd C = green_face_controls_3d(cube.V, T, similarity(cube.V, 2.5, false));
  for (Eigen::Index j = 0; j < C.rows(); ++j) EXPECT_NEAR(C.row(j).norm(), 2.5, 1e-12);
  // A non-conformal stretch of one axis changes s_j only for faces whose plane contains that axis.
  Eigen::MatrixXd stretched = cube.V;
  stretched.col(0) *= 3;
  const Eigen::MatrixXd S = green_face_controls_3d(cube.V, T, stretched);
  // Bottom triangle (0,3,2): u=(0,1,0), v=(1,1,0) -> u'=(0,1,0), v'=(3,1,0): numerator 2 - 2 + 10 = 10.
  EXPECT_NEAR(S.row(0).norm(), std::sqrt(10.0) / (std::sqrt(8.0) * 0.5), 1e-12);
}

TEST(Green3D, ExteriorPointsAreDetectedAndExtendedThroughTheNearestFace) {
  const Mesh cube = cube_cage();
  Eigen::MatrixXd P(4, 3);
  P << 1.3, 0.5, 0.5, 0.5, -0.2, 0.4, 0.5, 0.5, 0.5, 2, 2, 2;
  const CageBinding plain = [&] {
    CageBinding b;
    b.W = WeightMatrix::from_dense(green_coordinates_3d(P, cube.V, triangulate(cube.F), &b.outside_count, false));
    return b;
  }();
  EXPECT_EQ(plain.outside_count, 3);
  // Without the extension the outside points collapse (sum phi ~ 0).
  EXPECT_NEAR(plain.W.dense().row(0).head(8).sum(), 0.0, 1e-10);
  const CageBinding binding = bind_cage(P, cube, CoordMethod::Green);
  EXPECT_EQ(binding.outside_count, 3);
  const Eigen::MatrixXd posed = similarity(cube.V, 0.8, false);
  const Eigen::MatrixXd X = binding.W.apply_exact(binding.controls(posed));
  EXPECT_LT((X - similarity(P, 0.8, false)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((binding.W.apply_exact(binding.controls(cube.V)) - P).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(Green3D, BendingTheCageMovesPointsSmoothly) {
  // Moving one cage vertex moves nearby points more than far points, and the result stays finite.
  const Mesh cube = cube_cage();
  Eigen::MatrixXd P(2, 3);
  P << 0.9, 0.9, 0.9, 0.1, 0.1, 0.1;
  const CageBinding binding = bind_cage(P, cube, CoordMethod::Green);
  Eigen::MatrixXd posed = cube.V;
  posed.row(6) += Eigen::RowVector3d(0.3, 0.3, 0.3);
  const Eigen::MatrixXd X = binding.W.apply_exact(binding.controls(posed));
  ASSERT_TRUE(X.allFinite());
  EXPECT_GT((X.row(0) - P.row(0)).norm(), 3 * (X.row(1) - P.row(1)).norm());
}

TEST(Green3D, TopKRenormalisesOnlyVertexColumns) {
  const Mesh cube = cube_cage();
  Eigen::MatrixXd P(3, 3);
  P << 0.3, 0.4, 0.6, 0.5, 0.5, 0.5, 0.9, 0.1, 0.2;
  const CageBinding binding = bind_cage(P, cube, CoordMethod::Green);
  const WeightMatrix K = binding.W.top_k(12, true, cube.V.rows());
  const Eigen::MatrixXd D = K.to_dense();
  for (Eigen::Index i = 0; i < D.rows(); ++i) EXPECT_NEAR(D.row(i).head(8).sum(), 1.0, 1e-9);
}

TEST(Green2D, ClosedFormsMatchQuadratureAndReproduceIdentity) {
  const Mesh L = cw_test::l_polygon_cage();
  const Cage2D cage = make_cage_2d(L);
  Eigen::MatrixXd P(4, 2);
  P << 0.5, 0.5, 1.5, 0.6, 0.4, 1.7, 0.99, 0.99;
  const Eigen::MatrixXd W = green_coordinates_2d(P, cage, nullptr, false, 1);
  const int nv = 6;
  // Quadrature of psi_j = -(1/2pi) int log r and phi = (1/2pi) int Gamma (xi-eta).n / r^2 for point 0.
  for (int j = 0; j < 6; ++j) {
    const Eigen::Vector2d a = cage.P.row(cage.loop[j]), b = cage.P.row(cage.loop[(j + 1) % 6]);
    const double len = (b - a).norm();
    const Eigen::Vector2d n((b - a).y() / len, -(b - a).x() / len);
    const Eigen::Vector2d eta = P.row(0);
    const int steps = 20000;
    double psi = 0;
    for (int i = 0; i < steps; ++i) {
      const Eigen::Vector2d x = a + (i + 0.5) / steps * (b - a);
      psi += -len / steps * std::log((x - eta).norm()) / (2 * kPi);
    }
    EXPECT_NEAR(W(0, nv + j), psi, 1e-7) << "edge " << j;
  }
  Eigen::MatrixXd C(12, 3);
  C.topRows(6) = L.V;
  C.bottomRows(6) = green_edge_controls_2d(L.V, cage.loop, L.V);
  const Eigen::MatrixXd X = W * C;
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    EXPECT_NEAR(W.row(i).head(nv).sum(), 1.0, 1e-12);
    EXPECT_LT((X.row(i).head(2) - P.row(i)).norm(), 1e-12);
  }
}

TEST(Green2D, SimilarityPreservedThroughBindCageIncludingOutsidePoints) {
  const Mesh L = cw_test::l_polygon_cage();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(0.01, 0.99);
  Eigen::MatrixXd P(41, 3);
  for (Eigen::Index i = 0; i < 40; ++i) P.row(i) << U(rng) + (i % 3 == 1 ? 1 : 0), U(rng) + (i % 3 == 2 ? 1 : 0), 0.0;
  P.row(40) << 1.5, 1.5, 0;  // outside: in the notch of the L
  const CageBinding binding = bind_cage(P, L, CoordMethod::Green);
  EXPECT_EQ(binding.outside_count, 1);
  EXPECT_EQ(binding.W.cols(), 12);
  const Eigen::MatrixXd posed = similarity(L.V, 0.6, true);
  const Eigen::MatrixXd X = binding.W.apply_exact(binding.controls(posed));
  EXPECT_LT((X - similarity(P, 0.6, true)).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(Green2D, ClockwisePolygonGivesTheSameDeformation) {
  Mesh L = cw_test::l_polygon_cage();
  Mesh R = L;
  std::reverse(R.F[0].begin(), R.F[0].end());
  Eigen::MatrixXd P(2, 3);
  P << 0.5, 0.5, 0, 1.5, 0.5, 0;
  Eigen::MatrixXd posed = L.V;
  posed.row(2) += Eigen::RowVector3d(0.4, 0.2, 0);
  const CageBinding a = bind_cage(P, L, CoordMethod::Green), b = bind_cage(P, R, CoordMethod::Green);
  EXPECT_LT((a.W.apply_exact(a.controls(posed)) - b.W.apply_exact(b.controls(posed))).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(GreenBadInput, ZeroAreaFaceAndSelfIntersectingPolygonAreRejected) {
  Mesh cube = cube_cage();
  cube.V.row(2) = cube.V.row(1);  // face (1,2,6,5) and (0,3,2,1) now contain a repeated point
  Eigen::MatrixXd P(1, 3);
  P << 0.5, 0.5, 0.5;
  try {
    bind_cage(P, cube, CoordMethod::Green);
    FAIL() << "expected cw::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cube.obj"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("zero area"), std::string::npos) << e.what();
  }
  Mesh bowtie;
  bowtie.V.resize(4, 3);
  bowtie.V << 0, 0, 0, 1, 1, 0, 1, 0, 0, 0, 1, 0;
  bowtie.F = {{0, 1, 2, 3}};
  bowtie.path = "bowtie.obj";
  try {
    bind_cage(P, bowtie, CoordMethod::Green);
    FAIL() << "expected cw::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bowtie.obj"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("intersect"), std::string::npos) << e.what();
  }
}

TEST(Green3D, ProgressReachesOneAndCancellationThrows) {
  const Mesh cube = cube_cage();
  Eigen::MatrixXd P = Eigen::MatrixXd::Constant(500, 3, 0.5);
  for (Eigen::Index i = 0; i < P.rows(); ++i) P(i, 0) = 0.1 + 0.8 * static_cast<double>(i) / P.rows();
  std::vector<double> seen;
  bind_cage(P, cube, CoordMethod::Green, {}, [&](double p) { return seen.push_back(p), true; });
  ASSERT_FALSE(seen.empty());
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_DOUBLE_EQ(seen.back(), 1.0);
  try {
    bind_cage(P, cube, CoordMethod::Green, {}, [](double) { return false; });
    FAIL() << "expected cancellation";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cancelled"), std::string::npos);
  }
}

namespace {

// `count` random points inside `cage` (rejection sampling in the bounding box: the reference's sum of
// phi, the winding number, above 3/4) plus 3 x `count` points within 1e-4 of its surface on both sides:
// above random points of random faces, next to random edge points and next to vertices, at distances
// 1e-8 .. 1e-4 of the bounding-box diagonal.
Eigen::MatrixXd interior_and_near_surface_points(const Mesh& cage, const Eigen::MatrixXi& T, int count,
                                                 std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0, 1);
  const Eigen::RowVector3d lo = cage.V.colwise().minCoeff(), hi = cage.V.colwise().maxCoeff();
  const double diag = (hi - lo).norm();
  auto distance = [&] { return diag * std::pow(10.0, -8 + 4 * U(rng)); };  // 1e-8 .. 1e-4 of diag
  auto sign = [&] { return U(rng) < 0.5 ? -1.0 : 1.0; };
  std::vector<Eigen::RowVector3d> points;
  while (static_cast<int>(points.size()) < count) {
    const Eigen::RowVector3d p = lo.array() + (hi - lo).array() * Eigen::RowVector3d(U(rng), U(rng), U(rng)).array();
    const Eigen::MatrixXd W = green_coordinates_3d_reference(p, cage.V, T, nullptr, false);
    if (W.row(0).head(cage.V.rows()).sum() > 0.75) points.push_back(p);  // winding number 1 (inside)
  }
  for (int i = 0; i < count; ++i) {
    const Eigen::Index t = static_cast<Eigen::Index>(U(rng) * T.rows()) % T.rows();
    const Eigen::RowVector3d a = cage.V.row(T(t, 0)), b = cage.V.row(T(t, 1)), c = cage.V.row(T(t, 2));
    const Eigen::RowVector3d n = (b - a).cross(c - a).normalized();
    double u = U(rng), v = U(rng);
    if (u + v > 1) u = 1 - u, v = 1 - v;
    points.push_back(a + u * (b - a) + v * (c - a) + sign() * distance() * n);  // above / below a face
    const Eigen::RowVector3d off = Eigen::RowVector3d(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5).normalized();
    points.push_back(a + U(rng) * (b - a) + distance() * off);  // next to an edge
    points.push_back(a + distance() * off);                     // next to a vertex
  }
  Eigen::MatrixXd P(static_cast<Eigen::Index>(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i) P.row(static_cast<Eigen::Index>(i)) = points[i];
  return P;
}

struct SimdBaseline {  // forces the SSE2 kernels for its lifetime
  explicit SimdBaseline(bool on) { set_simd_baseline_only(on); }
  ~SimdBaseline() { set_simd_baseline_only(false); }
};

}  // namespace

TEST(Green3D, FastKernelMatchesScalarReferenceInsideAndNearTheSurface) {
  // The fast kernel (double SIMD, polynomial atan2 / log) evaluates the reference's closed forms, so they
  // agree to rounding as amplified by the conditioning of the coordinates: near the surface they vary on
  // the scale of the distance `dist` to it (the solid angle jumps across an edge), so a rounding of the
  // inputs (~1e-16 of the cage size) moves them by ~1e-16 diag / dist. Entrywise, relative to
  // max(1, |W_ref|): |W_fast - W_ref| <= 2e-13 + 2e-15 diag / dist (measured: at most 6% of that; the
  // SSE2 kernel, without FMA, is within 4e-14 everywhere; a 6-term atan series already fails). With and
  // without the exterior extension (points just outside take it), on a non-convex cage at the origin and
  // on a sphere far from it (with SIMD padding in every loop).
  Mesh sphere = uv_sphere(8, 11, 1.0);  // 79 vertices, 231 edges, 154 faces: none a multiple of 4
  sphere.V.rowwise() += Eigen::RowVector3d(30, -20, 50);
  std::mt19937 rng(11);
  for (const Mesh& cage : {l_prism_cage(), sphere}) {
    const Eigen::MatrixXi T = triangulate(cage.F);
    const Eigen::MatrixXd P = interior_and_near_surface_points(cage, T, 60, rng);
    const double diag = (cage.V.colwise().maxCoeff() - cage.V.colwise().minCoeff()).norm();
    Eigen::VectorXd tolerance(P.rows());
    for (Eigen::Index i = 0; i < P.rows(); ++i) {
      double dist = std::numeric_limits<double>::infinity();
      for (Eigen::Index t = 0; t < T.rows(); ++t) {
        const Eigen::Vector3d a = cage.V.row(T(t, 0)), b = cage.V.row(T(t, 1)), c = cage.V.row(T(t, 2));
        const Eigen::Vector3d p = P.row(i).transpose(), bc = closest_point_triangle_barycentric(p, a, b, c);
        dist = std::min(dist, (bc(0) * a + bc(1) * b + bc(2) * c - p).norm());
      }
      tolerance(i) = 2e-13 + 2e-15 * diag / dist;
    }
    for (bool extend : {false, true}) {
      int outside_ref = -1;
      const Eigen::MatrixXd R = green_coordinates_3d_reference(P, cage.V, T, &outside_ref, extend);
      ASSERT_TRUE(R.allFinite()) << cage.path;
      EXPECT_GT(outside_ref, 0) << cage.path;  // some near-surface points are outside
      for (bool baseline : {true, false}) {
        const SimdBaseline mode(baseline);
        int outside = -1;
        const Eigen::MatrixXd W = green_coordinates_3d(P, cage.V, T, &outside, extend, 2);
        EXPECT_EQ(outside, outside_ref) << cage.path;
        const Eigen::ArrayXXd scaled = (W - R).array().abs() / R.array().abs().max(1.0);
        for (Eigen::Index i = 0; i < P.rows(); ++i) {
          Eigen::Index col = 0;
          const double worst = scaled.row(i).maxCoeff(&col);
          EXPECT_LE(worst, tolerance(i)) << cage.path << (baseline ? " SSE2" : " default SIMD") << " extend "
                                         << extend << ": point " << i << " (" << P.row(i) << ") column " << col
                                         << " fast " << W(i, col) << " reference " << R(i, col);
        }
      }
    }
  }
}

TEST(Green3D, ThreadCountDoesNotChangeTheResult) {
  // Rows are computed independently and written in chunks; 1 and 3 threads, a point count that is not a
  // multiple of the chunk size, give the same matrix bit for bit.
  const Mesh cage = l_prism_cage();
  const Eigen::MatrixXi T = triangulate(cage.F);
  std::mt19937 rng(5);
  const Eigen::MatrixXd P = interior_and_near_surface_points(cage, T, 45, rng);
  const Eigen::MatrixXd A = green_coordinates_3d(P, cage.V, T, nullptr, true, 1);
  const Eigen::MatrixXd B = green_coordinates_3d(P, cage.V, T, nullptr, true, 3);
  EXPECT_EQ((A - B).cwiseAbs().maxCoeff(), 0.0);
}
