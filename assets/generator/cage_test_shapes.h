#pragma once
// Meshes as users bring them, for the automatic-cage tests and benchmark: every awkward case the
// cage generator must handle, each a small generated cw::Mesh (no files).
//  open_sphere_with_holes   a UV sphere with two caps cut away (open, with borders)
//  separate_parts           three spheres far apart (disconnected)
//  interpenetrating_parts   two boxes pushed into each other and a sphere touching one (overlaps)
//  non_manifold_fins        a box with two fins on one edge (an edge in four faces) and a loose triangle
//  duplicated_vertices      a sphere whose faces each have their own corners (nothing welded)
//  quads_and_ngons          a cylinder of quads closed by two 24-gons
//  thin_fingers             a palm with five long thin fingers (thin features close together)
//  flat_sheet               a planar grid of quads (zero volume)
//  far_and_large            a sphere of radius 250 centred 1e5 away from the origin
//  tiny                     a sphere of radius 1e-3
//  subdivided_sphere(n)     a closed sphere with about n vertices (scale benchmarks)
#include <string>
#include <utility>
#include <vector>

#include "core/geometry/mesh.h"

namespace cw::assets {

Mesh open_sphere_with_holes();
Mesh separate_parts();
Mesh interpenetrating_parts();
Mesh non_manifold_fins();
Mesh duplicated_vertices();
Mesh quads_and_ngons();
Mesh thin_fingers();
Mesh flat_sheet();
Mesh far_and_large();
Mesh tiny();
Mesh subdivided_sphere(int vertices);

// Every shape above but the scale one, by name.
std::vector<std::pair<std::string, Mesh>> cage_test_shapes();

}  // namespace cw::assets
