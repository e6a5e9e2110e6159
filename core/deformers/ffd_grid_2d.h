#pragma once
// 2D free-form deformation grid (lecture, "2D grid"): a point with local coordinates (u, v) in a grid
// cell with corners P00, P10 (u = 1), P01 (v = 1), P11 moves to
//   P = (1-u)(1-v) P00 + (1-u) v P01 + u (1-v) P10 + u v P11.
// A grid of nu x nv points (index i * nv + j, i along x, j along y) spans the axis-aligned box
// origin .. origin + size; each point is bound to its cell once (piecewise bilinear), and moving the
// grid points deforms it: deformed = W * controls(posed grid).
// Points outside the grid stay put: their rows of W carry (x, y, 1) on three extra identity columns,
// so the map stays a pure W * C product.
#include <Eigen/Core>

#include "core/weights/weight_matrix.h"

namespace cw {

// The bilinear patch formula above.
Eigen::Vector2d bilinear(const Eigen::Vector2d& P00, const Eigen::Vector2d& P01, const Eigen::Vector2d& P10,
                         const Eigen::Vector2d& P11, double u, double v);

struct FfdGrid2D {
  int nu = 2, nv = 2;  // grid points along x and y (>= 2 each)
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  Eigen::Vector2d size = Eigen::Vector2d::Ones();

  int num_points() const { return nu * nv; }
  int index(int i, int j) const { return i * nv + j; }
  Eigen::MatrixXd rest_points() const;  // num_points x 2
  void validate() const;                // cw::Error on bad dims / size
};

struct FfdGrid2DBinding {
  FfdGrid2D grid;
  WeightMatrix W;  // #points x (grid points + 3)
  int outside_count = 0;
  // [posed grid points; identity rows] so that deformed = W * controls.
  Eigen::MatrixXd controls(const Eigen::MatrixXd& posed_grid) const;
  Eigen::MatrixXd deform(const Eigen::MatrixXd& posed_grid) const { return W.sparse() * controls(posed_grid); }
};

// P: #P x 2 points.
FfdGrid2DBinding bind_ffd_grid_2d(const Eigen::MatrixXd& P, const FfdGrid2D& grid);

}  // namespace cw
