#pragma once
// The spherical projection of one cage face seen from a point eta, shared by the polygon-face mean value
// methods (quad_mean_value_coordinates, spherical_mean_value_coordinates).
// Input: u[0..n) the unit directions from eta to the face's vertices, in face order (counter-clockwise
// seen from outside the cage). Output: the face's mean vector m = integral of sigma over the projected
// face (edges project to great arcs), signed by the side eta sees: m = 1/2 sum_e theta_e n_e, theta_e the
// arc angle of edge e and n_e the unit normal of the plane through eta and that edge (Ju, Schaefer &
// Warren 2005, eq. 9, for any polygon). Mean value weights w_i of the face must satisfy
// sum_i w_i (v_i - eta) = m: summed over a closed cage this is 0, which is linear precision.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace cw {

// Arc angle between unit vectors, 2 asin(|a - b| / 2): accurate for small and nearly opposite angles.
inline double arc_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return 2.0 * std::asin(std::min(1.0, 0.5 * (a - b).norm()));
}

inline Eigen::Vector3d spherical_mean_vector(const Eigen::Vector3d* u, int n) {
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (int e = 0; e < n; ++e) {
    const Eigen::Vector3d& a = u[e];
    const Eigen::Vector3d& b = u[(e + 1) % n];
    const Eigen::Vector3d c = a.cross(b);
    const double len = c.norm();
    if (len > 0) m += (0.5 * arc_angle(a, b) / len) * c;  // an edge through eta's line has theta = 0 or pi (on it)
  }
  return m;
}

}  // namespace cw
