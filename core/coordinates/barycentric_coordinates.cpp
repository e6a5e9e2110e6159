#include "core/coordinates/barycentric_coordinates.h"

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
