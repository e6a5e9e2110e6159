#pragma once
// The editor's bone chain for linear blend skinning (issue #6): the model behind the Skin tool, without
// GL or ImGui. What it holds is what the scene file's "animation"."skeleton" holds (README's
// 'Skeleton': chain, weights, pose keys) plus the current, unkeyed pose.
//
// Composition with the cage: while a skeleton exists it *replaces* the cage as the mesh's control
// source (core/scene/scene_animation rejects a scene that animates both): deformed = W_lbs * C(pose), then
// the deformer stack. The cage stays in the scene, hidden and not editable, and comes back when the
// skeleton is removed. W_lbs (core/animation/linear_blend_skinning.h) is computed once per chain (bind_skin);
// a pose change recomputes only C = lbs_controls(pose), so the renderer keeps W on the GPU.
//
// Every change is one EditCommand (make_set_skin) that swaps the whole SkinState, so undo/redo is the
// editor's one History. The state is small: the binding is shared, the pose is #bones x 4.
#include <nlohmann/json.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "app/edit_commands.h"
#include "core/animation/keyframe_track.h"
#include "core/animation/linear_blend_skinning.h"
#include "core/scene/scene.h"
#include "core/weights/weight_matrix.h"

namespace cw::app {

constexpr int kMaxBones = 32;

// The chain and its weight scheme, as in "skeleton": {"chain": {...}, "weights": {...}}.
struct BoneChainParams {
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  Eigen::Vector3d end = Eigen::Vector3d::UnitZ();
  int bones = 4;           // 1 .. kMaxBones
  double power = 4.0;      // inverse-distance exponent of bone_weights, > 0
  int smoothing = 0;       // rounds of edge smoothing, 0 .. 100
  bool operator==(const BoneChainParams& o) const {
    return start == o.start && end == o.end && bones == o.bones && power == o.power && smoothing == o.smoothing;
  }
};

// `bones` bones along the mesh's longest bounding-box axis through the box centre (the same default
// core/scene/scene_animation uses when "chain" is not given).
BoneChainParams default_bone_chain(const Mesh& mesh, int bones = 4);

// The script's `bone-chain N [power=P] [smoothing=S] [start=x,y,z] [end=x,y,z]` arguments (after the
// verb); what is not given comes from default_bone_chain(mesh, N). Throws cw::Error naming the bad word.
BoneChainParams parse_bone_chain_args(const std::string& text, const Mesh& mesh);

// One chain bound to one mesh: skeleton, #V x bones weights and W = lbs_weight_matrix (#V x 4 bones).
struct SkinBinding {
  BoneChainParams chain;
  Skeleton skeleton;
  Eigen::MatrixXd weights;
  WeightMatrix W;
  std::shared_ptr<const Mesh> mesh;  // the mesh W belongs to
};

// Throws cw::Error naming the problem for a bone count outside 1..kMaxBones, start == end, a
// non-positive power or a smoothing count outside 0..100.
std::shared_ptr<const SkinBinding> bind_skin(std::shared_ptr<const Mesh> mesh, const BoneChainParams& chain);

struct SkinState {
  std::shared_ptr<const SkinBinding> binding;  // null: no skeleton (the cage drives the mesh)
  Eigen::MatrixXd pose;                        // #bones x 4: local rotation per joint, axis x y z, degrees
  KeyframeTrack keys{"animation.skeleton.pose"};  // #bones x 4 values, as the file's "rotations"
  bool present() const { return binding != nullptr; }
  int bones() const { return binding ? binding->skeleton.size() : 0; }
};

// #bones x 4 rows of [1, 0, 0, 0] (no rotation, written as in README's example).
Eigen::MatrixXd rest_pose_values(int bones);
// [axis x, axis y, axis z, degrees] of a rotation; [1, 0, 0, 0] for the identity.
Eigen::Vector4d axis_angle_degrees(const Eigen::Quaterniond& q);

// C (4 bones x 3) for the state's pose; the mesh as shown is binding->W * C.
Eigen::MatrixXd skin_controls(const SkinState& state);
Eigen::MatrixXd skinned_positions(const SkinState& state);
// Sets the pose to the skeleton keys' value at time t (no-op without keys).
void apply_skin_keys(SkinState& state, double t, bool loop);
// Posed joint positions and bone tips (rows = joints), model space.
void posed_bones(const SkinState& state, Eigen::MatrixXd& joints, Eigen::MatrixXd& tips);
// The pose with joint `joint` turned by `degrees` about the world-space `axis` through the joint
// (its children follow): new local rotation = (P R_rest)^-1 R(axis, degrees) (P R_rest) R_pose, with
// P the parent's posed global rotation.
Eigen::MatrixXd rotate_joint(const SkinState& state, int joint, const Eigen::Vector3d& axis, double degrees);

// The "skeleton" JSON for the scene file. The format needs a pose track, so a skeleton without keys
// is written with its current pose as one key at t = 0.
nlohmann::json skeleton_json(const SkinState& state);
// The scene's "animation"."skeleton" (kept by load_scene in timeline.other_animation), parsed by
// core/scene/scene_animation; an empty state when there is none. Throws cw::Error(scene file, location).
// The pose is the keys at scene.timeline.time.
SkinState skin_from_scene(const Scene& scene);
// Writes the state into scene.timeline.other_animation (removes "skeleton" when there is none), so
// save_scene keeps it in the format core/scene/scene_animation parses.
void store_skeleton(Scene& scene, const SkinState& state);

// ---- commands (each swaps `target` from its current value to `after`) ----
// Merges with the next command of the same non-empty `kind` (a drag, a slider): one undo step.
std::unique_ptr<EditCommand> make_set_skin(SkinState& target, SkinState after, const std::string& name,
                                           const std::string& kind = "");
// A chain bound now (throws on bad parameters, or while the scene has cage pose keys: a scene animates
// either the cage or a skeleton). Keeps the pose and keys when the bone count is unchanged (re-binding
// with another weight power keeps the animation), else starts at rest without keys.
std::unique_ptr<EditCommand> make_create_bone_chain(const Scene& scene, SkinState& skin, const BoneChainParams& chain);
std::unique_ptr<EditCommand> make_remove_skeleton(SkinState& skin);
// Joint `joint`'s local rotation to [axis, degrees] (mergeable "joint").
std::unique_ptr<EditCommand> make_set_joint_rotation(SkinState& skin, int joint, const Eigen::Vector4d& axis_angle);
// The whole pose (a view-axis drag, "joint-drag"; reset, "").
std::unique_ptr<EditCommand> make_set_skin_pose(SkinState& skin, const Eigen::MatrixXd& pose, const std::string& name,
                                                const std::string& kind = "");
std::unique_ptr<EditCommand> make_set_skin_keys(SkinState& skin, KeyframeTrack keys, const std::string& name);

// Several commands as one undo step (applied in order, reverted in reverse).
std::unique_ptr<EditCommand> make_compound(std::vector<std::unique_ptr<EditCommand>> commands, const std::string& name);

}  // namespace cw::app
