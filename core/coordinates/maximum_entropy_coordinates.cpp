#include "core/coordinates/maximum_entropy_coordinates.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <vector>

#include "core/base/error.h"
#include "core/base/thread_count.h"
#include "core/geometry/mesh.h"

namespace cw {
namespace {

using Vec3 = Eigen::Vector3d;

constexpr double kArmijo = 1e-4;
constexpr int kMaxHalvings = 60;
constexpr double kDualRounding = 1e-14;  // per support vertex, relative to 1 + |F|

struct Support {
  std::vector<double> log_prior, trial;  // trial: the line search's weights (scratch)
  std::vector<Vec3> d;  // (v_i - eta) / diagonal
  std::vector<int> index;
};

// F(k) and the weights at k (log-sum-exp, shifted by the largest exponent).
template <bool fast>
double dual(const Support& s, const Vec3& k, std::vector<double>& w) {
  const size_t n = s.d.size();
  w.resize(n);
  double top = -INFINITY;
  for (size_t i = 0; i < n; ++i) {
    w[i] = s.log_prior[i] - k.dot(s.d[i]);
    top = std::max(top, w[i]);
  }
  double z = 0;
  for (size_t i = 0; i < n; ++i) z += (w[i] = std::exp(w[i] - top));
  for (size_t i = 0; i < n; ++i) w[i] /= z;
  return top + std::log(z);
}

// True when the plane through eta normal to k has every support vertex more than kMecTolerance
// (diagonals) on its far side: then |sum w_i d_i| > kMecTolerance for every w in the simplex, so Newton
// cannot converge (eta is outside the hull of the support) and need not go on. Newton's k turns into
// such a separating direction within a few steps for points outside.
bool separates(const Support& s, const Vec3& k) {
  const double length = k.norm();
  if (!(length > 0)) return false;
  for (const Vec3& d : s.d)
    if (k.dot(d) <= kMecTolerance * length) return false;
  return true;
}

// Newton with backtracking on the dual; returns the iteration count, or -1 when it did not converge.
// The fast path stops early at a separating k (same result: the reference runs on to the limit).
template <bool fast>
int solve_point(const Support& s, std::vector<double>& w, std::vector<double>& trial) {
  Vec3 k = Vec3::Zero();
  double f = dual<fast>(s, k, w);
  for (int it = 0; it <= kMecMaxIterations; ++it) {
    Vec3 mean = Vec3::Zero();
    for (size_t i = 0; i < w.size(); ++i) mean += w[i] * s.d[i];
    const Vec3 gradient = -mean;
    if (gradient.norm() <= kMecTolerance) return it;
    if (it == kMecMaxIterations) break;
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < w.size(); ++i) H.noalias() += w[i] * s.d[i] * s.d[i].transpose();
    H.noalias() -= mean * mean.transpose();
    // A planar support (eta on a planar face) leaves H singular along the normal, where the gradient
    // is 0 too: a trace-relative ridge keeps the step in the plane.
    H.diagonal().array() += 1e-12 * H.trace();
    Vec3 step;
    if (fast) {
      const Eigen::Matrix3d adj = [&] {
        Eigen::Matrix3d a;
        a.col(0) = H.col(1).cross(H.col(2));
        a.col(1) = H.col(2).cross(H.col(0));
        a.col(2) = H.col(0).cross(H.col(1));
        return a;
      }();
      const double det = H.col(0).dot(adj.col(0));
      if (!(det > 1e-300)) break;  // flat support (eta outside its hull, or a planar face's span)
      step = -(adj * gradient) / det;  // H symmetric: adj^T = adj
    } else {
      const Eigen::LDLT<Eigen::Matrix3d> ldlt(H);
      if (ldlt.info() != Eigen::Success) break;
      step = -ldlt.solve(gradient);
      if (!step.allFinite()) break;
    }
    const double slope = gradient.dot(step);  // < 0: H is positive definite
    if (!(slope < 0)) break;
    // Near the minimum the predicted decrease falls below the rounding of F (a log-sum-exp over the
    // support: about n eps), where Armijo's test only sees noise and would halve a good step away (the
    // iteration then stalls just above the tolerance). There the full Newton step is taken.
    const bool below_rounding = -slope <= kDualRounding * static_cast<double>(s.d.size()) * (1 + std::abs(f));
    double t = 1;
    int halvings = 0;
    double f_new = dual<fast>(s, k + t * step, trial);
    while (!below_rounding && !(f_new <= f + kArmijo * t * slope) && halvings < kMaxHalvings) {
      t *= 0.5;
      ++halvings;
      f_new = dual<fast>(s, k + t * step, trial);
    }
    if (halvings == kMaxHalvings) break;
    k += t * step;
    f = f_new;
    w.swap(trial);
    if (fast && separates(s, k)) break;
  }
  return -1;
}

template <bool fast>
void mec_row(const Eigen::MatrixXd& CV, const Vec3& eta, const Eigen::RowVectorXd& prior, double diagonal,
             Support& s, std::vector<double>& w, Eigen::RowVectorXd& row, int& iterations) {
  // First the prior clamped at 0; where its support does not surround eta (a concave cage, where
  // QMVC is negative) there is no solution with it, so once more with a floor of kMecPriorFloor.
  for (const double floor : {0.0, kMecPriorFloor}) {
    s.log_prior.clear();
    s.d.clear();
    s.index.clear();
    double total = 0;
    for (Eigen::Index i = 0; i < CV.rows(); ++i) total += std::max(prior[i], 0.0);
    if (!(total > 0)) continue;
    for (Eigen::Index i = 0; i < CV.rows(); ++i) {
      const double p = std::max(prior[i], 0.0) / total + floor;
      if (!(p > 0) && fast) continue;  // the fast path drops zero-prior vertices (their weight is 0)
      s.log_prior.push_back(p > 0 ? std::log(p) : -INFINITY);
      s.d.push_back((CV.row(i).transpose() - eta) / diagonal);
      s.index.push_back(static_cast<int>(i));
    }
    iterations = solve_point<fast>(s, w, s.trial);
    if (iterations >= 0) break;
  }
  if (iterations < 0) {
    row = prior;
    return;
  }
  row.setZero(CV.rows());
  for (size_t j = 0; j < s.index.size(); ++j) row[s.index[j]] = w[j];
}

void check_inputs(const Eigen::MatrixXd& CV, const Eigen::MatrixXd& P, const Eigen::MatrixXd& prior) {
  if (prior.rows() != P.rows() || prior.cols() != CV.rows())
    throw Error("mec: the prior has " + std::to_string(prior.rows()) + " x " + std::to_string(prior.cols()) +
                " weights for " + std::to_string(P.rows()) + " points and " + std::to_string(CV.rows()) +
                " cage vertices");
  if (!prior.allFinite()) throw Error("mec: the prior has a NaN or infinite weight");
}

void add(MecReport* report, int iterations) {
  if (!report) return;
  ++report->points;
  if (iterations < 0) {
    ++report->failed;
    report->total_iterations += kMecMaxIterations;
    report->max_iterations = kMecMaxIterations;
  } else {
    report->total_iterations += iterations;
    report->max_iterations = std::max(report->max_iterations, iterations);
  }
}

}  // namespace

Eigen::MatrixXd maximum_entropy_coordinates(const Eigen::MatrixXd& CV, const Eigen::MatrixXd& P,
                                            const Eigen::MatrixXd& prior, MecReport* report, int threads,
                                            const std::function<bool(double)>& progress) {
  check_inputs(CV, P, prior);
  const double diagonal = bbox_diagonal(CV);
  Eigen::MatrixXd W(P.rows(), CV.rows());
  std::vector<int> iterations(static_cast<size_t>(P.rows()));
  parallel_chunks(P.rows(), threads, 64, progress, [&](Eigen::Index begin, Eigen::Index end, int) {
    Support s;
    std::vector<double> w;
    Eigen::RowVectorXd row;
    for (Eigen::Index i = begin; i < end; ++i) {
      mec_row<true>(CV, P.row(i).transpose(), prior.row(i), diagonal, s, w, row, iterations[static_cast<size_t>(i)]);
      W.row(i) = row;
    }
  });
  for (int it : iterations) add(report, it);
  return W;
}

Eigen::MatrixXd maximum_entropy_coordinates_reference(const Eigen::MatrixXd& CV, const Eigen::MatrixXd& P,
                                                      const Eigen::MatrixXd& prior, MecReport* report) {
  check_inputs(CV, P, prior);
  const double diagonal = bbox_diagonal(CV);
  Eigen::MatrixXd W(P.rows(), CV.rows());
  Support s;
  std::vector<double> w;
  Eigen::RowVectorXd row;
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    int iterations = 0;
    mec_row<false>(CV, P.row(i).transpose(), prior.row(i), diagonal, s, w, row, iterations);
    W.row(i) = row;
    add(report, iterations);
  }
  return W;
}

}  // namespace cw
