#include "assets/generator/mesh_checks.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>
#include <unordered_map>
#include <utility>

#include "core/barycentric_coordinates.h"

namespace cw::assets {

static uint64_t directed_key(int a, int b) { return (uint64_t(uint32_t(a)) << 32) | uint32_t(b); }

std::string closed_manifold_problem(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  std::unordered_map<uint64_t, int> directed;
  directed.reserve(size_t(F.rows()) * 3);
  for (Eigen::Index t = 0; t < F.rows(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = F(t, k), b = F(t, (k + 1) % 3);
      if (a < 0 || a >= V.rows() || b < 0 || b >= V.rows()) return "face index out of range";
      if (a == b) return "face " + std::to_string(t) + " repeats a vertex";
      if (++directed[directed_key(a, b)] > 1)
        return "edge " + std::to_string(a) + "-" + std::to_string(b) + " is used twice in the same direction";
    }
  for (const auto& [key, count] : directed) {
    const int a = int(key >> 32), b = int(key & 0xffffffffu);
    if (!directed.count(directed_key(b, a)))
      return "edge " + std::to_string(a) + "-" + std::to_string(b) + " is a boundary edge";
  }
  // Vertex-manifold: walking the fan around each vertex must visit all its faces.
  std::vector<std::vector<int>> vertex_faces(size_t(V.rows()));
  for (Eigen::Index t = 0; t < F.rows(); ++t)
    for (int k = 0; k < 3; ++k) vertex_faces[size_t(F(t, k))].push_back(int(t));
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    const auto& faces = vertex_faces[size_t(v)];
    if (faces.empty()) continue;
    // map: for each face around v, the next vertex after v -> face
    std::map<int, int> next_of;  // vertex after v in face -> vertex before v in face
    for (int t : faces) {
      int k = 0;
      while (F(t, k) != v) ++k;
      next_of[F(t, (k + 1) % 3)] = F(t, (k + 2) % 3);
    }
    size_t steps = 0;
    const int start = next_of.begin()->first;
    int cur = start;
    do {
      auto it = next_of.find(cur);
      if (it == next_of.end()) return "vertex " + std::to_string(v) + " has an open fan";
      cur = it->second;
      ++steps;
    } while (cur != start && steps <= faces.size());
    if (steps != faces.size()) return "vertex " + std::to_string(v) + " is not manifold (several fans)";
  }
  return "";
}

int face_components(const Eigen::MatrixXi& F, std::vector<int>& component) {
  const int nf = int(F.rows());
  std::vector<int> parent(static_cast<size_t>(nf));
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[size_t(x)] != x) x = parent[size_t(x)] = parent[size_t(parent[size_t(x)])];
    return x;
  };
  std::unordered_map<uint64_t, int> edge_face;
  for (int t = 0; t < nf; ++t)
    for (int k = 0; k < 3; ++k) {
      int a = F(t, k), b = F(t, (k + 1) % 3);
      if (a > b) std::swap(a, b);
      auto [it, inserted] = edge_face.emplace(directed_key(a, b), t);
      if (!inserted) parent[size_t(find(t))] = find(it->second);
    }
  component.assign(size_t(nf), -1);
  std::unordered_map<int, int> root_id;
  for (int t = 0; t < nf; ++t) {
    const int r = find(t);
    auto [it, inserted] = root_id.emplace(r, int(root_id.size()));
    component[size_t(t)] = it->second;
  }
  return int(root_id.size());
}

void remove_unreferenced(Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  std::vector<int> remap(size_t(V.rows()), -1);
  int next = 0;
  for (Eigen::Index t = 0; t < F.rows(); ++t)
    for (int k = 0; k < 3; ++k)
      if (remap[size_t(F(t, k))] < 0) remap[size_t(F(t, k))] = next++;
  // keep the original relative order of vertices
  std::vector<int> order;
  for (Eigen::Index v = 0; v < V.rows(); ++v)
    if (remap[size_t(v)] >= 0) order.push_back(int(v));
  std::vector<int> final_index(size_t(V.rows()), -1);
  Eigen::MatrixXd kept(Eigen::Index(order.size()), 3);
  for (size_t i = 0; i < order.size(); ++i) {
    final_index[size_t(order[i])] = int(i);
    kept.row(Eigen::Index(i)) = V.row(order[i]);
  }
  for (Eigen::Index t = 0; t < F.rows(); ++t)
    for (int k = 0; k < 3; ++k) F(t, k) = final_index[size_t(F(t, k))];
  V = std::move(kept);
}

void keep_largest_component(Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  std::vector<int> component;
  const int count = face_components(F, component);
  if (count <= 1) {
    remove_unreferenced(V, F);
    return;
  }
  std::vector<int> size(size_t(count), 0);
  for (int c : component) ++size[size_t(c)];
  const int best = int(std::max_element(size.begin(), size.end()) - size.begin());
  Eigen::MatrixXi kept(size[size_t(best)], 3);
  Eigen::Index row = 0;
  for (Eigen::Index t = 0; t < F.rows(); ++t)
    if (component[size_t(t)] == best) kept.row(row++) = F.row(t);
  F = std::move(kept);
  remove_unreferenced(V, F);
}

int euler_characteristic(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  std::unordered_map<uint64_t, int> edges;
  for (Eigen::Index t = 0; t < F.rows(); ++t)
    for (int k = 0; k < 3; ++k) {
      int a = F(t, k), b = F(t, (k + 1) % 3);
      if (a > b) std::swap(a, b);
      edges.emplace(directed_key(a, b), 0);
    }
  return int(V.rows()) - int(edges.size()) + int(F.rows());
}

double signed_volume(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  double vol = 0;
  for (Eigen::Index t = 0; t < F.rows(); ++t) {
    const Eigen::Vector3d a = V.row(F(t, 0)), b = V.row(F(t, 1)), c = V.row(F(t, 2));
    vol += a.dot(b.cross(c));
  }
  return vol / 6.0;
}

double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               const Eigen::Vector3d& c) {
  const Eigen::Vector3d w = closest_point_triangle_barycentric(p, a, b, c);
  return (p - (w[0] * a + w[1] * b + w[2] * c)).norm();
}

double min_triangle_angle(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  double best = M_PI;
  for (Eigen::Index t = 0; t < F.rows(); ++t)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = V.row(F(t, k)), q = V.row(F(t, (k + 1) % 3)), r = V.row(F(t, (k + 2) % 3));
      const Eigen::Vector3d u = q - p, w = r - p;
      best = std::min(best, std::atan2(u.cross(w).norm(), u.dot(w)));
    }
  return best;
}

// Segment p-q against triangle (a, b, c), Moller-Trumbore; hits closer than eps (in segment
// parameter) to a segment end that is a shared vertex are ignored by the caller via t_min/t_max.
static bool segment_hits_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b, const Eigen::Vector3d& c, double t_min, double t_max) {
  const Eigen::Vector3d d = q - p, e1 = b - a, e2 = c - a;
  const Eigen::Vector3d s = d.cross(e2);
  const double det = e1.dot(s);
  const double scale = d.norm() * e1.norm() * e2.norm();
  if (std::abs(det) <= 1e-12 * scale) return false;  // parallel (coplanar contact is not counted)
  const double inv = 1.0 / det;
  const Eigen::Vector3d o = p - a;
  const double u = o.dot(s) * inv;
  if (u < 0 || u > 1) return false;
  const Eigen::Vector3d r = o.cross(e1);
  const double v = d.dot(r) * inv;
  if (v < 0 || u + v > 1) return false;
  const double t = e2.dot(r) * inv;
  return t >= t_min && t <= t_max;
}

int self_intersections(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  int count = 0;
  const double eps = 1e-9;
  for (Eigen::Index s = 0; s < F.rows(); ++s)
    for (Eigen::Index t = s + 1; t < F.rows(); ++t) {
      int shared = 0;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) shared += F(s, i) == F(t, j);
      if (shared >= 2) continue;  // edge neighbours: folds are caught by the orientation checks
      bool hit = false;
      for (int pass = 0; pass < 2 && !hit; ++pass) {
        const Eigen::Index A = pass ? t : s, B = pass ? s : t;
        const Eigen::Vector3d a = V.row(F(B, 0)), b = V.row(F(B, 1)), c = V.row(F(B, 2));
        for (int k = 0; k < 3 && !hit; ++k) {
          const int i0 = F(A, k), i1 = F(A, (k + 1) % 3);
          const bool shared0 = (i0 == F(B, 0) || i0 == F(B, 1) || i0 == F(B, 2));
          const bool shared1 = (i1 == F(B, 0) || i1 == F(B, 1) || i1 == F(B, 2));
          hit = segment_hits_triangle(V.row(i0), V.row(i1), a, b, c, shared0 ? eps : -eps, shared1 ? 1 - eps : 1 + eps);
        }
      }
      count += hit;
    }
  return count;
}

}  // namespace cw::assets
