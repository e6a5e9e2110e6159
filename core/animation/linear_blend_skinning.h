#pragma once
// Linear blend skinning (LBS) through the weight-matrix path.
//   v_i' = sum_b w_ib M_b [v_i; 1],   M_b = G_b(pose) * G_b(rest)^-1   (3x4 affine skinning matrix)
// with G_b the global (model-space) transform of joint b. Because v' is linear in the entries of the
// M_b, LBS is W * C with
//   W (#V x 4B):  W(i, 4b + k) = w_ib * [x_i, y_i, z_i, 1]_k
//   C (4B x 3):   rows 4b..4b+3 = [A_b^T; t_b^T]  for M_b = [A_b | t_b]
// so the CPU deformer, the GPU shader and export run skinning unchanged.
//
// Skeleton: joints in parent-before-child order, each with a rest transform local to its parent
// (translation + rotation) and a bone tip (the bone's far end, in the joint's local frame) used for
// weights. Posed local transform = T(translation) * R(rest rotation) * R(pose rotation).
//
// Weights (bone_weights): inverse distance to the rest bone segments,
//   w_ib ∝ (d_ib + eps)^(-power),  d_ib = distance from v_i to segment [joint_b, tip_b],  eps = 1e-3 * diag,
// optionally smoothed by `smoothing_iterations` rounds of w_i <- (1-a) w_i + a mean_{j ~ i} w_j over mesh
// edges, then the `max_influences` largest kept and each row normalised to sum 1.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "core/geometry/mesh.h"
#include "core/weights/weight_matrix.h"

namespace cw {

struct Joint {
  std::string name;
  int parent = -1;                                      // index of the parent joint, -1 = root
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  // rest offset in the parent's frame
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  // rest rotation local to the parent
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();        // bone end in this joint's local frame
};

struct Skeleton {
  std::vector<Joint> joints;
  int size() const { return static_cast<int>(joints.size()); }

  // Throws cw::Error(context, ...) for no joints, a parent not before its child, or non-finite values.
  void validate(const std::string& context = "") const;
  // Global rest transforms G_b(rest).
  std::vector<Eigen::Affine3d> rest_transforms() const;
  // Global posed transforms for per-joint local pose rotations (size() quaternions).
  std::vector<Eigen::Affine3d> posed_transforms(const std::vector<Eigen::Quaterniond>& pose) const;
  // M_b = G_b(pose) * G_b(rest)^-1.
  std::vector<Eigen::Affine3d> skinning_transforms(const std::vector<Eigen::Quaterniond>& pose) const;
  // Rest bone segments in model space: row b of `from` / `to` = joint b / its tip.
  void rest_segments(Eigen::MatrixXd& from, Eigen::MatrixXd& to) const;
};

// A chain of `bones` joints from `start` to `end` (joint b at start + b/bones (end-start), each bone's
// tip at the next joint), named "<prefix>0", "<prefix>1", ... Throws for bones < 1 or start == end.
Skeleton make_bone_chain(const Eigen::Vector3d& start, const Eigen::Vector3d& end, int bones,
                         const std::string& prefix = "bone");

// The identity pose (one identity quaternion per joint).
std::vector<Eigen::Quaterniond> rest_pose(const Skeleton& skeleton);

struct BoneWeightOptions {
  double power = 4.0;             // inverse-distance exponent
  int smoothing_iterations = 0;   // rounds of edge smoothing (0 = none)
  double smoothing_alpha = 0.5;   // blend towards the neighbour mean per round
  int max_influences = 4;         // top-k kept per vertex (glTF JOINTS_0 holds 4)
};

// #V x #bones weights, rows sum to 1, at most max_influences non-zeros per row.
Eigen::MatrixXd bone_weights(const Eigen::MatrixXd& V, const Polygons& F, const Skeleton& skeleton,
                             const BoneWeightOptions& options = {});

// W (#V x 4B, sparse) as described above.
WeightMatrix lbs_weight_matrix(const Eigen::MatrixXd& V, const Eigen::MatrixXd& bone_weights);
// C (4B x 3) from the skinning transforms M_b.
Eigen::MatrixXd lbs_controls(const std::vector<Eigen::Affine3d>& skinning);
// Direct formula v_i' = sum_b w_ib M_b [v_i; 1] (reference for the W * C form).
Eigen::MatrixXd linear_blend_skinning(const Eigen::MatrixXd& V, const Eigen::MatrixXd& bone_weights,
                                      const std::vector<Eigen::Affine3d>& skinning);

}  // namespace cw
