// Translate (G): the mouse's motion in the view plane through the pivot; constrained, its component
// along the axis.
#include "app/transform/transform.h"

namespace cw::app {

AffineMap translate_by(const Eigen::Vector3d& pivot, const Eigen::Vector3d& delta) {
  AffineMap a;
  a.pivot = pivot;
  a.translation = delta;
  return a;
}

AffineMap translate_map(const TransformMouse& m, const Eigen::Vector3d& pivot, const AxisConstraint& c,
                        const Eigen::Matrix3d& frame) {
  Eigen::Vector3d d = m.current_point - m.start_point;
  if (c.axis >= 0) {
    const Eigen::Vector3d axis = c.direction(frame);
    d = d.dot(axis) * axis;
  }
  return translate_by(pivot, d);
}

}  // namespace cw::app
