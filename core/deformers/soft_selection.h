#pragma once
// Soft selection (proportional editing) of control points: a point r edges away from the nearest
// selected point moves by S(r) times the motion, with the pick-and-pull falloff of the lecture
// (core/deformers/pick_and_pull.h)
//   S(r) = 1 - (r/(n+1))^(k+1)   k >= 0,      S(r) = (1 - r/(n+1))^(-k+1)   k < 0,      0 for r > n.
// Ring distance counts the edges of the control net's polygons (consecutive corners of a face), so a
// quad cage's diagonals are not shortcuts. The Euclidean mode uses t = distance / radius to the
// nearest selected point instead of r/(n+1) (points at distance >= radius stay put).
// Inputs: adjacency of the control points (vertex_adjacency of the cage's faces, or a lattice grid),
// the selected indices; output: one weight per point, 1 on the selection.
#include <Eigen/Core>
#include <vector>

#include "core/deformers/pick_and_pull.h"

namespace cw {

// Edges from the nearest of `seeds` (multi-source breadth-first search), -1 beyond max_rings or
// unreachable. cw::Error for a seed out of range.
std::vector<int> ring_distances(const VertexAdjacency& adjacency, const std::vector<int>& seeds, int max_rings);

// S(ring distance) per point; seeds get 1. n >= 0, finite k (cw::Error otherwise).
Eigen::VectorXd soft_selection_weights(const VertexAdjacency& adjacency, const std::vector<int>& seeds, int n,
                                       double k);

// S with t = (distance to the nearest seed) / radius per row of P; radius > 0.
Eigen::VectorXd soft_selection_weights_euclidean(const Eigen::MatrixXd& P, const std::vector<int>& seeds,
                                                 double radius, double k);

// The adjacency of an l x m x n lattice's points (index (i*m + j)*n + k): the grid's axis-aligned edges.
VertexAdjacency lattice_adjacency(int l, int m, int n);
// The adjacency of a polyline's points: consecutive points.
VertexAdjacency chain_adjacency(int count);

}  // namespace cw
