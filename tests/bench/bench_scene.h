#pragma once
// The default scene for the benchmarks, loaded once: the creature mesh (assets/creature.obj), its
// cage and posed cage, the cage's triangles, and the midpoint-subdivided (~91k-vertex) mesh
// positions. ok = false, with a message on stderr, when the assets are missing.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>

#include "core/geometry/box_cage.h"
#include "core/geometry/mesh.h"
#include "core/geometry/winding_number.h"
#include "core/io/obj_io.h"
#include "core/base/resources.h"
#include "tests/test_meshes.h"

namespace cw_bench {

struct BenchScene {
  cw::Mesh mesh, cage, posed;
  Eigen::MatrixXi cage_triangles;
  Eigen::MatrixXd V100k;
  bool ok = false;
};

inline const BenchScene& bench_scene() {
  static const BenchScene s = [] {
    BenchScene sc;
    try {
      sc.mesh = cw::read_obj(cw::resource_path("assets/creature.obj"));
      sc.cage = cw::read_obj(cw::resource_path("assets/creature_cage.obj"));
      sc.posed = cw::read_obj(cw::resource_path("assets/creature_cage_posed.obj"));
      sc.cage_triangles = cw::triangulate(sc.cage.F);
      sc.V100k = cw_test::midpoint_subdivided_vertices(sc.mesh.V, cw::triangulate(sc.mesh.F));
      sc.ok = true;
      std::fprintf(stderr, "scene: %d vertices (%d subdivided), cage %d vertices / %d triangles\n",
                   static_cast<int>(sc.mesh.V.rows()), static_cast<int>(sc.V100k.rows()),
                   static_cast<int>(sc.cage.V.rows()), static_cast<int>(sc.cage_triangles.rows()));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "default scene unavailable: %s\n", e.what());
    }
    return sc;
  }();
  return s;
}

// Scenes generated like the real acceptance models (artist cages: quad-dominant, box-like, not exactly
// planar; 2% of the mesh outside and many vertices close to the cage), 60,000 points each:
//  - kind 0: a boxy superquadric surface (|x|^6 + |y|^6 + |z|^6 = 1, so most of it is nearly flat and
//    close to the cage) in a box cage of 4 x 4 quads per side (98 vertices);
//  - kind 1: 60,000 points of the subdivided creature in the 8-vertex box cage.
// The cage's vertices are moved by a smooth field of 0.5% of its diagonal (its quads are not planar,
// its faces not axis-aligned); then the cage is scaled about the points' box centre until 2% of the
// points lie outside it (winding number < 1/2).
struct RealLikeScene {
  Eigen::MatrixXd P;
  cw::Mesh cage, posed;
  Eigen::MatrixXi cage_triangles;
};

inline RealLikeScene real_like_scene(int kind) {
  RealLikeScene sc;
  const int side = 100;  // kind 0: 6 x 100 x 100 points
  if (kind == 0) {
    sc.P.resize(6 * side * side, 3);
    Eigen::Index r = 0;
    for (int axis = 0; axis < 3; ++axis)
      for (int sign = -1; sign <= 1; sign += 2)
        for (int i = 0; i < side; ++i)
          for (int j = 0; j < side; ++j) {
            Eigen::Vector3d q;
            q(axis) = sign;
            q((axis + 1) % 3) = -1 + (2 * i + 1.0) / side;
            q((axis + 2) % 3) = -1 + (2 * j + 1.0) / side;
            sc.P.row(r++) = (q / std::pow(q.array().abs().pow(6).sum(), 1.0 / 6)).transpose();
          }
  } else {
    const Eigen::MatrixXd& all = bench_scene().V100k;
    const Eigen::Index n = std::min<Eigen::Index>(60000, all.rows());
    sc.P.resize(n, 3);
    for (Eigen::Index i = 0; i < n; ++i) sc.P.row(i) = all.row(i * all.rows() / n);
  }
  const Eigen::RowVector3d lo = sc.P.colwise().minCoeff(), hi = sc.P.colwise().maxCoeff();
  const Eigen::RowVector3d centre = 0.5 * (lo + hi);
  const Eigen::Vector3d half = (0.5 * (hi - lo)).transpose();
  cw::Mesh unit = cw::make_box_cage(Eigen::AlignedBox3d(centre.transpose() - half, centre.transpose() + half),
                                    kind == 0 ? 4 : 1, 0.0);
  const double diag = 2 * half.norm();
  for (Eigen::Index j = 0; j < unit.V.rows(); ++j) {
    const Eigen::RowVector3d q = (unit.V.row(j) - centre) / diag;
    unit.V.row(j) += 0.005 * diag *
                     Eigen::RowVector3d(std::sin(7 * q(1) + 1), std::sin(5 * q(2) + 2), std::sin(9 * q(0) + 3));
  }
  sc.cage = unit;
  sc.cage_triangles = cw::triangulate(unit.F);
  const auto scaled = [&](double scale) {
    Eigen::MatrixXd V = (unit.V.rowwise() - centre) * scale;
    return Eigen::MatrixXd(V.rowwise() + centre);
  };
  const auto outside_fraction = [&](double scale) {
    const Eigen::VectorXd wn = cw::winding_number(scaled(scale), sc.cage_triangles, sc.P);
    return static_cast<double>((wn.array() < 0.5).count()) / static_cast<double>(sc.P.rows());
  };
  double a = 0.8, b = 1.2;  // the outside fraction decreases as the cage grows
  for (int it = 0; it < 16; ++it) (outside_fraction(0.5 * (a + b)) > 0.02 ? a : b) = 0.5 * (a + b);
  sc.cage.V = scaled(b);
  sc.posed = sc.cage;
  for (Eigen::Index j = 0; j < sc.posed.V.rows(); ++j) {  // a smooth pose: a shear and a bulge
    const Eigen::RowVector3d q = (sc.cage.V.row(j) - centre) / diag;
    sc.posed.V.row(j) += 0.1 * diag * Eigen::RowVector3d(std::sin(3 * q(1)), 0.3 * q(0), std::cos(4 * q(0)));
  }
  return sc;
}

}  // namespace cw_bench
