#include "core/geometry/mesh_checks.h"

#include <Eigen/Geometry>
#include <limits>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>
#include <unordered_map>
#include <utility>

#include "core/geometry/closest_point.h"
#include "core/geometry/mesh.h"

namespace cw {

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

double max_angle_cosine(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d q[3] = {a, b, c};
  double best = -1;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d e1 = q[(k + 1) % 3] - q[k], e2 = q[(k + 2) % 3] - q[k];
    const double len = e1.norm() * e2.norm();
    best = std::max(best, len > 0 ? e1.dot(e2) / len : 1.0);
  }
  return best;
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

namespace {

bool coplanar_direction_inside_angle(const Eigen::Vector3d& d, const Eigen::Vector3d& apex, const Eigen::Vector3d& b1,
                                     const Eigen::Vector3d& b2, double eps) {
  // Does direction d (from the shared apex) run into the triangle (apex, b1, b2) while lying in its plane?
  const Eigen::Vector3d e1 = b1 - apex, e2 = b2 - apex, n = e1.cross(e2);
  const double nn = n.norm(), dn = d.norm();
  if (nn <= 0 || dn <= 0) return true;  // degenerate: counts as touching
  if (std::abs(n.dot(d)) > eps * nn * dn) return false;
  return e1.cross(d).dot(n) >= -eps * nn * dn * e1.norm() && d.cross(e2).dot(n) >= -eps * nn * dn * e2.norm();
}

}  // namespace

namespace {

// True when the corners of B not shared with A lie strictly (beyond eps) on one side of A's plane:
// then B meets A's plane at most in the shared corners, and the pair cannot intersect elsewhere.
bool separated_by_plane(const Eigen::Vector3d* A, const Eigen::Vector3d* B, const int* ib, const int* ia, double eps) {
  const Eigen::Vector3d n = (A[1] - A[0]).cross(A[2] - A[0]);
  const double len = n.norm();
  if (!(len > 0)) return false;
  int above = 0, below = 0, free = 0;
  for (int j = 0; j < 3; ++j) {
    if (ib[j] == ia[0] || ib[j] == ia[1] || ib[j] == ia[2]) continue;
    ++free;
    const double d = n.dot(B[j] - A[0]) / len;
    above += d > eps;
    below += d < -eps;
  }
  return free > 0 && (above == free || below == free);
}

}  // namespace

bool triangles_intersect(const Eigen::Vector3d* A, const int* ia, const Eigen::Vector3d* B, const int* ib, double eps) {
  if (separated_by_plane(A, B, ib, ia, eps) || separated_by_plane(B, A, ia, ib, eps)) return false;
  int shared_a[3] = {-1, -1, -1};  // for each corner of A, the corner of B with the same index
  int shared = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (ia[i] == ib[j]) {
        shared_a[i] = j;
        ++shared;
      }
  if (shared == 0) return triangle_triangle_distance(A[0], A[1], A[2], B[0], B[1], B[2]) <= eps;
  if (shared >= 3) return true;  // the same face twice
  if (shared == 2) {
    // Edge neighbours overlap only when folded flat onto each other: both opposite corners on the same
    // side of the shared edge, in one plane.
    int oa = 0, ob = 0;
    while (shared_a[oa] >= 0) ++oa;
    while (ib[ob] == ia[(oa + 1) % 3] || ib[ob] == ia[(oa + 2) % 3]) ++ob;
    const Eigen::Vector3d s = A[(oa + 1) % 3], t = A[(oa + 2) % 3];
    const Eigen::Vector3d axis = (t - s).normalized();
    Eigen::Vector3d pa = A[oa] - s, pb = B[ob] - s;
    pa -= axis * axis.dot(pa);
    pb -= axis * axis.dot(pb);
    const double la = pa.norm(), lb = pb.norm();
    if (la <= 0 || lb <= 0) return true;
    const double angle = std::atan2(pa.cross(pb).norm(), pa.dot(pb));
    return angle < 1e-6;
  }
  // One shared corner: the opposite edges must keep apart from the other triangle, and no edge from the
  // apex may run inside the other triangle's angle in its plane.
  int ka = 0;
  while (shared_a[ka] < 0) ++ka;
  const int kb = shared_a[ka];
  const Eigen::Vector3d apex = A[ka];
  const Eigen::Vector3d a1 = A[(ka + 1) % 3], a2 = A[(ka + 2) % 3], b1 = B[(kb + 1) % 3], b2 = B[(kb + 2) % 3];
  if (segment_triangle_distance(a1, a2, B[0], B[1], B[2]) <= eps) return true;
  if (segment_triangle_distance(b1, b2, A[0], A[1], A[2]) <= eps) return true;
  const double angle_eps = 1e-9;
  return coplanar_direction_inside_angle(a1 - apex, apex, b1, b2, angle_eps) ||
         coplanar_direction_inside_angle(a2 - apex, apex, b1, b2, angle_eps) ||
         coplanar_direction_inside_angle(b1 - apex, apex, a1, a2, angle_eps) ||
         coplanar_direction_inside_angle(b2 - apex, apex, a1, a2, angle_eps);
}

std::vector<std::pair<int, int>> self_intersecting_pairs(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                                         size_t max_pairs) {
  std::vector<std::pair<int, int>> pairs;
  const Eigen::Index nf = F.rows();
  if (nf < 2) return pairs;
  const double eps = 1e-9 * bbox_diagonal(V);
  // Uniform grid over the face bounding boxes; a pair is tested in the cell holding the low corner of
  // the overlap of their boxes, so each pair is tested once.
  std::vector<Eigen::AlignedBox3d> box(static_cast<size_t>(nf));
  double mean_extent = 0;
  for (Eigen::Index t = 0; t < nf; ++t) {
    for (int k = 0; k < 3; ++k) box[size_t(t)].extend(Eigen::Vector3d(V.row(F(t, k))));
    box[size_t(t)].min().array() -= eps;
    box[size_t(t)].max().array() += eps;
    mean_extent += box[size_t(t)].sizes().maxCoeff();
  }
  mean_extent /= double(nf);
  const Eigen::Vector3d lo = V.colwise().minCoeff().transpose().array() - 2 * eps;
  const Eigen::Vector3d hi = V.colwise().maxCoeff().transpose().array() + 2 * eps;
  const double cell = std::max({mean_extent, (hi - lo).maxCoeff() / 256.0, 1e-300});
  Eigen::Vector3i dims;
  for (int c = 0; c < 3; ++c) dims[c] = std::max(1, int(std::ceil((hi[c] - lo[c]) / cell)));
  auto cell_of = [&](const Eigen::Vector3d& p) {
    Eigen::Vector3i c;
    for (int k = 0; k < 3; ++k) c[k] = std::clamp(int(std::floor((p[k] - lo[k]) / cell)), 0, dims[k] - 1);
    return c;
  };
  std::unordered_map<int64_t, std::vector<int>> cells;
  auto key = [&](const Eigen::Vector3i& c) { return (int64_t(c.z()) * dims.y() + c.y()) * dims.x() + c.x(); };
  for (Eigen::Index t = 0; t < nf; ++t) {
    const Eigen::Vector3i a = cell_of(box[size_t(t)].min()), b = cell_of(box[size_t(t)].max());
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int x = a.x(); x <= b.x(); ++x) cells[key({x, y, z})].push_back(int(t));
  }
  for (const auto& [cell_key, faces] : cells) {
    for (size_t i = 0; i < faces.size(); ++i)
      for (size_t j = i + 1; j < faces.size(); ++j) {
        const int s = faces[i], t = faces[j];
        const Eigen::AlignedBox3d overlap = box[size_t(s)].intersection(box[size_t(t)]);
        if (overlap.isEmpty() || key(cell_of(overlap.min())) != cell_key) continue;
        const Eigen::Vector3d A[3] = {V.row(F(s, 0)), V.row(F(s, 1)), V.row(F(s, 2))};
        const Eigen::Vector3d B[3] = {V.row(F(t, 0)), V.row(F(t, 1)), V.row(F(t, 2))};
        const int ia[3] = {F(s, 0), F(s, 1), F(s, 2)}, ib[3] = {F(t, 0), F(t, 1), F(t, 2)};
        if (triangles_intersect(A, ia, B, ib, eps)) {
          pairs.emplace_back(std::min(s, t), std::max(s, t));
          if (pairs.size() >= max_pairs) return pairs;
        }
      }
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

int self_intersections(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  return int(self_intersecting_pairs(V, F).size());
}

}  // namespace cw
