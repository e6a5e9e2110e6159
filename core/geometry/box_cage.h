#pragma once
// A box-shaped cage around an axis-aligned box, for meshes that come without a cage.
// Input: the box to enclose, `subdivisions` >= 1 (each side becomes subdivisions x subdivisions
// quads) and a relative `padding` (fraction of the box diagonal added on every side, so the mesh is
// strictly inside). Output: a closed, 2-manifold quad mesh, faces counter-clockwise seen from outside
// (outward normals); (n+1)^3 - (n-1)^3 vertices and 6 n^2 quads. Coordinates triangulate it (mesh.h).
#include <Eigen/Geometry>

#include "core/geometry/mesh.h"

namespace cw {

Mesh make_box_cage(const Eigen::AlignedBox3d& bbox, int subdivisions, double padding = 0.05);

}  // namespace cw
