#pragma once
// Euler angles in the "XYZ" order (degrees), as in Blender's default rotation mode:
// R = Rz(z) * Ry(y) * Rx(x), i.e. turn about the x axis first, then y, then z (fixed axes).
// Joint poses are stored as axis-angle (axis x, y, z, angle in degrees); these convert for the
// editor's Euler fields.
#include <Eigen/Core>

namespace cw {

// (axis x, y, z, angle in degrees) of R = Rz(z) Ry(y) Rx(x); a zero rotation gives (1, 0, 0, 0).
Eigen::Vector4d axis_angle_from_euler_xyz(const Eigen::Vector3d& degrees);

// Euler angles (degrees) of an axis-angle rotation. Every rotation has two Euler triples (more
// at gimbal lock, |y| = 90), each defined up to multiples of 360 per angle: this returns the one
// nearest to `near`, so fields that are being edited do not jump between equivalent triples.
// A zero axis is the identity.
Eigen::Vector3d euler_xyz_from_axis_angle(const Eigen::Vector4d& axis_angle,
                                          const Eigen::Vector3d& near = Eigen::Vector3d::Zero());

}  // namespace cw
