#include "core/coordinates/mean_value_coordinates_2d.h"

#include <cmath>
#include <vector>

namespace cw {

namespace {

// Beyond kFarRadius diagonals from the polygon's centre the evaluation loses ~1e-15 (R / diag)^2
// relative; there the coordinates are continued linearly along the ray from the centre (see the header).
constexpr double kFarRadius = 1e2;

Eigen::VectorXd mean_value_coordinates_2d_direct(const Eigen::Vector2d& x, const Eigen::MatrixXd& poly) {
  const Eigen::Index n = poly.rows();
  Eigen::VectorXd lambda = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd s(n, 2);
  Eigen::VectorXd r(n);
  double scale = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    s.row(i) = poly.row(i) - x.transpose();
    r(i) = s.row(i).norm();
    scale = std::max(scale, r(i));
  }
  const double eps = 1e-12 * scale;
  for (Eigen::Index i = 0; i < n; ++i)
    if (r(i) <= eps) {  // at a cage vertex: Lagrange property
      lambda(i) = 1;
      return lambda;
    }
  Eigen::VectorXd tan_half(n);  // tan(a_i / 2) for the angle between s_i and s_{i+1}
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index j = (i + 1) % n;
    const double A = s(i, 0) * s(j, 1) - s(i, 1) * s(j, 0);  // twice the signed area
    const double D = s.row(i).dot(s.row(j));
    const double rr = r(i) * r(j);
    if (std::abs(A) <= 1e-14 * rr && D < 0) {  // x on the edge (v_i, v_{i+1}): linear interpolation
      const double t = r(i) / (r(i) + r(j));
      lambda(i) = 1 - t;
      lambda(j) = t;
      return lambda;
    }
    tan_half(i) = D >= 0 ? A / (rr + D) : (rr - D) / A;
  }
  double total = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    lambda(i) = (tan_half((i + n - 1) % n) + tan_half(i)) / r(i);
    total += lambda(i);
  }
  lambda /= total;
  return lambda;
}

}  // namespace

Eigen::VectorXd mean_value_coordinates_2d(const Eigen::Vector2d& x, const Eigen::MatrixXd& poly) {
  const Eigen::Vector2d lo = poly.colwise().minCoeff(), hi = poly.colwise().maxCoeff(), centre = 0.5 * (lo + hi);
  const double far = kFarRadius * (hi - lo).norm(), r = (x - centre).norm();
  if (!(r > far)) return mean_value_coordinates_2d_direct(x, poly);
  // x = (1 - t) y1 + t y2 with y1, y2 on the ray at kFarRadius and 2 kFarRadius diagonals.
  const Eigen::Vector2d dir = (x - centre) / r;
  const double t = r / far - 1;
  return (1 - t) * mean_value_coordinates_2d_direct(centre + far * dir, poly) +
         t * mean_value_coordinates_2d_direct(centre + 2 * far * dir, poly);
}

Eigen::MatrixXd mean_value_coordinates_2d(const Eigen::MatrixXd& P, const Cage2D& cage) {
  const Eigen::Index n = static_cast<Eigen::Index>(cage.loop.size());
  Eigen::MatrixXd poly(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) poly.row(i) = cage.P.row(cage.loop[static_cast<size_t>(i)]);
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(P.rows(), cage.P.rows());
  for (Eigen::Index r = 0; r < P.rows(); ++r) {
    const Eigen::VectorXd l = mean_value_coordinates_2d(Eigen::Vector2d(P(r, 0), P(r, 1)), poly);
    for (Eigen::Index i = 0; i < n; ++i) W(r, cage.loop[static_cast<size_t>(i)]) = l(i);
  }
  return W;
}

}  // namespace cw
