#include "core/deformers/ffd_grid_2d.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/base/error.h"

namespace cw {

Eigen::Vector2d bilinear(const Eigen::Vector2d& P00, const Eigen::Vector2d& P01, const Eigen::Vector2d& P10,
                         const Eigen::Vector2d& P11, double u, double v) {
  const Eigen::Vector2d Pu0 = (1 - u) * P00 + u * P10;
  const Eigen::Vector2d Pu1 = (1 - u) * P01 + u * P11;
  return (1 - v) * Pu0 + v * Pu1;
}

void FfdGrid2D::validate() const {
  if (nu < 2 || nv < 2) throw Error("2D FFD grid: needs at least 2 x 2 points, got " + std::to_string(nu) + " x " + std::to_string(nv));
  if (static_cast<double>(nu) * nv > 1e6) throw Error("2D FFD grid: too many points (more than 1e6)");
  if (!origin.allFinite() || !size.allFinite() || size.minCoeff() <= 0)
    throw Error("2D FFD grid: origin must be finite and size positive");
}

Eigen::MatrixXd FfdGrid2D::rest_points() const {
  validate();
  Eigen::MatrixXd G(num_points(), 2);
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j)
      G.row(index(i, j)) << origin.x() + size.x() * i / (nu - 1), origin.y() + size.y() * j / (nv - 1);
  return G;
}

Eigen::MatrixXd FfdGrid2DBinding::controls(const Eigen::MatrixXd& posed) const {
  if (posed.rows() != grid.num_points() || posed.cols() != 2)
    throw Error("2D FFD grid: expected " + std::to_string(grid.num_points()) + " x 2 posed points");
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(posed.rows() + 3, 2);
  C.topRows(posed.rows()) = posed;
  C(posed.rows(), 0) = 1;      // x column
  C(posed.rows() + 1, 1) = 1;  // y column; the constant column multiplies a zero row
  return C;
}

FfdGrid2DBinding bind_ffd_grid_2d(const Eigen::MatrixXd& P, const FfdGrid2D& grid) {
  grid.validate();
  if (P.cols() != 2 && P.rows() > 0) throw Error("2D FFD grid: points must have 2 coordinates");
  if (!P.allFinite()) throw Error("2D FFD grid: points contain NaN or infinite coordinates");
  FfdGrid2DBinding b;
  b.grid = grid;
  const int n = grid.num_points();
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(static_cast<size_t>(P.rows()) * 4);
  for (Eigen::Index p = 0; p < P.rows(); ++p) {
    const double su = (P(p, 0) - grid.origin.x()) / grid.size.x() * (grid.nu - 1);
    const double sv = (P(p, 1) - grid.origin.y()) / grid.size.y() * (grid.nv - 1);
    if (su < 0 || sv < 0 || su > grid.nu - 1 || sv > grid.nv - 1) {
      ++b.outside_count;
      t.emplace_back(p, n, P(p, 0));
      t.emplace_back(p, n + 1, P(p, 1));
      t.emplace_back(p, n + 2, 1.0);
      continue;
    }
    const int i = std::min(static_cast<int>(su), grid.nu - 2), j = std::min(static_cast<int>(sv), grid.nv - 2);
    const double u = su - i, v = sv - j;
    t.emplace_back(p, grid.index(i, j), (1 - u) * (1 - v));
    t.emplace_back(p, grid.index(i, j + 1), (1 - u) * v);
    t.emplace_back(p, grid.index(i + 1, j), u * (1 - v));
    t.emplace_back(p, grid.index(i + 1, j + 1), u * v);
  }
  SparseRowMatrix W(P.rows(), n + 3);
  W.setFromTriplets(t.begin(), t.end());
  b.W = WeightMatrix::from_sparse(std::move(W));
  return b;
}

}  // namespace cw
