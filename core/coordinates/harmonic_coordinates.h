#pragma once
// Harmonic coordinates (Joshi, Meyer, DeRose, Green, Sanocki, "Harmonic Coordinates for Character
// Articulation", SIGGRAPH 2007), 2D and 3D.
// The cage's bounding box (padded by 2 cells) is sampled on a regular grid with `grid` cells along its
// longest axis. Grid nodes within half a cell of the cage boundary are boundary nodes (a watertight
// layer: every grid edge crossing the cage has a boundary end), exterior nodes are flood-filled from the
// box corner, the rest are interior. Boundary nodes take the cage's mean value coordinates (on the cage
// these are the piecewise-linear hat functions of the paper's Dirichlet data; off it they keep exact
// linear precision, so an unposed cage leaves the mesh in place; negatives near concave parts are
// clamped and renormalised), and Laplace's equation is solved on the interior nodes (7/5-point
// stencil) for every cage vertex. All #C right-hand sides share one operator: each is solved by
// conjugate gradients preconditioned with a geometric multigrid V-cycle (red-black Gauss-Seidel),
// columns in parallel. Mesh vertices read the grid by (bi/tri)linear interpolation over the
// non-exterior cell corners. Within one cell of the cage the result is blended linearly (in distance)
// towards the mean value coordinates of the vertex itself, so the coordinates interpolate on the cage
// (Lagrange property at cage vertices, linear on faces). Vertices OUTSIDE the cage (winding number
// < 1/2) get the hat functions of their closest cage point (clamped to the cage surface) and are counted.
// Rows are normalised to sum 1 (the discrete solution has partition of unity up to solver tolerance).
// With options.cache_dir set, results are cached in cache_dir/hc_<fnv1a64>.bin keyed by the mesh
// points, cage and grid (validated on load, written atomically).
#include <Eigen/Core>
#include <cstddef>
#include <string>

#include "core/geometry/cage_2d.h"
#include "core/coordinates/cage_binding.h"

namespace cw {

// Largest `grid` (cells along the longest cage axis) accepted; larger ones are refused before any work.
constexpr int kMaxHarmonicGrid = 4096;

// P: #P x 3 points; CV: #C x 3 cage vertices; CT: #T x 3 outward cage triangles.
// Returns dense #P x #C weights. Throws cw::Error when the grid is too large for memory, or "cancelled".
Eigen::MatrixXd harmonic_coordinates_3d(const Eigen::MatrixXd& P, const Eigen::MatrixXd& CV,
                                        const Eigen::MatrixXi& CT, const BindOptions& options = {},
                                        const ProgressFn& progress = {}, int* outside_count = nullptr);

// P: #P x 2 (or x 3, z ignored); returns dense #P x #cage.P weights.
Eigen::MatrixXd harmonic_coordinates_2d(const Eigen::MatrixXd& P, const Cage2D& cage, const BindOptions& options = {},
                                        const ProgressFn& progress = {}, int* outside_count = nullptr);

// Bytes the solve would need for a grid of `nodes` grid nodes (refused when above the machine's budget).
std::size_t harmonic_memory_estimate(std::size_t nodes, std::size_t points, std::size_t cage_vertices, int threads);

}  // namespace cw
