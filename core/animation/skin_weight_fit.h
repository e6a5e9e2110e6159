#pragma once
// K-influence skinning weights for translation-only joints, fitted to an exact deformation.
//
// A joint per control j (a cage vertex) at rest c_j, translated by t_j(f) = c'_j(f) - c_j in pose f,
// moves mesh vertex i by linear blend skinning to v_i + sum_j w_ij t_j(f) whenever sum_j w_ij = 1:
// the rest position is reproduced exactly for any such weights. For each vertex the fit chooses K
// joints S and solves the small quadratic programme
//     min_w  sum_f |sum_{j in S} w_j t_j(f) - d_i(f)|^2  +  lambda |w - W_i|^2
//     s.t.   w >= 0,  sum_j w_j = 1
// where d_i(f) = exact_i(f) - v_i is the displacement of the exact deformation (W * C(f) of the cage
// binding; for Green coordinates that includes the face terms, which no joint can carry) and the
// small ridge lambda |w - W_i|^2 (lambda = ridge * mean diagonal of the normal matrix, W_i the row of
// W, zero off S) picks, among the weights the poses do not tell apart, those closest to W. The
// programme is solved by a primal active-set method on its KKT system; S starts from the better of
// (a) the K largest entries of W_i and (b) the K largest weights of the same programme over a pool
// of the K + `extra_candidates` largest entries, then single-joint swaps with the pool are taken
// while they lower the objective.
//
// Inputs: W (#V x #J, the cage-vertex columns of the binding: ranks candidates, is the ridge target),
// SkinFitData (the normal equations, accumulated pose by pose), K. Output: SkinInfluences.
// topk_skin_weights is the reference: top-K of W per row, negatives dropped, renormalised.
#include <Eigen/Core>

namespace cw {

// Normal equations of the fit, summed over poses f and the x, y, z axes.
struct SkinFitData {
  Eigen::MatrixXd G;  // #J x #J: sum_f T(f) T(f)^T
  Eigen::MatrixXd B;  // #J x #V: sum_f T(f) D(f)^T
  Eigen::VectorXd e;  // #V: sum_f |d_i(f)|^2
  int poses = 0;

  // T: #J x 3 joint translations of one pose; D: #V x 3 displacements of the exact deformation.
  void add_pose(const Eigen::MatrixXd& T, const Eigen::MatrixXd& D);
};

// K joints and weights per vertex, as written to JOINTS_n / WEIGHTS_n (4 slots per set): slots in
// decreasing weight, unused slots joint 0 weight 0, weights >= 0 and summing to 1 in float to within
// the glTF validator's tolerance.
struct SkinInfluences {
  Eigen::MatrixXi joints;   // #V x K
  Eigen::MatrixXf weights;  // #V x K
  int influences() const { return static_cast<int>(joints.cols()); }
};

struct SkinFitOptions {
  int extra_candidates = 8;  // pool = the K + extra largest entries of W's row
  int swap_passes = 3;       // passes of single-joint swaps (0 = none)
  double ridge = 1e-4;       // lambda relative to the mean diagonal of G
  int threads = 0;           // 0 = all hardware threads
};

// Throws cw::Error when the shapes disagree or K < 1.
SkinInfluences fit_skin_weights(const Eigen::MatrixXd& W, const SkinFitData& data, int K,
                                const SkinFitOptions& options = {});

// Top-K of each row of W (ties: lower index first), negative entries dropped, renormalised to sum 1.
// Throws cw::Error naming the vertex when a row has no positive entry among its K largest.
SkinInfluences topk_skin_weights(const Eigen::MatrixXd& W, int K);

// Stores one row of non-negative weights (n of them, at joints) into row i of `out` (sorted, in float,
// summing to 1 as above). Weights are divided by their sum; throws cw::Error when it is not positive.
void store_influence_row(const double* weights, const int* joints, int n, Eigen::Index i, SkinInfluences& out);

}  // namespace cw
