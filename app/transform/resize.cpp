// Resize (S): the ratio of the mouse's distances from the pivot's projection now and at the start;
// uniform, or along the constraint axis only. factors are per column of `frame` (an orthonormal basis).
#include "app/transform/transform.h"

namespace cw::app {

double resize_factor_from_mouse(const TransformMouse& m) {
  const double start = (m.start - m.pivot_screen).norm();
  if (start < 1e-9) return 1.0;
  return (m.current - m.pivot_screen).norm() / start;
}

AffineMap resize_map(const Eigen::Vector3d& pivot, const Eigen::Vector3d& factors, const Eigen::Matrix3d& frame) {
  AffineMap a;
  a.pivot = pivot;
  a.linear = frame * factors.asDiagonal() * frame.transpose();
  return a;
}

}  // namespace cw::app
