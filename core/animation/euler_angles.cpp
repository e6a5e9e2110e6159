#include "core/animation/euler_angles.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace cw {

namespace {

constexpr double kDegree = M_PI / 180.0;

// `angle` shifted by a multiple of 360 to lie within 180 of `near`.
double nearest_turn(double angle, double near) { return angle + 360.0 * std::round((near - angle) / 360.0); }

}  // namespace

Eigen::Vector4d axis_angle_from_euler_xyz(const Eigen::Vector3d& degrees) {
  const Eigen::AngleAxisd r(Eigen::AngleAxisd(degrees.z() * kDegree, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(degrees.y() * kDegree, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(degrees.x() * kDegree, Eigen::Vector3d::UnitX()));
  if (std::abs(r.angle()) < 1e-15) return Eigen::Vector4d(1, 0, 0, 0);
  return Eigen::Vector4d(r.axis().x(), r.axis().y(), r.axis().z(), r.angle() / kDegree);
}

Eigen::Vector3d euler_xyz_from_axis_angle(const Eigen::Vector4d& axis_angle, const Eigen::Vector3d& near) {
  const Eigen::Vector3d axis = axis_angle.head<3>();
  const Eigen::Matrix3d R = axis.norm() > 0
                                ? Eigen::AngleAxisd(axis_angle[3] * kDegree, axis.normalized()).toRotationMatrix()
                                : Eigen::Matrix3d::Identity();
  // R = Rz Ry Rx: R(2,0) = -sin y, R(2,1) = sin x cos y, R(2,2) = cos x cos y,
  // R(1,0) = cos y sin z, R(0,0) = cos y cos z.
  const double sin_y = std::clamp(-R(2, 0), -1.0, 1.0);
  Eigen::Vector3d candidates[2];
  if (std::abs(sin_y) > 1.0 - 1e-12) {
    // Gimbal lock: only x - z (y = +90) or x + z (y = -90) is defined; keep x at `near`.
    const double y = sin_y > 0 ? 90.0 : -90.0;
    const double x = near.x();
    // With cos y = 0: R(0,1) = sin x sin y cos z - cos x sin z, R(1,1) = sin x sin y sin z + cos x cos z.
    const double combined = std::atan2(-R(0, 1), R(1, 1)) / kDegree;  // z - x sin y
    const double z = combined + x * (sin_y > 0 ? 1.0 : -1.0);
    candidates[0] = candidates[1] = Eigen::Vector3d(x, y, z);
  } else {
    const double y = std::asin(sin_y) / kDegree;
    const double x = std::atan2(R(2, 1), R(2, 2)) / kDegree;
    const double z = std::atan2(R(1, 0), R(0, 0)) / kDegree;
    candidates[0] = Eigen::Vector3d(x, y, z);
    candidates[1] = Eigen::Vector3d(x + 180.0, 180.0 - y, z + 180.0);
  }
  Eigen::Vector3d best = candidates[0];
  double best_distance = INFINITY;
  for (Eigen::Vector3d c : candidates) {
    for (int k = 0; k < 3; ++k) c[k] = nearest_turn(c[k], near[k]);
    const double distance = (c - near).squaredNorm();
    if (distance < best_distance) best = c, best_distance = distance;
  }
  return best;
}

}  // namespace cw
