#pragma once
// The bar test scene: a capped cylinder along z and a box cage around it.
//   bar: radius r, z in [-length/2, length/2], `segments` around, `rings` along z (uniform),
//        `cap_rings` concentric rings per cap; triangles; smooth side normals and flat cap normals
//        through per-corner normal indices, positions welded so the mesh is closed.
//   cage: axis-aligned box [-half_xy, half_xy]^2 x [-half_z, half_z] of quads, subdivided
//        nx x ny x nz, closed, counter-clockwise seen from outside.
#include "core/geometry/mesh.h"

namespace cw::assets {

Mesh make_bar(double radius, double length, int segments, int rings, int cap_rings);
Mesh make_box_cage_with_cells(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3i& cells);

}  // namespace cw::assets
