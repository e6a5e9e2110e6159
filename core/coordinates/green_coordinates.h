#pragma once
// Green coordinates (Lipman, Levin, Cohen-Or, "Green Coordinates", SIGGRAPH 2008), 2D and 3D.
// A point eta inside the cage is written as eta = sum_i phi_i(eta) v_i + sum_j psi_j(eta) n_j with
// vertex weights phi_i (integrals of the hat functions against dG/dn) and face weights psi_j (integrals
// of -G over face j); a posed cage gives eta' = sum_i phi_i v_i' + sum_j psi_j s_j n_j', where n_j' is the
// posed face's unit outward normal and s_j its stretch (3D: the paper's edge-length formula, exact for
// similarities; 2D: |e_j'| / |e_j|). The weights are returned as ONE matrix [phi | psi] so they travel
// through the weight-matrix path; green_*_controls build the matching control rows.
// Points outside the cage (detected by sum_i phi_i = winding number < 1/2) use the paper's exterior
// extension: the coordinates are continued through the nearest face t above which the point lies,
// phi_k += alpha_k, psi_t += alpha_n, with eta = sum_k alpha_k v_k + alpha_n n_t (exact for similarities).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>

#include "core/geometry/cage_2d.h"

namespace cw {

// P: #P x 3 points; CV: #C x 3 cage vertices; CT: #T x 3 outward triangles.
// Returns #P x (#C + #T): columns [0,#C) = phi, [#C, #C+#T) = psi. outside_count: points outside.
// Evaluated in double precision, SIMD over cage vertices / edges / faces (SSE2, or AVX2+FMA when
// simd_avx2_enabled()), with polynomial atan2 and log within a few ulps of libm's.
// threads: 0 = all hardware threads. progress: called from the calling thread with values in [0,1];
// returning false throws cw::Error("bind cancelled").
Eigen::MatrixXd green_coordinates_3d(const Eigen::MatrixXd& P, const Eigen::MatrixXd& CV, const Eigen::MatrixXi& CT,
                                     int* outside_count = nullptr, bool extend_exterior = true, int threads = 0,
                                     const std::function<bool(double)>& progress = {});

// The same closed forms evaluated plainly: scalar double precision with libm's atan2 and log, one thread.
// Slow; kept as the reference the fast path (double SIMD, polynomial atan2 / log) is tested against.
Eigen::MatrixXd green_coordinates_3d_reference(const Eigen::MatrixXd& P, const Eigen::MatrixXd& CV,
                                               const Eigen::MatrixXi& CT, int* outside_count = nullptr,
                                               bool extend_exterior = true);

// P: #P x 2 (or x 3, z ignored); edges are (loop[j], loop[j+1]) of the counter-clockwise cage.
// Returns #P x (#cage.P + #loop): [phi | psi].
Eigen::MatrixXd green_coordinates_2d(const Eigen::MatrixXd& P, const Cage2D& cage, int* outside_count = nullptr,
                                     bool extend_exterior = true, int threads = 0,
                                     const std::function<bool(double)>& progress = {});

// Control rows for the face terms: #T x 3, row j = s_j * n_j' (posed unit outward normal times stretch).
Eigen::MatrixXd green_face_controls_3d(const Eigen::MatrixXd& rest, const Eigen::MatrixXi& CT,
                                       const Eigen::MatrixXd& posed);

// 2D: #loop x 3, row j = (|e_j'| / |e_j|) * n_j' (z = 0) for edge (loop[j], loop[j+1]); rest/posed x,y used.
Eigen::MatrixXd green_edge_controls_2d(const Eigen::MatrixXd& rest, const std::vector<int>& loop,
                                       const Eigen::MatrixXd& posed);

}  // namespace cw
