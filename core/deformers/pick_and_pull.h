#pragma once
// Picking and pulling (lecture, first slide): the picked vertex moves by the drag vector delta and a
// vertex i edge rings away (i <= n) moves by S(i) * delta with
//   S(i) = 1 - (i / (n+1))^(k+1)        k >= 0
//   S(i) = (1 - i / (n+1))^(-k+1)       k <  0
// Rings are breadth-first over mesh edges (CSR adjacency built once per mesh), limited to n rings so
// an update touches only the neighbourhood. The Euclidean variant replaces i/(n+1) by distance/radius
// (vertices at distance >= radius stay put), for meshes made of disconnected parts.
// A pull is linear in delta: its binding is a sparse column s (#V) with deformed = V + s * delta^T;
// several picks form a WeightMatrix with one column per pick: deformed = V + W * D (D = #picks x 3).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/geometry/mesh.h"
#include "core/weights/weight_matrix.h"

namespace cw {

// S(i) above; 0 for i > n. i, n >= 0.
double pick_falloff(int ring, int n, double k);
// Same profile with t = i/(n+1) given directly (t in [0, 1)); 0 for t >= 1.
double pick_falloff_t(double t, double k);

// Vertex-vertex adjacency in compressed rows: neighbours of v are neighbors[offsets[v] .. offsets[v+1]).
struct VertexAdjacency {
  std::vector<int> offsets;    // #V + 1
  std::vector<int> neighbors;  // sorted, unique per vertex
  int num_vertices() const { return offsets.empty() ? 0 : static_cast<int>(offsets.size()) - 1; }
};
// Edges of polygon faces (consecutive corners). cw::Error when a face index is out of range.
VertexAdjacency vertex_adjacency(int num_vertices, const Polygons& F);

enum class PickMode { Rings, Euclidean };

struct Pick {
  int vertex = 0;
  int n = 4;                  // rings (Rings mode)
  double k = 1.0;             // falloff shape
  PickMode mode = PickMode::Rings;
  double radius = 0.0;        // Euclidean mode: influence radius (> 0)
  Eigen::Vector3d delta = Eigen::Vector3d::Zero();
};

// The sparse column of one pick: vertices[j] moves by weights[j] * delta.
struct PickBinding {
  std::vector<int> vertices;
  std::vector<double> weights;
};

// Reusable BFS workspace (visit stamps avoid clearing a #V array per query).
class RingSearch {
 public:
  // Vertices within n rings of `seed` with their ring index, seed first, in BFS order.
  void run(const VertexAdjacency& adjacency, int seed, int n, std::vector<int>& vertices, std::vector<int>& rings);

 private:
  std::vector<std::uint32_t> stamp_;
  std::uint32_t current_ = 0;
  std::vector<int> queue_;
};

// Validates the pick against the mesh (vertex in range, n >= 0, finite k / delta, radius > 0 in
// Euclidean mode) and computes its falloff column. `V` is needed for the Euclidean mode.
PickBinding bind_pick(const VertexAdjacency& adjacency, const Eigen::MatrixXd& V, const Pick& pick,
                      RingSearch* workspace = nullptr);

// Several picks' columns as one sparse #V x #picks weight matrix.
WeightMatrix pick_weight_matrix(const std::vector<PickBinding>& bindings, int num_vertices);

// Interactive pick-and-pull on one mesh: picks accumulate; changing a pick's delta updates only the
// vertices it influences.
class PickAndPull {
 public:
  PickAndPull() = default;
  PickAndPull(const Eigen::MatrixXd& rest, const Polygons& F);

  int add_pick(const Pick& pick);                        // returns the pick's index
  void set_delta(int pick, const Eigen::Vector3d& delta);  // incremental update of deformed()
  void remove_last_pick();
  void clear();

  int num_picks() const { return static_cast<int>(picks_.size()); }
  const Pick& pick(int i) const { return picks_.at(i); }
  const PickBinding& binding(int i) const { return bindings_.at(i); }
  const Eigen::MatrixXd& rest() const { return rest_; }
  const Eigen::MatrixXd& deformed() const { return deformed_; }
  const VertexAdjacency& adjacency() const { return adjacency_; }
  // Per-vertex display value in [0, 1]: the largest falloff of any pick (0 = untouched).
  Eigen::VectorXd falloff() const;
  // deformed = rest + W * D
  WeightMatrix weights() const { return pick_weight_matrix(bindings_, static_cast<int>(rest_.rows())); }
  Eigen::MatrixXd deltas() const;

 private:
  Eigen::MatrixXd rest_, deformed_;
  VertexAdjacency adjacency_;
  RingSearch search_;
  std::vector<Pick> picks_;
  std::vector<PickBinding> bindings_;
};

}  // namespace cw
