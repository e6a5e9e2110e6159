#pragma once
// Barycentric coordinates (lecture: "t1 + t2 + t3 = 1, proportional to the areas of the triangles
// A2A3P, A1A3P, A1A2P").
//  - triangle_barycentric: point p (2D or 3D, projected onto the triangle's plane) -> (t1, t2, t3),
//    signed area ratios (negative outside the triangle).
//  - polygon_barycentric_weights: for a simple 2D polygon cage, ear-clip the polygon and use the
//    barycentric coordinates of the containing triangle (a piecewise-linear cage map). Points outside
//    the polygon get the coordinates of their closest point on the polygon boundary (clamped).
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/geometry/cage_2d.h"
#include "core/geometry/closest_point.h"
#include "core/weights/weight_matrix.h"

namespace cw {

// Inputs: p, a, b, c as 3-vectors (use z = 0 for 2D). Output: (t1, t2, t3) with t1 + t2 + t3 = 1 and
// t1 a + t2 b + t3 c = the projection of p onto the plane of (a, b, c). Degenerate triangle -> NaN.
Eigen::Vector3d triangle_barycentric(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                     const Eigen::Vector3d& c);

// P: #P x 3 points -> #P x 3 triangle_barycentric of each row (one triangle for all points).
Eigen::MatrixXd barycentric_coordinates(const Eigen::MatrixXd& P, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                     const Eigen::Vector3d& c);

// P: #P x 2 (or x 3, z ignored) points. Returns a sparse #P x #cage.P weight matrix (3 weights per row).
// outside_count (optional) receives the number of points outside the polygon.
WeightMatrix polygon_barycentric_weights(const Eigen::MatrixXd& P, const Cage2D& cage, int* outside_count = nullptr);

}  // namespace cw
