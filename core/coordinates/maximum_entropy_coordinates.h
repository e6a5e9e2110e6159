#pragma once
// Maximum entropy coordinates (Hormann & Sukumar, "Maximum entropy coordinates for arbitrary polytopes",
// SGP 2008): per point eta, the weights closest to a prior m in relative entropy among those with
// partition of unity and linear precision:
//   maximise -sum_i w_i log(w_i / m_i)  s.t.  sum_i w_i = 1,  sum_i w_i (v_i - eta) = 0.
// The solution is w_i = m_i exp(-k . d_i) / Z(k), d_i = (v_i - eta) / diagonal, where k minimises the
// convex dual F(k) = log sum_i m_i exp(-k . d_i). Newton on F (gradient -sum w_i d_i, Hessian the
// covariance of the d_i under w) with a backtracking (Armijo) line search: the full step is halved
// until F decreases by at least 1e-4 of the predicted decrease (a predicted decrease below F's rounding,
// near the minimum, takes the full step: Armijo cannot see it there).
// Inputs:  CV #C x 3 cage vertices, P #P x 3 points, prior #P x #C (any rows; negative entries are
//          clamped to 0, as the QMVC viewer does with QMVC priors).
// Output:  W #P x #C. Converged rows are non-negative (exactly: products of exponentials), sum to 1
//          and reproduce eta to kMecTolerance x the cage diagonal. A point outside the convex hull of
//          its prior's support has no solution: Newton stops after kMecMaxIterations (or a line search
//          that cannot descend) and is retried once with the prior floored at kMecPriorFloor (every
//          vertex in the support, so every point inside the cage's convex hull converges, concave
//          cages included). Points outside that hull get the prior row as given (still a partition of
//          unity with linear precision if the prior has them) and are counted in MecReport::failed.
#include <Eigen/Core>
#include <functional>

namespace cw {

constexpr double kMecTolerance = 1e-11;  // |sum w_i d_i| at convergence, in cage diagonals
constexpr int kMecMaxIterations = 50;
constexpr double kMecPriorFloor = 1e-3;  // added to the clamped, normalised prior on the retry

struct MecReport {
  long long points = 0;
  long long failed = 0;           // did not converge: the prior row was kept
  long long total_iterations = 0; // Newton iterations over all points
  int max_iterations = 0;
  double mean_iterations() const { return points > 0 ? static_cast<double>(total_iterations) / points : 0.0; }
  void add(const MecReport& block) {  // the report of more points (a block bound separately)
    points += block.points;
    failed += block.failed;
    total_iterations += block.total_iterations;
    max_iterations = block.max_iterations > max_iterations ? block.max_iterations : max_iterations;
  }
};

// Fast evaluation: threads over the points (0 = all hardware threads), a closed-form 3 x 3 solve and
// log-sum-exp over the prior's support only, a stop as soon as k separates eta from the support (no
// solution: same result, fewer steps); progress as in mean_value_coordinates.h.
Eigen::MatrixXd maximum_entropy_coordinates(const Eigen::MatrixXd& CV, const Eigen::MatrixXd& P,
                                            const Eigen::MatrixXd& prior, MecReport* report = nullptr,
                                            int threads = 0, const std::function<bool(double)>& progress = {});

// Plain single-thread transcription (every vertex, Eigen LDLT for the Newton step). The reference the
// fast path is tested against.
Eigen::MatrixXd maximum_entropy_coordinates_reference(const Eigen::MatrixXd& CV, const Eigen::MatrixXd& P,
                                                      const Eigen::MatrixXd& prior, MecReport* report = nullptr);

}  // namespace cw
