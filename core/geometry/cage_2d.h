#pragma once
// Planar (2D) cages: a cage Mesh whose vertices share one z and whose single polygon face lists the
// cage vertices in order. make_cage_2d validates it (at least 3 distinct vertices, no zero-length
// edge, non-zero area, simple = no self-intersection) and orients it counter-clockwise.
// Also: point-in-polygon (winding number), ear-clipping triangulation, closest point on segment.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/geometry/mesh.h"

namespace cw {

struct Cage2D {
  Eigen::MatrixXd P;       // #C x 2 positions of ALL cage mesh vertices (x, y); columns of W follow these
  std::vector<int> loop;   // polygon vertex indices into P, counter-clockwise
  double z = 0;            // the cage plane's z
  bool reversed = false;   // the input polygon was clockwise and has been reversed
};

// True when `cage` is a planar cage: exactly one face and all vertices at the same z (relative
// tolerance 1e-9 of the bounding-box diagonal).
bool is_planar_cage(const Mesh& cage);

// True when `cage` is planar and every point of V lies in its plane (same tolerance): a 2D set-up.
// A planar polygon around a 3D mesh is not a 2D cage but an open 3D one.
bool is_planar_setup(const Eigen::MatrixXd& V, const Mesh& cage);

// Validates and orients; throws cw::Error(cage.path, ...) naming the problem (e.g. "2D cage edges 2 and
// 5 intersect", "2D cage has zero area").
Cage2D make_cage_2d(const Mesh& cage);

// Twice the signed area of the polygon P(loop) (positive = counter-clockwise).
double polygon_signed_area2(const Eigen::MatrixXd& P, const std::vector<int>& loop);

// Winding number of the closed polygon P(loop) around point q (integer-valued away from the boundary).
int polygon_winding_number(const Eigen::MatrixXd& P, const std::vector<int>& loop, const Eigen::Vector2d& q);

// Ear-clipping triangulation of a simple counter-clockwise polygon: #loop-2 triangles of indices into P.
Eigen::MatrixXi ear_clip_triangulate(const Eigen::MatrixXd& P, const std::vector<int>& loop);

// Closest point on segment [a,b] to q; returns the parameter t in [0,1] (point = a + t (b - a)).
double closest_point_on_segment(const Eigen::Vector2d& q, const Eigen::Vector2d& a, const Eigen::Vector2d& b);

}  // namespace cw
