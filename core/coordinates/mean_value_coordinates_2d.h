#pragma once
// 2D mean value coordinates (Floater 2003, "Mean value coordinates"; extended to arbitrary simple
// polygons and points outside by Hormann & Floater 2006):
//   w_i = (tan(a_{i-1}/2) + tan(a_i/2)) / ||v_i - x||,  lambda_i = w_i / sum_j w_j,
// with a_i the signed angle at x in the triangle (x, v_i, v_{i+1}). tan(a/2) is evaluated in the robust
// form 2A / (r_i r_{i+1} + D) or (r_i r_{i+1} - D) / 2A (A = signed area, D = dot product), whichever
// has no cancellation. At a cage vertex the coordinates are the Kronecker delta; on an edge they are
// the linear interpolation along the edge. More than 1e2 bounding-box diagonals from the polygon's
// centre, where the evaluation has no digits left, the coordinates are the linear continuation along the
// ray from the centre of those at 1e2 and 2e2 diagonals (exact partition of unity and linear precision).
#include <Eigen/Core>

#include "core/geometry/cage_2d.h"

namespace cw {

// P: #P x 2 (or x 3, z ignored) points; cage: validated 2D cage. Output: dense #P x #cage.P.
Eigen::MatrixXd mean_value_coordinates_2d(const Eigen::MatrixXd& P, const Cage2D& cage);

// Coordinates of one point x with respect to the polygon vertices poly (#n x 2, in order): #n weights.
Eigen::VectorXd mean_value_coordinates_2d(const Eigen::Vector2d& x, const Eigen::MatrixXd& poly);

}  // namespace cw
