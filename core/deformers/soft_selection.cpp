#include "core/deformers/soft_selection.h"

#include <cmath>
#include <string>

#include "core/base/error.h"

namespace cw {

namespace {

void check_seeds(int count, const std::vector<int>& seeds) {
  for (int s : seeds)
    if (s < 0 || s >= count)
      throw Error("soft selection: point " + std::to_string(s) + " does not exist (there are " +
                  std::to_string(count) + " points)");
}

VertexAdjacency adjacency_of_edges(int count, const std::vector<std::pair<int, int>>& edges) {
  Polygons F;
  F.reserve(edges.size());
  for (const auto& [a, b] : edges) F.push_back({a, b});
  return vertex_adjacency(count, F);  // a two-corner "face" is one edge
}

}  // namespace

std::vector<int> ring_distances(const VertexAdjacency& adjacency, const std::vector<int>& seeds, int max_rings) {
  const int count = adjacency.num_vertices();
  check_seeds(count, seeds);
  std::vector<int> ring(size_t(count), -1);
  std::vector<int> frontier, next;
  for (int s : seeds)
    if (ring[size_t(s)] < 0) ring[size_t(s)] = 0, frontier.push_back(s);
  for (int r = 1; r <= max_rings && !frontier.empty(); ++r) {
    next.clear();
    for (int v : frontier)
      for (int e = adjacency.offsets[size_t(v)]; e < adjacency.offsets[size_t(v) + 1]; ++e) {
        const int w = adjacency.neighbors[size_t(e)];
        if (ring[size_t(w)] < 0) ring[size_t(w)] = r, next.push_back(w);
      }
    frontier.swap(next);
  }
  return ring;
}

Eigen::VectorXd soft_selection_weights(const VertexAdjacency& adjacency, const std::vector<int>& seeds, int n,
                                       double k) {
  if (n < 0) throw Error("soft selection: n (rings) must be 0 or more, not " + std::to_string(n));
  if (!std::isfinite(k)) throw Error("soft selection: k must be a finite number");
  const std::vector<int> ring = ring_distances(adjacency, seeds, n);
  Eigen::VectorXd w = Eigen::VectorXd::Zero(Eigen::Index(ring.size()));
  for (size_t i = 0; i < ring.size(); ++i)
    if (ring[i] >= 0) w[Eigen::Index(i)] = pick_falloff(ring[i], n, k);
  return w;
}

Eigen::VectorXd soft_selection_weights_euclidean(const Eigen::MatrixXd& P, const std::vector<int>& seeds,
                                                 double radius, double k) {
  if (!(radius > 0) || !std::isfinite(radius)) throw Error("soft selection: the radius must be a positive number");
  if (!std::isfinite(k)) throw Error("soft selection: k must be a finite number");
  check_seeds(int(P.rows()), seeds);
  Eigen::VectorXd w = Eigen::VectorXd::Zero(P.rows());
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    double nearest = INFINITY;
    for (int s : seeds) nearest = std::min(nearest, (P.row(i) - P.row(s)).norm());
    w[i] = nearest == 0.0 ? 1.0 : pick_falloff_t(nearest / radius, k);
  }
  for (int s : seeds) w[s] = 1.0;
  return w;
}

VertexAdjacency lattice_adjacency(int l, int m, int n) {
  std::vector<std::pair<int, int>> edges;
  auto index = [&](int i, int j, int k) { return (i * m + j) * n + k; };
  for (int i = 0; i < l; ++i)
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < n; ++k) {
        if (i + 1 < l) edges.push_back({index(i, j, k), index(i + 1, j, k)});
        if (j + 1 < m) edges.push_back({index(i, j, k), index(i, j + 1, k)});
        if (k + 1 < n) edges.push_back({index(i, j, k), index(i, j, k + 1)});
      }
  return adjacency_of_edges(l * m * n, edges);
}

VertexAdjacency chain_adjacency(int count) {
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i + 1 < count; ++i) edges.push_back({i, i + 1});
  return adjacency_of_edges(count, edges);
}

}  // namespace cw
