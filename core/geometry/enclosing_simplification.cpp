#include "core/geometry/enclosing_simplification.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <queue>
#include <tuple>

#include "core/base/error.h"
#include "core/geometry/closest_point.h"
#include "core/geometry/mesh.h"
#include "core/geometry/mesh_checks.h"
#include "core/geometry/winding_number.h"

namespace cw {
namespace {

using Vec3 = Eigen::Vector3d;
using Box = Eigen::AlignedBox3d;


// Static bounding-volume tree over the samples, for box queries.
class PointTree {
 public:
  explicit PointTree(const Eigen::MatrixXd& P) : P_(P) {
    order_.resize(size_t(P.rows()));
    std::iota(order_.begin(), order_.end(), 0);
    if (!order_.empty()) build(0, int(order_.size()));
  }
  // fn(index) for every sample whose position lies in `box` (and passes no further test).
  template <class Fn>
  void query(const Box& box, Fn&& fn) const {
    if (nodes_.empty()) return;
    int stack[64];
    int top = 0;
    stack[top++] = 0;
    while (top) {
      const Node& node = nodes_[size_t(stack[--top])];
      if (!node.box.intersects(box)) continue;
      if (node.left < 0) {
        for (int k = node.begin; k < node.end; ++k) {
          const int i = order_[size_t(k)];
          if (box.contains(Vec3(P_.row(i).transpose()))) fn(i);
        }
      } else {
        stack[top++] = node.left;
        stack[top++] = node.right;
      }
    }
  }

 private:
  struct Node {
    Box box;
    int begin, end, left = -1, right = -1;
  };
  int build(int begin, int end) {
    const int id = int(nodes_.size());
    nodes_.push_back({Box(), begin, end});
    Box box;
    for (int k = begin; k < end; ++k) box.extend(Vec3(P_.row(order_[size_t(k)]).transpose()));
    nodes_[size_t(id)].box = box;
    if (end - begin > 8) {
      int axis;
      box.sizes().maxCoeff(&axis);
      const int mid = (begin + end) / 2;
      std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                       [&](int a, int b) { return P_(a, axis) < P_(b, axis); });
      const int l = build(begin, mid), r = build(mid, end);
      nodes_[size_t(id)].left = l;
      nodes_[size_t(id)].right = r;
    }
    return id;
  }
  const Eigen::MatrixXd& P_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
};

// Uniform grid of face ids by bounding box. Entries go stale when faces change; queries re-test the
// current boxes, and the grid is rebuilt when stale entries pile up or faces outgrow the cells.
class FaceGrid {
 public:
  void rebuild(const std::vector<Box>& boxes, const std::vector<char>& alive, const Box& domain) {
    double mean = 0;
    int count = 0;
    for (size_t t = 0; t < boxes.size(); ++t)
      if (alive[t]) {
        mean += boxes[t].sizes().maxCoeff();
        ++count;
      }
    mean = count ? mean / count : 1.0;
    lo_ = domain.min();
    const Vec3 size = domain.sizes();
    cell_ = std::max({mean, size.maxCoeff() / 96.0, 1e-300});
    for (int c = 0; c < 3; ++c) dims_[c] = std::max(1, int(std::ceil(size[c] / cell_)) + 1);
    cells_.assign(size_t(dims_.prod()), {});
    entries_ = 0;
    for (size_t t = 0; t < boxes.size(); ++t)
      if (alive[t]) insert(int(t), boxes[t]);
    live_entries_at_rebuild_ = entries_;
    faces_at_rebuild_ = count;
  }
  void insert(int face, const Box& box) {
    const Eigen::Vector3i a = cell(box.min()), b = cell(box.max());
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int x = a.x(); x <= b.x(); ++x) {
          cells_[size_t((z * dims_.y() + y) * dims_.x() + x)].push_back(face);
          ++entries_;
        }
  }
  // Stale entries pile up, and faces grow as they merge: rebuild when either has doubled.
  bool needs_rebuild(int alive_faces) const {
    return entries_ > 2 * live_entries_at_rebuild_ + 1024 || 2 * alive_faces < faces_at_rebuild_;
  }
  template <class Fn>
  void query(const Box& box, Fn&& fn) const {
    const Eigen::Vector3i a = cell(box.min()), b = cell(box.max());
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int x = a.x(); x <= b.x(); ++x)
          for (int f : cells_[size_t((z * dims_.y() + y) * dims_.x() + x)]) fn(f);
  }

 private:
  Eigen::Vector3i cell(const Vec3& p) const {
    Eigen::Vector3i c;
    for (int k = 0; k < 3; ++k) c[k] = std::clamp(int(std::floor((p[k] - lo_[k]) / cell_)), 0, dims_[k] - 1);
    return c;
  }
  Vec3 lo_ = Vec3::Zero();
  double cell_ = 1;
  Eigen::Vector3i dims_ = Eigen::Vector3i::Ones();
  std::vector<std::vector<int>> cells_;
  size_t entries_ = 0, live_entries_at_rebuild_ = 0;
  int faces_at_rebuild_ = 0;
};

class Simplifier {
 public:
  Simplifier(Eigen::MatrixXd& V, Eigen::MatrixXi& F, const Eigen::MatrixXd& samples,
             const EnclosingSimplificationOptions& opt)
      : V_(V), F_(F), samples_(samples), tree_(samples), opt_(opt) {
    const size_t nv = size_t(V.rows()), nf = size_t(F.rows());
    for (size_t v = 0; v < nv; ++v) pos_.push_back(V.row(Eigen::Index(v)).transpose());
    for (size_t t = 0; t < nf; ++t) faces_.push_back({F(Eigen::Index(t), 0), F(Eigen::Index(t), 1), F(Eigen::Index(t), 2)});
    face_alive_.assign(nf, 1);
    vertex_alive_.assign(nv, 1);
    stamp_.assign(nv, 0);
    vf_.assign(nv, {});
    Q_.assign(nv, Eigen::Matrix4d::Zero());
    boxes_.resize(nf);
    domain_ = Box();
    for (const Vec3& p : pos_) domain_.extend(p);
    for (Eigen::Index s = 0; s < samples.rows(); ++s) domain_.extend(Vec3(samples.row(s).transpose()));
    diag_ = std::max(domain_.diagonal().norm(), 1e-300);
    eps_ = 1e-9 * diag_;
    for (size_t t = 0; t < nf; ++t) {
      for (int k = 0; k < 3; ++k) vf_[size_t(faces_[t][k])].push_back(int(t));
      boxes_[t] = face_box(int(t));
      const Vec3 a = pos_[size_t(faces_[t][0])], b = pos_[size_t(faces_[t][1])], c = pos_[size_t(faces_[t][2])];
      Vec3 n = (b - a).cross(c - a);
      const double len = n.norm();
      if (len <= 0) continue;
      n /= len;
      const Eigen::Vector4d plane(n.x(), n.y(), n.z(), -n.dot(a));
      const Eigen::Matrix4d K = plane * plane.transpose();
      for (int k = 0; k < 3; ++k) Q_[size_t(faces_[t][k])] += K;
    }
    grid_.rebuild(boxes_, face_alive_, domain_);
    sample_seen_.assign(size_t(samples.rows()), 0);
    face_seen_.assign(nf, 0);
    mark_.assign(nv, 0);
    rejected_.assign(nv, {});
    alive_faces_ = int(nf);
    mirrored_ = opt.mirror_axis >= 0 && opt.mirror_partner.size() == nv;
  }

  EnclosingSimplificationResult run() {
    EnclosingSimplificationResult result;
    const int start_faces = alive_faces_;
    auto report = [&]() {
      if (!opt_.progress) return true;
      const double span = std::max(1, start_faces - opt_.max_faces);
      return opt_.progress(std::clamp(double(start_faces - alive_faces_) / span, 0.0, 1.0));
    };
    // Second pass, only when the first stalls above the target: collapse points may move outward and
    // the shape limits are relaxed.
    for (outward_ = false;; outward_ = true) {
      cos_max_turn_ = std::cos((outward_ ? 85.0 : opt_.max_normal_turn_degrees) * M_PI / 180.0);
      cos_min_angle_ = std::cos((outward_ ? std::min(2.0, opt_.min_angle_degrees) : opt_.min_angle_degrees) * M_PI / 180.0);
      queue_ = {};
      for (size_t v = 0; v < pos_.size(); ++v)
        if (vertex_alive_[v])
          for (int u : neighbours(int(v)))
            if (int(v) < u) push(int(v), u);
      while (alive_faces_ > opt_.max_faces && !queue_.empty()) {
        const auto [cost, u, v, su, sv] = queue_.top();
        queue_.pop();
        if (!vertex_alive_[size_t(u)] || !vertex_alive_[size_t(v)] || stamp_[size_t(u)] != su || stamp_[size_t(v)] != sv)
          continue;
        if (!try_collapse(u, v)) {
          rejected_[size_t(u)].push_back(v);  // retried when a collapse changes the neighbourhood
          rejected_[size_t(v)].push_back(u);
          continue;
        }
        ++result.collapses;
        if ((result.collapses & 63) == 0 && !report()) {
          result.cancelled = true;
          break;
        }
      }
      if (result.cancelled || outward_ || alive_faces_ <= opt_.max_faces) break;
    }
    write_back();
    result.faces = alive_faces_;
    result.reached = alive_faces_ <= opt_.max_faces;
    return result;
  }

 private:
  using Entry = std::tuple<double, int, int, int, int>;  // cost, u, v, stamp u, stamp v

  struct OldFace {
    int id;
    int group;  // which collapse of a mirrored pair moves it (0 or 1)
    std::array<int, 3> corners;
    std::array<Vec3, 3> p;
  };
  struct Undo {
    std::vector<std::pair<int, std::array<int, 3>>> corners;
    std::vector<int> killed;
    std::vector<std::pair<int, std::vector<int>>> lists;
    std::vector<std::pair<int, Vec3>> positions;
    std::vector<std::pair<int, Eigen::Matrix4d>> quadrics;
    std::vector<int> dead;
  };

  Box face_box(int t) const {
    Box b;
    for (int k = 0; k < 3; ++k) b.extend(pos_[size_t(faces_[size_t(t)][k])]);
    return b;
  }

  std::vector<int> neighbours(int v) const {
    std::vector<int> n;
    for (int t : vf_[size_t(v)])
      for (int k = 0; k < 3; ++k)
        if (faces_[size_t(t)][k] != v) n.push_back(faces_[size_t(t)][k]);
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
    return n;
  }

  bool on_plane(int v) const { return mirrored_ && opt_.mirror_partner[size_t(v)] == v; }
  double side(int v) const { return pos_[size_t(v)][opt_.mirror_axis] - opt_.mirror_center; }
  Vec3 mirror(const Vec3& p) const {
    Vec3 q = p;
    q[opt_.mirror_axis] = 2.0 * opt_.mirror_center - p[opt_.mirror_axis];
    return q;
  }

  // Which edges are collapsed directly: with a mirror, plane edges and edges of the positive half
  // (the negative half follows); an edge from the plane to a half would pull the plane off itself.
  bool canonical(int u, int v) const {
    if (!mirrored_) return true;
    const bool pu = on_plane(u), pv = on_plane(v);
    if (pu && pv) return true;
    if (pu || pv) return false;
    return side(u) > 0 && side(v) > 0;
  }

  double quadric_cost(const Eigen::Matrix4d& Q, const Vec3& p) const {
    const Eigen::Vector4d h(p.x(), p.y(), p.z(), 1.0);
    return std::max(0.0, h.dot(Q * h));
  }

  Vec3 edge_normal(int u, int v) const {
    Vec3 n = Vec3::Zero();
    for (int w : {u, v})
      for (int t : vf_[size_t(w)]) {
        const auto& f = faces_[size_t(t)];
        n += (pos_[size_t(f[1])] - pos_[size_t(f[0])]).cross(pos_[size_t(f[2])] - pos_[size_t(f[0])]);
      }
    const double len = n.norm();
    return len > 0 ? Vec3(n / len) : Vec3::Zero();
  }

  // Candidate positions for collapsing (u, v), cheapest first.
  std::vector<std::pair<double, Vec3>> candidates(int u, int v) const {
    const Eigen::Matrix4d Q = Q_[size_t(u)] + Q_[size_t(v)];
    const Vec3 pu = pos_[size_t(u)], pv = pos_[size_t(v)];
    std::vector<Vec3> points;
    const Eigen::Matrix3d A = Q.topLeftCorner<3, 3>();
    Eigen::Matrix3d inverse;
    bool invertible = false;
    const double a_norm = A.norm();
    A.computeInverseWithCheck(inverse, invertible, 1e-12 * a_norm * a_norm * a_norm);
    if (invertible) {
      const Vec3 opt = inverse * (-Q.topRightCorner<3, 1>());
      if ((opt - 0.5 * (pu + pv)).norm() < 1.5 * (pu - pv).norm()) points.push_back(opt);
    }
    points.reserve(10);
    points.push_back(0.5 * (pu + pv));
    points.push_back(pu);
    points.push_back(pv);
    if (outward_) {
      const Vec3 n = edge_normal(u, v);
      const size_t base = points.size();
      for (double step : {0.5, 1.0, 2.0})
        for (size_t i = 0; i < std::min<size_t>(base, 2); ++i) points.push_back(points[i] + step * opt_.clearance * n);
    }
    const bool plane_edge = mirrored_ && on_plane(u);
    std::vector<std::pair<double, Vec3>> out;
    const double length_term = opt_.length_weight * (pu - pv).squaredNorm();
    for (Vec3 p : points) {
      if (plane_edge) p[opt_.mirror_axis] = opt_.mirror_center;
      if (mirrored_ && !plane_edge && !(p[opt_.mirror_axis] - opt_.mirror_center > eps_)) continue;
      if (!p.allFinite()) continue;
      out.emplace_back(quadric_cost(Q, p) + length_term, p);
    }
    std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    return out;
  }

  void push(int u, int v) {
    if (u > v) std::swap(u, v);
    if (!canonical(u, v) || !topology_allows(u, v)) return;
    const auto c = candidates(u, v);
    if (c.empty()) return;
    queue_.emplace(c.front().first, u, v, stamp_[size_t(u)], stamp_[size_t(v)]);
  }

  // Link condition on a closed manifold: u and v share exactly two faces and two neighbours, and
  // every vertex keeps valence >= 3 (valence = number of faces around a vertex here).
  bool topology_allows(int u, int v) {
    int shared_faces = 0;
    ++mark_stamp_;
    for (int t : vf_[size_t(u)]) {
      const auto& f = faces_[size_t(t)];
      shared_faces += f[0] == v || f[1] == v || f[2] == v;
      for (int w : f) mark_[size_t(w)] = mark_stamp_;
    }
    if (shared_faces != 2) return false;
    const unsigned seen = ++mark_stamp_;
    int common = 0;
    for (int t : vf_[size_t(v)])
      for (int w : faces_[size_t(t)]) {
        if (w == u || w == v || mark_[size_t(w)] != seen - 1) continue;
        mark_[size_t(w)] = seen;
        ++common;
        if (vf_[size_t(w)].size() <= 3) return false;
      }
    if (common != 2) return false;
    return vf_[size_t(u)].size() + vf_[size_t(v)].size() - 4 >= 3;
  }

  void gather_old(int u, int v, int group, std::vector<OldFace>& old) const {
    for (int w : {u, v})
      for (int t : vf_[size_t(w)]) {
        if (std::any_of(old.begin(), old.end(), [&](const OldFace& o) { return o.id == t; })) continue;
        const auto& f = faces_[size_t(t)];
        old.push_back({t, group, f, {pos_[size_t(f[0])], pos_[size_t(f[1])], pos_[size_t(f[2])]}});
      }
  }

  void collapse(int u, int v, const Vec3& p, Undo& undo) {
    undo.positions.emplace_back(u, pos_[size_t(u)]);
    undo.quadrics.emplace_back(u, Q_[size_t(u)]);
    // every list this collapse edits, saved whole
    std::vector<int> touched = {u, v};
    for (int t : vf_[size_t(v)])
      for (int k = 0; k < 3; ++k) touched.push_back(faces_[size_t(t)][k]);
    std::sort(touched.begin(), touched.end());
    touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
    for (int w : touched) undo.lists.emplace_back(w, vf_[size_t(w)]);
    for (int t : std::vector<int>(vf_[size_t(v)])) {
      auto& f = faces_[size_t(t)];
      if (f[0] == u || f[1] == u || f[2] == u) {
        face_alive_[size_t(t)] = 0;
        undo.killed.push_back(t);
        --alive_faces_;
        for (int k = 0; k < 3; ++k) {
          auto& list = vf_[size_t(f[k])];
          if (f[k] != v) list.erase(std::remove(list.begin(), list.end(), t), list.end());
        }
      } else {
        undo.corners.emplace_back(t, f);
        for (int k = 0; k < 3; ++k)
          if (f[k] == v) f[k] = u;
        vf_[size_t(u)].push_back(t);
      }
    }
    vf_[size_t(v)].clear();
    vertex_alive_[size_t(v)] = 0;
    undo.dead.push_back(v);
    pos_[size_t(u)] = p;
    Q_[size_t(u)] += Q_[size_t(v)];
  }

  void rollback(Undo& undo) {
    for (auto it = undo.corners.rbegin(); it != undo.corners.rend(); ++it) faces_[size_t(it->first)] = it->second;
    for (int t : undo.killed) {
      face_alive_[size_t(t)] = 1;
      ++alive_faces_;
    }
    for (auto it = undo.lists.rbegin(); it != undo.lists.rend(); ++it) vf_[size_t(it->first)] = it->second;
    for (auto it = undo.positions.rbegin(); it != undo.positions.rend(); ++it) pos_[size_t(it->first)] = it->second;
    for (auto it = undo.quadrics.rbegin(); it != undo.quadrics.rend(); ++it) Q_[size_t(it->first)] = it->second;
    for (int v : undo.dead) vertex_alive_[size_t(v)] = 1;
  }


  std::array<Vec3, 3> corners_of(int t) const {
    const auto& f = faces_[size_t(t)];
    return {pos_[size_t(f[0])], pos_[size_t(f[1])], pos_[size_t(f[2])]};
  }

  // The faces around (u, v) as they would be with both at p (the mirror image behaves the same).
  bool shape_ok(const std::vector<OldFace>& old, int u, int v, const Vec3& p) const {
    double old_worst = -1, new_worst = -1;
    double old_flattest = std::numeric_limits<double>::infinity();
    for (const OldFace& o : old) {
      if (o.group) continue;
      old_worst = std::max(old_worst, max_angle_cosine(o.p[0], o.p[1], o.p[2]));
      old_flattest = std::min(old_flattest, (o.p[1] - o.p[0]).cross(o.p[2] - o.p[0]).norm());
    }
    // no face flatter than 1e-10 diag^2, unless the flattest face around gets less flat
    const double min_area = std::min(1e-10 * diag_ * diag_, std::nextafter(old_flattest, 1e300));
    for (const OldFace& o : old) {
      if (o.group) continue;
      std::array<Vec3, 3> c = o.p;
      int moved = 0;
      for (int k = 0; k < 3; ++k)
        if (o.corners[size_t(k)] == u || o.corners[size_t(k)] == v) {
          c[size_t(k)] = p;
          ++moved;
        }
      if (moved == 2) continue;  // the two faces on the edge disappear
      const Vec3 n_new = (c[1] - c[0]).cross(c[2] - c[0]);
      const double len = n_new.norm();
      if (!(len > min_area)) return false;
      const Vec3 n_old = (o.p[1] - o.p[0]).cross(o.p[2] - o.p[0]);
      if (n_old.dot(n_new) < cos_max_turn_ * n_old.norm() * len) return false;
      new_worst = std::max(new_worst, max_angle_cosine(c[0], c[1], c[2]));
    }
    return new_worst <= cos_min_angle_ || new_worst < old_worst;
  }

  bool intersection_free(const std::vector<int>& changed) {
    ++face_stamp_;
    for (int t : changed) face_seen_[size_t(t)] = face_stamp_;
    for (size_t i = 0; i < changed.size(); ++i) {
      const int s = changed[i];
      const auto A = corners_of(s);
      Box box = face_box(s);
      box.min().array() -= eps_;
      box.max().array() += eps_;
      bool hit = false;
      auto test = [&](int t) {
        if (hit || t == s || !face_alive_[size_t(t)]) return;
        Box other = face_box(t);
        if (!other.intersects(box)) return;
        const auto B = corners_of(t);
        hit = triangles_intersect(A.data(), faces_[size_t(s)].data(), B.data(), faces_[size_t(t)].data(), eps_);
      };
      for (size_t j = i + 1; j < changed.size(); ++j) test(changed[j]);
      if (hit) return false;
      grid_.query(box, [&](int t) {
        if (face_seen_[size_t(t)] != face_stamp_) test(t);
      });
      if (hit) return false;
    }
    return true;
  }

  static bool in_tetrahedron(const Vec3& x, const std::array<Vec3, 4>& q, double tol) {
    static const int face[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
    for (int f = 0; f < 4; ++f) {
      const Vec3 a = q[size_t(face[f][0])], b = q[size_t(face[f][1])], c = q[size_t(face[f][2])];
      const Vec3 n = (b - a).cross(c - a);
      const double opposite = n.dot(q[size_t(f)] - a), here = n.dot(x - a);
      const double slack = tol * n.norm();
      if (std::abs(opposite) <= slack) continue;  // flat: the box test alone decides for this plane
      if (opposite > 0 ? here < -slack : here > slack) return false;
    }
    return true;
  }

  bool enclosure_ok(const std::vector<OldFace>& old, const std::vector<int>& changed, const std::vector<Vec3>& moved_to) {
    // samples in the swept hulls: old corners plus the point the collapse moved them to
    std::vector<int> swept;
    ++sample_stamp_;
    for (const OldFace& o : old) {
      {  // the hull of the face's old corners and the point its collapse moves them to
        const Vec3& p = moved_to[size_t(o.group)];
        const std::array<Vec3, 4> hull = {o.p[0], o.p[1], o.p[2], p};
        Box box;
        for (const Vec3& c : hull) box.extend(c);
        box.min().array() -= eps_;
        box.max().array() += eps_;
        tree_.query(box, [&](int s) {
          if (sample_seen_[size_t(s)] == sample_stamp_) return;
          if (!in_tetrahedron(samples_.row(s).transpose(), hull, 1e-9 * diag_)) return;
          sample_seen_[size_t(s)] = sample_stamp_;
          swept.push_back(s);
        });
      }
    }
    for (int s : swept) {
      const Vec3 x = samples_.row(s).transpose();
      double change = 0;
      for (const OldFace& o : old) change -= solid_angle(x, o.p[0], o.p[1], o.p[2]);
      for (int t : changed) {
        const auto c = corners_of(t);
        change += solid_angle(x, c[0], c[1], c[2]);
      }
      if (std::abs(change) > 2.0 * M_PI) return false;  // winding number changed by 1
    }
    return true;
  }

  bool clearance_ok(const std::vector<int>& changed) const {
    const double d = opt_.clearance;
    for (int t : changed) {
      const auto c = corners_of(t);
      Box box = face_box(t);
      box.min().array() -= d;
      box.max().array() += d;
      bool ok = true;
      const Vec3 n = (c[1] - c[0]).cross(c[2] - c[0]).normalized();
      tree_.query(box, [&](int s) {
        if (!ok) return;
        const Vec3 x = samples_.row(s).transpose();
        if (std::abs(n.dot(x - c[0])) >= d) return;  // the plane is already far enough
        if (point_triangle_distance(x, c[0], c[1], c[2]) < d) ok = false;
      });
      if (!ok) return false;
    }
    return true;
  }

  bool try_collapse(int u, int v) {
    const bool paired = mirrored_ && !on_plane(u);
    const int mu = paired ? opt_.mirror_partner[size_t(u)] : -1, mv = paired ? opt_.mirror_partner[size_t(v)] : -1;
    if (!topology_allows(u, v)) return false;  // a collapse nearby may have changed a common neighbour
    std::vector<OldFace> old;
    gather_old(u, v, 0, old);
    if (paired) gather_old(mu, mv, 1, old);
    const Vec3 pos_u = pos_[size_t(u)], pos_v = pos_[size_t(v)];
    for (const auto& [cost, p] : candidates(u, v)) {
      (void)cost;
      if (!shape_ok(old, u, v, p)) continue;
      Undo undo;
      collapse(u, v, p, undo);
      const std::vector<Vec3> moved_to = {p, paired ? mirror(p) : p};
      bool ok = true;
      if (paired) {
        if (topology_allows(mu, mv)) collapse(mu, mv, moved_to[1], undo);
        else ok = false;
      }
      std::vector<int> changed;
      if (ok) {
        for (int w : {u, mu})
          if (w >= 0)
            for (int t : vf_[size_t(w)]) changed.push_back(t);
        std::sort(changed.begin(), changed.end());
        changed.erase(std::unique(changed.begin(), changed.end()), changed.end());
        // A sample can change side only inside the swept hulls, whose points are within the moving
        // distance of the old faces; the old faces keep the clearance, so short moves need no test.
        const double moved = std::max((pos_u - p).norm(), (pos_v - p).norm());
        ok = clearance_ok(changed) && (moved < opt_.clearance || enclosure_ok(old, changed, moved_to)) &&
             intersection_free(changed);
      }
      if (!ok) {
        rollback(undo);
        continue;
      }
      commit(u, mu, changed);
      return true;
    }
    return false;
  }

  void commit(int u, int mu, const std::vector<int>& changed) {
    for (int t : changed) {
      boxes_[size_t(t)] = face_box(t);
      grid_.insert(t, boxes_[size_t(t)]);
    }
    if (grid_.needs_rebuild(alive_faces_)) grid_.rebuild(boxes_, face_alive_, domain_);
    // The survivors' edges have new costs; edges rejected around them may be acceptable now.
    std::vector<int> ring;
    for (int w : {u, mu})
      if (w >= 0) {
        ++stamp_[size_t(w)];
        ring.push_back(w);
        for (int x : neighbours(w)) ring.push_back(x);
      }
    for (int w : {u, mu})
      if (w >= 0)
        for (int x : neighbours(w)) push(w, x);
    for (int w : ring) {
      std::vector<int> retry;
      retry.swap(rejected_[size_t(w)]);
      for (int x : retry)
        if (vertex_alive_[size_t(x)] && vertex_alive_[size_t(w)]) push(w, x);
    }
  }

  void write_back() {
    std::vector<int> remap(pos_.size(), -1);
    int n = 0;
    for (size_t v = 0; v < pos_.size(); ++v)
      if (vertex_alive_[v] && !vf_[v].empty()) remap[v] = n++;
    V_.resize(n, 3);
    for (size_t v = 0; v < pos_.size(); ++v)
      if (remap[v] >= 0) V_.row(remap[v]) = pos_[v].transpose();
    F_.resize(alive_faces_, 3);
    int row = 0;
    for (size_t t = 0; t < faces_.size(); ++t)
      if (face_alive_[t]) F_.row(row++) << remap[size_t(faces_[t][0])], remap[size_t(faces_[t][1])], remap[size_t(faces_[t][2])];
  }

  Eigen::MatrixXd& V_;
  Eigen::MatrixXi& F_;
  const Eigen::MatrixXd& samples_;
  PointTree tree_;
  EnclosingSimplificationOptions opt_;
  std::vector<Vec3> pos_;
  std::vector<std::array<int, 3>> faces_;
  std::vector<char> face_alive_, vertex_alive_;
  std::vector<int> stamp_;
  std::vector<std::vector<int>> vf_, rejected_;
  std::vector<Eigen::Matrix4d, Eigen::aligned_allocator<Eigen::Matrix4d>> Q_;
  std::vector<Box> boxes_;
  FaceGrid grid_;
  Box domain_;
  double diag_ = 1, eps_ = 1e-9;
  std::vector<unsigned> sample_seen_, face_seen_, mark_;
  unsigned mark_stamp_ = 0;
  unsigned sample_stamp_ = 0, face_stamp_ = 0;
  int alive_faces_ = 0;
  bool mirrored_ = false, outward_ = false;
  double cos_max_turn_ = 0.5, cos_min_angle_ = 0.98;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue_;
};

}  // namespace

EnclosingSimplificationResult simplify_enclosing(Eigen::MatrixXd& V, Eigen::MatrixXi& F, const Eigen::MatrixXd& samples,
                                                 const EnclosingSimplificationOptions& options) {
  if (F.cols() != 3) throw Error("simplify_enclosing: faces must be triangles");
  if (!options.mirror_partner.empty() && options.mirror_partner.size() != size_t(V.rows()))
    throw Error("simplify_enclosing: one mirror partner per vertex is needed");
  return Simplifier(V, F, samples, options).run();
}

}  // namespace cw
