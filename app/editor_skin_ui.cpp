// The editor's Skin tool: create / re-bind / remove a bone chain, pick and pose joints (drag = turn about
// the view axis so the bone tip follows the mouse; numeric axis-angle sliders), the bone overlay and the
// Skin panel, and the Skin tool's --script verbs. The model and its commands are app/editor_skin.h; every
// edit goes through the History.
#include <imgui.h>

#include <algorithm>
#include <cmath>

#include "app/editor.h"
#include "core/base/error.h"
#include "core/animation/euler_angles.h"

namespace cw::app {

namespace {

glm::vec3 to_glm(const Eigen::Vector3d& v) { return {float(v.x()), float(v.y()), float(v.z())}; }

// Joint and tip colours: one hue for bones, orange for the selection (as cage handles).
constexpr ImU32 kBoneFill = IM_COL32(150, 170, 255, 70);
constexpr ImU32 kBoneEdge = IM_COL32(170, 190, 255, 230);
constexpr ImU32 kSelectedFill = IM_COL32(255, 150, 40, 110);
constexpr ImU32 kSelectedEdge = IM_COL32(255, 160, 50, 255);
constexpr ImU32 kOutline = IM_COL32(15, 18, 28, 220);

}  // namespace

// ---- actions ----

void Editor::create_bone_chain(const BoneChainParams& chain) {
  if (comparing()) set_comparison(false, {});  // comparison panels are about cage coordinates
  execute(make_create_bone_chain(scene_, skin_, chain));
  chain_ui_ = chain;
  tool_ = Tool::Skin;
  scene_.selection.clear();
  if (joint_ >= skin_.bones()) joint_ = -1;
}

void Editor::remove_skeleton() {
  execute(make_remove_skeleton(skin_));
  joint_ = -1;
  if (tool_ == Tool::Skin) tool_ = Tool::Cage;
}

int Editor::pick_joint(float x, float y) const {
  if (!skin_.present() || !in_view(x, y)) return -1;
  Eigen::MatrixXd joints, tips;
  posed_bones(skin_, joints, tips);
  const glm::vec2 p = to_view(x, y);
  const float radius = 9.0f * ui_scale_;
  int best = -1;
  float best_distance = radius;
  for (Eigen::Index b = 0; b < joints.rows(); ++b) {
    bool front = false;
    const glm::vec3 s = camera_.project(to_glm(joints.row(b).transpose()), view_w_, view_h_, &front);
    const float d = std::hypot(s.x - p.x, s.y - p.y);
    if (front && d <= best_distance) {  // nearest on screen (bones are drawn over the mesh)
      best_distance = d;
      best = int(b);
    }
  }
  return best;
}

void Editor::select_joint(int joint) {
  if (joint < -1 || joint >= skin_.bones())
    throw Error("joint " + std::to_string(joint) + " does not exist (the chain has " + std::to_string(skin_.bones()) +
                " joints)");
  joint_ = joint;
}

void Editor::set_joint_rotation(int joint, const Eigen::Vector4d& axis_angle, bool mergeable) {
  execute(make_set_joint_rotation(skin_, joint, axis_angle), mergeable);
  joint_ = joint;
}

void Editor::reset_skeleton_pose() {
  if (!skin_.present()) throw Error("reset: there is no skeleton");
  execute(make_set_skin_pose(skin_, rest_pose_values(skin_.bones()), "Reset skeleton pose"));
}

bool Editor::begin_joint_drag(const glm::vec2& mouse) {
  const int joint = pick_joint(mouse.x, mouse.y);
  if (joint < 0) return false;
  select_joint(joint);
  Eigen::MatrixXd joints, tips;
  posed_bones(skin_, joints, tips);
  bool front = false;
  const glm::vec3 j = camera_.project(to_glm(joints.row(joint).transpose()), view_w_, view_h_, &front);
  const glm::vec3 t = camera_.project(to_glm(tips.row(joint).transpose()), view_w_, view_h_, &front);
  const glm::vec2 dir(t.x - j.x, t.y - j.y);
  joint_drag_dir_ = glm::length(dir) > 1e-3f ? dir : glm::vec2(1, 0);  // a bone seen end-on: any start direction
  joint_drag_pose_ = skin_.pose;
  joint_drag_started_ = false;
  history_.close_merge();  // a new drag is a new undo step
  return true;
}

void Editor::update_joint_drag(const glm::vec2& mouse) {
  if (joint_ < 0 || joint_ >= skin_.bones() || joint_drag_pose_.rows() != skin_.bones()) return;
  // The joint's own position does not change while it turns (only its parents place it).
  SkinState start = skin_;
  start.pose = joint_drag_pose_;
  Eigen::MatrixXd joints, tips;
  posed_bones(start, joints, tips);
  const Eigen::Vector3d joint = joints.row(joint_).transpose();
  bool front = false;
  const glm::vec3 s = camera_.project(to_glm(joint), view_w_, view_h_, &front);
  const glm::vec2 m = to_view(mouse.x, mouse.y) - glm::vec2(s.x, s.y);
  if (!front || glm::length(m) < 4.0f * ui_scale_) return;  // too close to the joint for a direction
  // Signed screen angle from the bone's start direction to the mouse (y down: positive = clockwise),
  // which is a positive turn about the view ray pointing away from the eye.
  const glm::vec2 a = joint_drag_dir_;
  const double degrees = std::atan2(double(a.x * m.y - a.y * m.x), double(a.x * m.x + a.y * m.y)) * 180.0 / M_PI;
  const glm::vec3 ray = to_glm(joint) - camera_.eye();
  const Eigen::Vector3d axis = glm::length(ray) > 1e-9f ? Eigen::Vector3d(ray.x, ray.y, ray.z)
                                                        : Eigen::Vector3d(camera_.forward().x, camera_.forward().y,
                                                                          camera_.forward().z);
  const Eigen::MatrixXd pose = rotate_joint(start, joint_, axis, degrees);
  execute(make_set_skin_pose(skin_, pose, "Rotate " + skin_.binding->skeleton.joints[size_t(joint_)].name, "joint-drag"),
          true);
  joint_drag_started_ = true;
}

void Editor::drag_joint(int joint, float dx, float dy) {
  if (!skin_.present()) throw Error("drag-joint: there is no skeleton (bone-chain N)");
  select_joint(joint);
  if (joint < 0) throw Error("drag-joint: no joint given");
  Eigen::MatrixXd joints, tips;
  posed_bones(skin_, joints, tips);
  bool front_j = false, front_t = false;
  const glm::vec3 j = camera_.project(to_glm(joints.row(joint).transpose()), view_w_, view_h_, &front_j);
  const glm::vec3 t = camera_.project(to_glm(tips.row(joint).transpose()), view_w_, view_h_, &front_t);
  if (!front_j || !front_t) throw Error("drag-joint: joint " + std::to_string(joint) + " is behind the camera");
  if (!begin_joint_drag({j.x + view_x_ + 1.0f, j.y + view_y_ - 1.0f}) || joint_ != joint)
    throw Error("drag-joint: the press on joint " + std::to_string(joint) + " picked another joint or none");
  // The mouse goes from the drawn tip to tip + (dx, dy) in steps, merged into one command.
  const int steps = 4;
  for (int k = 1; k <= steps; ++k) {
    const float u = float(k) / steps;
    update_joint_drag({t.x + u * dx + view_x_, t.y + u * dy + view_y_});
  }
  history_.close_merge();
  if (!joint_drag_started_) throw Error("drag-joint: the drag ended too close to the joint to turn it");
  show_info(history_.undo_name());
}

void Editor::sync_skin() {
  if (skin_.present() && skin_.binding->mesh != scene_.mesh) {
    // A new (or undone) mesh: the chain is re-bound to it, so W keeps matching the vertices.
    try {
      skin_.binding = bind_skin(scene_.mesh, skin_.binding->chain);
    } catch (const std::exception& e) {
      show_error(std::string("Skeleton removed: ") + e.what());
      skin_ = SkinState{};
    }
  }
  // The cage tool has nothing to edit under a skeleton, and the Skin tool nothing without one.
  if (skin_.present() && tool_ == Tool::Cage) tool_ = Tool::Skin;
  if (!skin_.present() && tool_ == Tool::Skin) tool_ = Tool::Cage;
  if (joint_ >= skin_.bones()) joint_ = -1;
}

// ---- panel ----

void Editor::draw_skin_panel() {
  if (!ImGui::CollapsingHeader("Skin", ImGuiTreeNodeFlags_DefaultOpen)) return;
  const double diag = std::max(bbox_diagonal(scene_.mesh->V), 1e-6);
  if (skin_.present()) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(0.62f, 0.70f, 1.0f, 1.0f));
    ImGui::TextUnformatted("Skeleton drives the mesh");
    ImGui::PopStyleColor();
    if (scene_.has_cage()) {
      ImGui::SameLine();
      ImGui::TextDisabled("(cage hidden)");
    }
    ImGui::TextDisabled("%d bones, W %lld x %lld sparse, LBS", skin_.bones(), (long long)skin_.binding->W.rows(),
                        (long long)skin_.binding->W.cols());
  } else {
    ImGui::TextDisabled("Linear blend skinning: a bone chain that\nreplaces the cage as the control source");
  }

  // Chain parameters: view state until Create / Rebind (then one undo step).
  BoneChainParams& c = chain_ui_;
  const float label_w = 64 * ui_scale_;
  auto row_label = [&](const char* text) {
    ImGui::AlignTextToFramePadding();
    ImGui::TextDisabled("%s", text);
    ImGui::SameLine(label_w);
    ImGui::SetNextItemWidth(-1);
  };
  row_label("bones");
  ImGui::SliderInt("##bones", &c.bones, 1, kMaxBones, "%d");
  c.bones = std::clamp(c.bones, 1, kMaxBones);
  float start[3] = {float(c.start.x()), float(c.start.y()), float(c.start.z())};
  float end[3] = {float(c.end.x()), float(c.end.y()), float(c.end.z())};
  row_label("start");
  if (ImGui::DragFloat3("##start", start, float(0.002 * diag), 0, 0, "%.3f")) c.start = {start[0], start[1], start[2]};
  row_label("end");
  if (ImGui::DragFloat3("##end", end, float(0.002 * diag), 0, 0, "%.3f")) c.end = {end[0], end[1], end[2]};
  float power = float(c.power);
  row_label("power");
  if (ImGui::SliderFloat("##power", &power, 0.5f, 12.0f, "w ~ d^-%.1f")) c.power = std::max(0.5f, power);
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("Weights: inverse distance to each bone segment, to this power");
  row_label("smooth");
  ImGui::SliderInt("##smoothing", &c.smoothing, 0, 20, "%d rounds");
  c.smoothing = std::clamp(c.smoothing, 0, 100);
  const float w2 = (ImGui::GetContentRegionAvail().x - ImGui::GetStyle().ItemSpacing.x) / 2;
  if (ImGui::Button("Fit to longest axis", ImVec2(w2, 0))) {
    const BoneChainParams fitted = default_bone_chain(*scene_.mesh, c.bones);
    c.start = fitted.start;
    c.end = fitted.end;
  }
  ImGui::SameLine();
  ImGui::PushStyleColor(ImGuiCol_Button, ImVec4(0.26f, 0.33f, 0.62f, 1.0f));
  if (ImGui::Button(skin_.present() ? "Rebind chain" : "Create bone chain", ImVec2(w2, 0)))
    attempt([&] { create_bone_chain(c); });
  ImGui::PopStyleColor();
  if (!skin_.present()) return;

  // Joints: pick in the list or in the view; pose numerically.
  ImGui::Separator();
  const Skeleton& skeleton = skin_.binding->skeleton;
  ImGui::AlignTextToFramePadding();
  ImGui::TextDisabled("joint");
  ImGui::SameLine(label_w);
  ImGui::SetNextItemWidth(-1);
  const std::string current = joint_ >= 0 ? skeleton.joints[size_t(joint_)].name : "(click a joint in the view)";
  if (ImGui::BeginCombo("##joint", current.c_str())) {
    for (int b = 0; b < skeleton.size(); ++b)
      if (ImGui::Selectable(skeleton.joints[size_t(b)].name.c_str(), b == joint_)) joint_ = b;
    ImGui::EndCombo();
  }
  if (joint_ >= 0) {
    const Eigen::Vector4d aa = skin_.pose.row(joint_).transpose();
    if (joint_euler_hint_for_ != joint_) joint_euler_hint_ = Eigen::Vector3d::Zero(), joint_euler_hint_for_ = joint_;
    joint_euler_hint_ = euler_xyz_from_axis_angle(aa, joint_euler_hint_);
    float euler[3] = {float(joint_euler_hint_.x()), float(joint_euler_hint_.y()), float(joint_euler_hint_.z())};
    row_label("euler");
    ImGui::SetNextItemWidth(-1);
    if (ImGui::DragFloat3("##euler", euler, 0.5f, 0.0f, 0.0f, "%.1f deg")) {
      joint_euler_hint_ = Eigen::Vector3d(euler[0], euler[1], euler[2]);
      attempt([&] { set_joint_rotation(joint_, axis_angle_from_euler_xyz(joint_euler_hint_), true); });
    }
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("Euler XYZ in degrees: turn about x first, then y, then z (the axis field's axes)");
    if (ImGui::IsItemDeactivated()) history_.close_merge();
    float axis[3] = {float(aa[0]), float(aa[1]), float(aa[2])};
    float degrees = float(aa[3]);
    row_label("axis");
    ImGui::SetNextItemWidth(-3 * (ImGui::GetFrameHeight() + 2) - 4);
    if (ImGui::DragFloat3("##axis", axis, 0.01f, -1.0f, 1.0f, "%.2f"))
      attempt([&] { set_joint_rotation(joint_, Eigen::Vector4d(axis[0], axis[1], axis[2], degrees), true); });
    if (ImGui::IsItemDeactivated()) history_.close_merge();
    for (int a = 0; a < 3; ++a) {  // axis presets
      ImGui::SameLine(0, 2);
      const char* names[] = {"X", "Y", "Z"};
      if (ImGui::Button(names[a], ImVec2(ImGui::GetFrameHeight(), 0))) {
        Eigen::Vector4d preset(0, 0, 0, degrees);
        preset[a] = 1;
        attempt([&] { set_joint_rotation(joint_, preset, false); });
      }
    }
    row_label("angle");
    if (ImGui::SliderFloat("##angle", &degrees, -180.0f, 180.0f, "%.1f deg"))
      attempt([&] { set_joint_rotation(joint_, Eigen::Vector4d(axis[0], axis[1], axis[2], degrees), true); });
    if (ImGui::IsItemDeactivated()) history_.close_merge();
    if (ImGui::Button("Reset joint", ImVec2(w2, 0)))
      attempt([&] { set_joint_rotation(joint_, Eigen::Vector4d(1, 0, 0, 0), false); });
    ImGui::SameLine();
  }
  if (ImGui::Button("Reset pose", ImVec2(joint_ >= 0 ? w2 : -1, 0))) attempt([&] { reset_skeleton_pose(); });
  ImGui::TextDisabled("Drag a joint: it turns about the view axis.\nH: the selected bone's weights.");
  if (ImGui::Button("Remove skeleton", ImVec2(-1, 0))) attempt([&] { remove_skeleton(); });
}

// ---- overlay ----

void Editor::draw_skin_overlay() {
  if (!skin_.present() || comparing()) return;
  Eigen::MatrixXd joints, tips;
  posed_bones(skin_, joints, tips);
  const int n = int(joints.rows());
  const size_t count = static_cast<size_t>(n);
  std::vector<ImVec2> js(count), ts(count);
  std::vector<bool> front(count);
  for (int b = 0; b < n; ++b) {
    bool fj = false, ft = false;
    const glm::vec3 j = camera_.project(to_glm(joints.row(b).transpose()), view_w_, view_h_, &fj);
    const glm::vec3 t = camera_.project(to_glm(tips.row(b).transpose()), view_w_, view_h_, &ft);
    js[size_t(b)] = ImVec2(j.x + view_x_, j.y + view_y_);
    ts[size_t(b)] = ImVec2(t.x + view_x_, t.y + view_y_);
    front[size_t(b)] = fj && ft;
  }
  ImDrawList* dl = ImGui::GetBackgroundDrawList();
  dl->PushClipRect(ImVec2(view_x_, view_y_), ImVec2(view_x_ + view_w_, view_y_ + view_h_), true);
  const float s = ui_scale_;
  const float alpha = tool_ == Tool::Skin ? 1.0f : 0.55f;  // fainter while another tool is active
  auto faded = [&](ImU32 c) {
    const ImU32 a = ImU32(float((c >> IM_COL32_A_SHIFT) & 0xFF) * alpha);
    return (c & ~IM_COL32_A_MASK) | (a << IM_COL32_A_SHIFT);
  };
  // Bones as flat "octahedral" diamonds from joint to tip, widest a fifth along the bone.
  for (int b = 0; b < n; ++b) {
    if (!front[size_t(b)]) continue;
    const ImVec2 j = js[size_t(b)], t = ts[size_t(b)];
    const float dx = t.x - j.x, dy = t.y - j.y, len = std::hypot(dx, dy);
    if (len < 2.0f) continue;
    const float width = std::min(0.11f * len, 12.0f * s);
    const ImVec2 mid(j.x + 0.2f * dx, j.y + 0.2f * dy), side(-dy / len * width, dx / len * width);
    const ImVec2 a(mid.x + side.x, mid.y + side.y), c(mid.x - side.x, mid.y - side.y);
    const bool selected = b == joint_;
    dl->AddQuadFilled(j, a, t, c, faded(selected ? kSelectedFill : kBoneFill));
    dl->AddQuad(j, a, t, c, kOutline, 3.0f * s);
    dl->AddQuad(j, a, t, c, faded(selected ? kSelectedEdge : kBoneEdge), 1.5f * s);
  }
  if (n > 0 && front[size_t(n - 1)]) {  // the chain's end
    dl->AddCircleFilled(ts[size_t(n - 1)], 3.0f * s, faded(kBoneEdge));
    dl->AddCircle(ts[size_t(n - 1)], 3.0f * s, kOutline, 0, 1.0f * s);
  }
  for (int b = 0; b < n; ++b) {
    if (!front[size_t(b)]) continue;
    const bool selected = b == joint_, hovered = b == hovered_joint_;
    const float r = (selected ? 6.0f : hovered ? 5.5f : 4.5f) * s;
    dl->AddCircleFilled(js[size_t(b)], r + 1.5f * s, kOutline);
    dl->AddCircleFilled(js[size_t(b)], r, faded(selected ? kSelectedEdge : hovered ? IM_COL32(235, 240, 255, 255)
                                                                                   : IM_COL32(200, 210, 255, 255)));
  }
  if (joint_ >= 0 && joint_ < n && front[size_t(joint_)]) {
    const ImVec2 j = js[size_t(joint_)];
    const std::string& name = skin_.binding->skeleton.joints[size_t(joint_)].name;
    char label[96];
    std::snprintf(label, sizeof label, "%s  %.1f deg", name.c_str(), skin_.pose(joint_, 3));
    dl->AddText(ImVec2(j.x + 10 * s + 1, j.y - 22 * s + 1), kOutline, label);
    dl->AddText(ImVec2(j.x + 10 * s, j.y - 22 * s), IM_COL32(255, 190, 110, 255), label);
    if (dragging_tool(Tool::Skin)) {  // the rotation ring about the view axis and the line to the mouse
      const ImVec2 m = ImGui::GetIO().MousePos;
      const float radius = std::hypot(ts[size_t(joint_)].x - j.x, ts[size_t(joint_)].y - j.y);
      dl->AddCircle(j, radius, IM_COL32(255, 160, 50, 120), 64, 1.2f * s);
      dl->AddLine(j, m, IM_COL32(255, 160, 50, 200), 1.2f * s);
    }
  }
  dl->PopClipRect();
}

// ---- script verbs ----

// Script verbs of the Skin tool: bone-chain, remove-skeleton, select-joint, click-joint, expect-joint,
// pose-joint, pose-joint-euler, drag-joint. Returns false for any other verb (Editor::run_script).
bool Editor::run_skin_script_command(const ScriptCommand& c) {
  const auto& n = c.numbers;
  const std::string& v = c.verb;
  if (v == "bone-chain") {
    create_bone_chain(parse_bone_chain_args(c.text, *scene_.mesh));
  } else if (v == "remove-skeleton") {
    remove_skeleton();
  } else if (v == "select-joint") {
    select_joint(int(n[0]));
  } else if (v == "click-joint") {
    const int j = int(n[0]);
    Eigen::MatrixXd joints, tips;
    if (j >= skin_.bones()) throw Error("click-joint: joint " + std::to_string(j) + " does not exist");
    posed_bones(skin_, joints, tips);
    bool front = false;
    const glm::vec3 s = camera_.project(to_glm(joints.row(j).transpose()), view_w_, view_h_, &front);
    if (!front) throw Error("joint " + std::to_string(j) + " is behind the camera");
    const int hit = pick_joint(s.x + view_x_ + 1.0f, s.y + view_y_ - 1.0f);  // a pixel off centre
    if (hit < 0) throw Error("click on joint " + std::to_string(j) + " picked nothing");
    select_joint(hit);
  } else if (v == "expect-joint") {
    if (joint_ != int(n[0]))
      throw Error("expected joint " + std::to_string(int(n[0])) + " selected, have " + std::to_string(joint_));
  } else if (v == "pose-joint") {
    set_joint_rotation(int(n[0]), Eigen::Vector4d(n[1], n[2], n[3], n[4]), false);
  } else if (v == "pose-joint-euler") {
    set_joint_rotation(int(n[0]), axis_angle_from_euler_xyz(Eigen::Vector3d(n[1], n[2], n[3])), false);
  } else if (v == "drag-joint") {
    drag_joint(int(n[0]), float(n[1]), float(n[2]));
  } else {
    return false;
  }
  return true;
}

}  // namespace cw::app
