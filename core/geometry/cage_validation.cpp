#include "core/geometry/cage_validation.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <map>
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include "core/base/error.h"
#include "core/geometry/winding_number.h"

namespace cw {

namespace {

std::string edge_name(int a, int b) {
  return "(" + std::to_string(std::min(a, b) + 1) + "," + std::to_string(std::max(a, b) + 1) + ")";
}

uint64_t undirected_key(int a, int b) {
  const auto lo = static_cast<uint64_t>(std::min(a, b)), hi = static_cast<uint64_t>(std::max(a, b));
  return (lo << 32) | hi;
}

struct EdgeUse {
  int forward = 0;   // traversed from the smaller to the larger vertex index
  int backward = 0;
  int first_face = -1;
  int second_face = -1;
};

}  // namespace

CageReport validate_cage(Mesh& cage) {
  check_mesh(cage);
  const std::string& path = cage.path;
  if (cage.F.empty()) throw Error(path, "cage has no faces");
  CageReport report;

  // Degenerate faces.
  const double diagonal = bbox_diagonal(cage.V);
  if (!(diagonal > 0)) throw Error(path, "cage has zero size (all vertices coincide)");
  const double area_eps = 1e-12 * diagonal * diagonal;
  for (size_t f = 0; f < cage.F.size(); ++f) {
    const auto& face = cage.F[f];
    std::vector<int> sorted(face);
    std::sort(sorted.begin(), sorted.end());
    auto dup = std::adjacent_find(sorted.begin(), sorted.end());
    if (dup != sorted.end())
      throw Error(path, "degenerate cage face " + std::to_string(f + 1) + ": vertex " + std::to_string(*dup + 1) +
                            " appears twice");
    const Eigen::Vector3d a = cage.V.row(face[0]).transpose();
    for (size_t k = 1; k + 1 < face.size(); ++k) {
      const Eigen::Vector3d b = cage.V.row(face[k]).transpose(), c = cage.V.row(face[k + 1]).transpose();
      if (0.5 * (b - a).cross(c - a).norm() <= area_eps)
        throw Error(path, "degenerate cage face " + std::to_string(f + 1) +
                              (face.size() == 3 ? std::string(": zero area")
                                                : ": zero-area triangle (vertices " + std::to_string(face[0] + 1) + "," +
                                                      std::to_string(face[k] + 1) + "," + std::to_string(face[k + 1] + 1) + ")"));
    }
  }

  // Closed, edge-manifold, consistently oriented: each undirected edge used exactly once per direction.
  std::unordered_map<uint64_t, EdgeUse> edges;
  edges.reserve(cage.F.size() * 4);
  for (size_t f = 0; f < cage.F.size(); ++f) {
    const auto& face = cage.F[f];
    for (size_t k = 0; k < face.size(); ++k) {
      const int a = face[k], b = face[(k + 1) % face.size()];
      EdgeUse& use = edges[undirected_key(a, b)];
      (a < b ? use.forward : use.backward)++;
      (use.first_face < 0 ? use.first_face : use.second_face) = static_cast<int>(f);
    }
  }
  // Report the first problem in face order so messages are reproducible.
  for (size_t f = 0; f < cage.F.size(); ++f) {
    const auto& face = cage.F[f];
    for (size_t k = 0; k < face.size(); ++k) {
      const int a = face[k], b = face[(k + 1) % face.size()];
      const EdgeUse& use = edges[undirected_key(a, b)];
      const int total = use.forward + use.backward;
      if (total == 1)
        throw Error(path, "cage is not closed: edge " + edge_name(a, b) + " is used by 1 face (face " +
                              std::to_string(f + 1) + ")");
      if (total > 2)
        throw Error(path, "cage is not edge-manifold: edge " + edge_name(a, b) + " is used by " +
                              std::to_string(total) + " faces");
      if (use.forward != 1)
        throw Error(path, "cage is not consistently oriented: faces " + std::to_string(use.first_face + 1) + " and " +
                              std::to_string(use.second_face + 1) + " traverse edge " + edge_name(a, b) +
                              " in the same direction");
    }
  }

  // Orientation: outward cages have positive signed volume.
  const Eigen::MatrixXi T = triangulate(cage.F);
  const Eigen::RowVector3d center = cage.V.colwise().mean();  // reduces cancellation for far-off cages
  double volume = 0;
  for (Eigen::Index t = 0; t < T.rows(); ++t) {
    const Eigen::Vector3d a = (cage.V.row(T(t, 0)) - center).transpose();
    const Eigen::Vector3d b = (cage.V.row(T(t, 1)) - center).transpose();
    const Eigen::Vector3d c = (cage.V.row(T(t, 2)) - center).transpose();
    volume += a.dot(b.cross(c)) / 6.0;
  }
  if (std::abs(volume) <= 1e-12 * diagonal * diagonal * diagonal)
    throw Error(path, "cage encloses no volume (flat or self-cancelling)");
  if (volume < 0) {
    for (auto& face : cage.F) std::reverse(face.begin(), face.end());
    for (auto& face : cage.FUV) std::reverse(face.begin(), face.end());
    for (auto& face : cage.FN) std::reverse(face.begin(), face.end());
    report.flipped = true;
    report.warnings.push_back((path.empty() ? std::string() : path + ": ") +
                              "cage faces point inward (negative signed volume); flipped them to point outward");
    volume = -volume;
  }
  report.volume = volume;

  std::vector<bool> used(static_cast<size_t>(cage.V.rows()), false);
  for (const auto& face : cage.F)
    for (int i : face) used[static_cast<size_t>(i)] = true;
  const auto unused = std::count(used.begin(), used.end(), false);
  if (unused > 0)
    report.warnings.push_back((path.empty() ? std::string() : path + ": ") + std::to_string(unused) +
                              " cage vertices are not used by any face (they get no weight)");
  return report;
}

std::vector<int> weld_coincident_vertices(Mesh& cage) {
  std::map<std::array<double, 3>, int> index_of;
  std::vector<int> remap(static_cast<size_t>(cage.V.rows()));
  std::vector<int> kept;
  for (Eigen::Index i = 0; i < cage.V.rows(); ++i) {
    auto [it, inserted] =
        index_of.emplace(std::array<double, 3>{cage.V(i, 0), cage.V(i, 1), cage.V(i, 2)}, static_cast<int>(kept.size()));
    if (inserted) kept.push_back(static_cast<int>(i));
    remap[static_cast<size_t>(i)] = it->second;
  }
  Eigen::MatrixXd V(static_cast<Eigen::Index>(kept.size()), 3);
  for (size_t k = 0; k < kept.size(); ++k) V.row(static_cast<Eigen::Index>(k)) = cage.V.row(kept[k]);
  cage.V = std::move(V);
  for (auto& face : cage.F)
    for (int& i : face) i = remap[static_cast<size_t>(i)];
  cage.UV.resize(0, 2);
  cage.FUV.clear();
  cage.N.resize(0, 3);
  cage.FN.clear();
  return kept;
}

int count_points_outside_cage(const Eigen::MatrixXd& P, const Mesh& cage, int threads) {
  return count_outside(winding_number(cage.V, triangulate(cage.F), P, threads));
}

}  // namespace cw
