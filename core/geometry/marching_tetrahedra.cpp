#include "core/geometry/marching_tetrahedra.h"

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/base/error.h"

namespace cw {

void marching_tetrahedra(const std::function<double(const Eigen::Vector3d&)>& f, const Eigen::Vector3d& origin,
                         double h, const Eigen::Vector3i& n, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  if (n.minCoeff() < 2 || !(h > 0)) throw Error("marching_tetrahedra: grid needs >= 2 points per axis and h > 0");
  std::vector<double> value(static_cast<size_t>(int64_t(n.x()) * n.y() * n.z()));
  size_t at = 0;
  for (int k = 0; k < n.z(); ++k)
    for (int j = 0; j < n.y(); ++j)
      for (int i = 0; i < n.x(); ++i) value[at++] = f(origin + h * Eigen::Vector3d(double(i), double(j), double(k)));
  marching_tetrahedra(std::move(value), origin, h, n, V, F);
}

void marching_tetrahedra(std::vector<double> value, const Eigen::Vector3d& origin, double h, const Eigen::Vector3i& n,
                         Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  if (n.minCoeff() < 2 || !(h > 0)) throw Error("marching_tetrahedra: grid needs >= 2 points per axis and h > 0");
  const int64_t nx = n.x(), ny = n.y(), nz = n.z();
  if (int64_t(value.size()) != nx * ny * nz) throw Error("marching_tetrahedra: wrong number of samples");
  auto id = [&](int64_t i, int64_t j, int64_t k) { return (k * ny + j) * nx + i; };
  auto position = [&](int64_t gid) {
    const int64_t i = gid % nx, j = (gid / nx) % ny, k = gid / (nx * ny);
    return Eigen::Vector3d(origin + h * Eigen::Vector3d(double(i), double(j), double(k)));
  };

  // Keep every value away from exactly zero so each tetrahedron edge crosses at most once and
  // iso-vertices never coincide with grid points.
  const double nudge = 1e-6 * h;
  for (double& v : value) {
    if (!std::isfinite(v)) throw Error("marching_tetrahedra: field is not finite");
    if (std::abs(v) < nudge) v = v < 0 ? -nudge : nudge;
  }

  std::vector<Eigen::Vector3d> verts;
  std::vector<std::array<int, 3>> tris;
  std::unordered_map<uint64_t, int> edge_vertex;
  const uint64_t count = static_cast<uint64_t>(nx * ny * nz);
  auto iso_vertex = [&](int64_t a, int64_t b) {
    if (a > b) std::swap(a, b);
    const uint64_t key = static_cast<uint64_t>(a) * count + static_cast<uint64_t>(b);
    auto it = edge_vertex.find(key);
    if (it != edge_vertex.end()) return it->second;
    const double fa = value[size_t(a)], fb = value[size_t(b)];
    const double t = fa / (fa - fb);
    verts.push_back(position(a) + t * (position(b) - position(a)));
    const int index = static_cast<int>(verts.size()) - 1;
    edge_vertex.emplace(key, index);
    return index;
  };
  auto orient3 = [&](int64_t a, int64_t b, int64_t c, int64_t d) {
    const Eigen::Vector3d pa = position(a);
    return (position(b) - pa).dot((position(c) - pa).cross(position(d) - pa));
  };
  auto emit = [&](int a, int b, int c) { tris.push_back({a, b, c}); };

  // Kuhn triangulation: one tetrahedron per axis permutation, walking from corner 000 to corner 111.
  static const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int64_t k = 0; k + 1 < nz; ++k)
    for (int64_t j = 0; j + 1 < ny; ++j)
      for (int64_t i = 0; i + 1 < nx; ++i) {
        // quick reject: cube entirely on one side
        int inside_corners = 0;
        for (int c = 0; c < 8; ++c)
          inside_corners += value[size_t(id(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1)))] < 0;
        if (inside_corners == 0 || inside_corners == 8) continue;
        for (const auto& p : perms) {
          int64_t step[3] = {0, 0, 0};
          std::array<int64_t, 4> t;
          t[0] = id(i, j, k);
          for (int s = 0; s < 3; ++s) {
            step[p[s]] = 1;
            t[s + 1] = id(i + step[0], j + step[1], k + step[2]);
          }
          std::array<int64_t, 4> in, out;
          int n_in = 0, n_out = 0;
          for (int64_t g : t) (value[size_t(g)] < 0 ? in[n_in++] : out[n_out++]) = g;
          if (n_in == 0 || n_out == 0) continue;
          if (n_in == 1 || n_out == 1) {
            // lone corner s with the others (a, b, c) ordered so that (s, a, b, c) is positively
            // oriented: triangle (sa, sb, sc) then faces away from s.
            const bool lone_inside = n_in == 1;
            const int64_t s = lone_inside ? in[0] : out[0];
            std::array<int64_t, 3> o = lone_inside ? std::array<int64_t, 3>{out[0], out[1], out[2]}
                                                   : std::array<int64_t, 3>{in[0], in[1], in[2]};
            if (orient3(s, o[0], o[1], o[2]) < 0) std::swap(o[1], o[2]);
            const int va = iso_vertex(s, o[0]), vb = iso_vertex(s, o[1]), vc = iso_vertex(s, o[2]);
            if (lone_inside) emit(va, vb, vc);
            else emit(va, vc, vb);
          } else {
            // inside (a, b), outside (c, d), (a, b, c, d) positively oriented: the quad
            // (ac, ad, bd, bc) faces from inside to outside.
            int64_t a = in[0], b = in[1], c = out[0], d = out[1];
            if (orient3(a, b, c, d) < 0) std::swap(c, d);
            const int ac = iso_vertex(a, c), ad = iso_vertex(a, d), bd = iso_vertex(b, d), bc = iso_vertex(b, c);
            // split along the shorter diagonal for better triangles
            if ((verts[size_t(ac)] - verts[size_t(bd)]).squaredNorm() <= (verts[size_t(ad)] - verts[size_t(bc)]).squaredNorm()) {
              emit(ac, ad, bd);
              emit(ac, bd, bc);
            } else {
              emit(ad, bd, bc);
              emit(ad, bc, ac);
            }
          }
        }
      }

  V.resize(static_cast<Eigen::Index>(verts.size()), 3);
  for (size_t v = 0; v < verts.size(); ++v) V.row(Eigen::Index(v)) = verts[v].transpose();
  F.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (size_t t = 0; t < tris.size(); ++t) F.row(Eigen::Index(t)) << tris[t][0], tris[t][1], tris[t][2];
}

}  // namespace cw
