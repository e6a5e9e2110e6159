#pragma once
// Animated free-form deformations: the three cases of the lecture's "Animated FFDs" slides.
//  (a) control points animated:  deformed(t) = W * C(t), W bound once (cage coordinates, lattice
//      weights, skinning), C(t) from a keyframed pose of the control points.
//  (b) a deformation tool moved through space: a lattice tool carries a fixed deformation
//      (displacements of its interior control points, in tool space) and follows a keyed rigid path;
//      the object stays. With tool pose T(t) = [R | p]:
//        v' = v + R d(T(t)^-1 v),   d(s,t,u) = sum_ijk B_i^l(s) B_j^m(t) B_k^n(u) dP_ijk
//      in normalised tool coordinates (s,t,u) in [0,1]^3 (Bernstein basis, Sederberg-Parry FFD).
//      dP is zero on the lattice boundary, so d vanishes on the box faces: vertices outside the box
//      are untouched exactly and the object deforms continuously as the tool passes.
//  (c) the object moved through a fixed deformed space: v'(t) = D(T(t) v) for a keyed object path
//      T(t) and a fixed world-space deformer D (a lattice tool at a fixed place, a global twist, ...).
// A rigid path is keyed translation (1x3 values) and optional rotation (1x3 Euler angles in degrees,
// R = Rz * Ry * Rx) tracks.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <vector>

#include "core/animation/keyframe_track.h"
#include "core/weights/weight_matrix.h"

namespace cw {

// R = Rz(c) * Ry(b) * Rx(a) for degrees (a, b, c).
Eigen::Matrix3d rotation_from_euler_degrees(const Eigen::Vector3d& degrees);

struct RigidPath {
  KeyframeTrack translation{"translation"};  // keys of 1x3 values
  KeyframeTrack rotation{"rotation"};        // keys of 1x3 Euler degrees; no keys = no rotation
  // Throws cw::Error when the translation track is empty or a track's values are not 1x3.
  void validate() const;
  Eigen::Affine3d at(double t, bool loop = false) const;
};

// Bernstein lattice of (l+1) x (m+1) x (n+1) control points filling the box [-size/2, size/2] of tool
// space, with a displacement per control point (zero at rest). Point (i,j,k) has index
// i + (l+1) * (j + (m+1) * k).
class LatticeTool {
 public:
  LatticeTool() = default;
  // Degrees l, m, n >= 1 (>= 2 to have interior points) and positive finite size; throws cw::Error.
  LatticeTool(const Eigen::Vector3d& size, int l, int m, int n);

  Eigen::Vector3i degrees() const { return degrees_; }
  const Eigen::Vector3d& size() const { return size_; }
  int num_points() const { return (degrees_.array() + 1).prod(); }
  int index(int i, int j, int k) const { return i + (degrees_(0) + 1) * (j + (degrees_(1) + 1) * k); }
  bool is_boundary(int i, int j, int k) const;

  // Rest control points in tool space (#points x 3).
  Eigen::MatrixXd rest_points() const;
  // Interior displacement of point (i,j,k); a boundary point or non-finite d throws cw::Error.
  void set_displacement(int i, int j, int k, const Eigen::Vector3d& d);
  // All deformed points at once (#points x 3, tool space); boundary points must stay at rest.
  void set_deformed_points(const Eigen::MatrixXd& deformed, const std::string& context = "");
  const Eigen::MatrixXd& displacements() const { return displacement_; }

  // Normalised coordinates in [0,1]^3 of a tool-space point (outside the box: outside [0,1]).
  Eigen::Vector3d normalised(const Eigen::Vector3d& local) const;
  bool contains(const Eigen::Vector3d& local) const;
  // Displacement field d at a tool-space point (exactly zero outside the box).
  Eigen::Vector3d displacement_at(const Eigen::Vector3d& local) const;
  // v' = v + R d(pose^-1 v) for every row of V (world space); rows outside the box are copied.
  Eigen::MatrixXd apply(const Eigen::MatrixXd& V, const Eigen::Affine3d& pose) const;


 private:
  Eigen::Vector3d size_ = Eigen::Vector3d::Ones();
  Eigen::Vector3i degrees_ = Eigen::Vector3i::Ones();
  Eigen::MatrixXd displacement_ = Eigen::MatrixXd::Zero(8, 3);
};

// (a) W bound once (bind_cage, bind_lattice of ffd_lattice.h, lbs_weight_matrix), control points
// keyed. `to_controls` maps a posed point set to C (identity when empty; e.g. CageBinding::controls
// for Green coordinates, LatticeBinding::controls for lattices).
struct ControlPointAnimation {
  WeightMatrix W;
  KeyframeTrack pose{"pose"};  // keys of #points x 3
  std::function<Eigen::MatrixXd(const Eigen::MatrixXd&)> to_controls;
  Eigen::MatrixXd at(double t, bool loop = false) const;
};

// (b) the object stays, the deformed lattice tool moves along `path`.
struct ToolPassAnimation {
  Eigen::MatrixXd V;  // rest object (world space)
  LatticeTool tool;
  RigidPath path;
  Eigen::MatrixXd at(double t, bool loop = false) const { return tool.apply(V, path.at(t, loop)); }
};

// (c) the object moves along `path` through the fixed world-space deformer `space`.
struct ObjectThroughSpaceAnimation {
  Eigen::MatrixXd V;  // rest object (object space)
  RigidPath path;
  std::function<Eigen::MatrixXd(const Eigen::MatrixXd&)> space;  // fixed deformer; empty = identity
  Eigen::MatrixXd at(double t, bool loop = false) const;
};

// Rows of V transformed by T.
Eigen::MatrixXd transform_points(const Eigen::MatrixXd& V, const Eigen::Affine3d& T);

// Positions at each time: frames[k] = at(times[k]).
std::vector<Eigen::MatrixXd> sample_frames(const std::function<Eigen::MatrixXd(double)>& at,
                                           const std::vector<double>& times);

}  // namespace cw
