#pragma once
// The bundled creature: a four-legged animal (y up, facing +z, feet on y = 0, about 3.1 units from
// snout to tail tip) modelled as a smooth union of ellipsoids and tapered capsules: body, chest,
// hips, neck, head, snout, two ears, four two-segment legs with feet, and a four-segment tail.
// The joint positions are shared with the cage poser so the posed cage bends where the model does.
#include <Eigen/Core>

#include "assets/generator/implicit_field.h"

namespace cw::assets {

struct CreatureJoints {
  Eigen::Vector3d neck_base;   // where the neck leaves the chest
  Eigen::Vector3d head;        // head centre
  Eigen::Vector3d tail_base;   // where the tail leaves the hips
  Eigen::Vector3d hip[4];      // leg tops: 0 front-left (+x), 1 front-right (-x), 2 back-left, 3 back-right
  Eigen::Vector3d knee[4];
  Eigen::Vector3d ankle[4];
};

const CreatureJoints& creature_joints();
ImplicitField creature_field();

}  // namespace cw::assets
