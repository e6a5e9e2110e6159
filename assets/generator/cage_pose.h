#pragma once
// Poses the creature cage: the same vertices (count and order) moved by three soft-weighted
// rotations about the creature's joints: head raised and turned about the neck base, tail lifted and
// swung about its base, front-left leg swung forward about its hip. Each vertex moves by
// p + w(p) (R (p - pivot) + pivot - p), w a smoothstep of position, so the cage bends smoothly.
#include <Eigen/Core>

namespace cw::assets {

Eigen::MatrixXd pose_creature_cage(const Eigen::MatrixXd& rest_cage);

}  // namespace cw::assets
