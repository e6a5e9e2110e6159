#pragma once
// Polyline deformation (lecture, "Polyline deformation"): mesh vertices are bound to a rest polyline
// and follow it when its points are dragged.
// Each polyline segment j carries a rotation-minimising frame (tangent, normal, binormal) computed by
// the double reflection method (Wang, Juettler, Zheng, Liu 2008) on the segment midpoints/tangents,
// for the rest and for the posed polyline alike (the posed first frame is the rest first frame turned
// by the minimal rotation between the two first tangents, so no twist is introduced).
// A vertex x has in segment j the local coordinates q = R_j^T (x - a_j) (a_j segment start; q.x runs
// along the segment and is stretched by L'_j / L_j), and segment j maps it to a'_j + R'_j q.
// So that the mesh bends smoothly without tearing at joints, a vertex blends the maps of every
// segment nearly as close as its closest one: with d_j its distance to segment j and
// h = blend * (mean segment length + d_min), weight w_j = (1 - ((d_j - d_min) / h)^2)^2 for
// d_j - d_min < h, normalised. Weights are continuous in x, so the deformation is continuous; the
// rest polyline is the identity and a rigid motion of the polyline moves the mesh rigidly.
// Errors (cw::Error): fewer than 2 points, point count mismatch, NaN/Inf, zero-length segments.
#include <Eigen/Core>
#include <vector>

namespace cw {

// Rotation-minimising frames, one per segment of the polyline P (#P x 3): columns (t, r, t x r).
// `first_normal` is projected perpendicular to the first tangent (any vector not parallel to it).
std::vector<Eigen::Matrix3d> polyline_frames(const Eigen::MatrixXd& P, const Eigen::Vector3d& first_normal);

struct PolylineBindOptions {
  double blend = 0.25;  // joint neighbourhood, in units of (mean segment length + distance); 0 = closest only
};

struct PolylineBinding {
  Eigen::MatrixXd rest;                      // rest polyline points
  std::vector<Eigen::Matrix3d> rest_frames;  // per segment
  Eigen::Vector3d rest_first_normal;
  // Per vertex v: entries offsets[v] .. offsets[v+1] of (segment, weight, local).
  std::vector<int> offsets, segment;
  std::vector<double> weight;
  std::vector<Eigen::Vector3d> local;
  std::vector<int> closest;  // closest segment of each vertex (display)

  int num_vertices() const { return offsets.empty() ? 0 : static_cast<int>(offsets.size()) - 1; }
  // Deformed vertices for a posed polyline with the rest polyline's point count.
  Eigen::MatrixXd deform(const Eigen::MatrixXd& posed) const;
};

PolylineBinding bind_polyline(const Eigen::MatrixXd& V, const Eigen::MatrixXd& rest_polyline,
                              const PolylineBindOptions& options = {});

// Distance from x to segment a-b and the segment parameter in [0,1] of the closest point.
double point_segment_distance(const Eigen::Vector3d& x, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                              double* parameter = nullptr);

}  // namespace cw
