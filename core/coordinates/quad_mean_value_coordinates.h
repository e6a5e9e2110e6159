#pragma once
// Mean value coordinates for tri/quad cages (Thiery, Memari & Boubekeur, "Mean value coordinates for
// quad cages in 3D", SIGGRAPH Asia 2018). Quads are bilinear patches, not split into triangles.
// Inputs:  CV #C x 3 cage vertices; F closed, outward faces, each a triangle or a quad (a quad
//          p0 p1 p2 p3 is x(u,v) = (1-u)(1-v) p0 + u(1-v) p1 + uv p2 + (1-u)v p3); P #P x 3 points.
// Output:  W #P x #C; rows sum to 1 and reproduce linear functions exactly (W * CV = P up to rounding,
//          whatever the accuracy setting); triangles get the MVC of Ju et al. 2005; a point on a quad
//          gets its bilinear coordinates, on a triangle its barycentric ones, on a vertex its indicator.
// A face's unnormalised weights are w = integral over its spherical projection of phi_i / |x - eta|.
// For a quad the paper writes w = w_p + lambda N: w_p solves sum w_i (v_i - eta) = m (the face's exact
// mean vector, spherical_polygon.h) and N spans the null space of that 3 x 4 system, so only the scalar
// lambda comes from numerical integration. Integration here (our choices, the structure is the
// paper's): a tensor grid split at the point's projection onto the quad, `samples` intervals on each
// side along each axis, graded quadratically towards the projection (where the integrand peaks), two
// Gauss-Legendre nodes per interval (the default 2 gives 4 nodes per side, the paper's 4 samples per
// side). The peak, which grows as 1/distance near the quad, is subtracted first: the tangent
// parallelogram at the projection has a closed-form integral, and only the differences go to the
// grid, so near-surface points keep their accuracy. Quads farther than a quad diagonal get fewer
// intervals (down to one unsplit interval beyond `samples` diagonals), blended where the count steps
// so W stays smooth. Far quads (eta more than 0.12 x `samples` quad diagonals from the quad's bounding
// sphere) skip the projection and the subtraction: a fixed 4 x 4 Gauss rule on the whole quad, blended
// in from 0.06 x `samples` (89% of the pairs on the 54-quad box cage of bench_polygon_coords; max
// |W - W_converged| unchanged to 3 digits).
// Default accuracy: max |W - W_converged| ~4e-3 on unit-cube-like test cages (test_quad_mean_value_
// coordinates prints the table); 4 samples ~8e-4, 16 ~5e-5.
#include <Eigen/Core>
#include <functional>

#include "core/geometry/mesh.h"

namespace cw {

constexpr int kQmvcDefaultSamples = 2;  // 4 Gauss nodes per side, as the paper's 4 samples

// Fast evaluation: per-face polynomial forms of the integrand and per-face constants computed once,
// AVX2 over the integration nodes where the CPU has it, threads over the points (0 = all
// hardware threads), progress as in mean_value_coordinates.h. Throws cw::Error for a face that is not
// a triangle or a quad, or samples outside [1, 256].
Eigen::MatrixXd quad_mean_value_coordinates(const Eigen::MatrixXd& CV, const Polygons& F, const Eigen::MatrixXd& P,
                                            int samples = kQmvcDefaultSamples, int threads = 0,
                                            const std::function<bool(double)>& progress = {});

// Plain double-precision, single-thread transcription (explicit bilinear basis at every sample, one
// integral per basis function as in the paper). Kept as the reference the fast path is tested
// against; with many samples (64) it is the converged evaluation.
Eigen::MatrixXd quad_mean_value_coordinates_reference(const Eigen::MatrixXd& CV, const Polygons& F,
                                                      const Eigen::MatrixXd& P, int samples = kQmvcDefaultSamples);

// Point of the bilinear quad nearest to eta, as (u, v) in the unit square: Gauss-Newton from the centre
// with the parameters clamped to the square (a fixed short iteration, so it moves smoothly with eta).
Eigen::Vector2d bilinear_projection(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                                    const Eigen::Vector3d& p3, const Eigen::Vector3d& eta);

}  // namespace cw
