#pragma once
// Small closed meshes built in code, shared by several test files.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include "core/geometry/mesh.h"

namespace cw_test {

using cw::Mesh;

// n points in [-0.1, 1.1]^3 around the unit cube cage (about 40% outside it).
inline Eigen::MatrixXd points_around_cube(Eigen::Index n, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.1, 1.1);
  Eigen::MatrixXd P(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) P.row(i) << u(rng), u(rng), u(rng);
  return P;
}

// The cube cage's vertices with two corners pulled.
inline Eigen::MatrixXd posed_cube(const Mesh& cage) {
  Eigen::MatrixXd posed = cage.V;
  posed.row(6) += Eigen::RowVector3d(0.3, 0.2, 0.4);
  posed.row(0) -= Eigen::RowVector3d(0.1, 0.0, 0.05);
  return posed;
}

inline Mesh cube_cage() {
  Mesh m;
  m.V.resize(8, 3);
  m.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1;
  m.F = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  m.path = "cube.obj";
  return m;
}

// An L-shaped prism: the non-convex polygon (0,0) (2,0) (2,1) (1,1) (1,2) (0,2) extruded to z in [0,1].
// The L-shaped (non-convex) hexagon (0,0) (2,0) (2,1) (1,1) (1,2) (0,2) at height z: a planar 2D cage.
inline Mesh l_polygon_cage(double z = 0) {
  Mesh m;
  m.V.resize(6, 3);
  m.V << 0, 0, z, 2, 0, z, 2, 1, z, 1, 1, z, 1, 2, z, 0, 2, z;
  m.F = {{0, 1, 2, 3, 4, 5}};
  m.path = "l.obj";
  return m;
}

inline Mesh l_prism_cage() {
  Mesh m;
  const double L[6][2] = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  m.V.resize(12, 3);
  for (int i = 0; i < 6; ++i) {
    m.V.row(i) << L[i][0], L[i][1], 0;
    m.V.row(i + 6) << L[i][0], L[i][1], 1;
  }
  // Caps as triangles (the polygon is not convex, so no fan): bottom faces -z, top faces +z.
  const int caps[4][3] = {{0, 1, 2}, {0, 2, 3}, {0, 3, 5}, {3, 4, 5}};
  for (auto& t : caps) {
    m.F.push_back({t[0], t[2], t[1]});
    m.F.push_back({t[0] + 6, t[1] + 6, t[2] + 6});
  }
  for (int i = 0; i < 6; ++i) {
    const int j = (i + 1) % 6;
    m.F.push_back({i, j, j + 6, i + 6});
  }
  m.path = "l_prism.obj";
  return m;
}

// Regular octahedron with vertices at +-r on the axes (8 outward triangles).
inline Mesh octahedron_cage(double r = 1) {
  Mesh m;
  m.V.resize(6, 3);
  m.V << r, 0, 0, -r, 0, 0, 0, r, 0, 0, -r, 0, 0, 0, r, 0, 0, -r;
  m.F = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  m.path = "octahedron.obj";
  return m;
}

// A planar (2D) cage: the polygon through `xy` (in order) at height z, as one face.
inline Mesh polygon_cage(const std::vector<Eigen::Vector2d>& xy, double z = 0) {
  Mesh m;
  m.V.resize(static_cast<Eigen::Index>(xy.size()), 3);
  m.F.emplace_back();
  for (size_t i = 0; i < xy.size(); ++i) {
    m.V.row(static_cast<Eigen::Index>(i)) << xy[i].x(), xy[i].y(), z;
    m.F[0].push_back(static_cast<int>(i));
  }
  m.path = "polygon.obj";
  return m;
}

// A closed bar along +z: `rings` rings of `sides` vertices (radius r), z from 0 to length, capped.
inline Mesh make_bar(int rings, int sides, double r, double length) {
  Mesh m;
  m.V.resize(rings * sides, 3);
  for (int k = 0; k < rings; ++k)
    for (int s = 0; s < sides; ++s) {
      const double a = 2 * M_PI * s / sides;
      m.V.row(k * sides + s) << r * std::cos(a), r * std::sin(a), length * k / (rings - 1);
    }
  for (int k = 0; k + 1 < rings; ++k)
    for (int s = 0; s < sides; ++s) {
      const int s1 = (s + 1) % sides;
      m.F.push_back({k * sides + s, k * sides + s1, (k + 1) * sides + s1, (k + 1) * sides + s});
    }
  std::vector<int> bottom, top;
  for (int s = sides - 1; s >= 0; --s) bottom.push_back(s);
  for (int s = 0; s < sides; ++s) top.push_back((rings - 1) * sides + s);
  m.F.push_back(bottom);
  m.F.push_back(top);
  return m;
}

// Closed UV sphere (quads + triangle fans at the poles), radius r.
inline Mesh uv_sphere(int rings, int segments, double r) {
  Mesh m;
  m.path = "uv_sphere";
  const int n = 2 + (rings - 1) * segments;
  m.V.resize(n, 3);
  m.V.row(0) << 0, r, 0;
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double th = M_PI * i / rings, ph = 2 * M_PI * j / segments;
      m.V.row(1 + (i - 1) * segments + j) << r * std::sin(th) * std::cos(ph), r * std::cos(th),
          -r * std::sin(th) * std::sin(ph);
    }
  m.V.row(n - 1) << 0, -r, 0;
  auto id = [&](int i, int j) { return 1 + (i - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) m.F.push_back({0, id(1, j), id(1, j + 1)});
  for (int i = 1; i + 1 < rings; ++i)
    for (int j = 0; j < segments; ++j) m.F.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
  for (int j = 0; j < segments; ++j) m.F.push_back({n - 1, id(rings - 1, j + 1), id(rings - 1, j)});
  return m;
}

// Vertices of the midpoint subdivision (each triangle -> 4): the new points lie on the surface, so a
// mesh inside its cage stays inside. Only positions are produced (enough for binding benchmarks).
inline Eigen::MatrixXd midpoint_subdivided_vertices(const Eigen::MatrixXd& V, const Eigen::MatrixXi& T) {
  std::map<std::pair<int, int>, int> edge_vertex;
  std::vector<Eigen::RowVector3d> added;
  for (Eigen::Index t = 0; t < T.rows(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = std::min(T(t, k), T(t, (k + 1) % 3)), b = std::max(T(t, k), T(t, (k + 1) % 3));
      if (edge_vertex.emplace(std::make_pair(a, b), static_cast<int>(added.size())).second)
        added.push_back(0.5 * (V.row(a) + V.row(b)));
    }
  Eigen::MatrixXd out(V.rows() + static_cast<Eigen::Index>(added.size()), 3);
  out.topRows(V.rows()) = V;
  for (size_t i = 0; i < added.size(); ++i) out.row(V.rows() + static_cast<Eigen::Index>(i)) = added[i];
  return out;
}

}  // namespace cw_test
