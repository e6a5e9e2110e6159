#pragma once
// 3D mean value coordinates (Ju, Schaefer & Warren, "Mean Value Coordinates for Closed Triangular
// Meshes", SIGGRAPH 2005).
// Inputs:  CV #C x 3 cage vertices, CT #T x 3 cage triangles (closed, outward-oriented),
//          P #P x 3 query points (inside or outside the cage).
// Output:  W #P x #C, rows sum to 1 and reproduce linear functions: W * CV = P.
// At a cage vertex the row is that vertex's indicator; on a cage triangle (or edge) it is the
// barycentric coordinates on that triangle.
#include <Eigen/Core>
#include <functional>

namespace cw {

// Fast evaluation: the mean-vector form of Ju et al. (lambda_k = e_k . m / det[u0 u1 u2]) in single
// precision, SIMD over cage triangles (SSE, or AVX2+FMA when the CPU has it). Every (point, triangle)
// pair seen nearly edge-on -- the point close to the triangle's plane, which includes its edges and
// on-surface points -- is recomputed in double, as is every row whose weights cancel (typical outside
// the cage). Result within ~1e-7 of the bounding-box diagonal of a double evaluation.
// Threads split the points (0 = all hardware threads). `progress` (may be empty) is called from one
// thread with nondecreasing values in [0,1], ending with 1; when it returns false the evaluation stops
// and cw::Error("bind cancelled") is thrown. When `winding` is non-null it receives each point's
// generalized winding number (from the same pass; 1/2 on the cage surface).
// Points more than 1e2 bounding-box diagonals from the cage centre, where the nearly parallel rays
// leave no digits, get the linear continuation along the ray from the centre of the coordinates at
// 1e2 and 2e2 diagonals (exact partition of unity and linear precision; the winding number is 0).
// When `fallbacks` is non-null it receives how often each double-precision fallback fired.
struct MeanValueFallbacks {
  long long points = 0, pairs = 0;  // rows evaluated, (point, triangle) pairs of the float kernel
  long long edge_on_pairs = 0;      // pairs recomputed in double: triangle seen nearly edge-on
  long long cancelling_rows = 0;    // rows redone wholly in double: their weights cancel
  long long vertex_rows = 0, surface_rows = 0, far_rows = 0;  // at a cage vertex / on a face / far away
};
Eigen::MatrixXd mean_value_coordinates(const Eigen::MatrixXd& CV, const Eigen::MatrixXi& CT,
                                       const Eigen::MatrixXd& P, int threads = 0,
                                       const std::function<bool(double)>& progress = {},
                                       Eigen::VectorXd* winding = nullptr, MeanValueFallbacks* fallbacks = nullptr);

// Plain double-precision, single-thread transcription of the paper's robust per-triangle formula
// (the "Robust evaluation on a triangular mesh" pseudocode) with exact on-vertex / on-triangle
// tests. Slow; kept as the reference the fast path is tested against.
Eigen::MatrixXd mean_value_coordinates_reference(const Eigen::MatrixXd& CV, const Eigen::MatrixXi& CT,
                                                 const Eigen::MatrixXd& P);

}  // namespace cw
