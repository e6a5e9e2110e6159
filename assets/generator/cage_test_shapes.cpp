#include "assets/generator/cage_test_shapes.h"

#include <Eigen/Geometry>
#include <cmath>

namespace cw::assets {
namespace {

using Vec3 = Eigen::Vector3d;

// Appends `part` to `mesh` (vertices renumbered).
void append(Mesh& mesh, const Mesh& part) {
  const int offset = int(mesh.V.rows());
  Eigen::MatrixXd V(mesh.V.rows() + part.V.rows(), 3);
  if (offset > 0) V.topRows(offset) = mesh.V;
  V.bottomRows(part.V.rows()) = part.V;
  mesh.V = V;
  for (auto f : part.F) {
    for (int& i : f) i += offset;
    mesh.F.push_back(f);
  }
}

// UV sphere: rings x segments quads (triangles at the poles), outward.
Mesh sphere(const Vec3& c, double r, int rings, int segments) {
  Mesh m;
  m.V.resize(2 + (rings - 1) * segments, 3);
  m.V.row(0) = (c + Vec3(0, 0, -r)).transpose();
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double th = M_PI * i / rings, ph = 2 * M_PI * j / segments;
      m.V.row(1 + (i - 1) * segments + j) = (c + r * Vec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), -std::cos(th))).transpose();
    }
  const int top = int(m.V.rows()) - 1;
  m.V.row(top) = (c + Vec3(0, 0, r)).transpose();
  auto at = [&](int i, int j) { return 1 + (i - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) m.F.push_back({0, at(1, j + 1), at(1, j)});
  for (int i = 1; i + 1 < rings; ++i)
    for (int j = 0; j < segments; ++j) m.F.push_back({at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j)});
  for (int j = 0; j < segments; ++j) m.F.push_back({at(rings - 1, j), at(rings - 1, j + 1), top});
  return m;
}

// Axis-aligned box of quads, outward.
Mesh box(const Vec3& lo, const Vec3& hi) {
  Mesh m;
  m.V.resize(8, 3);
  for (int k = 0; k < 8; ++k) m.V.row(k) << (k & 1 ? hi.x() : lo.x()), (k & 2 ? hi.y() : lo.y()), (k & 4 ? hi.z() : lo.z());
  m.F = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  return m;
}

// Capped cylinder along z: `segments` quads around, `rings` rows, caps as single polygons.
Mesh cylinder(const Vec3& base, double radius, double length, int segments, int rings) {
  Mesh m;
  m.V.resize((rings + 1) * segments, 3);
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double ph = 2 * M_PI * j / segments;
      m.V.row(i * segments + j) = (base + Vec3(radius * std::cos(ph), radius * std::sin(ph), length * i / rings)).transpose();
    }
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j)
      m.F.push_back({i * segments + j, i * segments + (j + 1) % segments, (i + 1) * segments + (j + 1) % segments,
                     (i + 1) * segments + j});
  std::vector<int> bottom, top;
  for (int j = segments - 1; j >= 0; --j) bottom.push_back(j);
  for (int j = 0; j < segments; ++j) top.push_back(rings * segments + j);
  m.F.push_back(bottom);
  m.F.push_back(top);
  return m;
}

}  // namespace

Mesh open_sphere_with_holes() {
  Mesh s = sphere(Vec3::Zero(), 1.0, 24, 32), out;
  out.V = s.V;
  for (const auto& f : s.F) {
    Vec3 c = Vec3::Zero();
    for (int i : f) c += s.V.row(i).transpose();
    c /= double(f.size());
    if (c.z() > 0.8 || c.x() > 0.75) continue;  // two holes: the top cap and a side window
    out.F.push_back(f);
  }
  return out;
}

Mesh separate_parts() {
  Mesh m;
  append(m, sphere(Vec3(0, 0, 0), 0.5, 12, 16));
  append(m, sphere(Vec3(2.0, 0, 0), 0.3, 12, 16));
  append(m, sphere(Vec3(0.5, 1.8, 0.4), 0.4, 12, 16));
  return m;
}

Mesh interpenetrating_parts() {
  Mesh m = box(Vec3(-1, -0.4, -0.4), Vec3(0.3, 0.4, 0.4));
  append(m, box(Vec3(-0.2, -0.6, -0.2), Vec3(1.0, 0.2, 0.6)));
  append(m, sphere(Vec3(1.35, 0, 0.2), 0.35, 12, 16));  // touches the second box's face at x = 1
  return m;
}

Mesh non_manifold_fins() {
  Mesh m = box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  // two fins on the edge from (1, 1, 0) to (1, 1, 1): that edge is then in four faces
  const int a = 3, b = 7;  // box corners (1, 1, 0) and (1, 1, 1)
  Eigen::MatrixXd V(m.V.rows() + 3, 3);
  V.topRows(m.V.rows()) = m.V;
  V.bottomRows(3) << 1.6, 1.3, 0.5, 1.3, 1.6, 0.5, 2.0, 2.0, 2.0;
  m.V = V;
  m.F.push_back({a, b, 8});
  m.F.push_back({b, a, 9});
  m.F.push_back({10, 8, 9});  // a triangle touching the fins only at their tips
  return m;
}

Mesh duplicated_vertices() {
  const Mesh s = sphere(Vec3(0.2, -0.1, 0.3), 0.8, 10, 14);
  Mesh m;
  std::vector<Vec3> corners;
  for (const auto& f : s.F) {
    std::vector<int> face;
    for (int i : f) {
      face.push_back(int(corners.size()));
      corners.push_back(s.V.row(i).transpose());
    }
    m.F.push_back(face);
  }
  m.V.resize(Eigen::Index(corners.size()), 3);
  for (size_t i = 0; i < corners.size(); ++i) m.V.row(Eigen::Index(i)) = corners[i].transpose();
  return m;
}

Mesh quads_and_ngons() { return cylinder(Vec3(0, 0, -1), 0.5, 2.0, 24, 8); }

Mesh thin_fingers() {
  Mesh m = box(Vec3(-0.4, -0.1, -0.5), Vec3(0.4, 0.1, 0.0));  // the palm
  for (int k = 0; k < 5; ++k)
    append(m, cylinder(Vec3(-0.32 + 0.16 * k, 0, -0.02), 0.035, 0.9 - 0.08 * std::abs(k - 2), 12, 6));
  return m;
}

Mesh flat_sheet() {
  Mesh m;
  const int n = 20;
  m.V.resize((n + 1) * (n + 1), 3);
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) m.V.row(i * (n + 1) + j) << double(i) / n - 0.5, 0.7 * (double(j) / n - 0.5), 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) m.F.push_back({i * (n + 1) + j, (i + 1) * (n + 1) + j, (i + 1) * (n + 1) + j + 1, i * (n + 1) + j + 1});
  return m;
}

Mesh far_and_large() { return sphere(Vec3(1e5, -2e4, 3e4), 250.0, 16, 24); }

Mesh tiny() { return sphere(Vec3(1e-3, 0, 0), 1e-3, 16, 24); }

Mesh subdivided_sphere(int vertices) {
  const int segments = std::max(8, int(std::sqrt(2.0 * vertices)));
  return sphere(Vec3(0, 0, 0), 1.0, std::max(4, segments / 2), segments);
}

std::vector<std::pair<std::string, Mesh>> cage_test_shapes() {
  std::vector<std::pair<std::string, Mesh>> shapes = {
      {"open_sphere_with_holes", open_sphere_with_holes()}, {"separate_parts", separate_parts()},
      {"interpenetrating_parts", interpenetrating_parts()}, {"non_manifold_fins", non_manifold_fins()},
      {"duplicated_vertices", duplicated_vertices()},         {"quads_and_ngons", quads_and_ngons()},
      {"thin_fingers", thin_fingers()},                       {"flat_sheet", flat_sheet()},
      {"far_and_large", far_and_large()},                     {"tiny", tiny()}};
  for (auto& [name, mesh] : shapes) mesh.path = name;
  return shapes;
}

}  // namespace cw::assets
