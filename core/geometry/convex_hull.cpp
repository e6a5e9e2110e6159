#include "core/geometry/convex_hull.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <vector>

namespace cw {
namespace {

using Vec3 = Eigen::Vector3d;

struct HullFace {
  std::array<int, 3> v;
  Vec3 n;  // outward, unnormalised
  double offset;
  bool alive = true;
};

HullFace make_face(const std::vector<Vec3>& p, int a, int b, int c) {
  HullFace f;
  f.v = {a, b, c};
  f.n = (p[size_t(b)] - p[size_t(a)]).cross(p[size_t(c)] - p[size_t(a)]);
  f.offset = f.n.dot(p[size_t(a)]);
  return f;
}

}  // namespace

double convex_hull_volume(const Eigen::MatrixXd& P) {
  if (P.rows() < 4) return 0;
  std::vector<Vec3> p(size_t(P.rows()));
  for (Eigen::Index i = 0; i < P.rows(); ++i) p[size_t(i)] = P.row(i).transpose();
  Eigen::AlignedBox3d box;
  for (const Vec3& q : p) box.extend(q);
  const double diag = box.diagonal().norm();
  if (!(diag > 0)) return 0;
  const double eps = 1e-12 * diag;

  // Extreme points along 13 directions seed the hull and give a fast inside test.
  std::vector<Vec3> dirs;
  for (int x = -1; x <= 1; ++x)
    for (int y = -1; y <= 1; ++y)
      for (int z = -1; z <= 1; ++z)
        if (x > 0 || (x == 0 && y > 0) || (x == 0 && y == 0 && z > 0)) dirs.push_back(Vec3(x, y, z));
  std::vector<int> extreme;
  for (const Vec3& d : dirs) {
    int lo = 0, hi = 0;
    for (size_t i = 0; i < p.size(); ++i) {
      if (p[i].dot(d) < p[size_t(lo)].dot(d)) lo = int(i);
      if (p[i].dot(d) > p[size_t(hi)].dot(d)) hi = int(i);
    }
    extreme.push_back(lo);
    extreme.push_back(hi);
  }
  std::sort(extreme.begin(), extreme.end());
  extreme.erase(std::unique(extreme.begin(), extreme.end()), extreme.end());

  // initial tetrahedron: the farthest pair, the farthest from their line, the farthest from that plane
  int a = extreme[0], b = extreme[0];
  for (int i : extreme)
    for (int j : extreme)
      if ((p[size_t(i)] - p[size_t(j)]).squaredNorm() > (p[size_t(a)] - p[size_t(b)]).squaredNorm()) a = i, b = j;
  if ((p[size_t(a)] - p[size_t(b)]).norm() <= eps) return 0;
  int c = -1, d = -1;
  double best = eps;
  const Vec3 ab = (p[size_t(b)] - p[size_t(a)]).normalized();
  for (size_t i = 0; i < p.size(); ++i) {
    const double dist = ab.cross(p[i] - p[size_t(a)]).norm();
    if (dist > best) best = dist, c = int(i);
  }
  if (c < 0) return 0;
  const Vec3 n = (p[size_t(b)] - p[size_t(a)]).cross(p[size_t(c)] - p[size_t(a)]).normalized();
  best = eps;
  for (size_t i = 0; i < p.size(); ++i) {
    const double dist = std::abs(n.dot(p[i] - p[size_t(a)]));
    if (dist > best) best = dist, d = int(i);
  }
  if (d < 0) return 0;
  if (n.dot(p[size_t(d)] - p[size_t(a)]) > 0) std::swap(b, c);  // d below face (a, b, c)
  std::vector<HullFace> faces = {make_face(p, a, b, c), make_face(p, a, d, b), make_face(p, b, d, c),
                                 make_face(p, c, d, a)};

  auto outside = [&](const HullFace& f, const Vec3& q) { return f.n.dot(q) - f.offset > eps * f.n.norm(); };
  auto insert = [&](int i) {
    const Vec3& q = p[size_t(i)];
    std::map<std::pair<int, int>, int> horizon;  // directed edges of visible faces
    bool any = false;
    for (HullFace& f : faces) {
      if (!f.alive || !outside(f, q)) continue;
      any = true;
      f.alive = false;
      for (int k = 0; k < 3; ++k) {
        const int u = f.v[size_t(k)], w = f.v[size_t((k + 1) % 3)];
        auto rev = horizon.find({w, u});
        if (rev != horizon.end()) horizon.erase(rev);
        else horizon[{u, w}] = 1;
      }
    }
    if (!any) return;
    for (const auto& [edge, one] : horizon) faces.push_back(make_face(p, edge.first, edge.second, i));
    faces.erase(std::remove_if(faces.begin(), faces.end(), [](const HullFace& f) { return !f.alive; }), faces.end());
  };
  for (int i : extreme) insert(i);
  const std::vector<HullFace> seed = faces;
  for (size_t i = 0; i < p.size(); ++i) {
    bool inside_seed = true;
    for (const HullFace& f : seed)
      if (f.n.dot(p[i]) - f.offset > -eps * f.n.norm()) {
        inside_seed = false;
        break;
      }
    if (!inside_seed) insert(int(i));
  }
  double volume = 0;
  for (const HullFace& f : faces) volume += p[size_t(f.v[0])].dot(p[size_t(f.v[1])].cross(p[size_t(f.v[2])]));
  return std::max(0.0, volume / 6.0);
}

}  // namespace cw
