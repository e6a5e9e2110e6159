#pragma once
// Generalized winding number of points with respect to a closed triangle mesh (Jacobson, Kavan &
// Sorkine-Hornung 2013): w(p) = sum over triangles of the signed solid angle / (4 pi), each solid angle
// by the Van Oosterom-Strackee formula
//   tan(Omega/2) = det[a b c] / (|a||b||c| + (a.b)|c| + (b.c)|a| + (c.a)|b|),  a,b,c = corners - p.
// Inputs:  V #V x 3, T #T x 3 (outward-oriented), P #P x 3 query points.
// Output:  #P winding numbers: 1 inside a closed outward mesh, 0 outside, 1/2 on the surface.
#include <Eigen/Core>

namespace cw {

Eigen::VectorXd winding_number(const Eigen::MatrixXd& V, const Eigen::MatrixXi& T, const Eigen::MatrixXd& P,
                               int threads = 0);

// Signed solid angle of triangle (a, b, c) seen from p (the formula above, scalar double precision).
double solid_angle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                   const Eigen::Vector3d& c);

// Points with winding number < 0.5 (outside the closed mesh).
int count_outside(const Eigen::VectorXd& winding);

}  // namespace cw
