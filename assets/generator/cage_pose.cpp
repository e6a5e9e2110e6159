#include "assets/generator/cage_pose.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "assets/generator/creature_model.h"

namespace cw::assets {

// 0 at edge0, 1 at edge1 (either order), cubic in between.
static double smoothstep(double edge0, double edge1, double x) {
  const double t = std::clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

static Eigen::Matrix3d rot(double degrees, const Eigen::Vector3d& axis) {
  return Eigen::AngleAxisd(degrees * M_PI / 180.0, axis.normalized()).toRotationMatrix();
}

Eigen::MatrixXd pose_creature_cage(const Eigen::MatrixXd& rest_cage) {
  const CreatureJoints& j = creature_joints();
  const Eigen::Matrix3d head_rotation = rot(30, Eigen::Vector3d::UnitY()) * rot(-12, Eigen::Vector3d::UnitX());
  const Eigen::Matrix3d tail_rotation = rot(-15, Eigen::Vector3d::UnitY()) * rot(18, Eigen::Vector3d::UnitX());
  const Eigen::Matrix3d leg_rotation = rot(-25, Eigen::Vector3d::UnitX());
  auto blend = [](const Eigen::Vector3d& p, double w, const Eigen::Matrix3d& R, const Eigen::Vector3d& pivot) {
    return Eigen::Vector3d(p + w * (R * (p - pivot) + pivot - p));
  };
  Eigen::MatrixXd posed = rest_cage;
  for (Eigen::Index i = 0; i < rest_cage.rows(); ++i) {
    const Eigen::Vector3d rest = rest_cage.row(i).transpose();
    Eigen::Vector3d p = rest;
    // weights are functions of the rest position, so the regions do not drift into each other
    const double w_head = smoothstep(j.neck_base.z() - 0.05, j.neck_base.z() + 0.2, rest.z()) *
                          smoothstep(0.95, 1.15, rest.y());
    const double w_tail = smoothstep(j.tail_base.z() + 0.08, j.tail_base.z() - 0.17, rest.z()) *
                          smoothstep(0.75, 0.95, rest.y());
    const double w_leg = smoothstep(0.75, 0.55, rest.y()) * smoothstep(0.0, 0.12, rest.x()) *
                         smoothstep(0.0, 0.2, rest.z());
    p = blend(p, w_head, head_rotation, j.neck_base);
    p = blend(p, w_tail, tail_rotation, j.tail_base);
    p = blend(p, w_leg, leg_rotation, j.hip[0]);
    posed.row(i) = p.transpose();
  }
  return posed;
}

}  // namespace cw::assets
