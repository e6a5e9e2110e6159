#include "core/barycentric_coordinates.h"

#include <cmath>
#include <limits>
#include <vector>

namespace cw {

Eigen::Vector3d triangle_barycentric(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                     const Eigen::Vector3d& c) {
  // Signed areas relative to the triangle normal n: t_i = area(opposite sub-triangle) / area(abc).
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const double area2 = n.squaredNorm();  // |n|^2 = (2 area) * |n|
  if (!(area2 > 0)) return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  const double t1 = (c - b).cross(p - b).dot(n) / area2;  // triangle A2 A3 P
  const double t2 = (a - c).cross(p - c).dot(n) / area2;  // triangle A1 A3 P (A3 A1 P, same orientation)
  return Eigen::Vector3d(t1, t2, 1.0 - t1 - t2);
}

Eigen::MatrixXd barycentric_coordinates(const Eigen::MatrixXd& P, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                     const Eigen::Vector3d& c) {
  Eigen::MatrixXd B(P.rows(), 3);
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    p.head(P.cols() >= 3 ? 3 : P.cols()) = P.row(i).head(P.cols() >= 3 ? 3 : P.cols()).transpose();
    B.row(i) = triangle_barycentric(p, a, b, c).transpose();
  }
  return B;
}

// Barycentric coordinates of the closest point on triangle (a, b, c) to q (Ericson's region test).
Eigen::Vector3d closest_point_triangle_barycentric(const Eigen::Vector3d& q, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = q - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Eigen::Vector3d bp = q - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return {1 - v, v, 0};
  }
  const Eigen::Vector3d cp = q - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return {1 - w, 0, w};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - w, w};
  }
  const double denom = 1 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return {1 - v - w, v, w};
}

WeightMatrix polygon_barycentric_weights(const Eigen::MatrixXd& P, const Cage2D& cage, int* outside_count) {
  const Eigen::MatrixXi T = ear_clip_triangulate(cage.P, cage.loop);
  auto pt3 = [&](int i) { return Eigen::Vector3d(cage.P(i, 0), cage.P(i, 1), 0.0); };
  const double eps = 1e-12;
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(static_cast<size_t>(P.rows()) * 3);
  int outside = 0;
  const size_t n = cage.loop.size();
  for (Eigen::Index r = 0; r < P.rows(); ++r) {
    const Eigen::Vector3d p(P(r, 0), P(r, 1), 0.0);
    int best_t = -1;
    Eigen::Vector3d best_b;
    double best_violation = std::numeric_limits<double>::infinity();
    for (Eigen::Index t = 0; t < T.rows(); ++t) {
      const Eigen::Vector3d b = triangle_barycentric(p, pt3(T(t, 0)), pt3(T(t, 1)), pt3(T(t, 2)));
      const double violation = -b.minCoeff();
      if (violation < best_violation) {
        best_violation = violation;
        best_b = b;
        best_t = static_cast<int>(t);
      }
      if (violation <= 0) break;
    }
    if (best_violation <= eps) {
      for (int k = 0; k < 3; ++k) triplets.emplace_back(r, T(best_t, k), best_b(k));
      continue;
    }
    // Outside: closest point on the boundary, linear along that edge.
    ++outside;
    const Eigen::Vector2d q = p.head<2>();
    double best_d = std::numeric_limits<double>::infinity();
    size_t best_e = 0;
    double best_s = 0;
    for (size_t e = 0; e < n; ++e) {
      const Eigen::Vector2d a = cage.P.row(cage.loop[e]), b = cage.P.row(cage.loop[(e + 1) % n]);
      const double s = closest_point_on_segment(q, a, b);
      const double d = (a + s * (b - a) - q).squaredNorm();
      if (d < best_d) {
        best_d = d;
        best_e = e;
        best_s = s;
      }
    }
    triplets.emplace_back(r, cage.loop[best_e], 1.0 - best_s);
    triplets.emplace_back(r, cage.loop[(best_e + 1) % n], best_s);
  }
  if (outside_count) *outside_count = outside;
  SparseRowMatrix W(P.rows(), cage.P.rows());
  W.setFromTriplets(triplets.begin(), triplets.end());
  return WeightMatrix::from_sparse(std::move(W));
}

}  // namespace cw
