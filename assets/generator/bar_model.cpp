#include "assets/generator/bar_model.h"

#include <cmath>
#include <map>
#include <tuple>

#include "core/base/error.h"

namespace cw::assets {

Mesh make_bar(double radius, double length, int segments, int rings, int cap_rings) {
  if (segments < 3 || rings < 2 || cap_rings < 1) throw Error("make_bar: too few segments/rings");
  Mesh m;
  const int side = segments * rings;
  const int cap = segments * (cap_rings - 1) + 1;  // inner rings + centre, the rim is the side's end ring
  m.V.resize(side + 2 * cap, 3);
  auto ring_point = [&](int s, double r, double z) {
    const double a = 2.0 * M_PI * s / segments;
    return Eigen::RowVector3d(r * std::cos(a), r * std::sin(a), z);
  };
  const double z0 = -0.5 * length;
  for (int k = 0; k < rings; ++k)
    for (int s = 0; s < segments; ++s) m.V.row(k * segments + s) = ring_point(s, radius, z0 + length * k / (rings - 1));
  // normals: one radial normal per segment, then -z, +z
  m.N.resize(segments + 2, 3);
  for (int s = 0; s < segments; ++s) m.N.row(s) = ring_point(s, 1.0, 0.0);
  m.N.row(segments) << 0, 0, -1;
  m.N.row(segments + 1) << 0, 0, 1;
  for (int k = 0; k + 1 < rings; ++k)
    for (int s = 0; s < segments; ++s) {
      const int s1 = (s + 1) % segments;
      const int a = k * segments + s, b = k * segments + s1, c = (k + 1) * segments + s1, d = (k + 1) * segments + s;
      // counter-clockwise seen from outside (normal = radial)
      m.F.push_back({a, b, c});
      m.FN.push_back({s, s1, s1});
      m.F.push_back({a, c, d});
      m.FN.push_back({s, s1, s});
    }
  // caps: ring i (0 = rim .. cap_rings-1 innermost), then the centre
  for (int end = 0; end < 2; ++end) {
    const double z = end ? 0.5 * length : z0;
    const int base = side + end * cap;
    const int rim = end ? (rings - 1) * segments : 0;
    for (int i = 1; i < cap_rings; ++i)
      for (int s = 0; s < segments; ++s)
        m.V.row(base + (i - 1) * segments + s) = ring_point(s, radius * (cap_rings - i) / cap_rings, z);
    const int centre = base + cap - 1;
    m.V.row(centre) << 0, 0, z;
    auto ring_index = [&](int i, int s) { return i == 0 ? rim + s : base + (i - 1) * segments + s; };
    const int normal = segments + end;
    auto add = [&](int a, int b, int c) {
      // the +z cap faces +z: counter-clockwise in xy; the -z cap: clockwise in xy
      if (end) m.F.push_back({a, b, c});
      else m.F.push_back({a, c, b});
      m.FN.push_back({normal, normal, normal});
    };
    for (int i = 0; i + 1 < cap_rings; ++i)
      for (int s = 0; s < segments; ++s) {
        const int s1 = (s + 1) % segments;
        add(ring_index(i, s), ring_index(i, s1), ring_index(i + 1, s1));
        add(ring_index(i, s), ring_index(i + 1, s1), ring_index(i + 1, s));
      }
    for (int s = 0; s < segments; ++s) add(ring_index(cap_rings - 1, s), ring_index(cap_rings - 1, (s + 1) % segments), centre);
  }
  return m;
}

Mesh make_box_cage_with_cells(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3i& cells) {
  if (cells.minCoeff() < 1) throw Error("make_box_cage_with_cells: need at least one cell per axis");
  Mesh m;
  std::map<std::tuple<int, int, int>, int> index;
  std::vector<Eigen::Vector3d> points;
  auto vertex = [&](int i, int j, int k) {
    auto [it, inserted] = index.emplace(std::make_tuple(i, j, k), int(points.size()));
    if (inserted)
      points.push_back(lo + (hi - lo).cwiseProduct(Eigen::Vector3d(double(i) / cells.x(), double(j) / cells.y(),
                                                                   double(k) / cells.z())));
    return it->second;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, w = (axis + 2) % 3;  // (u, w, axis) is right-handed
      for (int a = 0; a < cells[u]; ++a)
        for (int b = 0; b < cells[w]; ++b) {
          auto corner = [&](int da, int db) {
            int c[3];
            c[axis] = side ? cells[axis] : 0;
            c[u] = a + da;
            c[w] = b + db;
            return vertex(c[0], c[1], c[2]);
          };
          // u x w = +axis: counter-clockwise in (u, w) faces +axis
          if (side) m.F.push_back({corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)});
          else m.F.push_back({corner(0, 0), corner(0, 1), corner(1, 1), corner(1, 0)});
        }
    }
  m.V.resize(Eigen::Index(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i) m.V.row(Eigen::Index(i)) = points[i].transpose();
  return m;
}

}  // namespace cw::assets
