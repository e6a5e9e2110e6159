#include "core/geometry/cage_2d.h"

#include <algorithm>
#include <cmath>

#include "core/base/error.h"

namespace cw {

namespace {

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Orientation of (a, b, c) with a scale-relative tolerance: +1 left turn, -1 right turn, 0 collinear.
int orient(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, double eps) {
  const double d = cross2(b - a, c - a);
  return d > eps ? 1 : (d < -eps ? -1 : 0);
}

bool on_segment(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
  return std::min(a.x(), b.x()) <= p.x() && p.x() <= std::max(a.x(), b.x()) && std::min(a.y(), b.y()) <= p.y() &&
         p.y() <= std::max(a.y(), b.y());
}

bool segments_intersect(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                        const Eigen::Vector2d& d, double eps) {
  const int o1 = orient(a, b, c, eps), o2 = orient(a, b, d, eps), o3 = orient(c, d, a, eps),
            o4 = orient(c, d, b, eps);
  if (o1 != o2 && o3 != o4 && o1 * o2 <= 0 && o3 * o4 <= 0) {
    if (o1 != 0 || o2 != 0) return true;
  }
  if (o1 == 0 && on_segment(a, b, c)) return true;
  if (o2 == 0 && on_segment(a, b, d)) return true;
  if (o3 == 0 && on_segment(c, d, a)) return true;
  if (o4 == 0 && on_segment(c, d, b)) return true;
  return false;
}

}  // namespace

bool is_planar_cage(const Mesh& cage) {
  if (cage.F.size() != 1 || cage.V.rows() < 3 || cage.V.cols() != 3) return false;
  const double tol = 1e-9 * std::max(bbox_diagonal(cage.V), 1e-300);
  return cage.V.col(2).maxCoeff() - cage.V.col(2).minCoeff() <= tol;
}

bool is_planar_setup(const Eigen::MatrixXd& V, const Mesh& cage) {
  if (!is_planar_cage(cage) || V.rows() == 0 || V.cols() != 3) return false;
  const double tol = 1e-9 * std::max(std::max(bbox_diagonal(cage.V), bbox_diagonal(V)), 1e-300);
  const double z = cage.V(0, 2);
  return (V.col(2).array() - z).abs().maxCoeff() <= tol;
}

double polygon_signed_area2(const Eigen::MatrixXd& P, const std::vector<int>& loop) {
  double a = 0;
  const size_t n = loop.size();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d p = P.row(loop[i]), q = P.row(loop[(i + 1) % n]);
    a += cross2(p, q);
  }
  return a;
}

int polygon_winding_number(const Eigen::MatrixXd& P, const std::vector<int>& loop, const Eigen::Vector2d& q) {
  int wn = 0;
  const size_t n = loop.size();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a = P.row(loop[i]), b = P.row(loop[(i + 1) % n]);
    if (a.y() <= q.y()) {
      if (b.y() > q.y() && cross2(b - a, q - a) > 0) ++wn;
    } else if (b.y() <= q.y() && cross2(b - a, q - a) < 0) {
      --wn;
    }
  }
  return wn;
}

double closest_point_on_segment(const Eigen::Vector2d& q, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d e = b - a;
  const double len2 = e.squaredNorm();
  if (len2 <= 0) return 0;
  return std::clamp((q - a).dot(e) / len2, 0.0, 1.0);
}

Cage2D make_cage_2d(const Mesh& cage) {
  check_mesh(cage);
  if (cage.F.size() != 1) throw Error(cage.path, "a 2D cage must have exactly one polygon face");
  if (!is_planar_cage(cage)) throw Error(cage.path, "a 2D cage must lie in a plane z = constant");
  Cage2D out;
  out.P = cage.V.leftCols(2);
  out.z = cage.V(0, 2);
  out.loop = cage.F[0];
  const size_t n = out.loop.size();
  if (n < 3) throw Error(cage.path, "2D cage polygon has fewer than 3 vertices");
  {
    std::vector<int> sorted = out.loop;
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end())
      throw Error(cage.path, "2D cage polygon visits a vertex twice (not a simple polygon)");
  }
  const double diag = bbox_diagonal(cage.V);
  const double len_eps = 1e-12 * diag;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a = out.P.row(out.loop[i]), b = out.P.row(out.loop[(i + 1) % n]);
    if ((b - a).norm() <= len_eps)
      throw Error(cage.path, "2D cage edge " + std::to_string(i + 1) + " has zero length");
  }
  // Simplicity: no two non-adjacent edges may touch; adjacent edges may only share their common vertex.
  const double eps = 1e-12 * diag * diag;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a = out.P.row(out.loop[i]), b = out.P.row(out.loop[(i + 1) % n]);
    for (size_t j = i + 1; j < n; ++j) {
      const Eigen::Vector2d c = out.P.row(out.loop[j]), d = out.P.row(out.loop[(j + 1) % n]);
      const bool adjacent = (j == i + 1) || (i == 0 && j == n - 1);
      if (adjacent) {
        // Adjacent edges overlap only when they fold back onto each other (collinear, opposite directions).
        const Eigen::Vector2d shared = (j == i + 1) ? b : a;
        const Eigen::Vector2d p = (j == i + 1) ? a : b, q = (j == i + 1) ? d : c;
        if (std::abs(cross2(p - shared, q - shared)) <= eps && (p - shared).dot(q - shared) > 0)
          throw Error(cage.path, "2D cage edges " + std::to_string(i + 1) + " and " + std::to_string(j + 1) +
                                     " overlap (self-intersecting polygon)");
        continue;
      }
      if (segments_intersect(a, b, c, d, eps))
        throw Error(cage.path, "2D cage edges " + std::to_string(i + 1) + " and " + std::to_string(j + 1) +
                                   " intersect (self-intersecting polygon)");
    }
  }
  const double area2 = polygon_signed_area2(out.P, out.loop);
  if (std::abs(area2) <= 1e-12 * diag * diag) throw Error(cage.path, "2D cage has zero area");
  if (area2 < 0) {
    std::reverse(out.loop.begin(), out.loop.end());
    out.reversed = true;
  }
  return out;
}

Eigen::MatrixXi ear_clip_triangulate(const Eigen::MatrixXd& P, const std::vector<int>& loop) {
  std::vector<int> poly = loop;
  Eigen::MatrixXi T(static_cast<Eigen::Index>(loop.size() >= 3 ? loop.size() - 2 : 0), 3);
  Eigen::Index row = 0;
  auto pt = [&](int i) { return Eigen::Vector2d(P(i, 0), P(i, 1)); };
  while (poly.size() > 3) {
    const size_t n = poly.size();
    size_t best = n;
    double best_quality = -1;
    // Among all valid ears pick the one with the largest minimum angle proxy (avoids slivers).
    for (size_t i = 0; i < n; ++i) {
      const int ia = poly[(i + n - 1) % n], ib = poly[i], ic = poly[(i + 1) % n];
      const Eigen::Vector2d a = pt(ia), b = pt(ib), c = pt(ic);
      const double area2 = cross2(b - a, c - a);
      if (area2 <= 0) continue;  // reflex or degenerate corner
      bool contains = false;
      for (size_t k = 0; k < n && !contains; ++k) {
        const int ik = poly[k];
        if (ik == ia || ik == ib || ik == ic) continue;
        const Eigen::Vector2d p = pt(ik);
        contains = cross2(b - a, p - a) >= 0 && cross2(c - b, p - b) >= 0 && cross2(a - c, p - c) >= 0;
      }
      if (contains) continue;
      const double quality = area2 / ((b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm());
      if (quality > best_quality) {
        best_quality = quality;
        best = i;
      }
    }
    if (best == n) best = 0;  // numerically degenerate remainder: clip anyway so we always terminate
    T.row(row++) << poly[(best + n - 1) % n], poly[best], poly[(best + 1) % n];
    poly.erase(poly.begin() + static_cast<std::ptrdiff_t>(best));
  }
  if (poly.size() == 3) T.row(row++) << poly[0], poly[1], poly[2];
  T.conservativeResize(row, 3);
  return T;
}

}  // namespace cw
