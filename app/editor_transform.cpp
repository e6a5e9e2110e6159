// The editor's side of the transform system (app/transform/): which points the active tool
// transforms, soft-selection weights and mirror pairs for them, the modal session's input (mouse,
// X/Y/Z, typed numbers, wheel, confirm/cancel), the gizmo, the Transform panel, and handle selection
// by cage edges (linked, grow, shrink, invert, a face).
#include <imgui.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>

#include "app/editor.h"
#include "app/editor_deformers.h"
#include "core/base/error.h"
#include "core/deformers/soft_selection.h"
#include "core/geometry/mirror_partners.h"

namespace cw::app {

namespace {

glm::vec3 to_glm(const Eigen::Vector3d& v) { return {float(v.x()), float(v.y()), float(v.z())}; }
Eigen::Vector3d to_eigen(const glm::vec3& v) { return {v.x, v.y, v.z}; }

const char* verb_of(TransformKind kind) {
  return kind == TransformKind::Translate ? "move" : kind == TransformKind::Rotate ? "rotate" : "scale";
}

}  // namespace

// ---- what is transformed ----

std::unique_ptr<PointConverter> Editor::transform_converter() const {
  if (tool_ == Tool::Cage && scene_.has_cage() && !skin_.present() && !previewing_cage())
    return cage_handle_converter();
  if (tool_ == Tool::Lattice && scene_.stack && lattice_entry_ >= 0 && lattice_entry_ < scene_.stack->size()) {
    const std::string type = scene_.stack->type(lattice_entry_);
    if (type == "lattice") return lattice_point_converter(lattice_entry_);
    if (type == "polyline") return polyline_point_converter(lattice_entry_);
  }
  return nullptr;
}

std::vector<int> Editor::transform_indices() const {
  if (tool_ == Tool::Lattice) return lattice_point_ >= 0 ? std::vector<int>{lattice_point_} : std::vector<int>{};
  return scene_.selection;
}

Eigen::VectorXd Editor::transform_weights(const PointConverter& kind, const std::vector<int>& selection) const {
  const Eigen::MatrixXd P = kind.positions(scene_);
  Eigen::VectorXd w = Eigen::VectorXd::Zero(P.rows());
  if (!soft_.on) {
    for (int i : selection)
      if (i >= 0 && i < P.rows()) w[i] = 1.0;
  } else if (soft_.euclidean) {
    const double radius = soft_.radius > 0 ? soft_.radius : 0.2 * std::max(bbox_diagonal(P), 1e-9);
    w = soft_selection_weights_euclidean(P, selection, radius, soft_.k);
  } else {
    w = soft_selection_weights(kind.neighbours(scene_), selection, soft_.rings, soft_.k);
  }
  if (tool_ == Tool::Cage)  // locked and hidden handles: negative weight, they never move (transform_points)
    for (Eigen::Index i = 0; i < w.size(); ++i)
      if (locked(int(i)) || hidden(int(i))) w[i] = -1.0;
  return w;
}

void Editor::lock_selection() {
  locked_.resize(size_t(scene_.cage_vertex_count()), 0);
  for (int i : scene_.selection) locked_[size_t(i)] = 1;
}

std::vector<int> Editor::unlocked(const std::vector<int>& handles) const {
  std::vector<int> out;
  for (int i : handles)
    if (!locked(i)) out.push_back(i);
  return out;
}

void Editor::hide_selection() {
  if (hidden_cage_ != scene_.cage) hidden_.clear();
  hidden_cage_ = scene_.cage;
  hidden_.resize(size_t(scene_.cage_vertex_count()), 0);
  for (int i : scene_.selection) hidden_[size_t(i)] = 1;
  const size_t count = scene_.selection.size();
  scene_.selection.clear();
  if (count > 0) show_info("Hid " + std::to_string(count) + " handle" + (count == 1 ? "" : "s"));
}

void Editor::unhide_all() {
  const std::vector<int> revealed = hidden_handles();
  hidden_.clear();
  hidden_cage_.reset();
  select(revealed, true);
}

std::vector<int> Editor::hidden_handles() const {
  std::vector<int> out;
  for (int i = 0; i < int(hidden_.size()); ++i)
    if (hidden(i)) out.push_back(i);
  return out;
}

MirrorPairs Editor::mirror_pairs(const PointConverter& kind) const {
  MirrorPairs m;
  if (mirror_axis_ < 0) return m;
  m.axis = mirror_axis_;
  m.partner = mirror_partners(kind.rest_positions(scene_), mirror_axis_);
  return m;
}

int Editor::mirror_partner_count() const {
  const auto kind = transform_converter();
  if (!kind || mirror_axis_ < 0) return 0;
  try {
    return count_mirror_partners(mirror_pairs(*kind).partner);
  } catch (const std::exception&) {
    return 0;
  }
}

Eigen::Vector3d Editor::transform_pivot() const {
  const auto kind = transform_converter();
  const std::vector<int> sel = transform_indices();
  if (!kind || sel.empty()) return Eigen::Vector3d::Zero();
  const Eigen::MatrixXd P = kind->positions(scene_);
  if (pivot_active_) return P.row(sel.back()).transpose();
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i : sel) c += P.row(i).transpose();
  return c / double(sel.size());
}

void Editor::set_soft_selection(bool on, int rings, double k) {
  if (rings < 0 || rings > 1000) throw Error("soft-select: n (rings) must be between 0 and 1000");
  if (!std::isfinite(k)) throw Error("soft-select: k must be a finite number");
  soft_.on = on;
  soft_.rings = rings;
  soft_.k = k;
  if (transform_) {  // the wheel during a transform
    transform_->set_weights(transform_weights(*transform_kind_, transform_indices()));
    transform_kind_->preview(scene_, transform_->positions());
  }
}

void Editor::set_mirror(int axis) {
  if (axis < -1 || axis > 2) throw Error("mirror: expected x, y, z or off");
  mirror_axis_ = axis;
}

// ---- the modal transform ----

void Editor::begin_transform(TransformKind kind) {
  if (transform_) cancel_transform();
  auto points = transform_converter();
  if (!points) throw Error("nothing to transform: use the Cage tool (handles) or the Points tool");
  const std::vector<int> sel = transform_indices();
  if (sel.empty()) throw Error("nothing to transform: select " + points->noun() + "s first");
  history_.close_merge();
  playing_ = false;  // playback would pose the cage under the preview
  const Eigen::MatrixXd start = points->positions(scene_);
  transform_ = std::make_unique<TransformSession>(kind, start, transform_weights(*points, sel), transform_pivot(),
                                                  points->local_frame(scene_, sel), mirror_pairs(*points));
  transform_kind_ = std::move(points);
  transform_verb_ = verb_of(kind);
  transform_saved_pose_ = scene_.posed_cage;
  transform_saved_stack_ = scene_.stack;
  transform_from_drag_ = false;
  const ImGuiIO& io = ImGui::GetIO();
  transform_mouse_start_ = io.MousePos.x > -1e30f ? glm::vec2(io.MousePos.x, io.MousePos.y)
                                                  : glm::vec2(view_x_ + 0.5f * view_w_, view_y_ + 0.5f * view_h_);
  update_transform_mouse(transform_mouse_start_);
  show_info(transform_->describe());
}

void Editor::update_transform_mouse(const glm::vec2& mouse) {
  if (!transform_) return;
  TransformMouse m;
  const Eigen::Vector3d pivot = transform_->pivot();
  bool front = false;
  const glm::vec3 s = camera_.project(to_glm(pivot), view_w_, view_h_, &front);
  m.pivot_screen = Eigen::Vector2d(s.x, s.y);
  const glm::vec2 a = to_view(transform_mouse_start_.x, transform_mouse_start_.y), b = to_view(mouse.x, mouse.y);
  m.start = Eigen::Vector2d(a.x, a.y);
  m.current = Eigen::Vector2d(b.x, b.y);
  const auto pa = view_plane_point(a, pivot), pb = view_plane_point(b, pivot);
  m.start_point = pa ? *pa : pivot;
  m.current_point = pb ? *pb : m.start_point;
  const Eigen::Vector3d ray = pivot - to_eigen(camera_.eye());
  m.view_axis = ray.norm() > 1e-12 ? Eigen::Vector3d(ray.normalized()) : to_eigen(camera_.forward());
  transform_->set_mouse(m);
  transform_kind_->preview(scene_, transform_->positions());
}

void Editor::confirm_transform() {
  if (!transform_) return;
  const Eigen::MatrixXd after = transform_->positions();
  const std::string status = transform_->describe();
  scene_.posed_cage = transform_saved_pose_;  // the command goes from the exact start state
  scene_.stack = transform_saved_stack_;
  auto points = std::move(transform_kind_);
  const bool moved = after != transform_->start();
  transform_.reset();
  if (moved) execute(points->command(scene_, after, transform_verb_));
  history_.close_merge();
  show_info(moved ? history_.undo_name() : "Nothing moved");
  (void)status;
}

void Editor::cancel_transform() {
  if (!transform_) return;
  scene_.posed_cage = transform_saved_pose_;
  scene_.stack = transform_saved_stack_;
  transform_.reset();
  transform_kind_.reset();
  show_info("Transform cancelled");
}

void Editor::transform_selection(const AffineMap& map, const std::string& verb) {
  if (transform_) cancel_transform();
  auto points = transform_converter();
  if (!points) throw Error(verb + ": nothing to transform (Cage tool handles or Points tool points)");
  const std::vector<int> sel = transform_indices();
  if (sel.empty()) throw Error(verb + ": no " + points->noun() + "s selected");
  const Eigen::MatrixXd start = points->positions(scene_);
  const Eigen::MatrixXd after = transform_points(start, transform_weights(*points, sel), map, mirror_pairs(*points));
  if (!after.allFinite()) throw Error(verb + ": the result is not finite");
  history_.close_merge();
  execute(points->command(scene_, after, verb));
}

// While a transform runs the view's mouse and keys belong to it (Blender's modal operator).
void Editor::handle_transform_input() {
  if (!transform_ || scripted_) return;  // scripts drive it with transform-* commands
  ImGuiIO& io = ImGui::GetIO();
  const glm::vec2 mouse(io.MousePos.x, io.MousePos.y);
  auto pressed = [](int key) { return ImGui::IsKeyPressed(key, false); };
  if (pressed(GLFW_KEY_ESCAPE) || (!transform_from_drag_ && ImGui::IsMouseClicked(ImGuiMouseButton_Right))) {
    cancel_transform();
    return;
  }
  if (pressed(GLFW_KEY_ENTER) || pressed(GLFW_KEY_KP_ENTER) ||
      (!transform_from_drag_ && ImGui::IsMouseClicked(ImGuiMouseButton_Left)) ||
      (transform_from_drag_ && !ImGui::IsMouseDown(ImGuiMouseButton_Left))) {
    confirm_transform();
    return;
  }
  for (int axis = 0; axis < 3; ++axis)
    if (pressed(GLFW_KEY_X + axis)) transform_->press_axis(axis);
  for (int d = 0; d <= 9; ++d)
    if (pressed(GLFW_KEY_0 + d) || pressed(GLFW_KEY_KP_0 + d)) transform_->numeric().type(char('0' + d));
  if (pressed(GLFW_KEY_PERIOD) || pressed(GLFW_KEY_KP_DECIMAL)) transform_->numeric().type('.');
  if (pressed(GLFW_KEY_MINUS) || pressed(GLFW_KEY_KP_SUBTRACT)) transform_->numeric().type('-');
  if (pressed(GLFW_KEY_BACKSPACE)) transform_->numeric().backspace();
  if (io.MouseWheel != 0.0f && soft_.on)  // proportional size during the transform
    attempt([&] { set_soft_selection(true, std::max(0, soft_.rings + (io.MouseWheel > 0 ? 1 : -1)), soft_.k); });
  if (io.MousePos.x > -1e30f) update_transform_mouse(mouse);
  show_info(transform_->describe());
}

// ---- selection by cage edges ----

void Editor::select_linked() {
  if (!scene_.has_cage()) throw Error("select-linked: there is no cage");
  const std::vector<int> ring = ring_distances(vertex_adjacency(scene_.cage_vertex_count(), scene_.cage->F),
                                               scene_.selection, INT_MAX);
  std::vector<int> sel;
  for (size_t i = 0; i < ring.size(); ++i)
    if (ring[i] >= 0) sel.push_back(int(i));
  select(sel, false);
}

void Editor::grow_selection() {
  if (!scene_.has_cage()) throw Error("grow: there is no cage");
  const std::vector<int> ring =
      ring_distances(vertex_adjacency(scene_.cage_vertex_count(), scene_.cage->F), scene_.selection, 1);
  std::vector<int> added;
  for (size_t i = 0; i < ring.size(); ++i)
    if (ring[i] == 1) added.push_back(int(i));
  select(added, true);
}

void Editor::shrink_selection() {
  if (!scene_.has_cage()) throw Error("shrink: there is no cage");
  const VertexAdjacency adj = vertex_adjacency(scene_.cage_vertex_count(), scene_.cage->F);
  std::vector<char> in(size_t(scene_.cage_vertex_count()), 0);
  for (int i : scene_.selection) in[size_t(i)] = 1;
  std::vector<int> kept;
  for (int i : scene_.selection) {  // a handle with an unselected neighbour is on the border
    bool inner = true;
    for (int e = adj.offsets[size_t(i)]; e < adj.offsets[size_t(i) + 1]; ++e) inner = inner && in[size_t(adj.neighbors[size_t(e)])];
    if (inner) kept.push_back(i);
  }
  select(kept, false);
}

void Editor::invert_selection() {
  std::vector<char> in(size_t(scene_.cage_vertex_count()), 0);
  for (int i : scene_.selection) in[size_t(i)] = 1;
  std::vector<int> out;
  for (size_t i = 0; i < in.size(); ++i)
    if (!in[i]) out.push_back(int(i));
  select(out, false);
}

void Editor::select_face_at(float x, float y, bool add) {
  if (!scene_.has_cage() || skin_.present() || previewing_cage() || !in_view(x, y)) return;
  const glm::vec2 p = to_view(x, y);
  const Ray ray = camera_.pixel_ray(p.x, p.y, view_w_, view_h_);
  const Eigen::Vector3d o = to_eigen(ray.origin), d = to_eigen(ray.direction);
  const Eigen::MatrixXd& P = scene_.posed_cage;
  double best = INFINITY;
  int face = -1;
  for (size_t f = 0; f < scene_.cage->F.size(); ++f) {
    const auto& c = scene_.cage->F[f];
    for (size_t k = 1; k + 1 < c.size(); ++k) {  // Möller–Trumbore on the face's fan
      const Eigen::Vector3d a = P.row(c[0]).transpose();
      const Eigen::Vector3d e1 = P.row(c[k]).transpose() - a, e2 = P.row(c[k + 1]).transpose() - a;
      const Eigen::Vector3d q = d.cross(e2);
      const double det = e1.dot(q);
      if (std::abs(det) < 1e-15) continue;
      const Eigen::Vector3d s = o - a;
      const double u = s.dot(q) / det;
      const Eigen::Vector3d r = s.cross(e1);
      const double v = d.dot(r) / det, t = e2.dot(r) / det;
      if (u >= 0 && v >= 0 && u + v <= 1 && t > 0 && t < best) best = t, face = int(f);
    }
  }
  if (face >= 0) select(scene_.cage->F[size_t(face)], add);
  else if (!add) scene_.selection.clear();
}

// ---- gizmo, weights and panel ----

// The gizmo's axis tips on screen (window pixels; front = in front of the camera).
std::array<glm::vec2, 3> Editor::gizmo_tips(const Eigen::Vector3d& pivot, std::array<bool, 3>& front) const {
  const double len = 0.12 * std::max(double(camera_.distance), 1e-6);
  const Eigen::Matrix3d frame = transform_ ? transform_->local_frame() : Eigen::Matrix3d::Identity();
  const bool local = transform_ && transform_->constraint().local;
  std::array<glm::vec2, 3> tips;
  for (int a = 0; a < 3; ++a) {
    const Eigen::Vector3d dir = local ? Eigen::Vector3d(frame.col(a)) : Eigen::Vector3d::Unit(a);
    bool f = false;
    const glm::vec3 v = camera_.project(to_glm(pivot + len * dir), view_w_, view_h_, &f);
    tips[size_t(a)] = glm::vec2(v.x + view_x_, v.y + view_y_);
    front[size_t(a)] = f;
  }
  return tips;
}

int Editor::gizmo_axis_at(const glm::vec2& mouse) const {
  if (transform_ || transform_indices().empty() || !transform_converter()) return -1;
  std::array<bool, 3> front{};
  const auto tips = gizmo_tips(transform_pivot(), front);
  for (int a = 0; a < 3; ++a)
    if (front[size_t(a)] && std::hypot(tips[size_t(a)].x - mouse.x, tips[size_t(a)].y - mouse.y) <= 7.0f * ui_scale_)
      return a;
  return -1;
}

void Editor::begin_gizmo_drag(int axis) {
  begin_transform(TransformKind::Translate);
  transform_->press_axis(axis);
  transform_from_drag_ = true;
}

void Editor::draw_transform_overlay() {
  if (comparing()) return;
  const auto kind = transform_ ? nullptr : transform_converter();
  const PointConverter* points = transform_ ? transform_kind_.get() : kind.get();
  const std::vector<int> sel = transform_indices();
  if (!points) return;
  Eigen::MatrixXd P;
  Eigen::VectorXd w;
  try {
    P = points->positions(scene_);
    w = transform_ ? transform_->weights() : transform_weights(*points, sel);
  } catch (const std::exception&) {
    return;
  }
  ImDrawList* dl = ImGui::GetBackgroundDrawList();
  dl->PushClipRect(ImVec2(view_x_, view_y_), ImVec2(view_x_ + view_w_, view_y_ + view_h_), true);
  const float s = ui_scale_;
  auto screen = [&](const Eigen::Vector3d& q, bool* front) {
    const glm::vec3 v = camera_.project(to_glm(q), view_w_, view_h_, front);
    return ImVec2(v.x + view_x_, v.y + view_y_);
  };
  if (soft_.on)  // the soft selection's weights: orange (1) to dark red (near 0)
    for (Eigen::Index i = 0; i < P.rows() && i < w.size(); ++i) {
      if (!(w[i] > 0) || w[i] >= 1.0) continue;
      bool front = false;
      const ImVec2 c = screen(P.row(i).transpose(), &front);
      if (!front) continue;
      const float t = float(w[i]);
      dl->AddCircleFilled(c, 4.5f * s, IM_COL32(int(120 + 135 * t), int(30 + 130 * t), 30, 230));
    }
  if (tool_ == Tool::Cage)  // locked handles: a grey ring
    for (Eigen::Index i = 0; i < P.rows(); ++i) {
      bool f = false;
      const ImVec2 c = screen(P.row(i).transpose(), &f);
      if (f && locked(int(i)) && !hidden(int(i))) dl->AddCircle(c, 7.0f * s, IM_COL32(150, 150, 160, 230), 16, 2.0f * s);
    }
  // The gizmo: three axes from the pivot, the constrained one bright, a ring while rotating.
  const Eigen::Vector3d pivot = transform_ ? transform_->pivot() : transform_pivot();
  bool front = false;
  const ImVec2 o = screen(pivot, &front);
  if (front && !sel.empty()) {
    const int axis = transform_ ? transform_->constraint().axis : -1;
    const ImU32 colours[3] = {IM_COL32(230, 70, 70, 255), IM_COL32(110, 210, 80, 255), IM_COL32(80, 140, 240, 255)};
    std::array<bool, 3> tip_front{};
    const auto tips = gizmo_tips(pivot, tip_front);
    for (int a = 0; a < 3; ++a) {
      if (!tip_front[size_t(a)]) continue;
      const ImVec2 tip(tips[size_t(a)].x, tips[size_t(a)].y);
      const bool lit = axis < 0 || axis == a;
      dl->AddLine(o, tip, lit ? colours[a] : (colours[a] & 0x60FFFFFF), (axis == a ? 3.0f : 1.8f) * s);
      dl->AddCircleFilled(tip, 3.5f * s, colours[a]);
    }
    if (transform_ && transform_->kind() == TransformKind::Rotate)
      dl->AddCircle(o, 0.5f * std::hypot(ImGui::GetIO().MousePos.x - o.x, ImGui::GetIO().MousePos.y - o.y) + 20 * s,
                    IM_COL32(255, 200, 90, 140), 64, 1.2f * s);
    if (transform_ && transform_->kind() != TransformKind::Translate)
      dl->AddLine(o, ImGui::GetIO().MousePos, IM_COL32(255, 200, 90, 160), 1.0f * s);
  }
  dl->PopClipRect();
}

void Editor::draw_transform_panel() {
  const auto points = transform_converter();
  if (!points) return;
  ImGui::Separator();
  ImGui::TextDisabled("Transform: G / R / S, then X / Y / Z (twice: local), a number, Enter");
  const float w = (ImGui::GetContentRegionAvail().x - 2 * ImGui::GetStyle().ItemSpacing.x) / 3;
  const bool none = transform_indices().empty() || transform_;
  ImGui::BeginDisabled(none);
  if (ImGui::Button("Grab (G)", ImVec2(w, 0))) attempt([&] { begin_transform(TransformKind::Translate); });
  ImGui::SameLine();
  if (ImGui::Button("Rotate (R)", ImVec2(w, 0))) attempt([&] { begin_transform(TransformKind::Rotate); });
  ImGui::SameLine();
  if (ImGui::Button("Scale (S)", ImVec2(w, 0))) attempt([&] { begin_transform(TransformKind::Resize); });
  ImGui::EndDisabled();
  int pivot = pivot_active_ ? 1 : 0;
  ImGui::SetNextItemWidth(-1);
  if (ImGui::Combo("##pivot", &pivot, "Pivot: selection centroid\0Pivot: active (last selected)\0"))
    pivot_active_ = pivot == 1;
  bool soft = soft_.on;
  if (ImGui::Checkbox("Soft selection", &soft)) attempt([&] { set_soft_selection(soft, soft_.rings, soft_.k); });
  if (soft_.on) {
    ImGui::SameLine();
    ImGui::Checkbox("Euclidean", &soft_.euclidean);
    int n = soft_.rings;
    float k = float(soft_.k);
    ImGui::SetNextItemWidth(-1);
    bool changed = soft_.euclidean ? false : ImGui::SliderInt("##soft-n", &n, 0, 16, "n = %d rings (wheel)");
    if (soft_.euclidean) {
      float r = float(soft_.radius);
      ImGui::SetNextItemWidth(-1);
      if (ImGui::DragFloat("##soft-radius", &r, 0.01f, 0.0f, 1e4f, r > 0 ? "radius %.3f" : "radius: 20%% of the diagonal"))
        soft_.radius = std::max(0.0f, r);
    }
    ImGui::SetNextItemWidth(-1);
    changed |= ImGui::SliderFloat("##soft-k", &k, -4.0f, 8.0f, "k = %.2f");
    if (changed) attempt([&] { set_soft_selection(true, n, k); });
  }
  int mirror = mirror_axis_ + 1;
  ImGui::SetNextItemWidth(120 * ui_scale_);
  if (ImGui::Combo("Mirror", &mirror, "off\0x\0y\0z\0")) attempt([&] { set_mirror(mirror - 1); });
  if (mirror_axis_ >= 0) {
    ImGui::SameLine();
    ImGui::TextDisabled("%d of %d with a partner", mirror_partner_count(), int(points->positions(scene_).rows()));
  }
  if (tool_ == Tool::Cage) {
    const float q = (ImGui::GetContentRegionAvail().x - 3 * ImGui::GetStyle().ItemSpacing.x) / 4;
    if (ImGui::Button("Linked", ImVec2(q, 0))) attempt([&] { select_linked(); });
    ImGui::SameLine();
    if (ImGui::Button("Grow", ImVec2(q, 0))) attempt([&] { grow_selection(); });
    ImGui::SameLine();
    if (ImGui::Button("Shrink", ImVec2(q, 0))) attempt([&] { shrink_selection(); });
    ImGui::SameLine();
    if (ImGui::Button("Invert", ImVec2(q, 0))) attempt([&] { invert_selection(); });
    if (ImGui::Button("Lock selected")) lock_selection();
    ImGui::SameLine();
    ImGui::BeginDisabled(locked_.empty());
    if (ImGui::Button("Unlock all")) unlock_all();
    ImGui::EndDisabled();
    ImGui::BeginDisabled(scene_.selection.empty());
    if (ImGui::Button("Hide selected (H)")) hide_selection();
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::BeginDisabled(hidden_handles().empty());
    if (ImGui::Button("Unhide all (Alt+H)")) unhide_all();
    ImGui::EndDisabled();
    ImGui::TextDisabled("Double-click inside a cage face: select it");
  }
}

}  // namespace cw::app

namespace cw::app {

// While a modal transform runs, scripts may drive it, look and write files, nothing else (an edit would
// be lost when the transform restores its saved state).
bool Editor::allowed_during_transform(const std::string& verb) {
  return verb.rfind("transform", 0) == 0 || verb.rfind("expect-", 0) == 0 || verb == "export" ||
         verb == "screenshot" || verb == "wait" || verb == "check-gpu" || verb == "camera";
}

// Script verbs of the transform system (app/script.h); false for any other verb.
bool Editor::run_transform_script_command(const ScriptCommand& c) {
  const auto& n = c.numbers;
  const std::string& v = c.verb;
  auto axis_of = [](const std::string& t) { return t == "x" ? 0 : t == "y" ? 1 : t == "z" ? 2 : -1; };
  auto session = [&]() -> TransformSession& {
    if (!transform_) throw Error(v + ": no transform is running (transform grab|rotate|scale first)");
    return *transform_;
  };
  if (v == "rotate") {
    const Eigen::Vector3d axis(n[0], n[1], n[2]);
    if (!(axis.norm() > 0)) throw Error("rotate: the axis (" + std::to_string(n[0]) + ", " + std::to_string(n[1]) +
                                        ", " + std::to_string(n[2]) + ") has no direction");
    transform_selection(rotate_map(transform_pivot(), axis, n[3]), "rotate");
  } else if (v == "scale") {
    const Eigen::Vector3d f = n.size() == 1 ? Eigen::Vector3d::Constant(n[0]) : Eigen::Vector3d(n[0], n[1], n[2]);
    transform_selection(resize_map(transform_pivot(), f, Eigen::Matrix3d::Identity()), "scale");
  } else if (v == "soft-select") {
    if (c.text == "off") set_soft_selection(false, soft_.rings, soft_.k);
    else set_soft_selection(true, int(n[0]), n[1]);
    soft_.euclidean = false;
  } else if (v == "soft-select-euclidean") {
    if (!(n[0] > 0)) throw Error("soft-select-euclidean: the radius must be positive");
    set_soft_selection(true, soft_.rings, n[1]);
    soft_.euclidean = true;
    soft_.radius = n[0];
  } else if (v == "mirror") {
    set_mirror(axis_of(c.text));
  } else if (v == "expect-mirror-partners") {
    if (mirror_partner_count() != int(n[0]))
      throw Error("expected " + std::to_string(int(n[0])) + " points with a mirror partner, found " +
                  std::to_string(mirror_partner_count()));
  } else if (v == "pivot") {
    pivot_active_ = c.text == "active";
  } else if (v == "select-linked") {
    select_linked();
  } else if (v == "grow") {
    grow_selection();
  } else if (v == "shrink") {
    shrink_selection();
  } else if (v == "select-invert") {
    invert_selection();
  } else if (v == "lock") {
    lock_selection();
  } else if (v == "unlock") {
    unlock_all();
  } else if (v == "hide") {
    if (scene_.selection.empty()) throw Error("hide: no handles selected");
    hide_selection();
  } else if (v == "unhide") {
    unhide_all();
  } else if (v == "transform") {
    begin_transform(c.text == "grab" ? TransformKind::Translate
                    : c.text == "rotate" ? TransformKind::Rotate : TransformKind::Resize);
    transform_mouse_start_ = glm::vec2(view_x_ + 0.5f * view_w_, view_y_ + 0.5f * view_h_);
    update_transform_mouse(transform_mouse_start_);
  } else if (v == "transform-axis") {
    session().press_axis(axis_of(c.text));
    update_transform_mouse(transform_mouse_start_ + script_mouse_offset_);
  } else if (v == "transform-type") {
    for (char ch : c.text) session().numeric().type(ch);
    update_transform_mouse(transform_mouse_start_ + script_mouse_offset_);
  } else if (v == "transform-mouse") {
    session();
    script_mouse_offset_ = glm::vec2(float(n[0]), float(n[1]));
    update_transform_mouse(transform_mouse_start_ + script_mouse_offset_);
  } else if (v == "transform-wheel") {
    session();
    if (!soft_.on) throw Error("transform-wheel: soft selection is off");
    set_soft_selection(true, std::max(0, soft_.rings + int(n[0])), soft_.k);
  } else if (v == "transform-confirm") {
    session();
    confirm_transform();
    script_mouse_offset_ = glm::vec2(0);
  } else if (v == "transform-cancel") {
    session();
    cancel_transform();
    script_mouse_offset_ = glm::vec2(0);
  } else {
    return false;
  }
  return true;
}

}  // namespace cw::app
