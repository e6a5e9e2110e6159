#include "assets/generator/creature_model.h"

#include <cmath>

namespace cw::assets {

static Eigen::Matrix3d rotation_x(double radians) {
  return Eigen::AngleAxisd(radians, Eigen::Vector3d::UnitX()).toRotationMatrix();
}

const CreatureJoints& creature_joints() {
  static const CreatureJoints joints = [] {
    CreatureJoints j;
    j.neck_base = {0.0, 1.18, 0.62};
    j.head = {0.0, 1.62, 1.08};
    j.tail_base = {0.0, 1.0, -0.78};
    for (int leg = 0; leg < 4; ++leg) {
      const double sx = (leg % 2 == 0) ? 1.0 : -1.0;
      const bool front = leg < 2;
      const double z = front ? 0.48 : -0.5;
      j.hip[leg] = {sx * 0.25, 0.82, z};
      // front knees bend back, back hocks bend forward
      j.knee[leg] = {sx * 0.28, 0.45, z + (front ? -0.04 : 0.07)};
      j.ankle[leg] = {sx * 0.28, 0.12, z + (front ? 0.0 : -0.04)};
    }
    return j;
  }();
  return joints;
}

ImplicitField creature_field() {
  const CreatureJoints& j = creature_joints();
  ImplicitField f;
  // torso
  f.add(Ellipsoid{{0.0, 0.95, 0.0}, {0.42, 0.38, 0.75}}, 0.0);
  f.add(Ellipsoid{{0.0, 1.0, 0.4}, {0.38, 0.4, 0.42}}, 0.2);     // chest
  f.add(Ellipsoid{{0.0, 0.98, -0.45}, {0.36, 0.36, 0.38}}, 0.2);  // hips
  // neck and head
  f.add(TaperedCapsule{j.neck_base, {0.0, 1.5, 0.95}, 0.22, 0.14}, 0.12);
  f.add(Ellipsoid{j.head, {0.22, 0.21, 0.28}, rotation_x(-0.25)}, 0.1);
  f.add(Ellipsoid{{0.0, 1.53, 1.33}, {0.14, 0.12, 0.17}, rotation_x(0.15)}, 0.08);  // snout
  for (double sx : {1.0, -1.0})                                                       // ears
    f.add(TaperedCapsule{{sx * 0.11, 1.76, 1.0}, {sx * 0.23, 1.98, 0.9}, 0.065, 0.035}, 0.05);
  // legs: thigh, shin, foot
  for (int leg = 0; leg < 4; ++leg) {
    f.add(TaperedCapsule{j.hip[leg], j.knee[leg], 0.15, 0.1}, 0.12);
    f.add(TaperedCapsule{j.knee[leg], j.ankle[leg], 0.1, 0.075}, 0.05);
    const Eigen::Vector3d foot = j.ankle[leg] + Eigen::Vector3d(0.0, -0.06, 0.06);
    f.add(Ellipsoid{foot, {0.1, 0.065, 0.14}}, 0.06);
  }
  // tail: curving up and back
  const Eigen::Vector3d t1{0.0, 1.06, -1.15}, t2{0.0, 1.26, -1.45}, t3{0.0, 1.52, -1.6};
  f.add(TaperedCapsule{j.tail_base, t1, 0.11, 0.08}, 0.1);
  f.add(TaperedCapsule{t1, t2, 0.08, 0.06}, 0.04);
  f.add(TaperedCapsule{t2, t3, 0.06, 0.045}, 0.03);
  return f;
}

}  // namespace cw::assets
