#pragma once
// The closed surface at a distance `offset` outside a point set (samples of a mesh), morphologically
// closed over gaps narrower than about 2 x `closing` (Calderon & Boubekeur 2017, "Bounding proxies
// for shape approximation": the offset of the shape, then a closing, as the enclosing volume).
//
//  1. Each sample seeds its nearest node of a regular grid of spacing h; the exact Euclidean distance
//     transform of the seeds (Felzenszwalb & Huttenlocher 2012, separable lower envelopes of
//     parabolas) gives d(x) at every node, within h sqrt(3)/2 of the distance to the samples.
//  2. Outside O = the nodes with d > offset + closing connected (26-neighbours) to the grid border,
//     so cavities and the inside of closed parts belong to the solid, whatever the mesh's orientation
//     or holes (holes narrower than the offset are closed).
//  3. The solid is the set of nodes farther than `closing` from O (a second distance transform); its
//     boundary is extracted by marching tetrahedra of psi = closing - dist(x, O) (or of d - offset
//     when closing = 0), a closed, consistently oriented 2-manifold.
//  With a mirror axis, the grid is symmetric about the plane x_axis = mirror_center, only the half
//  x_axis >= mirror_center is extracted and its mirror image is welded to it along the plane, so the
//  surface is exactly symmetric (mirror_partner below gives each vertex its partner).
// Inputs: samples #S x 3; options. Output: V, F (triangles, outward).
#include <Eigen/Core>
#include <vector>

namespace cw {

struct OffsetSurfaceOptions {
  double offset = 0;         // distance of the surface from the samples (before grid error)
  double closing = 0;        // closing radius (0 = none)
  double spacing = 0;        // grid spacing h (> 0)
  int mirror_axis = -1;      // 0, 1, 2: make the surface symmetric about this axis' plane; -1: no symmetry
  double mirror_center = 0;  // the plane's coordinate
};

struct OffsetSurface {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  std::vector<int> mirror_partner;  // with a mirror axis: the mirror vertex of each vertex (itself on the plane)
};

// Throws cw::Error when the grid would exceed `max_nodes` nodes or the options are invalid.
OffsetSurface offset_surface(const Eigen::MatrixXd& samples, const OffsetSurfaceOptions& options,
                             long long max_nodes = 24'000'000);

// Exact squared Euclidean distance transform on an nx x ny x nz grid (index (k ny + j) nx + i):
// in: 0 at seeds, a large value elsewhere; out: squared distance, in grid units, to the nearest seed.
void squared_distance_transform(std::vector<float>& f, int nx, int ny, int nz);

}  // namespace cw
