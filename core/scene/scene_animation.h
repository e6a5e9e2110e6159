#pragma once
// The "animation" section of a scene file (schema: README's 'Animation'), parsed once and
// evaluated per frame. One implementation for `cagewarp export-anim` and `cagewarp render --frames`.
// Per frame the mesh goes through: [control points: skeleton LBS | cage pose W*C(t) | lattice W*C(t)]
// -> [object path T(t)] -> [global deformers with keyed parameters] -> [moving lattice tool]
// (the three cases of the lecture's "Animated FFDs": control points animated, object moved through
// space, tool moved through space).
// Inputs: the scene's JSON document and the loaded Scene; outputs: #V x 3 positions at time t.
// Every problem is one cw::Error naming the scene file and the JSON location.
#include <nlohmann/json_fwd.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/animation/animated_ffd.h"
#include "core/coordinates/cage_binding.h"
#include "core/deformers/ffd_lattice.h"
#include "core/deformers/global_deformations.h"
#include "core/animation/keyframe_track.h"
#include "core/animation/linear_blend_skinning.h"
#include "core/scene/scene.h"
#include "core/animation/timeline.h"
#include "core/weights/weight_matrix.h"

namespace cw {

// A world-space global deformer (twist | taper | bend) whose parameters may be keyed.
struct AnimatedGlobalDeformer {
  std::string type;
  DeformerFrame frame;
  std::map<std::string, KeyframeTrack> params;  // k, z_min, z_max, s0, s1, y0, rate
  TaperProfile profile = TaperProfile::Linear;
  bool smooth_tail = false;

  // Parameter `name` at time t, or `fallback` when it is not given.
  double at(const std::string& name, double t, bool loop, double fallback) const;
  Eigen::MatrixXd apply(const Eigen::MatrixXd& P, double t, bool loop) const;
};

// Local joint rotations from rows (axis x, y, z, angle in degrees); a zero axis is the identity.
std::vector<Eigen::Quaterniond> axis_angle_rotations(const Eigen::MatrixXd& axis_angle_degrees);

// A bone chain with LBS weights and keyed local joint rotations.
struct SkeletonAnimation {
  Skeleton skeleton;
  Eigen::MatrixXd weights;
  KeyframeTrack pose;  // #joints x 4 values: axis x, y, z, angle in degrees (local pose rotation)
  std::vector<Eigen::Quaterniond> at(double t, bool loop) const;
};

struct SceneAnimation {
  std::string source;  // the scene file (for messages)
  Timeline timeline;
  std::optional<KeyframeTrack> cage_pose;  // keys of #cage vertices x 3
  std::optional<LatticeBinding> lattice;
  std::optional<KeyframeTrack> lattice_pose;
  std::optional<RigidPath> object_path;
  std::vector<AnimatedGlobalDeformer> deformers;
  std::optional<LatticeTool> tool;
  RigidPath tool_path;
  std::optional<SkeletonAnimation> skeleton;
  // The scene's deformer stack (its "stack" field) with the editor's keyed fields ("stack_keys"),
  // applied last, after every stage above: what the editor shows and exports. Null without a stack.
  std::shared_ptr<const DeformerStack> stack;
  std::map<std::string, KeyframeTrack> stack_keys;
  std::string export_mode = "auto";  // auto | morph | skin
  // Joints per vertex of a cage-pose animation exported as a skin ("influences": 4 or 8; 0 = not given,
  // which means 4). Only a cage skin takes it.
  int influences = 0;

  // Only a skeleton is animated (export-anim writes a glTF skin then).
  bool skeleton_only() const;
  // Only the cage pose is animated: deformed(t) = W * C(t) with the scene's cage binding, so a
  // renderer can keep W on the GPU and upload only C(t).
  bool cage_pose_only() const;

  // Computes what the per-frame evaluation needs, once: the cage binding (bind_scene, when a cage
  // pose is animated) and the LBS weight matrix. Throws cw::Error when more than one source of
  // control points (skeleton, cage_pose, lattice) is given.
  void bind(Scene& scene);
  // Deformed mesh positions (#V x 3) at time t; bind() must have been called.
  Eigen::MatrixXd positions_at(double t) const;
  // The cage at time t: the animated cage pose, else the rest cage (without a cage_pose track the
  // frames start from the rest mesh, not the scene's pose); empty when the scene has no cage.
  Eigen::MatrixXd cage_at(double t) const;

 private:
  std::shared_ptr<const Mesh> mesh_;  // the rest mesh (and the stack's faces)
  Eigen::MatrixXd rest_cage_;
  std::shared_ptr<const CageBinding> binding_;
  double poisson_ratio_ = 0.3;  // the scene's, which may differ from the bound one (Somigliana)
  std::optional<WeightMatrix> lbs_W_;
  bool bound_ = false;
};

// Parses doc["animation"] for `scene` (loaded from `scene_path`); throws cw::Error(scene_path,
// "<json location>: problem"), or "no \"animation\" section" when there is none.
SceneAnimation parse_scene_animation(const nlohmann::json& doc, const Scene& scene, const std::string& scene_path);
// The "cage_pose" track alone (keys of #cage vertices x 3: "rest", "scene", a pose file or inline
// points), as the editor's timeline (core/scene/scene) reads it; errors name the scene file.
KeyframeTrack parse_cage_pose_track(const nlohmann::json& track, const Scene& scene, const std::string& scene_path);
// Reads the scene file's JSON and parses its animation section.
SceneAnimation load_scene_animation(const std::string& scene_path, const Scene& scene);

}  // namespace cw
