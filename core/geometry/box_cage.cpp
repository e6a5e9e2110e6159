#include "core/geometry/box_cage.h"

#include <algorithm>
#include <map>
#include <string>
#include <tuple>

#include "core/base/error.h"

namespace cw {

Mesh make_box_cage(const Eigen::AlignedBox3d& bbox, int subdivisions, double padding) {
  if (bbox.isEmpty()) throw Error("box cage: the box to enclose is empty");
  if (subdivisions < 1 || subdivisions > 64)
    throw Error("box cage: subdivisions must be between 1 and 64, got " + std::to_string(subdivisions));
  if (!(padding >= 0)) throw Error("box cage: padding must be non-negative");

  const int n = subdivisions;
  // Pad by a fraction of the diagonal, with a floor so a flat box (a plane mesh) still gets volume.
  const double diagonal = bbox.diagonal().norm();
  const double pad = std::max(padding * diagonal, 1e-3 * std::max(diagonal, 1e-9));
  const Eigen::Vector3d lo = bbox.min().array() - pad;
  const Eigen::Vector3d size = (bbox.max().array() + pad) - lo.array();

  // Lattice points (i,j,k) in [0,n]^3 that lie on the box surface, deduplicated across faces.
  Mesh cage;
  std::map<std::tuple<int, int, int>, int> index_of;
  std::vector<Eigen::Vector3d> points;
  auto vertex = [&](int i, int j, int k) {
    auto key = std::make_tuple(i, j, k);
    auto it = index_of.find(key);
    if (it != index_of.end()) return it->second;
    const int id = static_cast<int>(points.size());
    points.push_back(lo + Eigen::Vector3d(size.x() * i / n, size.y() * j / n, size.z() * k / n));
    index_of.emplace(key, id);
    return id;
  };

  // Each side: a fixed axis at 0 or n, and two in-plane axes (u, v) ordered so that u x v points
  // outward; quads (u,v) -> (u+1,v) -> (u+1,v+1) -> (u,v+1) are then counter-clockwise from outside.
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      int u = (axis + 1) % 3, v = (axis + 2) % 3;  // u x v = +axis
      if (side == 0) std::swap(u, v);              // flip for the side facing -axis
      for (int a = 0; a < n; ++a) {
        for (int b = 0; b < n; ++b) {
          auto corner = [&](int du, int dv) {
            int c[3];
            c[axis] = side * n;
            c[u] = a + du;
            c[v] = b + dv;
            return vertex(c[0], c[1], c[2]);
          };
          cage.F.push_back({corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)});
        }
      }
    }
  }
  cage.V.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i) cage.V.row(static_cast<Eigen::Index>(i)) = points[i].transpose();
  cage.path = "box cage";
  return cage;
}

}  // namespace cw
