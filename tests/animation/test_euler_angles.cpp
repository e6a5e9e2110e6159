// Euler XYZ <-> axis-angle for the editor's joint fields (core/animation/euler_angles).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "core/animation/euler_angles.h"

namespace {

Eigen::Matrix3d rotation_of(const Eigen::Vector4d& aa) {
  return Eigen::AngleAxisd(aa[3] * M_PI / 180.0, aa.head<3>().normalized()).toRotationMatrix();
}

Eigen::Matrix3d rotation_of_euler(const Eigen::Vector3d& d) {
  const double k = M_PI / 180.0;
  return (Eigen::AngleAxisd(d.z() * k, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(d.y() * k, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(d.x() * k, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

}  // namespace

TEST(EulerAngles, SingleAxesAreThatAxis) {
  EXPECT_LT((cw::axis_angle_from_euler_xyz({90, 0, 0}) - Eigen::Vector4d(1, 0, 0, 90)).norm(), 1e-12);
  EXPECT_LT((rotation_of(cw::axis_angle_from_euler_xyz({0, -30, 0})) - rotation_of_euler({0, -30, 0})).norm(), 1e-12);
  EXPECT_LT((cw::axis_angle_from_euler_xyz({0, 0, 45}) - Eigen::Vector4d(0, 0, 1, 45)).norm(), 1e-12);
  EXPECT_EQ(cw::axis_angle_from_euler_xyz({0, 0, 0}), Eigen::Vector4d(1, 0, 0, 0));
  EXPECT_EQ(cw::euler_xyz_from_axis_angle({0, 0, 0, 35}), Eigen::Vector3d::Zero());  // zero axis: identity
  // x is turned about first: Rx(90) takes y to z, then Rz(90) leaves z.
  const Eigen::Vector3d v = rotation_of(cw::axis_angle_from_euler_xyz({90, 0, 90})) * Eigen::Vector3d::UnitY();
  EXPECT_LT((v - Eigen::Vector3d(0, 0, 1)).norm(), 1e-12);
}

TEST(EulerAngles, RoundTripReturnsTheTripleNearest) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> turn(-180, 180), tilt(-89, 89);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d e(turn(rng), tilt(rng), turn(rng));
    const Eigen::Vector4d aa = cw::axis_angle_from_euler_xyz(e);
    EXPECT_LT((rotation_of(aa) - rotation_of_euler(e)).norm(), 1e-12);
    EXPECT_LT((cw::euler_xyz_from_axis_angle(aa, e) - e).norm(), 1e-8) << e.transpose();
    // The other triple of the same rotation, and turns of 360, are found when they are nearer.
    const Eigen::Vector3d other(e.x() + 180, 180 - e.y(), e.z() + 180);
    EXPECT_LT((cw::euler_xyz_from_axis_angle(aa, other) - other).norm(), 1e-8);
    const Eigen::Vector3d turned = e + Eigen::Vector3d(360, -360, 720);
    EXPECT_LT((cw::euler_xyz_from_axis_angle(aa, turned) - turned).norm(), 1e-8);
    // From the default (zero) it is a valid triple of the same rotation within +-180 of zero.
    const Eigen::Vector3d from_zero = cw::euler_xyz_from_axis_angle(aa);
    EXPECT_LT((rotation_of_euler(from_zero) - rotation_of_euler(e)).norm(), 1e-9);
    EXPECT_LE(from_zero.cwiseAbs().maxCoeff(), 180.0 + 1e-9);
  }
}

TEST(EulerAngles, GimbalLockKeepsXAndTheRotation) {
  for (double y : {90.0, -90.0}) {
    const Eigen::Vector3d e(30, y, 40);
    const Eigen::Vector4d aa = cw::axis_angle_from_euler_xyz(e);
    const Eigen::Vector3d got = cw::euler_xyz_from_axis_angle(aa, Eigen::Vector3d(12, y, 0));
    EXPECT_NEAR(got.x(), 12.0, 1e-9);
    EXPECT_NEAR(got.y(), y, 1e-6);
    EXPECT_LT((rotation_of_euler(got) - rotation_of_euler(e)).norm(), 1e-7) << got.transpose();
  }
}
