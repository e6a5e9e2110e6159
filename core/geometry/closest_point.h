#pragma once
// Closest points and distances between points, segments and triangles in 3D (Ericson, "Real-Time
// Collision Detection", 2005, sections 5.1.2, 5.1.5 and 5.1.9).
#include <Eigen/Core>

namespace cw {

// Barycentric coordinates (all >= 0) of the point of triangle (a, b, c) closest to q (Ericson's regions).
Eigen::Vector3d closest_point_triangle_barycentric(const Eigen::Vector3d& q, const Eigen::Vector3d& a,
                                                  const Eigen::Vector3d& b, const Eigen::Vector3d& c);

// Euclidean distance from p to the triangle (a, b, c), its interior included.
double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               const Eigen::Vector3d& c);

// Smallest distance between the segments p0-p1 and q0-q1 (degenerate segments allowed).
double segment_segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                                const Eigen::Vector3d& q1);

// Smallest distance between the segment p0-p1 and the triangle (a, b, c); 0 when the segment pierces it.
double segment_triangle_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& a,
                                 const Eigen::Vector3d& b, const Eigen::Vector3d& c);

// Smallest distance between two triangles: the minimum over each one's edges against the other
// triangle (a pair that intersects has an edge of one piercing the other).
double triangle_triangle_distance(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1, const Eigen::Vector3d& a2,
                                  const Eigen::Vector3d& b0, const Eigen::Vector3d& b1, const Eigen::Vector3d& b2);

}  // namespace cw
