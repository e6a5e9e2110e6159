// Fitted K-influence skinning weights (see skin_weight_fit.h).
#include "core/animation/skin_weight_fit.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include "core/base/error.h"
#include "core/base/thread_count.h"

namespace cw {
namespace {

// min w^T H w - 2 g^T w  subject to w >= 0, sum w = 1, for symmetric positive definite H, by a primal
// active-set method started from the feasible `w` (overwritten with the solution). On the free set F
// the KKT system 2 (H w - g) = nu 1, sum w = 1 gives w_F = a + (nu/2) c with a = H_FF^-1 g_F,
// c = H_FF^-1 1. Returns the objective.
double solve_simplex_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, Eigen::VectorXd& w) {
  const int n = static_cast<int>(H.rows());
  std::vector<char> fixed(static_cast<size_t>(n));
  for (int j = 0; j < n; ++j) {
    if (!(w(j) > 0)) w(j) = 0;
    fixed[static_cast<size_t>(j)] = w(j) == 0;
  }
  const double tol = 1e-13 * std::max(1.0, H.diagonal().cwiseAbs().maxCoeff() + g.cwiseAbs().maxCoeff());
  std::vector<int> F;
  Eigen::MatrixXd Hf;
  Eigen::VectorXd gf, wf;
  for (int iter = 0; iter < 8 * n + 16; ++iter) {
    F.clear();
    for (int j = 0; j < n; ++j)
      if (!fixed[static_cast<size_t>(j)]) F.push_back(j);
    const int m = static_cast<int>(F.size());
    Hf.resize(m, m);
    gf.resize(m);
    for (int a = 0; a < m; ++a) {
      gf(a) = g(F[static_cast<size_t>(a)]);
      for (int b = 0; b < m; ++b) Hf(a, b) = H(F[static_cast<size_t>(a)], F[static_cast<size_t>(b)]);
    }
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(Hf);
    const Eigen::VectorXd a = ldlt.solve(gf), c = ldlt.solve(Eigen::VectorXd::Ones(m));
    const double nu_half = (1.0 - a.sum()) / c.sum();
    wf = a + nu_half * c;
    // Step towards the free-set optimum, stopping at the first weight that reaches 0.
    double alpha = 1.0;
    int block = -1;
    for (int k = 0; k < m; ++k) {
      const double cur = w(F[static_cast<size_t>(k)]), p = wf(k) - cur;
      if (wf(k) < 0 && p < 0 && cur / -p < alpha) {
        alpha = cur / -p;
        block = k;
      }
    }
    for (int k = 0; k < m; ++k) w(F[static_cast<size_t>(k)]) += alpha * (wf(k) - w(F[static_cast<size_t>(k)]));
    if (block >= 0) {
      w(F[static_cast<size_t>(block)]) = 0;
      fixed[static_cast<size_t>(F[static_cast<size_t>(block)])] = 1;
      continue;
    }
    // Optimal on F: release the fixed weight whose multiplier (H w - g)_j - nu/2 is most negative.
    const Eigen::VectorXd r = H * w - g;
    int release = -1;
    double most = -tol;
    for (int j = 0; j < n; ++j)
      if (fixed[static_cast<size_t>(j)] && r(j) - nu_half < most) {
        most = r(j) - nu_half;
        release = j;
      }
    if (release < 0) break;
    fixed[static_cast<size_t>(release)] = 0;
  }
  return w.dot(H * w) - 2.0 * g.dot(w);
}

// The per-vertex programme over joint subsets S of one vertex.
struct VertexFit {
  const Eigen::MatrixXd& G;
  Eigen::VectorXd b;     // B's column of the vertex
  Eigen::VectorXd row;   // W's row
  double lambda;
  Eigen::MatrixXd H;
  Eigen::VectorXd g;

  // Objective (without the constant e_i + lambda |W_i|^2) of S, solving for w in place.
  double solve(const std::vector<int>& S, Eigen::VectorXd& w) {
    const int n = static_cast<int>(S.size());
    H.resize(n, n);
    g.resize(n);
    for (int a = 0; a < n; ++a) {
      const int ja = S[static_cast<size_t>(a)];
      g(a) = b(ja) + lambda * row(ja);
      for (int c = 0; c < n; ++c) H(a, c) = G(ja, S[static_cast<size_t>(c)]);
      H(a, a) += lambda;
    }
    return solve_simplex_qp(H, g, w);
  }
};

// Feasible start for S: W's entries, negatives dropped, normalised (uniform when none is positive).
Eigen::VectorXd start_weights(const Eigen::VectorXd& row, const std::vector<int>& S) {
  Eigen::VectorXd w(static_cast<Eigen::Index>(S.size()));
  for (size_t k = 0; k < S.size(); ++k) w(static_cast<Eigen::Index>(k)) = std::max(0.0, row(S[k]));
  const double sum = w.sum();
  if (sum > 0) w /= sum;
  else w.setConstant(1.0 / static_cast<double>(S.size()));
  return w;
}

// The K largest of `order`'s candidates by weight w (a subset's solution), as joints.
std::vector<int> largest(const std::vector<int>& S, const Eigen::VectorXd& w, int K) {
  std::vector<int> idx(S.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::stable_sort(idx.begin(), idx.end(), [&](int a, int b) { return w(a) > w(b); });
  std::vector<int> out;
  for (int k = 0; k < K && k < static_cast<int>(idx.size()); ++k) out.push_back(S[static_cast<size_t>(idx[static_cast<size_t>(k)])]);
  return out;
}

// Joints of `row` in decreasing weight (ties: lower index first).
std::vector<int> ranked(const Eigen::VectorXd& row) {
  std::vector<int> order(static_cast<size_t>(row.size()));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return row(a) > row(b); });
  return order;
}

void fit_vertex(const Eigen::MatrixXd& W, const SkinFitData& data, int K, const SkinFitOptions& options,
                double lambda, Eigen::Index i, SkinInfluences& out) {
  const int J = static_cast<int>(W.cols());
  VertexFit fit{data.G, data.B.col(i), W.row(i).transpose(), lambda, {}, {}};
  const std::vector<int> order = ranked(fit.row);
  const int k = std::min(K, J);
  const int pool_size = std::min(J, k + std::max(0, options.extra_candidates));
  const std::vector<int> pool(order.begin(), order.begin() + pool_size);

  std::vector<int> S(order.begin(), order.begin() + k);
  Eigen::VectorXd w = start_weights(fit.row, S);
  double best = fit.solve(S, w);
  if (pool_size > k) {
    Eigen::VectorXd wp = start_weights(fit.row, pool);
    fit.solve(pool, wp);
    std::vector<int> S2 = largest(pool, wp, k);
    Eigen::VectorXd w2 = start_weights(fit.row, S2);
    const double v2 = fit.solve(S2, w2);
    if (v2 < best) {
      best = v2;
      S = S2;
      w = w2;
    }
  }
  const double scale = 1e-12 * (std::abs(best) + data.e(i) + lambda * fit.row.squaredNorm());
  for (int pass = 0; pass < options.swap_passes && pool_size > k; ++pass) {
    bool improved = false;
    for (int s = 0; s < k; ++s)
      for (int c : pool) {
        if (std::find(S.begin(), S.end(), c) != S.end()) continue;
        std::vector<int> S2 = S;
        S2[static_cast<size_t>(s)] = c;
        Eigen::VectorXd w2 = w;  // the swapped-out weight goes to the new joint: still feasible
        const double v = fit.solve(S2, w2);
        if (v < best - scale) {
          best = v;
          S = S2;
          w = w2;
          improved = true;
        }
      }
    if (!improved) break;
  }
  store_influence_row(w.data(), S.data(), k, i, out);
}

}  // namespace

void SkinFitData::add_pose(const Eigen::MatrixXd& T, const Eigen::MatrixXd& D) {
  if (T.cols() != 3 || D.cols() != 3) throw Error("skin fit: poses must be #joints x 3 and #vertices x 3");
  if (poses == 0) {
    G = Eigen::MatrixXd::Zero(T.rows(), T.rows());
    B = Eigen::MatrixXd::Zero(T.rows(), D.rows());
    e = Eigen::VectorXd::Zero(D.rows());
  }
  if (T.rows() != G.rows() || D.rows() != B.cols())
    throw Error("skin fit: pose " + std::to_string(poses) + " has " + std::to_string(T.rows()) + " joints and " +
                std::to_string(D.rows()) + " vertices, earlier poses " + std::to_string(G.rows()) + " and " +
                std::to_string(B.cols()));
  G.noalias() += T * T.transpose();
  B.noalias() += T * D.transpose();
  e += D.rowwise().squaredNorm();
  ++poses;
}

void store_influence_row(const double* weights, const int* joints, int n, Eigen::Index i, SkinInfluences& out) {
  std::vector<int> idx(static_cast<size_t>(n));
  std::iota(idx.begin(), idx.end(), 0);
  std::stable_sort(idx.begin(), idx.end(), [&](int a, int b) { return weights[a] > weights[b]; });
  double sum = 0;
  for (int s = 0; s < n; ++s) sum += std::max(0.0, weights[s]);
  if (!(sum > 0)) throw Error("vertex " + std::to_string(i) + " has no positive skinning weight");
  const int K = out.influences();
  out.joints.row(i).setZero();
  out.weights.row(i).setZero();
  int slot = 0;
  for (int s = 0; s < n && slot < K; ++s) {
    const int k = idx[static_cast<size_t>(s)];
    const float w = float(std::max(0.0, weights[k]) / sum);
    if (w <= 0.0f) continue;
    out.joints(i, slot) = joints[k];
    out.weights(i, slot) = w;
    ++slot;
  }
  // The float rounding residual goes on the largest weight, so the stored weights sum to 1 within
  // one rounding per weight in any order of float summation (what glTF validators check).
  double rest = 0;
  for (int s = 1; s < slot; ++s) rest += out.weights(i, s);
  out.weights(i, 0) = float(1.0 - rest);
}

SkinInfluences topk_skin_weights(const Eigen::MatrixXd& W, int K) {
  if (K < 1) throw Error("skin weights: influences must be at least 1, got " + std::to_string(K));
  SkinInfluences out;
  out.joints = Eigen::MatrixXi::Zero(W.rows(), K);
  out.weights = Eigen::MatrixXf::Zero(W.rows(), K);
  const int k = std::min<int>(K, static_cast<int>(W.cols()));
  std::vector<double> w(static_cast<size_t>(k));
  for (Eigen::Index i = 0; i < W.rows(); ++i) {
    const std::vector<int> order = ranked(W.row(i).transpose());
    for (int s = 0; s < k; ++s) w[static_cast<size_t>(s)] = std::max(0.0, W(i, order[static_cast<size_t>(s)]));
    store_influence_row(w.data(), order.data(), k, i, out);
  }
  return out;
}

SkinInfluences fit_skin_weights(const Eigen::MatrixXd& W, const SkinFitData& data, int K,
                                const SkinFitOptions& options) {
  if (K < 1) throw Error("skin fit: influences must be at least 1, got " + std::to_string(K));
  if (data.poses == 0) throw Error("skin fit: no poses to fit");
  if (data.G.rows() != W.cols() || data.B.cols() != W.rows())
    throw Error("skin fit: W is " + std::to_string(W.rows()) + "x" + std::to_string(W.cols()) + " but the poses have " +
                std::to_string(data.B.cols()) + " vertices and " + std::to_string(data.G.rows()) + " joints");
  if (!W.allFinite() || !data.G.allFinite() || !data.B.allFinite())
    throw Error("skin fit: NaN or infinite weights or poses");
  const double mean_diagonal = W.cols() > 0 ? data.G.trace() / static_cast<double>(W.cols()) : 0.0;
  const double lambda = mean_diagonal > 0 ? options.ridge * mean_diagonal : 1.0;
  SkinInfluences out;
  out.joints = Eigen::MatrixXi::Zero(W.rows(), K);
  out.weights = Eigen::MatrixXf::Zero(W.rows(), K);
  const Eigen::Index n = W.rows();
  const int threads = worker_thread_count(std::max(0, options.threads), n / 256);
  // Vertices are interleaved over the threads (neighbouring rows cost alike); every row is
  // independent, so the result does not depend on the thread count.
  std::vector<std::thread> workers;
  std::vector<std::string> failures(static_cast<size_t>(threads));
  auto work = [&](int t) {
    try {
      for (Eigen::Index i = t; i < n; i += threads) fit_vertex(W, data, K, options, lambda, i, out);
    } catch (const std::exception& e) {
      failures[static_cast<size_t>(t)] = e.what();
    }
  };
  for (int t = 1; t < threads; ++t) workers.emplace_back(work, t);
  work(0);
  for (auto& th : workers) th.join();
  for (const std::string& f : failures)
    if (!f.empty()) throw Error(f);
  return out;
}

}  // namespace cw
