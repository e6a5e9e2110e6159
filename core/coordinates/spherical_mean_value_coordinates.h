#pragma once
// Mean value coordinates for cages with polygon faces of any size, from spherical barycentric
// coordinates (Langer, Belyaev & Seidel, "Spherical barycentric coordinates", SGP 2006, section 5).
// Inputs:  CV #C x 3 cage vertices; F closed, outward polygon faces (3 or more vertices, planar or
//          not); P #P x 3 points.
// Output:  W #P x #C; rows sum to 1 and reproduce linear functions (W * CV = P up to rounding). On a
//          triangle cage they are the MVC of Ju et al. 2005; a point on a planar face gets the 2D mean
//          value coordinates of that polygon (Floater 2003), on an edge the linear ones, on a vertex its
//          indicator.
// Per face, seen from eta: m = the face's mean vector (spherical_polygon.h) is written as
// sum_i lambda_i u_i with the spherical mean value coordinates of m's direction s in the projected
// polygon: lambda_i = |m| mu_i / sum_j mu_j cos(theta_j), mu_i = (tan(alpha_{i-1}/2) + tan(alpha_i/2)) /
// sin(theta_i), theta_i the angle between s and u_i, alpha_i the signed angle at s between the planes
// (s, u_i) and (s, u_{i+1}). The face then adds lambda_i / |v_i - eta| to vertex i.
#include <Eigen/Core>
#include <functional>

#include "core/geometry/mesh.h"

namespace cw {

// Fast evaluation (tangents of half angles from cross and dot products, threads over the points,
// 0 = all hardware threads; progress as in mean_value_coordinates.h).
Eigen::MatrixXd spherical_mean_value_coordinates(const Eigen::MatrixXd& CV, const Polygons& F,
                                                 const Eigen::MatrixXd& P, int threads = 0,
                                                 const std::function<bool(double)>& progress = {});

// Plain double-precision, single-thread transcription of the formulas above (angles by atan2 / acos,
// then their tangents). The reference the fast path is tested against.
Eigen::MatrixXd spherical_mean_value_coordinates_reference(const Eigen::MatrixXd& CV, const Polygons& F,
                                                           const Eigen::MatrixXd& P);

}  // namespace cw
