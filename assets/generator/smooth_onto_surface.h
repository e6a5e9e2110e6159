#pragma once
// Relaxes a triangle mesh extracted from an implicit field: each iteration moves every vertex by
// lambda times its uniform Laplacian (the average of its neighbours minus itself), which evens out
// the sliver triangles marching tetrahedra leaves, then projects it back onto the field's zero set
// with Newton steps, so the shape stays on the surface instead of shrinking.
// Inputs: V (#V x 3), F (#F x 3), field, iterations, lambda. Output: V updated in place.
#include <Eigen/Core>

#include "assets/generator/implicit_field.h"

namespace cw::assets {

void smooth_onto_surface(Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const ImplicitField& field, int iterations,
                         double lambda = 0.5);

}  // namespace cw::assets
