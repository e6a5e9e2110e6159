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
#include <map>
#include <utility>
#include <vector>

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

// The edges of a cage's polygon faces, each once, so that a point's per-edge terms of the mean vector are
// computed once and shared by the two faces of the edge (which use it with opposite signs).
struct PolygonEdges {
  std::vector<std::pair<int, int>> edges;  // (a, b) in the orientation first met
  std::vector<int> corner_edge;            // per face corner k, in face order: edge (face[k], face[k+1]) is
                                           // edges[e] for e >= 0, edges[-e-1] reversed for e < 0
  std::vector<size_t> first_corner;        // per face: its corner 0 in corner_edge
};

inline PolygonEdges polygon_edges(const std::vector<std::vector<int>>& F) {
  PolygonEdges pe;
  std::map<std::pair<int, int>, int> index;
  for (const auto& face : F) {
    pe.first_corner.push_back(pe.corner_edge.size());
    for (size_t k = 0; k < face.size(); ++k) {
      const int a = face[k], b = face[(k + 1) % face.size()];
      const auto reversed = index.find({b, a});
      if (reversed != index.end()) {
        pe.corner_edge.push_back(-reversed->second - 1);
        continue;
      }
      const auto inserted = index.emplace(std::make_pair(a, b), static_cast<int>(pe.edges.size()));
      if (inserted.second) pe.edges.emplace_back(a, b);
      pe.corner_edge.push_back(inserted.first->second);
    }
  }
  return pe;
}

// Per edge (a, b): its term of the mean vector, theta / (2 |u_a x u_b|) u_a x u_b (as in
// spherical_mean_vector, so a face's sum of its terms, signed, is that function's result bit for bit).
inline void edge_mean_terms(const PolygonEdges& pe, const std::vector<Eigen::Vector3d>& u,
                            std::vector<Eigen::Vector3d>& terms) {
  terms.resize(pe.edges.size());
  for (size_t e = 0; e < pe.edges.size(); ++e) {
    const Eigen::Vector3d& a = u[static_cast<size_t>(pe.edges[e].first)];
    const Eigen::Vector3d& b = u[static_cast<size_t>(pe.edges[e].second)];
    const Eigen::Vector3d c = a.cross(b);
    const double len = c.norm();
    terms[e] = len > 0 ? Eigen::Vector3d((0.5 * arc_angle(a, b) / len) * c) : Eigen::Vector3d::Zero();
  }
}

// Face f's mean vector from the shared edge terms.
inline Eigen::Vector3d face_mean_vector(const PolygonEdges& pe, const std::vector<Eigen::Vector3d>& terms, size_t f,
                                        size_t corners) {
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < corners; ++k) {
    const int e = pe.corner_edge[pe.first_corner[f] + k];
    if (e >= 0)
      m += terms[static_cast<size_t>(e)];
    else
      m -= terms[static_cast<size_t>(-e - 1)];
  }
  return m;
}

}  // namespace cw
