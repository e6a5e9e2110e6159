#include "core/deformers/pick_and_pull.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/base/error.h"

namespace cw {

double pick_falloff_t(double t, double k) {
  if (t >= 1.0) return 0.0;
  if (t <= 0.0) return 1.0;
  return k >= 0 ? 1.0 - std::pow(t, k + 1.0) : std::pow(1.0 - t, -k + 1.0);
}

double pick_falloff(int ring, int n, double k) {
  if (ring > n) return 0.0;
  return pick_falloff_t(static_cast<double>(ring) / (n + 1), k);
}

VertexAdjacency vertex_adjacency(int num_vertices, const Polygons& F) {
  VertexAdjacency adj;
  std::vector<int> degree(static_cast<size_t>(num_vertices) + 1, 0);
  for (size_t fi = 0; fi < F.size(); ++fi)
    for (int v : F[fi])
      if (v < 0 || v >= num_vertices)
        throw Error("face " + std::to_string(fi + 1) + " references vertex " + std::to_string(v) + " but there are only " +
                    std::to_string(num_vertices));
  for (const auto& f : F)
    for (size_t c = 0; c < f.size(); ++c) {
      const int a = f[c], b = f[(c + 1) % f.size()];
      if (a == b) continue;
      ++degree[a];
      ++degree[b];
    }
  adj.offsets.assign(static_cast<size_t>(num_vertices) + 1, 0);
  for (int v = 0; v < num_vertices; ++v) adj.offsets[v + 1] = adj.offsets[v] + degree[v];
  std::vector<int> fill(adj.offsets.begin(), adj.offsets.end() - 1);
  adj.neighbors.resize(static_cast<size_t>(adj.offsets.back()));
  for (const auto& f : F)
    for (size_t c = 0; c < f.size(); ++c) {
      const int a = f[c], b = f[(c + 1) % f.size()];
      if (a == b) continue;
      adj.neighbors[fill[a]++] = b;
      adj.neighbors[fill[b]++] = a;
    }
  // Each interior edge appears twice (once per adjacent face): sort and compact every row.
  int write = 0;
  for (int v = 0; v < num_vertices; ++v) {
    auto first = adj.neighbors.begin() + adj.offsets[v], last = adj.neighbors.begin() + adj.offsets[v + 1];
    std::sort(first, last);
    const int start = write;
    for (auto it = first; it != last; ++it)
      if (write == start || adj.neighbors[write - 1] != *it) adj.neighbors[write++] = *it;
    adj.offsets[v] = start;
  }
  adj.offsets[num_vertices] = write;
  adj.neighbors.resize(static_cast<size_t>(write));
  return adj;
}

void RingSearch::run(const VertexAdjacency& adj, int seed, int n, std::vector<int>& vertices,
                     std::vector<int>& rings) {
  const int count = adj.num_vertices();
  if (static_cast<int>(stamp_.size()) != count) {
    stamp_.assign(static_cast<size_t>(count), 0);
    current_ = 0;
  }
  if (++current_ == 0) {  // wrapped: reset stamps once every 2^32 searches
    std::fill(stamp_.begin(), stamp_.end(), 0);
    current_ = 1;
  }
  vertices.clear();
  rings.clear();
  vertices.push_back(seed);
  rings.push_back(0);
  stamp_[seed] = current_;
  for (size_t head = 0; head < vertices.size(); ++head) {
    const int v = vertices[head], ring = rings[head];
    if (ring == n) continue;  // do not expand beyond n rings
    for (int e = adj.offsets[v]; e < adj.offsets[v + 1]; ++e) {
      const int w = adj.neighbors[e];
      if (stamp_[w] == current_) continue;
      stamp_[w] = current_;
      vertices.push_back(w);
      rings.push_back(ring + 1);
    }
  }
}

static void validate_pick(const Pick& p, int num_vertices) {
  const std::string who = "pick of vertex " + std::to_string(p.vertex);
  if (p.vertex < 0 || p.vertex >= num_vertices)
    throw Error(who + ": vertex out of range (the mesh has " + std::to_string(num_vertices) + " vertices)");
  if (!std::isfinite(p.k)) throw Error(who + ": k is NaN or infinite");
  if (!p.delta.allFinite()) throw Error(who + ": delta is NaN or infinite");
  if (p.mode == PickMode::Rings && p.n < 0) throw Error(who + ": n must be >= 0");
  if (p.mode == PickMode::Euclidean && !(std::isfinite(p.radius) && p.radius > 0))
    throw Error(who + ": radius must be a positive number");
}

PickBinding bind_pick(const VertexAdjacency& adjacency, const Eigen::MatrixXd& V, const Pick& pick,
                      RingSearch* workspace) {
  const int count = static_cast<int>(V.rows());
  validate_pick(pick, count);
  PickBinding b;
  if (pick.mode == PickMode::Rings) {
    if (adjacency.num_vertices() != count) throw Error("pick: adjacency does not match the mesh");
    RingSearch local;
    RingSearch& search = workspace ? *workspace : local;
    std::vector<int> rings;
    search.run(adjacency, pick.vertex, pick.n, b.vertices, rings);
    b.weights.resize(b.vertices.size());
    for (size_t j = 0; j < rings.size(); ++j) b.weights[j] = pick_falloff(rings[j], pick.n, pick.k);
  } else {
    const Eigen::RowVector3d centre = V.row(pick.vertex);
    for (int v = 0; v < count; ++v) {
      const double t = (V.row(v) - centre).norm() / pick.radius;
      if (t < 1.0) {
        b.vertices.push_back(v);
        b.weights.push_back(pick_falloff_t(t, pick.k));
      }
    }
  }
  return b;
}

WeightMatrix pick_weight_matrix(const std::vector<PickBinding>& bindings, int num_vertices) {
  std::vector<Eigen::Triplet<double>> triplets;
  for (size_t c = 0; c < bindings.size(); ++c)
    for (size_t j = 0; j < bindings[c].vertices.size(); ++j)
      triplets.emplace_back(bindings[c].vertices[j], static_cast<int>(c), bindings[c].weights[j]);
  SparseRowMatrix W(num_vertices, static_cast<Eigen::Index>(bindings.size()));
  W.setFromTriplets(triplets.begin(), triplets.end());
  return WeightMatrix::from_sparse(std::move(W));
}

PickAndPull::PickAndPull(const Eigen::MatrixXd& rest, const Polygons& F)
    : rest_(rest), deformed_(rest), adjacency_(vertex_adjacency(static_cast<int>(rest.rows()), F)) {}

int PickAndPull::add_pick(const Pick& pick) {
  PickBinding b = bind_pick(adjacency_, rest_, pick, &search_);
  for (size_t j = 0; j < b.vertices.size(); ++j) deformed_.row(b.vertices[j]) += b.weights[j] * pick.delta.transpose();
  picks_.push_back(pick);
  bindings_.push_back(std::move(b));
  return num_picks() - 1;
}

void PickAndPull::set_delta(int i, const Eigen::Vector3d& delta) {
  if (i < 0 || i >= num_picks()) throw Error("pick " + std::to_string(i) + " does not exist");
  if (!delta.allFinite()) throw Error("pick: delta is NaN or infinite");
  const Eigen::RowVector3d change = (delta - picks_[i].delta).transpose();
  const PickBinding& b = bindings_[i];
  for (size_t j = 0; j < b.vertices.size(); ++j) deformed_.row(b.vertices[j]) += b.weights[j] * change;
  picks_[i].delta = delta;
}

void PickAndPull::remove_last_pick() {
  if (picks_.empty()) return;
  set_delta(num_picks() - 1, Eigen::Vector3d::Zero());
  picks_.pop_back();
  bindings_.pop_back();
}

void PickAndPull::clear() {
  picks_.clear();
  bindings_.clear();
  deformed_ = rest_;
}

Eigen::VectorXd PickAndPull::falloff() const {
  Eigen::VectorXd f = Eigen::VectorXd::Zero(rest_.rows());
  for (const auto& b : bindings_)
    for (size_t j = 0; j < b.vertices.size(); ++j) f[b.vertices[j]] = std::max(f[b.vertices[j]], b.weights[j]);
  return f;
}

Eigen::MatrixXd PickAndPull::deltas() const {
  Eigen::MatrixXd D(num_picks(), 3);
  for (int i = 0; i < num_picks(); ++i) D.row(i) = picks_[i].delta.transpose();
  return D;
}

}  // namespace cw
