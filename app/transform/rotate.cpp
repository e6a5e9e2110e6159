// Rotate (R): the screen angle the mouse turned about the pivot's projection; about the view axis,
// or the constraint axis. Rodrigues' rotation about a unit axis through the pivot.
#include <Eigen/Geometry>
#include <cmath>

#include "app/transform/transform.h"

namespace cw::app {

double rotate_angle_from_mouse(const TransformMouse& m) {
  const Eigen::Vector2d a = m.start - m.pivot_screen, b = m.current - m.pivot_screen;
  if (a.norm() < 1e-9 || b.norm() < 1e-9) return 0.0;
  // y points down on screen, so a positive cross product is a clockwise turn as seen.
  return std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b)) * 180.0 / M_PI;
}

AffineMap rotate_map(const Eigen::Vector3d& pivot, const Eigen::Vector3d& axis, double degrees) {
  AffineMap a;
  a.pivot = pivot;
  if (axis.norm() > 0) a.linear = Eigen::AngleAxisd(degrees * M_PI / 180.0, axis.normalized()).toRotationMatrix();
  return a;
}

}  // namespace cw::app
