// The editor's bone chain: binding, pose arithmetic, scene JSON and the undoable commands
// (see editor_skin.h; skinning formulas in core/animation/linear_blend_skinning.h).
#include "app/editor_skin.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "app/editor_deformers.h"
#include "core/base/error.h"
#include "core/scene/scene_animation.h"

namespace cw::app {

using json = nlohmann::json;

namespace {

json rotations_json(const Eigen::MatrixXd& pose) {
  json rows = json::array();
  for (Eigen::Index b = 0; b < pose.rows(); ++b)
    rows.push_back(json::array({pose(b, 0), pose(b, 1), pose(b, 2), pose(b, 3)}));
  return rows;
}

class SetSkin : public EditCommand {
 public:
  SetSkin(SkinState& target, SkinState after, std::string name, std::string kind)
      : target_(target), before_(target), after_(std::move(after)), name_(std::move(name)), kind_(std::move(kind)) {}
  std::string name() const override { return name_; }
  void apply(Scene&) override { target_ = after_; }
  void revert(Scene&) override { target_ = before_; }
  bool merge(const EditCommand& next) override {
    auto* other = dynamic_cast<const SetSkin*>(&next);
    if (!other || kind_.empty() || other->kind_ != kind_ || &other->target_ != &target_) return false;
    after_ = other->after_;
    return true;
  }

 private:
  SkinState& target_;  // the editor's skin state (outlives its History)
  SkinState before_, after_;
  std::string name_, kind_;
};

class Compound : public EditCommand {
 public:
  Compound(std::vector<std::unique_ptr<EditCommand>> commands, std::string name)
      : commands_(std::move(commands)), name_(std::move(name)) {}
  std::string name() const override { return name_; }
  void apply(Scene& scene) override {
    for (auto& c : commands_) c->apply(scene);
  }
  void revert(Scene& scene) override {
    for (auto it = commands_.rbegin(); it != commands_.rend(); ++it) (*it)->revert(scene);
  }

 private:
  std::vector<std::unique_ptr<EditCommand>> commands_;
  std::string name_;
};

void check_joint(const SkinState& skin, int joint) {
  if (!skin.present()) throw Error("there is no skeleton (create a bone chain first)");
  if (joint < 0 || joint >= skin.bones())
    throw Error("joint " + std::to_string(joint) + " does not exist (the chain has " + std::to_string(skin.bones()) +
                " joints)");
}

}  // namespace

BoneChainParams default_bone_chain(const Mesh& mesh, int bones) {
  const AxisSegment line = longest_axis_segment(mesh.V);
  BoneChainParams p;
  p.start = line.start;
  p.end = line.end;
  p.bones = bones;
  return p;
}

BoneChainParams parse_bone_chain_args(const std::string& text, const Mesh& mesh) {
  std::istringstream words(text);
  std::string first;
  words >> first;
  char* end = nullptr;
  const long bones = std::strtol(first.c_str(), &end, 10);
  if (first.empty() || *end) throw Error("bone-chain: expected the bone count first, got '" + first + "'");
  BoneChainParams chain = default_bone_chain(mesh, int(std::clamp(bones, -1L, 1000L)));
  for (std::string w; words >> w;) {
    const auto eq = w.find('=');
    const std::string key = w.substr(0, eq), value = eq == std::string::npos ? "" : w.substr(eq + 1);
    auto number = [&]() {
      const double v = std::strtod(value.c_str(), &end);
      if (value.empty() || *end) throw Error("bone-chain: " + key + " expects a number, got '" + value + "'");
      return v;
    };
    auto point = [&](Eigen::Vector3d& out) {
      char tail = 0;
      if (std::sscanf(value.c_str(), "%lf,%lf,%lf%c", &out.x(), &out.y(), &out.z(), &tail) != 3)
        throw Error("bone-chain: " + key + " expects x,y,z, got '" + value + "'");
    };
    if (key == "power") chain.power = number();
    else if (key == "smoothing") {
      const double rounds = number();
      if (rounds != std::floor(rounds)) throw Error("bone-chain: smoothing expects a whole number, got '" + value + "'");
      chain.smoothing = int(std::clamp(rounds, -1.0, 1000.0));  // range checked by bind_skin
    }
    else if (key == "start") point(chain.start);
    else if (key == "end") point(chain.end);
    else throw Error("bone-chain: unknown option '" + w + "' (power=, smoothing=, start=x,y,z, end=x,y,z)");
  }
  return chain;
}

std::shared_ptr<const SkinBinding> bind_skin(std::shared_ptr<const Mesh> mesh, const BoneChainParams& chain) {
  if (!mesh) throw Error("there is no mesh to skin");
  if (chain.bones < 1 || chain.bones > kMaxBones)
    throw Error("bone chain: the bone count must be 1 to " + std::to_string(kMaxBones) + ", got " +
                std::to_string(chain.bones));
  if (!(chain.power > 0) || !std::isfinite(chain.power))
    throw Error("bone chain: the weight power must be a positive number");
  if (chain.smoothing < 0 || chain.smoothing > 100) throw Error("bone chain: smoothing must be 0 to 100 rounds");
  if (!chain.start.allFinite() || !chain.end.allFinite() || !((chain.end - chain.start).norm() > 0))
    throw Error("bone chain: start and end must be finite and differ");
  auto b = std::make_shared<SkinBinding>();
  b->chain = chain;
  b->skeleton = make_bone_chain(chain.start, chain.end, chain.bones, "bone");
  BoneWeightOptions options;
  options.power = chain.power;
  options.smoothing_iterations = chain.smoothing;
  b->weights = bone_weights(mesh->V, mesh->F, b->skeleton, options);
  b->W = lbs_weight_matrix(mesh->V, b->weights);
  b->mesh = std::move(mesh);
  return b;
}

Eigen::MatrixXd rest_pose_values(int bones) {
  Eigen::MatrixXd pose = Eigen::MatrixXd::Zero(bones, 4);
  pose.col(0).setOnes();
  return pose;
}


Eigen::Vector4d axis_angle_degrees(const Eigen::Quaterniond& q) {
  const Eigen::AngleAxisd aa(q.normalized());
  if (!(std::abs(aa.angle()) > 1e-12)) return {1, 0, 0, 0};
  double degrees = aa.angle() * 180.0 / M_PI;
  Eigen::Vector3d axis = aa.axis();
  if (degrees > 180.0) {  // the shorter way round, for sliders in [-180, 180]
    degrees = 360.0 - degrees;
    axis = -axis;
  }
  return {axis.x(), axis.y(), axis.z(), degrees};
}

Eigen::MatrixXd skin_controls(const SkinState& state) {
  if (!state.present()) throw Error("there is no skeleton");
  return lbs_controls(state.binding->skeleton.skinning_transforms(axis_angle_rotations(state.pose)));
}

void apply_skin_keys(SkinState& state, double t, bool loop) {
  // #joints x [axis, degrees] keys, evaluated as SkeletonAnimation evaluates them for export-anim.
  if (state.present() && !state.keys.empty() && state.keys.rows() == state.bones()) state.pose = state.keys.evaluate(t, loop);
}

Eigen::MatrixXd skinned_positions(const SkinState& state) { return state.binding->W.apply(skin_controls(state)); }

void posed_bones(const SkinState& state, Eigen::MatrixXd& joints, Eigen::MatrixXd& tips) {
  const int n = state.bones();
  joints.resize(n, 3);
  tips.resize(n, 3);
  if (n == 0) return;
  const auto G = state.binding->skeleton.posed_transforms(axis_angle_rotations(state.pose));
  for (int b = 0; b < n; ++b) {
    joints.row(b) = G[size_t(b)].translation().transpose();
    tips.row(b) = (G[size_t(b)] * state.binding->skeleton.joints[size_t(b)].tip).transpose();
  }
}

Eigen::MatrixXd rotate_joint(const SkinState& state, int joint, const Eigen::Vector3d& axis, double degrees) {
  check_joint(state, joint);
  if (!(axis.norm() > 0) || !axis.allFinite() || !std::isfinite(degrees))
    throw Error("rotate joint: the axis must be non-zero and the angle finite");
  const Skeleton& s = state.binding->skeleton;
  const auto q = axis_angle_rotations(state.pose);
  const auto G = s.posed_transforms(q);
  const Joint& j = s.joints[size_t(joint)];
  const Eigen::Matrix3d parent =
      j.parent >= 0 ? Eigen::Matrix3d(G[size_t(j.parent)].linear()) : Eigen::Matrix3d(Eigen::Matrix3d::Identity());
  const Eigen::Matrix3d frame = parent * j.rotation.toRotationMatrix();  // the pose rotation acts after this
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(degrees * M_PI / 180.0, axis.normalized()).toRotationMatrix();
  const Eigen::Matrix3d local = frame.transpose() * turn * frame * q[size_t(joint)].toRotationMatrix();
  Eigen::MatrixXd pose = state.pose;
  pose.row(joint) = axis_angle_degrees(Eigen::Quaterniond(local)).transpose();
  return pose;
}

json skeleton_json(const SkinState& state) {
  if (!state.present()) throw Error("there is no skeleton to save");
  const BoneChainParams& c = state.binding->chain;
  json keys = json::array();
  if (state.keys.empty()) {
    keys.push_back({{"time", 0.0}, {"rotations", rotations_json(state.pose)}});
  } else {
    for (const Keyframe& k : state.keys.keys())
      keys.push_back({{"time", k.time}, {"rotations", rotations_json(k.value)},
                      {"interpolation", interpolation_name(k.interpolation)}});
  }
  return {{"chain", {{"start", point_json(c.start)}, {"end", point_json(c.end)}, {"bones", c.bones}}},
          {"weights", {{"power", c.power}, {"smoothing", c.smoothing}}},
          {"pose", {{"keys", keys}}}};
}

SkinState skin_from_scene(const Scene& scene) {
  SkinState state;
  if (scene.timeline.other_animation.empty() || !scene.mesh) return state;
  const json animation = json::parse(scene.timeline.other_animation);
  if (!animation.is_object() || !animation.contains("skeleton")) return state;
  // Parsed by core/scene/scene_animation alone (only the skeleton), so the editor reads exactly what
  // export-anim reads and its errors name the file and the JSON location.
  const std::string source = scene.path.empty() ? scene.mesh_file : scene.path;
  const json doc = {{"animation", {{"skeleton", animation["skeleton"]}}}};
  const SceneAnimation parsed = parse_scene_animation(doc, scene, source);
  const SkeletonAnimation& sk = *parsed.skeleton;
  Eigen::MatrixXd from, to;
  sk.skeleton.rest_segments(from, to);
  BoneChainParams chain;
  chain.start = from.row(0).transpose();
  chain.end = to.row(to.rows() - 1).transpose();
  chain.bones = sk.skeleton.size();
  const json& s = animation["skeleton"];
  if (s.contains("weights") && s["weights"].contains("power")) chain.power = s["weights"]["power"].get<double>();
  if (s.contains("weights") && s["weights"].contains("smoothing"))
    chain.smoothing = s["weights"]["smoothing"].get<int>();
  if (chain.bones > kMaxBones)
    throw Error(source, "animation.skeleton.chain.bones: the editor poses at most " + std::to_string(kMaxBones) +
                            " bones, the file has " + std::to_string(chain.bones));
  auto binding = std::make_shared<SkinBinding>();
  binding->chain = chain;
  binding->skeleton = sk.skeleton;
  binding->weights = sk.weights;  // the weights export-anim computes, from the same options
  binding->W = lbs_weight_matrix(scene.mesh->V, sk.weights);
  binding->mesh = scene.mesh;
  state.binding = binding;
  state.keys = sk.pose;
  state.pose = sk.pose.evaluate(scene.timeline.time, scene.timeline.loop);
  return state;
}

void store_skeleton(Scene& scene, const SkinState& state) {
  json animation = scene.timeline.other_animation.empty() ? json::object() : json::parse(scene.timeline.other_animation);
  if (!animation.is_object()) animation = json::object();
  animation.erase("skeleton");
  if (state.present()) animation["skeleton"] = skeleton_json(state);
  scene.timeline.other_animation = animation.empty() ? "" : animation.dump();
}

// ---- commands ----

std::unique_ptr<EditCommand> make_set_skin(SkinState& target, SkinState after, const std::string& name,
                                           const std::string& kind) {
  return std::make_unique<SetSkin>(target, std::move(after), name, kind);
}

std::unique_ptr<EditCommand> make_create_bone_chain(const Scene& scene, SkinState& skin, const BoneChainParams& chain) {
  if (!scene.timeline.pose.empty())
    throw Error("bone chain: the timeline has cage pose keys; delete them first (a scene animates either the cage "
                "or a skeleton)");
  SkinState after;
  after.binding = bind_skin(scene.mesh, chain);
  if (skin.present() && skin.bones() == chain.bones) {
    after.pose = skin.pose;
    after.keys = skin.keys;
  } else {
    after.pose = rest_pose_values(chain.bones);
  }
  const std::string name = std::string(skin.present() ? "Rebind" : "Create") + " bone chain (" +
                           std::to_string(chain.bones) + (chain.bones == 1 ? " bone)" : " bones)");
  return make_set_skin(skin, std::move(after), name);
}

std::unique_ptr<EditCommand> make_remove_skeleton(SkinState& skin) {
  if (!skin.present()) throw Error("there is no skeleton to remove");
  return make_set_skin(skin, SkinState{}, "Remove skeleton");
}

std::unique_ptr<EditCommand> make_set_joint_rotation(SkinState& skin, int joint, const Eigen::Vector4d& axis_angle) {
  check_joint(skin, joint);
  if (!axis_angle.allFinite()) throw Error("joint rotation: axis and angle must be finite numbers");
  SkinState after = skin;
  after.pose.row(joint) = axis_angle.transpose();
  return make_set_skin(skin, std::move(after), "Rotate " + skin.binding->skeleton.joints[size_t(joint)].name, "joint");
}

std::unique_ptr<EditCommand> make_set_skin_pose(SkinState& skin, const Eigen::MatrixXd& pose, const std::string& name,
                                                const std::string& kind) {
  if (!skin.present()) throw Error("there is no skeleton to pose");
  if (pose.rows() != skin.bones() || pose.cols() != 4 || !pose.allFinite())
    throw Error("skeleton pose: expected " + std::to_string(skin.bones()) + " finite [axis, degrees] rows");
  SkinState after = skin;
  after.pose = pose;
  return make_set_skin(skin, std::move(after), name, kind);
}

std::unique_ptr<EditCommand> make_set_skin_keys(SkinState& skin, KeyframeTrack keys, const std::string& name) {
  if (!skin.present()) throw Error("there is no skeleton to key");
  SkinState after = skin;
  after.keys = std::move(keys);
  return make_set_skin(skin, std::move(after), name);
}

std::unique_ptr<EditCommand> make_compound(std::vector<std::unique_ptr<EditCommand>> commands, const std::string& name) {
  return std::make_unique<Compound>(std::move(commands), name);
}

}  // namespace cw::app
