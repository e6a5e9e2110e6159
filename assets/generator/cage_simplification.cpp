#include "assets/generator/cage_simplification.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <queue>
#include <tuple>
#include <vector>

#include "core/geometry/mesh_checks.h"
#include "core/geometry/winding_number.h"

namespace cw::assets {
namespace {

using Vec3 = Eigen::Vector3d;


// Uniform grid of point indices for box queries.
struct PointGrid {
  Eigen::Vector3d lo;
  double cell = 1;
  Eigen::Vector3i dims;
  std::vector<std::vector<int>> bins;
  const Eigen::MatrixXd* P = nullptr;

  void build(const Eigen::MatrixXd& points, double cell_size) {
    P = &points;
    cell = cell_size;
    lo = points.colwise().minCoeff().transpose().array() - 1e-9;
    const Eigen::Vector3d hi = points.colwise().maxCoeff().transpose();
    for (int c = 0; c < 3; ++c) dims[c] = std::max(1, int(std::ceil((hi[c] - lo[c]) / cell)) + 1);
    bins.assign(size_t(dims.prod()), {});
    for (Eigen::Index i = 0; i < points.rows(); ++i) bins[size_t(bin_of(points.row(i).transpose()))].push_back(int(i));
  }
  Eigen::Vector3i coords(const Eigen::Vector3d& p) const {
    Eigen::Vector3i c;
    for (int k = 0; k < 3; ++k) c[k] = std::clamp(int(std::floor((p[k] - lo[k]) / cell)), 0, dims[k] - 1);
    return c;
  }
  int bin_of(const Eigen::Vector3d& p) const {
    const Eigen::Vector3i c = coords(p);
    return (c.z() * dims.y() + c.y()) * dims.x() + c.x();
  }
  template <class Fn>
  void for_each_in_box(const Eigen::Vector3d& bmin, const Eigen::Vector3d& bmax, Fn&& fn) const {
    const Eigen::Vector3i a = coords(bmin), b = coords(bmax);
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int x = a.x(); x <= b.x(); ++x)
          for (int i : bins[size_t((z * dims.y() + y) * dims.x() + x)]) {
            const Eigen::Vector3d p = P->row(i).transpose();
            if ((p.array() >= bmin.array()).all() && (p.array() <= bmax.array()).all()) fn(p);
          }
  }
};

class Simplifier {
 public:
  Simplifier(Eigen::MatrixXd& V, Eigen::MatrixXi& F, const ImplicitField& field, const Eigen::MatrixXd& points,
             const CageSimplificationOptions& opt)
      : V_(V), F_(F), field_(field), opt_(opt) {
    for (Eigen::Index v = 0; v < V.rows(); ++v) pos_.push_back(V.row(v).transpose());
    for (Eigen::Index t = 0; t < F.rows(); ++t) faces_.push_back({F(t, 0), F(t, 1), F(t, 2)});
    face_alive_.assign(faces_.size(), true);
    vertex_alive_.assign(pos_.size(), true);
    stamp_.assign(pos_.size(), 0);
    vf_.assign(pos_.size(), {});
    Q_.assign(pos_.size(), Eigen::Matrix4d::Zero());
    for (size_t t = 0; t < faces_.size(); ++t) {
      for (int k = 0; k < 3; ++k) vf_[size_t(faces_[t][k])].push_back(int(t));
      const Vec3 a = pos_[size_t(faces_[t][0])], b = pos_[size_t(faces_[t][1])], c = pos_[size_t(faces_[t][2])];
      Vec3 n = (b - a).cross(c - a);
      const double len = n.norm();
      if (len <= 0) continue;
      n /= len;
      Eigen::Vector4d plane(n.x(), n.y(), n.z(), -n.dot(a));
      const Eigen::Matrix4d K = plane * plane.transpose();
      for (int k = 0; k < 3; ++k) Q_[size_t(faces_[t][k])] += K;
    }
    grid_.build(points, 0.1);
    cos_max_turn_ = std::cos(opt.max_normal_turn_degrees * M_PI / 180.0);
    cos_min_angle_ = std::cos(opt.min_angle_degrees * M_PI / 180.0);
  }

  void run() {
    int alive = int(pos_.size());
    for (size_t v = 0; v < pos_.size(); ++v)
      for (int u : neighbours(int(v)))
        if (int(v) < u) push(int(v), u);
    while (alive > opt_.target_vertices && !queue_.empty()) {
      const auto [cost, u, v, su, sv] = queue_.top();
      queue_.pop();
      if (!vertex_alive_[size_t(u)] || !vertex_alive_[size_t(v)] || stamp_[size_t(u)] != su ||
          stamp_[size_t(v)] != sv)
        continue;
      Vec3 p;
      if (!best_valid_position(u, v, /*full=*/true, p, nullptr)) continue;
      collapse(u, v, p);
      --alive;
      // The collapse changed the geometry seen by every edge touching u's 1-ring: invalidate their
      // queue entries and re-evaluate them (an edge rejected before may be acceptable now).
      std::vector<int> ring = neighbours(u);
      ring.push_back(u);
      for (int w : ring) ++stamp_[size_t(w)];
      std::vector<std::pair<int, int>> edges;
      for (int w : ring)
        for (int x : neighbours(w)) edges.emplace_back(std::min(w, x), std::max(w, x));
      std::sort(edges.begin(), edges.end());
      edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
      for (const auto& [a, b] : edges) push(a, b);
    }
    write_back();
  }

 private:
  using Entry = std::tuple<double, int, int, int, int>;  // cost, u, v, stamp u, stamp v

  std::vector<int> neighbours(int v) const {
    std::vector<int> n;
    for (int t : vf_[size_t(v)])
      for (int k = 0; k < 3; ++k)
        if (faces_[size_t(t)][k] != v) n.push_back(faces_[size_t(t)][k]);
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
    return n;
  }

  void push(int u, int v) {
    if (u > v) std::swap(u, v);
    Vec3 p;
    double cost;
    if (best_valid_position(u, v, /*full=*/false, p, &cost)) queue_.emplace(cost, u, v, stamp_[size_t(u)], stamp_[size_t(v)]);
  }

  double quadric_cost(const Eigen::Matrix4d& Q, const Vec3& p) const {
    const Eigen::Vector4d h(p.x(), p.y(), p.z(), 1.0);
    return std::max(0.0, h.dot(Q * h));
  }

  // Candidate positions in increasing cost; returns the first that passes the checks.
  bool best_valid_position(int u, int v, bool full, Vec3& best, double* best_cost) {
    if (!topology_allows(u, v)) return false;
    const Eigen::Matrix4d Q = Q_[size_t(u)] + Q_[size_t(v)];
    const Vec3 pu = pos_[size_t(u)], pv = pos_[size_t(v)];
    std::vector<std::pair<double, Vec3>> candidates;
    const Eigen::Matrix3d A = Q.topLeftCorner<3, 3>();
    if (std::abs(A.determinant()) > 1e-10) {
      const Vec3 opt = A.inverse() * (-Q.topRightCorner<3, 1>());
      if ((opt - 0.5 * (pu + pv)).norm() < (pu - pv).norm()) candidates.emplace_back(0, opt);
    }
    candidates.emplace_back(0, 0.5 * (pu + pv));
    candidates.emplace_back(0, pu);
    candidates.emplace_back(0, pv);
    const double length_term = opt_.length_weight * (pu - pv).squaredNorm();
    for (auto& c : candidates) c.first = quadric_cost(Q, c.second) + length_term;
    std::stable_sort(candidates.begin(), candidates.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    for (const auto& [cost, p] : candidates) {
      if (!geometry_allows(u, v, p)) continue;
      if (full && !enclosure_allows(u, v, p)) continue;
      best = p;
      if (best_cost) *best_cost = cost;
      return true;
    }
    return false;
  }

  bool topology_allows(int u, int v) const {
    std::vector<int> shared_faces;
    for (int t : vf_[size_t(u)])
      for (int k = 0; k < 3; ++k)
        if (faces_[size_t(t)][k] == v) shared_faces.push_back(t);
    if (shared_faces.size() != 2) return false;
    const std::vector<int> nu = neighbours(u), nv = neighbours(v);
    std::vector<int> common;
    std::set_intersection(nu.begin(), nu.end(), nv.begin(), nv.end(), std::back_inserter(common));
    if (common.size() != 2) return false;
    for (int o : common)
      if (neighbours(o).size() <= 3) return false;
    return nu.size() + nv.size() - 4 >= 3;
  }

  // The faces after the collapse (u, v -> p) that replace faces around u and v.
  void changed_faces(int u, int v, std::vector<std::array<int, 3>>& old_faces, std::vector<int>& old_ids) const {
    old_ids.clear();
    for (int t : vf_[size_t(u)]) old_ids.push_back(t);
    for (int t : vf_[size_t(v)]) old_ids.push_back(t);
    std::sort(old_ids.begin(), old_ids.end());
    old_ids.erase(std::unique(old_ids.begin(), old_ids.end()), old_ids.end());
    old_faces.clear();
    for (int t : old_ids) old_faces.push_back(faces_[size_t(t)]);
  }

  static bool has(const std::array<int, 3>& f, int x) { return f[0] == x || f[1] == x || f[2] == x; }

  Vec3 corner(const std::array<int, 3>& f, int k, int u, int v, const Vec3& p) const {
    return (f[k] == u || f[k] == v) ? p : pos_[size_t(f[k])];
  }


  // Normals may not turn too far; angles may not drop below the minimum unless the collapse improves
  // the worst angle of its neighbourhood (so slivers of the input can be collapsed away).
  bool geometry_allows(int u, int v, const Vec3& p) const {
    std::vector<std::array<int, 3>> old_faces;
    std::vector<int> ids;
    changed_faces(u, v, old_faces, ids);
    double old_worst = -1, new_worst = -1;  // cosines of the smallest angles
    for (const auto& f : old_faces) {
      const Vec3 a0 = pos_[size_t(f[0])], b0 = pos_[size_t(f[1])], c0 = pos_[size_t(f[2])];
      old_worst = std::max(old_worst, max_angle_cosine(a0, b0, c0));
      if (has(f, u) && has(f, v)) continue;  // removed
      const Vec3 a = corner(f, 0, u, v, p), b = corner(f, 1, u, v, p), c = corner(f, 2, u, v, p);
      const Vec3 n_old = (b0 - a0).cross(c0 - a0), n_new = (b - a).cross(c - a);
      if (n_new.norm() < 1e-12) return false;
      if (n_old.normalized().dot(n_new.normalized()) < cos_max_turn_) return false;
      new_worst = std::max(new_worst, max_angle_cosine(a, b, c));
    }
    return new_worst <= cos_min_angle_ || new_worst < old_worst;
  }

  bool enclosure_allows(int u, int v, const Vec3& p) const {
    std::vector<std::array<int, 3>> old_faces;
    std::vector<int> ids;
    changed_faces(u, v, old_faces, ids);
    Vec3 bmin = p, bmax = p;
    for (const auto& f : old_faces)
      for (int k = 0; k < 3; ++k) {
        bmin = bmin.cwiseMin(pos_[size_t(f[k])]);
        bmax = bmax.cwiseMax(pos_[size_t(f[k])]);
      }
    // new faces keep their clearance from the shape
    for (const auto& f : old_faces) {
      if (has(f, u) && has(f, v)) continue;
      const Vec3 a = corner(f, 0, u, v, p), b = corner(f, 1, u, v, p), c = corner(f, 2, u, v, p);
      const double longest = std::max({(a - b).norm(), (b - c).norm(), (c - a).norm()});
      const int m = std::clamp(int(std::ceil(longest / (1.5 * opt_.clearance))), 2, 12);
      for (int i = 0; i <= m; ++i)
        for (int j = 0; i + j <= m; ++j) {
          const Vec3 s = a + (b - a) * (double(i) / m) + (c - a) * (double(j) / m);
          if (field_.value(s) < opt_.clearance) return false;
        }
    }
    // no shape sample point changes side
    bool ok = true;
    grid_.for_each_in_box(bmin, bmax, [&](const Vec3& q) {
      if (!ok) return;
      double change = 0;
      for (const auto& f : old_faces) {
        change -= solid_angle(q, pos_[size_t(f[0])], pos_[size_t(f[1])], pos_[size_t(f[2])]);
        if (has(f, u) && has(f, v)) continue;
        change += solid_angle(q, corner(f, 0, u, v, p), corner(f, 1, u, v, p), corner(f, 2, u, v, p));
      }
      if (std::abs(change) > 2.0 * M_PI) ok = false;  // winding number changed by ~1
    });
    return ok;
  }

  void collapse(int u, int v, const Vec3& p) {
    for (int t : vf_[size_t(v)]) {
      auto& f = faces_[size_t(t)];
      if (has(f, u)) {
        face_alive_[size_t(t)] = false;
        for (int k = 0; k < 3; ++k) {
          auto& list = vf_[size_t(f[k])];
          if (f[k] != v) list.erase(std::remove(list.begin(), list.end(), t), list.end());
        }
      } else {
        for (int k = 0; k < 3; ++k)
          if (f[k] == v) f[k] = u;
        vf_[size_t(u)].push_back(t);
      }
    }
    vf_[size_t(v)].clear();
    vertex_alive_[size_t(v)] = false;
    pos_[size_t(u)] = p;
    Q_[size_t(u)] += Q_[size_t(v)];
    ++stamp_[size_t(u)];
    ++stamp_[size_t(v)];
  }

  void write_back() {
    std::vector<int> remap(pos_.size(), -1);
    int n = 0;
    for (size_t v = 0; v < pos_.size(); ++v)
      if (vertex_alive_[v] && !vf_[v].empty()) remap[v] = n++;
    V_.resize(n, 3);
    for (size_t v = 0; v < pos_.size(); ++v)
      if (remap[v] >= 0) V_.row(remap[v]) = pos_[v].transpose();
    int nf = int(std::count(face_alive_.begin(), face_alive_.end(), true));
    F_.resize(nf, 3);
    int row = 0;
    for (size_t t = 0; t < faces_.size(); ++t)
      if (face_alive_[t]) F_.row(row++) << remap[size_t(faces_[t][0])], remap[size_t(faces_[t][1])], remap[size_t(faces_[t][2])];
  }

  Eigen::MatrixXd& V_;
  Eigen::MatrixXi& F_;
  const ImplicitField& field_;
  CageSimplificationOptions opt_;
  std::vector<Vec3> pos_;
  std::vector<std::array<int, 3>> faces_;
  std::vector<bool> face_alive_, vertex_alive_;
  std::vector<int> stamp_;
  std::vector<std::vector<int>> vf_;
  std::vector<Eigen::Matrix4d, Eigen::aligned_allocator<Eigen::Matrix4d>> Q_;
  PointGrid grid_;
  double cos_max_turn_ = 0.5, cos_min_angle_ = 0.98;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue_;
};

}  // namespace

void simplify_cage(Eigen::MatrixXd& V, Eigen::MatrixXi& F, const ImplicitField& field,
                   const Eigen::MatrixXd& shape_points, const CageSimplificationOptions& options) {
  Simplifier(V, F, field, shape_points, options).run();
}

}  // namespace cw::assets
