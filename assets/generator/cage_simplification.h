#pragma once
// Simplifies a closed triangle mesh that surrounds a shape into a coarse enclosing cage, by
// quadric-error edge collapse (Garland & Heckbert 1997) with the constraints a cage needs:
//  - topology: the link condition (the endpoints' common neighbours are exactly the two opposite
//    vertices) and valence >= 3 keep the mesh a closed 2-manifold;
//  - geometry: no face normal turns by more than max_normal_turn, no angle drops below min_angle
//    (unless the collapse raises the worst angle around it, which lets input slivers go away);
//  - enclosure: every new face stays at least `clearance` outside the shape (field samples on the
//    face), and no shape sample point changes side: the winding-number change of a collapse at q is
//    (sum of solid angles of the new faces - sum over the old ones) / 4 pi, a local computation.
// A small edge-length term in the cost evens out the triangle sizes.
// Inputs: V, F (closed, outward), field (< 0 inside the shape), shape sample points.
// Outputs: V, F with at most target_vertices vertices where the constraints allow.
#include <Eigen/Core>

#include "assets/generator/implicit_field.h"

namespace cw::assets {

struct CageSimplificationOptions {
  int target_vertices = 150;
  double clearance = 0.02;           // minimal field value on cage faces
  double min_angle_degrees = 12.0;
  double max_normal_turn_degrees = 60.0;
  double length_weight = 0.02;       // weight of the squared edge length in the collapse cost
};

void simplify_cage(Eigen::MatrixXd& V, Eigen::MatrixXi& F, const ImplicitField& field,
                   const Eigen::MatrixXd& shape_points, const CageSimplificationOptions& options);

}  // namespace cw::assets
