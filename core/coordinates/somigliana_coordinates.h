#pragma once
// Somigliana coordinates (Chen, de Goes, Desbrun, "Somigliana coordinates: an elasticity-derived approach
// for cage deformation", SIGGRAPH 2023), 3D triangle cages.
//
// Somigliana's identity (linear elasticity, no body force) writes a displacement field inside a solid from
// its boundary values u and tractions t:  u(x) = int_dO U(x,y) t(y) dA - int_dO T(x,y) u(y) dA, with the
// Kelvin kernel U = [(3 - 4 nu) I / r + r r^T / r^3] / (16 pi mu (1 - nu)) and its traction kernel
// -T = [(r.n)/r ((1 - 2 nu) I + 3 rh rh^T) - (1 - 2 nu)(rh n^T - n rh^T)] / (8 pi (1 - nu) r^2), r = y - x.
// Applied to the map f itself (u = x at rest: strain I, traction (3 lambda + 2 mu) n), with u linear on
// each cage triangle (hat functions Gamma_k) and the traction constant per face, the identity gives
// matrix-valued coordinates. mu cancels; with a = (1 - 2 nu) / (8 pi (1 - nu)), b = 3 / (8 pi (1 - nu)):
//   x = sum_i Phi_i v_i + sum_t K_t n_t,
//   Phi_i = phi_i I + b Mt_i - a [w_i]_x,      K_t = kappa psi_t I + k2 St_t,
//   kappa = (1 + nu)(5 - 6 nu) / (3 (1 - nu)(1 - 2 nu)),   k2 = (1 + nu) / (8 pi (1 - nu)(1 - 2 nu)),
// where phi_i and psi_t are exactly Green coordinates (Lipman et al. 2008; the identity's scalar parts,
// using a + b/3 = 1/(4 pi)), Mt_i = traceless part of sum_t d int_t Gamma_i r r^T / r^5 (d = r.n, constant
// on a face), w_i = sum_t n_t x int_t Gamma_i r / r^3, St_t = traceless part of int_t r r^T / r^3.
// Every integral has a closed form from the ones of Green coordinates (edge integrals of 1/r, solid angle)
// plus edge integrals of 1/r^3, s/r^3, s^2/r^3 and s/r, by the in-plane divergence theorem applied to
// grad(1/r), grad(1/r^3) and div(u / r^3) (derivation at somigliana_point in the .cpp).
// None of the weights depends on nu: W is nu-free and nu enters only the controls, so changing the
// Poisson ratio is a control update, not a rebind.
//
// Deformation (corotational, as the paper): linear elasticity is not rotation invariant, so each term is
// evaluated in a rotated frame: per cage face A_t maps the rest face frame (edges, normal) to the posed one
// (normal scaled by Green's stretch s_t), A_t = R_t S_t (polar); per vertex R_i = polar rotation of the
// area-weighted sum of its faces' A_t. Then
//   f(x) = sum_i [phi_i v'_i + b R_i Mt_i R_i^T v'_i - a (R_i w_i) x v'_i]
//        + sum_t [kappa psi_t tau_t + k2 R_t St_t R_t^T tau_t],   tau_t = R_t sigma(S_t) n_t,
// with the normalised corotated traction sigma(S) n = (nu tr(S) n + (1 - 2 nu) S n) / (1 + nu) (= s n for
// S = s I). For a similarity v' = s R v + c every R_i = R_t = R, S_t = s I, tau_t = s n'_t, and the sums of
// Mt_i and w_i vanish (partition of unity), so f(x) = s R x + c exactly, for every nu. nu -> 1/2 makes the
// bulk stiffness infinite (kappa, k2 diverge); the accepted range is [kMinPoissonRatio, kMaxPoissonRatio].
// Choices made here where the paper's text was not at hand: the normal column of A_t (Green's stretch times
// the posed normal), the per-vertex rotation (area-weighted face maps) and the exterior extension below.
// The face terms carry 1 / (1 - 2 nu): away from similarities, strong poses bulge visibly above nu ~ 0.35.
//
// Exterior and near-cage points: the identity gives 0 outside the cage (detected by sum_i phi_i < 1/2);
// such rows add the barycentric coordinates of x in the tetrahedron made of the nearest face and the cage
// vertex farthest from its plane (affine, so similarities stay exact). Points within kNear diagonals of
// the cage surface are evaluated 2 kNear diagonals inside and moved back with the same tetrahedral
// barycentric difference (exact for affine cage maps).
//
// Column layout of W (#P rows; C = cage vertices, T = triangles):
//   [0, C)                  phi_i           control v'_i
//   [C, C+T)                psi_t           control kappa tau_t
//   [C+T + 5i + q]          Mt_i component  control b R_i B_q R_i^T v'_i   (q: xx, yy, xy, xz, yz; zz = -xx-yy)
//   [C+T+5C + 3i + c]       w_i component   control -a (R_i e_c) x v'_i
//   [C+T+8C + 5t + q]       St_t component  control k2 R_t B_q R_t^T tau_t
// so the first C + T columns are Green coordinates' [phi | psi].
#include <Eigen/Core>
#include <functional>

#include "core/weights/weight_matrix.h"

namespace cw {

constexpr double kMinPoissonRatio = -0.9;
constexpr double kMaxPoissonRatio = 0.45;  // above ~0.35 strong poses already bulge visibly (README)
constexpr double kDefaultPoissonRatio = 0.3;

// Throws cw::Error naming the value when nu is not finite or outside [kMinPoissonRatio, kMaxPoissonRatio].
void check_poisson_ratio(double nu);

// Number of columns of Somigliana W for a cage with nv vertices and nt triangles: 9 nv + 6 nt.
Eigen::Index somigliana_columns(Eigen::Index nv, Eigen::Index nt);

// P: #P x 3 points; CV: #C x 3 cage vertices; CT: #T x 3 outward triangles (non-degenerate).
// Returns #P x somigliana_columns(#C, #T). outside_count: points outside the cage.
// Fast path: SIMD over points (4 lanes AVX2+FMA, else 2 SSE2), each unique edge's integrals once per point,
// per-face constants precomputed, no allocation per point; within 1e-9 (relative) of the reference, also
// near the cage; threads (0 = all); progress in [0,1] from the calling thread, false cancels
// (cw::Error("bind cancelled")).
Eigen::MatrixXd somigliana_coordinates_3d(const Eigen::MatrixXd& P, const Eigen::MatrixXd& CV,
                                          const Eigen::MatrixXi& CT, int* outside_count = nullptr, int threads = 0,
                                          const std::function<bool(double)>& progress = {});

// The same W built as a WeightMatrix: rows bound block by block, each block's float copy taken while it is in
// cache (WeightMatrix::from_dense_rows), equal to from_dense(somigliana_coordinates_3d(...)) bit for bit.
// What bind_cage uses.
WeightMatrix somigliana_weights_3d(const Eigen::MatrixXd& P, const Eigen::MatrixXd& CV, const Eigen::MatrixXi& CT,
                                   int* outside_count = nullptr, int threads = 0,
                                   const std::function<bool(double)>& progress = {});

// The same closed forms transcribed plainly, face by face and corner by corner with Eigen 3x3 matrices and
// libm, one thread. Slow; the reference the fast path is tested against.
Eigen::MatrixXd somigliana_coordinates_3d_reference(const Eigen::MatrixXd& P, const Eigen::MatrixXd& CV,
                                                    const Eigen::MatrixXi& CT, int* outside_count = nullptr);

// Control matrix (somigliana_columns(#C, #T) x 3) for the posed cage and Poisson ratio nu (see above).
Eigen::MatrixXd somigliana_controls_3d(const Eigen::MatrixXd& rest, const Eigen::MatrixXi& CT,
                                       const Eigen::MatrixXd& posed, double nu);

}  // namespace cw
