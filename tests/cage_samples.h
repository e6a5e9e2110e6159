#pragma once
// Cages and point sets for the polygon-face coordinate tests (qmvc, smvc, mec): a cube with non-planar
// quads, seeded points inside / outside a cage, points just inside each face with the face's
// interpolation weights, and the coordinate properties every method must have.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "core/geometry/mesh.h"
#include "core/geometry/winding_number.h"
#include "tests/test_meshes.h"

namespace cw_test {

using Eigen::MatrixXd;
using Eigen::Vector3d;

// The unit cube with its top face twisted out of plane (vertices 5 and 7 raised): non-planar quads.
inline Mesh twisted_cube() {
  Mesh m = cw_test::cube_cage();
  m.V(5, 2) += 0.25;
  m.V(7, 2) += 0.25;
  m.V(6, 0) += 0.1;
  m.path = "twisted.obj";
  return m;
}

// Points in the cage's box, kept inside (winding number) or outside, by a seeded generator.
inline MatrixXd sample_points(const Mesh& cage, int count, bool inside, unsigned seed) {
  std::mt19937 rng(seed);
  const Vector3d lo = cw::bbox_min(cage.V), hi = cw::bbox_max(cage.V), ext = hi - lo;
  std::uniform_real_distribution<double> unit(0, 1);
  const Eigen::MatrixXi T = cw::triangulate(cage.F);
  MatrixXd P(count, 3);
  int n = 0;
  while (n < count) {
    Vector3d p;
    for (int c = 0; c < 3; ++c) p[c] = inside ? lo[c] + ext[c] * unit(rng) : lo[c] - 0.5 * ext[c] + 2 * ext[c] * unit(rng);
    double w = 0;
    for (Eigen::Index t = 0; t < T.rows(); ++t)
      w += cw::solid_angle(p, cage.V.row(T(t, 0)), cage.V.row(T(t, 1)), cage.V.row(T(t, 2)));
    w /= 4 * M_PI;
    if ((w > 0.5) == inside && std::abs(w - 0.5) > 0.45) P.row(n++) = p;
  }
  return P;
}

// Points just inside each face: a point of the face (bilinear or barycentric), moved inward by
// `offset` diagonals along the face normal there. Also returns the face's interpolation weights.
inline MatrixXd near_surface_points(const Mesh& cage, double offset, MatrixXd* expected) {
  const double diag = cw::bbox_diagonal(cage.V);
  MatrixXd P(static_cast<Eigen::Index>(cage.F.size()), 3);
  expected->setZero(P.rows(), cage.V.rows());
  for (size_t f = 0; f < cage.F.size(); ++f) {
    const auto& face = cage.F[f];
    Vector3d x, n;
    const Eigen::Index r = static_cast<Eigen::Index>(f);
    if (face.size() == 4) {
      const double u = 0.3, v = 0.6;
      const double phi[4] = {(1 - u) * (1 - v), u * (1 - v), u * v, (1 - u) * v};
      x.setZero();
      for (int k = 0; k < 4; ++k) {
        x += phi[k] * cage.V.row(face[k]).transpose();
        (*expected)(r, face[k]) = phi[k];
      }
      const Vector3d p0 = cage.V.row(face[0]), p1 = cage.V.row(face[1]), p2 = cage.V.row(face[2]),
                     p3 = cage.V.row(face[3]);
      n = ((1 - v) * (p1 - p0) + v * (p2 - p3)).cross((1 - u) * (p3 - p0) + u * (p2 - p1));
    } else {
      const double b[3] = {0.2, 0.5, 0.3};
      x.setZero();
      for (int k = 0; k < 3; ++k) {
        x += b[k] * cage.V.row(face[k]).transpose();
        (*expected)(r, face[k]) = b[k];
      }
      const Vector3d a = cage.V.row(face[0]), b1 = cage.V.row(face[1]), c = cage.V.row(face[2]);
      n = (b1 - a).cross(c - a);
    }
    P.row(r) = x - offset * diag * n.normalized();
  }
  return P;
}

inline void expect_coordinates(const MatrixXd& W, const MatrixXd& CV, const MatrixXd& P, double tol, const char* what) {
  ASSERT_TRUE(W.allFinite()) << what;
  EXPECT_LT((W.rowwise().sum().array() - 1).abs().maxCoeff(), 1e-12) << what << ": partition of unity";
  EXPECT_LT((W * CV - P).cwiseAbs().maxCoeff(), tol * cw::bbox_diagonal(CV)) << what << ": linear precision";
}

inline std::vector<Mesh> test_cages() { return {cw_test::cube_cage(), twisted_cube(), cw_test::l_prism_cage(), cw_test::octahedron_cage()}; }

}  // namespace cw_test
