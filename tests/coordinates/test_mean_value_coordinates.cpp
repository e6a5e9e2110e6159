// Mean value coordinates: partition of unity, linear reproduction (inside, on and near the cage,
// outside), interpolation at vertices / edges / faces, agreement of the fast path with the reference
// transcription and with direct numerical integration of the defining sphere integral.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>

#include <cmath>
#include <random>

#include "core/coordinates/cage_binding.h"
#include "core/base/error.h"
#include "core/coordinates/mean_value_coordinates.h"
#include "core/geometry/mesh.h"
#include "core/weights/weight_matrix.h"
#include "core/geometry/winding_number.h"

namespace {

using Eigen::MatrixXd;
using Eigen::MatrixXi;
using Eigen::Vector3d;

struct Cage {
  MatrixXd V;
  MatrixXi T;
  double diag() const { return cw::bbox_diagonal(V); }
};

// Axis-aligned box [lo, hi], quads triangulated by cw::triangulate, outward.
Cage box_cage(const Vector3d& lo, const Vector3d& hi) {
  Cage c;
  c.V.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    c.V.row(i) << ((i & 1) ? hi.x() : lo.x()), ((i & 2) ? hi.y() : lo.y()), ((i & 4) ? hi.z() : lo.z());
  const cw::Polygons quads = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  c.T = cw::triangulate(quads);
  return c;
}

// Prism over the L-shaped polygon (0,0)-(2,0)-(2,1)-(1,1)-(1,2)-(0,2), z in [0, 1]: non-convex.
Cage l_cage() {
  const double xy[6][2] = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  Cage c;
  c.V.resize(12, 3);
  for (int i = 0; i < 6; ++i) {
    c.V.row(i) << xy[i][0], xy[i][1], 0.0;
    c.V.row(i + 6) << xy[i][0], xy[i][1], 1.0;
  }
  std::vector<std::array<int, 3>> tris;
  const int cap[4][3] = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 5}};  // CCW seen from +z
  for (const auto& t : cap) {
    tris.push_back({t[0] + 6, t[1] + 6, t[2] + 6});  // top, normal +z
    tris.push_back({t[0], t[2], t[1]});              // bottom, normal -z
  }
  for (int i = 0; i < 6; ++i) {
    const int j = (i + 1) % 6;
    tris.push_back({i, j, j + 6});
    tris.push_back({i, j + 6, i + 6});
  }
  c.T.resize(static_cast<int>(tris.size()), 3);
  for (size_t t = 0; t < tris.size(); ++t) c.T.row(static_cast<int>(t)) << tris[t][0], tris[t][1], tris[t][2];
  return c;
}

// Star-shaped (about the origin) bumpy sphere: radius r(dir) = 1 + 0.35 sin(3 phi) sin(2 theta).
double star_radius(const Vector3d& dir) {
  const double theta = std::acos(std::clamp(dir.z(), -1.0, 1.0)), phi = std::atan2(dir.y(), dir.x());
  return 1.0 + 0.35 * std::sin(3 * phi) * std::sin(2 * theta);
}
Cage star_cage(int rings = 8, int segments = 12) {
  Cage c;
  c.V.resize(2 + (rings - 1) * segments, 3);
  c.V.row(0) << 0, 0, star_radius(Vector3d(0, 0, 1));
  c.V.row(1) << 0, 0, -star_radius(Vector3d(0, 0, -1));
  for (int r = 1; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const double theta = M_PI * r / rings, phi = 2 * M_PI * s / segments;
      const Vector3d dir(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
      c.V.row(2 + (r - 1) * segments + s) = star_radius(dir) * dir.transpose();
    }
  auto id = [&](int r, int s) { return 2 + (r - 1) * segments + (s % segments); };
  std::vector<std::array<int, 3>> tris;
  for (int s = 0; s < segments; ++s) {
    tris.push_back({0, id(1, s), id(1, s + 1)});
    tris.push_back({1, id(rings - 1, s + 1), id(rings - 1, s)});
    for (int r = 1; r + 1 < rings; ++r) {
      tris.push_back({id(r, s), id(r + 1, s), id(r + 1, s + 1)});
      tris.push_back({id(r, s), id(r + 1, s + 1), id(r, s + 1)});
    }
  }
  c.T.resize(static_cast<int>(tris.size()), 3);
  for (size_t t = 0; t < tris.size(); ++t) c.T.row(static_cast<int>(t)) << tris[t][0], tris[t][1], tris[t][2];
  return c;
}

// Max over points of |W V - P| / diag and max |row sum - 1|.
struct Residual {
  double linear = 0, unity = 0;
};
Residual residual(const MatrixXd& W, const Cage& c, const MatrixXd& P) {
  Residual r;
  r.linear = ((W * c.V - P).rowwise().norm()).maxCoeff() / c.diag();
  r.unity = (W.rowwise().sum().array() - 1.0).abs().maxCoeff();
  return r;
}

void expect_reproduces(const Cage& c, const MatrixXd& P, double tol, const char* what) {
  for (int impl = 0; impl < 2; ++impl) {
    const MatrixXd W = impl == 0 ? cw::mean_value_coordinates(c.V, c.T, P) : cw::mean_value_coordinates_reference(c.V, c.T, P);
    ASSERT_TRUE(W.allFinite()) << what;
    const Residual r = residual(W, c, P);
    EXPECT_LE(r.linear, tol) << what << (impl == 0 ? " (fast)" : " (reference)");
    EXPECT_LE(r.unity, 1e-9) << what << (impl == 0 ? " (fast)" : " (reference)");
  }
}

MatrixXd random_points_in_box(int n, const Vector3d& lo, const Vector3d& hi, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  MatrixXd P(n, 3);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) P(i, k) = lo(k) + (hi(k) - lo(k)) * u(rng);
  return P;
}

bool inside_l(const Vector3d& p) {
  return p.z() > 0 && p.z() < 1 && p.x() > 0 && p.y() > 0 && ((p.x() < 2 && p.y() < 1) || (p.x() < 1 && p.y() < 2));
}

// Points inside the star cage's polyhedron: shrink random directions well below the sampled radius.
MatrixXd star_interior_points(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  MatrixXd P(n, 3);
  for (int i = 0; i < n; ++i) {
    Vector3d d(g(rng), g(rng), g(rng));
    d.normalize();
    P.row(i) = (0.6 * std::cbrt(u(rng)) * (1 - 0.35)) * d.transpose();
  }
  return P;
}

TEST(MeanValueCoordinates, RandomInteriorPointsCube) {
  const Cage c = box_cage(Vector3d(-1, -2, 0.5), Vector3d(3, 1, 2));
  const MatrixXd P = random_points_in_box(300, Vector3d(-0.99, -1.99, 0.51), Vector3d(2.99, 0.99, 1.99), 1);
  expect_reproduces(c, P, 1e-6, "cube interior");
  // MVC are positive inside a convex polyhedron.
  const MatrixXd W = cw::mean_value_coordinates(c.V, c.T, P);
  EXPECT_GT(W.minCoeff(), 0.0);
}

TEST(MeanValueCoordinates, RandomInteriorPointsNonConvexL) {
  const Cage c = l_cage();
  MatrixXd P = random_points_in_box(600, Vector3d(0, 0, 0), Vector3d(2, 2, 1), 2);
  std::vector<int> keep;
  for (int i = 0; i < P.rows(); ++i)
    if (inside_l(P.row(i).transpose())) keep.push_back(i);
  ASSERT_GT(keep.size(), 200u);
  MatrixXd Q(keep.size(), 3);
  for (size_t i = 0; i < keep.size(); ++i) Q.row(i) = P.row(keep[i]);
  expect_reproduces(c, Q, 1e-6, "L interior");
}

TEST(MeanValueCoordinates, RandomInteriorPointsStarShaped) {
  const Cage c = star_cage();
  expect_reproduces(c, star_interior_points(300, 3), 1e-6, "star interior");
}

TEST(MeanValueCoordinates, CubeCenterPositiveAndMatchesReference) {
  // With triangulated quads the weights depend on the diagonals, so they are not all 1/8; they are
  // positive (convex cage) and the fast path agrees with the reference.
  const Cage c = box_cage(Vector3d(0, 0, 0), Vector3d(1, 1, 1));
  const MatrixXd x = Eigen::RowVector3d(0.5, 0.5, 0.5);
  const MatrixXd W = cw::mean_value_coordinates(c.V, c.T, x), R = cw::mean_value_coordinates_reference(c.V, c.T, x);
  EXPECT_GT(W.minCoeff(), 0.0);
  EXPECT_LE((W - R).cwiseAbs().maxCoeff(), 1e-6);
}

// Octahedron: the centre sees 8 congruent triangles, so every vertex weight is exactly 1/6.
TEST(MeanValueCoordinates, OctahedronCenterIsExactlyUniform) {
  Cage c;
  c.V.resize(6, 3);
  c.V << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
  c.T.resize(8, 3);
  c.T << 0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5;
  const MatrixXd x = Eigen::RowVector3d(0, 0, 0);
  for (const MatrixXd& W : {cw::mean_value_coordinates(c.V, c.T, x), cw::mean_value_coordinates_reference(c.V, c.T, x)})
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(W(0, j), 1.0 / 6.0, 1e-7);
}

// Independent check of the closed-form per-triangle integral: w_i ~ integral over the unit sphere of
// phi_i(sigma) / r(sigma), where the ray from x in direction sigma hits the cage at distance r with
// barycentric coordinates phi. Quadrature over a Fibonacci sphere.
TEST(MeanValueCoordinates, MatchesNumericalSphereIntegral) {
  const Cage c = box_cage(Vector3d(0, 0, 0), Vector3d(2, 1, 1.5));
  const Vector3d x(0.4, 0.7, 0.5);
  const int samples = 200000;
  Eigen::VectorXd w = Eigen::VectorXd::Zero(c.V.rows());
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int s = 0; s < samples; ++s) {
    const double z = 1.0 - 2.0 * (s + 0.5) / samples, r = std::sqrt(1 - z * z);
    const Vector3d dir(r * std::cos(golden * s), r * std::sin(golden * s), z);
    for (int t = 0; t < c.T.rows(); ++t) {  // Moeller-Trumbore
      const Vector3d a = c.V.row(c.T(t, 0)), b = c.V.row(c.T(t, 1)), cc = c.V.row(c.T(t, 2));
      const Vector3d e1 = b - a, e2 = cc - a, pv = dir.cross(e2);
      const double det = e1.dot(pv);
      if (std::abs(det) < 1e-14) continue;
      const Vector3d tv = x - a;
      const double u = tv.dot(pv) / det;
      const Vector3d qv = tv.cross(e1);
      const double v = dir.dot(qv) / det, dist = e2.dot(qv) / det;
      if (u < 0 || v < 0 || u + v > 1 || dist <= 0) continue;
      w(c.T(t, 0)) += (1 - u - v) / dist;
      w(c.T(t, 1)) += u / dist;
      w(c.T(t, 2)) += v / dist;
      break;
    }
  }
  w /= w.sum();
  const MatrixXd W = cw::mean_value_coordinates(c.V, c.T, MatrixXd(x.transpose()));
  for (int j = 0; j < c.V.rows(); ++j) EXPECT_NEAR(W(0, j), w(j), 2e-4) << "vertex " << j;
}

TEST(MeanValueCoordinates, ExactlyAtVerticesGivesIndicator) {
  for (const Cage& c : {box_cage(Vector3d(0, 0, 0), Vector3d(1, 2, 3)), l_cage(), star_cage()}) {
    for (int impl = 0; impl < 2; ++impl) {
      const MatrixXd W = impl ? cw::mean_value_coordinates_reference(c.V, c.T, c.V) : cw::mean_value_coordinates(c.V, c.T, c.V);
      EXPECT_LE((W - MatrixXd::Identity(c.V.rows(), c.V.rows())).cwiseAbs().maxCoeff(), 1e-12);
    }
  }
}

// Points on edges and triangles: weights are the (1D / 2D) barycentric coordinates on that simplex.
TEST(MeanValueCoordinates, OnEdgesAndFacesIsBarycentric) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.05, 0.95);
  for (const Cage& c : {box_cage(Vector3d(-1, 0, 0), Vector3d(1, 2, 3)), l_cage(), star_cage()}) {
    const int n = static_cast<int>(c.T.rows());
    MatrixXd P(2 * n, 3), expected = MatrixXd::Zero(2 * n, c.V.rows());
    for (int t = 0; t < n; ++t) {
      // a point strictly inside triangle t
      double b0 = u(rng), b1 = u(rng);
      if (b0 + b1 > 0.95) {
        b0 = 0.95 - b0 * 0.5;
        b1 = 0.95 - b0 - 0.01;
      }
      const double b[3] = {b0, b1, 1 - b0 - b1};
      P.row(2 * t).setZero();
      for (int k = 0; k < 3; ++k) {
        P.row(2 * t) += b[k] * c.V.row(c.T(t, k));
        expected(2 * t, c.T(t, k)) += b[k];
      }
      // a point on the edge (corner 0, corner 1) of triangle t
      const double s = u(rng);
      P.row(2 * t + 1) = (1 - s) * c.V.row(c.T(t, 0)) + s * c.V.row(c.T(t, 1));
      expected(2 * t + 1, c.T(t, 0)) += 1 - s;
      expected(2 * t + 1, c.T(t, 1)) += s;
    }
    for (int impl = 0; impl < 2; ++impl) {
      const MatrixXd W = impl ? cw::mean_value_coordinates_reference(c.V, c.T, P) : cw::mean_value_coordinates(c.V, c.T, P);
      EXPECT_LE((W - expected).cwiseAbs().maxCoeff(), 1e-8) << (impl ? "reference" : "fast");
    }
  }
}

// Points at distance h (1e-4 .. 1e-6 of the cage size, and 1e-8 / 1e-10) inside and outside a
// triangle, above its interior, near one of its vertices and near one of its edges.
TEST(MeanValueCoordinates, NearSurfaceInsideAndOutside) {
  for (const Cage& c : {box_cage(Vector3d(-1, 0, 0), Vector3d(1, 2, 3)), l_cage(), star_cage(6, 8)}) {
    const double size = c.diag();
    std::vector<Eigen::RowVector3d> pts;
    for (int t = 0; t < c.T.rows(); ++t) {
      const Vector3d a = c.V.row(c.T(t, 0)), b = c.V.row(c.T(t, 1)), cc = c.V.row(c.T(t, 2));
      const Vector3d n = (b - a).cross(cc - a).normalized();
      const Vector3d anchors[3] = {(a + b + cc) / 3, 0.98 * a + 0.01 * b + 0.01 * cc, 0.5 * a + 0.49 * b + 0.01 * cc};
      for (double h : {1e-4, 1e-5, 1e-6, 1e-8, 1e-10})
        for (double side : {-1.0, 1.0})  // -1: inside (against the outward normal)
          for (const Vector3d& anchor : anchors) pts.push_back((anchor + side * h * size * n).transpose());
    }
    MatrixXd P(pts.size(), 3);
    for (size_t i = 0; i < pts.size(); ++i) P.row(i) = pts[i];
    expect_reproduces(c, P, 1e-6, "near surface");
  }
}

TEST(MeanValueCoordinates, ExteriorPoints) {
  const Cage c = box_cage(Vector3d(0, 0, 0), Vector3d(1, 1, 1));
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0, 1);
  MatrixXd P(200, 3);
  for (int i = 0; i < P.rows(); ++i) {
    Vector3d d(g(rng), g(rng), g(rng));
    P.row(i) = (Vector3d(0.5, 0.5, 0.5) + (1.0 + 0.03 * i) * d.normalized()).transpose();  // 1..7 away
  }
  expect_reproduces(c, P, 1e-6, "outside cube");
  const Cage l = l_cage();
  MatrixXd Q(4, 3);
  Q << 1.5, 1.5, 0.5, 3, 3, 3, -1, 0.5, 0.5, 1.2, 1.2, 0.2;  // in the notch, far, beside, notch
  expect_reproduces(l, Q, 1e-6, "outside L");
}

TEST(MeanValueCoordinates, FastMatchesReference) {
  for (const Cage& c : {l_cage(), star_cage()}) {
    const Vector3d lo = cw::bbox_min(c.V), hi = cw::bbox_max(c.V);
    const MatrixXd P = random_points_in_box(400, lo - 0.2 * (hi - lo), hi + 0.2 * (hi - lo), 5);  // in and out
    const MatrixXd F = cw::mean_value_coordinates(c.V, c.T, P), R = cw::mean_value_coordinates_reference(c.V, c.T, P);
    // a random pose of the cage: deformed positions agree to 1e-5 of the diagonal
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> u(-0.3, 0.3);
    MatrixXd posed = c.V;
    for (int i = 0; i < posed.size(); ++i) posed.data()[i] += u(rng);
    const double diag = cw::bbox_diagonal(posed);
    EXPECT_LE(((F - R) * posed).rowwise().norm().maxCoeff() / diag, 1e-5);
    // and the weights themselves where they are O(1) (inside the cage)
    const Eigen::VectorXd wn = cw::winding_number(c.V, c.T, P);
    for (int i = 0; i < P.rows(); ++i)
      if (wn(i) > 0.5) EXPECT_LE((F.row(i) - R.row(i)).cwiseAbs().maxCoeff(), 1e-5) << i;
  }
}

TEST(MeanValueCoordinates, ThreadCountDoesNotChangeResult) {
  const Cage c = star_cage();
  const MatrixXd P = star_interior_points(500, 4);
  const MatrixXd A = cw::mean_value_coordinates(c.V, c.T, P, 1), B = cw::mean_value_coordinates(c.V, c.T, P, 2),
                 C = cw::mean_value_coordinates(c.V, c.T, P, 5);
  EXPECT_EQ(A, B);
  EXPECT_EQ(A, C);
}

// The SSE (baseline) kernels give the same coordinates as the AVX2 ones, to float rounding.
TEST(MeanValueCoordinates, BaselineSimdMatchesDispatched) {
  for (const Cage& c : {l_cage(), star_cage()}) {
    const Vector3d lo = cw::bbox_min(c.V), hi = cw::bbox_max(c.V);
    MatrixXd P = random_points_in_box(300, lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo), 12);
    P.topRows(4) = c.V.topRows(4);  // vertex rows too
    const MatrixXd A = cw::mean_value_coordinates(c.V, c.T, P);
    cw::set_simd_baseline_only(true);
    const MatrixXd B = cw::mean_value_coordinates(c.V, c.T, P);
    cw::set_simd_baseline_only(false);
    EXPECT_LE(((A - B) * c.V).rowwise().norm().maxCoeff() / c.diag(), 1e-6);
    EXPECT_LE(residual(B, c, P).linear, 1e-6);
  }
}

TEST(MeanValueCoordinates, WindingNumberFromSamePass) {
  const Cage c = l_cage();
  const MatrixXd P = random_points_in_box(300, Vector3d(-0.5, -0.5, -0.5), Vector3d(2.5, 2.5, 1.5), 6);
  Eigen::VectorXd fused;
  cw::mean_value_coordinates(c.V, c.T, P, 0, {}, &fused);
  const Eigen::VectorXd wn = cw::winding_number(c.V, c.T, P);
  EXPECT_LE((fused - wn).cwiseAbs().maxCoeff(), 1e-5);
  for (int i = 0; i < P.rows(); ++i) EXPECT_EQ(fused(i) > 0.5, inside_l(P.row(i).transpose())) << i;
}

TEST(MeanValueCoordinates, BadInputThrows) {
  const Cage c = box_cage(Vector3d(0, 0, 0), Vector3d(1, 1, 1));
  MatrixXi T = c.T;
  T(3, 1) = 8;
  EXPECT_THROW(cw::mean_value_coordinates(c.V, T, c.V), cw::Error);
  EXPECT_THROW(cw::mean_value_coordinates_reference(c.V, T, c.V), cw::Error);
  MatrixXd P = MatrixXd::Zero(2, 3);
  P(1, 2) = std::nan("");
  EXPECT_THROW(cw::mean_value_coordinates(c.V, c.T, P), cw::Error);
  EXPECT_EQ(cw::mean_value_coordinates(c.V, c.T, MatrixXd(0, 3)).rows(), 0);
}

// ---- bind_cage (the dispatcher) for MVC ----

cw::Mesh as_mesh(const Cage& c) {
  cw::Mesh m;
  m.V = c.V;
  for (int t = 0; t < c.T.rows(); ++t) m.F.push_back({c.T(t, 0), c.T(t, 1), c.T(t, 2)});
  m.path = "cage.obj";
  return m;
}

TEST(CageBinding, MethodNamesRoundTrip) {
  for (const char* name : {"bary", "mvc", "mvc2d", "hc", "gc"})
    EXPECT_EQ(cw::coord_method_name(cw::parse_coord_method(name)), name);
  try {
    cw::parse_coord_method("harmonic");
    FAIL() << "no throw";
  } catch (const cw::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'harmonic'"), std::string::npos);
  }
}

TEST(CageBinding, IdentityPoseReproducesMeshAndCountsOutside) {
  const Cage c = l_cage();
  MatrixXd V = random_points_in_box(400, Vector3d(-0.3, -0.3, -0.3), Vector3d(2.3, 2.3, 1.3), 8);
  int outside = 0;
  for (int i = 0; i < V.rows(); ++i) outside += !inside_l(V.row(i).transpose());
  const cw::CageBinding b = cw::bind_cage(V, as_mesh(c), cw::CoordMethod::MeanValue);
  EXPECT_EQ(b.outside_count, outside);
  EXPECT_EQ(b.W.rows(), V.rows());
  EXPECT_EQ(b.W.cols(), c.V.rows());
  EXPECT_LE((b.deform(c.V) - V).rowwise().norm().maxCoeff() / c.diag(), 1e-6);
  // a translated cage translates the mesh
  MatrixXd moved = c.V;
  moved.rowwise() += Eigen::RowVector3d(10, -5, 2);
  const MatrixXd D = b.deform(moved);
  EXPECT_LE(((D - V).rowwise() - Eigen::RowVector3d(10, -5, 2)).rowwise().norm().maxCoeff() / c.diag(), 1e-6);
  EXPECT_THROW(b.controls(c.V.topRows(5)), cw::Error);
}

TEST(CageBinding, ProgressIsReportedAndCancellationThrows) {
  const Cage c = star_cage();
  const MatrixXd V = star_interior_points(3000, 10);
  std::vector<double> seen;
  cw::bind_cage(V, as_mesh(c), cw::CoordMethod::MeanValue, {}, [&](double p) {
    seen.push_back(p);
    return true;
  });
  ASSERT_GE(seen.size(), 2u);
  for (size_t i = 0; i < seen.size(); ++i) {
    EXPECT_GE(seen[i], 0.0);
    EXPECT_LE(seen[i], 1.0);
    if (i) EXPECT_GE(seen[i], seen[i - 1]);
  }
  EXPECT_DOUBLE_EQ(seen.back(), 1.0);
  int calls = 0;
  try {
    cw::bind_cage(V, as_mesh(c), cw::CoordMethod::MeanValue, {}, [&](double) { return ++calls < 3; });
    FAIL() << "no throw";
  } catch (const cw::Error& e) {
    EXPECT_STREQ(e.what(), "bind cancelled");
  }
  EXPECT_EQ(calls, 3);
}

TEST(CageBinding, RejectsBadCage) {
  Cage c = box_cage(Vector3d(0, 0, 0), Vector3d(1, 1, 1));
  cw::Mesh m = as_mesh(c);
  m.F[2][1] = 42;
  try {
    cw::bind_cage(c.V, m, cw::CoordMethod::MeanValue);
    FAIL() << "no throw";
  } catch (const cw::Error& e) {
    EXPECT_NE(std::string(e.what()).find("cage.obj"), std::string::npos) << e.what();
  }
}

}  // namespace
