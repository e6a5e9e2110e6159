// The editor's frame loop, input handling, actions and scripted mode (panels are in editor_ui.cpp).
#include "app/editor.h"

#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/gl.h>
#include <GL/glext.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <thread>

#include "app/commands.h"
#include "app/tools/tools.h"
#include "core/base/error.h"
#include "core/animation/euler_angles.h"
#include "core/animation/cage_skin.h"
#include "core/animation/gltf_animation_export.h"
#include "core/io/mesh_io.h"
#include "core/base/resources.h"
#include "core/animation/timeline.h"
#include "render/image.h"

namespace fs = std::filesystem;

namespace cw::app {

void apply_editor_theme(float ui_scale);  // editor_ui.cpp

namespace {

glm::vec3 to_glm(const Eigen::Vector3d& v) { return {float(v.x()), float(v.y()), float(v.z())}; }
Eigen::Vector3d to_eigen(const glm::vec3& v) { return {v.x, v.y, v.z}; }

Camera camera_from_params(const CameraParams& p) {
  Camera c;
  c.target = to_glm(p.target);
  c.yaw = float(p.yaw);
  c.pitch = float(std::clamp(p.pitch, -89.0, 89.0));
  c.distance = float(p.distance);
  c.fov_y = float(p.fov);
  return c;
}

CameraParams params_from_camera(const Camera& c) {
  CameraParams p;
  p.target = to_eigen(c.target);
  p.yaw = c.yaw;
  p.pitch = c.pitch;
  p.distance = c.distance;
  p.fov = c.fov_y;
  return p;
}

}  // namespace

Editor::Editor(WindowContext& window, Renderer& renderer, float ui_scale)
    : window_(window), renderer_(renderer), ui_scale_(ui_scale) {
  renderer_.style().pixel_scale = ui_scale;
  panel_w_ = 360.0f * ui_scale;
  tools_[Tool::Cage] = make_cage_handles_tool(*this);
  tools_[Tool::Pull] = make_pick_pull_tool(*this);
  tools_[Tool::Lattice] = make_points_tool(*this);
  tools_[Tool::Skin] = make_skin_joints_tool(*this);
  box_tool_ = make_box_select_tool(*this);
}

Editor::~Editor() = default;

void Editor::end_tool_drag() {
  if (drag_ == Drag::Tool && tool_dragging_) tool_dragging_->cancel();
  tool_dragging_ = nullptr;
  drag_ = Drag::None;
}

// ---- messages ----

void Editor::show_info(const std::string& message) {
  status_ = message;
  status_is_error_ = false;
}

void Editor::show_error(const std::string& message, bool modal) {
  status_ = message;
  status_is_error_ = true;
  if (modal) modal_error_ = message;
}

void Editor::attempt(const std::function<void()>& action, bool modal) {
  try {
    action();
  } catch (const std::exception& e) {
    show_error(e.what(), modal);
  }
}

// ---- document ----

void Editor::open_document(Scene scene) {
  scene.sanitize_selection();
  scene_ = std::move(scene);
  history_.clear();
  binder_.cancel();  // a bind of the previous document is of no use any more
  cage_job_.cancel();  // nor a cage generated for its mesh
  cage_preview_.reset();
  cage_error_.clear();
  have_request_ = false;
  bind_error_.clear();
  bind_seconds_ = 0.0;
  end_tool_drag();
  transform_.reset();  // its saved state belongs to the previous document
  transform_kind_.reset();
  locked_.clear();
  hidden_.clear();
  hidden_cage_.reset();
  drag_ = Drag::None;
  // Tool state belongs to the previous document.
  tool_ = Tool::Cage;
  pick_vertex_ = pull_entry_ = lattice_entry_ = lattice_point_ = -1;
  playing_ = false;
  skin_ = SkinState{};
  joint_ = hovered_joint_ = -1;
  chain_ui_ = default_bone_chain(*scene_.mesh);
  std::string skin_error;
  try {
    skin_ = skin_from_scene(scene_);  // "animation"."skeleton", as export-anim reads it
  } catch (const std::exception& e) {
    skin_error = e.what();
  }
  if (skin_.present()) {
    chain_ui_ = skin_.binding->chain;
    tool_ = Tool::Skin;
    if (!scene_.timeline.pose.empty())
      skin_error = "the scene animates both the cage and a skeleton; the skeleton drives the mesh (delete the cage "
                   "pose keys)";
  }
  const Eigen::MatrixXd& V = scene_.mesh->V;
  if (scene_.camera_from_file) {
    camera_ = camera_from_params(scene_.camera);
    camera_.scene_radius = float(std::max(0.5 * bbox_diagonal(V), 1e-6));
  } else {
    camera_ = Camera{};
    frame_pending_ = true;  // once the viewport size is known (next layout)
  }
  offer_box_cage_ = !scripted_ && !scene_.has_cage();
  std::string name = scene_.path.empty() ? scene_.mesh_file : scene_.path;
  show_info("Opened " + fs::path(name).filename().string());
  document_.opened(scene_.path, fs::path(name).filename().string(), history_.state());
  document_tick();  // the title
  if (!skin_error.empty()) show_error(skin_error);
}

void Editor::open_path(const std::string& path) {
  if (lower_extension(path) == "json") {
    open_document(load_scene(path));
  } else {
    check_mesh_extension(path);
    open_document(scene_from_files(path));
  }
}

void Editor::execute(std::unique_ptr<EditCommand> command, bool mergeable) {
  const std::string name = command ? command->name() : "";
  history_.execute(std::move(command), scene_, mergeable);
  if (!mergeable) show_info(name);
}

void Editor::undo() {
  const std::string name = history_.undo_name();
  if (history_.undo(scene_)) show_info("Undo " + name);
  scene_.sanitize_selection();
}

void Editor::redo() {
  const std::string name = history_.redo_name();
  if (history_.redo(scene_)) show_info("Redo " + name);
  scene_.sanitize_selection();
}

Eigen::MatrixXd Editor::current_positions() const { return positions_of(scene_, skin_); }

Eigen::MatrixXd Editor::stack_input_of(const Scene& scene, const SkinState& skin) const {
  // The skeleton, while there is one (bound to this mesh), replaces the cage as the control source
  // (app/editor_skin.h).
  const bool skinned = skin.present() && skin.binding->mesh == scene.mesh;
  return skinned ? skinned_positions(skin) : scene.deformed_vertices();
}

Eigen::MatrixXd Editor::positions_of(const Scene& scene, const SkinState& skin) const {
  Eigen::MatrixXd V = stack_input_of(scene, skin);
  if (scene.stack && scene.stack->size() > 0 && apply_stack_) V = scene.stack->apply(V, scene.mesh->F);
  return V;
}

void Editor::export_animation(const std::string& path, int influences) {
  const std::string ext = lower_extension(path);
  if (ext != "glb" && ext != "gltf") throw Error(path, "animation export writes .glb or .gltf");
  if (!timeline_has_keys()) throw Error(path, "the timeline has no keys to export (key a pose or a parameter first)");
  const bool stack_shown = scene_.stack && scene_.stack->size() > 0 && apply_stack_;
  if (influences != 0 && influences != 4 && influences != 8)
    throw Error(path, "a skin export takes 4 or 8 influences, not " + std::to_string(influences));
  if (influences && (skin_.present() || !scene_.has_cage() || !scene_.timeline.params.empty() || stack_shown ||
                     scene_.timeline.pose.empty()))
    throw Error(path, "a skin export needs an animation of the cage pose alone (no skeleton, deformer stack or "
                      "parameter keys); export morph targets instead");
  if (!skin_active() && !scene_.binding_usable() && scene_.has_cage())
    throw Error(path, "the binding is not ready yet (wait for the bind to finish)");
  Timeline sampling(path);  // frames 0 .. the last key at the timeline's fps
  sampling.set_fps(scene_.timeline.fps);
  sampling.set_range(0.0, timeline_end());
  const int count = sampling.frame_count();
  if (count > 10000)
    throw Error(path, std::to_string(count) + " frames at " + std::to_string(scene_.timeline.fps) + " fps: too many (at most 10000)");
  const std::vector<double> times = sampling.frame_times();
  Scene probe = scene_;
  SkinState probe_skin = skin_;
  std::vector<Eigen::MatrixXd> frames, cages;
  for (double t : times) {
    probe.timeline.time = t;
    apply_timeline(probe);  // as set_time does for the scene itself
    apply_skin_keys(probe_skin, t, probe.timeline.loop);
    frames.push_back(positions_of(probe, probe_skin));
    cages.push_back(probe.posed_cage);
  }
  if (!influences) {
    write_morph_animation(path, *scene_.mesh, times, frames);
    show_info("Exported " + std::to_string(count) + " frames to " + path);
    return;
  }
  const CageSkin skin = make_cage_skin(scene_.mesh->V, *scene_.binding, times, cages, frames, influences, path);
  const std::string bytes = format_cage_skin_animation(*scene_.mesh, skin.animation, ext == "glb", path);
  write_file_atomic(path, bytes);
  show_info("Exported " + std::to_string(count) + " frames to " + path + ", " + describe_cage_skin(skin.report, bytes.size()));
}

void Editor::export_deformed(const std::string& path) {
  check_mesh_extension(path);
  if (!skin_active() && !scene_.binding_usable() && scene_.has_cage())
    throw Error(path, "the binding is not ready yet (wait for the bind to finish)");
  Mesh out = *scene_.mesh;
  out.V = current_positions();  // CPU W*C: the same weights and controls the GPU draws with
  save_mesh(path, out);
  show_info("Exported " + path);
}

Scene Editor::document_snapshot() const {
  Scene scene = scene_;
  scene.camera = params_from_camera(camera_);
  store_skeleton(scene, skin_);  // "animation"."skeleton" in the format export-anim reads
  return scene;
}

void Editor::save_scene_as(const std::string& path) {
  scene_.camera = params_from_camera(camera_);
  store_skeleton(scene_, skin_);
  save_scene(scene_, path);
  scene_.path = fs::absolute(path).lexically_normal().string();
  document_.saved(scene_.path, history_.state());
  document_tick();  // the title, and the recovery file goes: nothing to recover
  show_info("Saved " + path);
}

// ---- selection, picking ----

bool Editor::in_view(float x, float y) const {
  return x >= view_x_ && y >= view_y_ && x < view_x_ + view_w_ && y < view_y_ + view_h_;
}

int Editor::pick_handle(float x, float y) const {
  // The cage is hidden under a skeleton, and replaced by a generated cage's preview.
  if (!scene_.has_cage() || skin_.present() || previewing_cage() || !in_view(x, y)) return -1;
  const glm::vec2 p = to_view(x, y);
  const float radius = (renderer_.style().handle_size * 0.5f + 5.0f) * ui_scale_;
  int best = -1;
  float best_depth = 2.0f;
  for (Eigen::Index i = 0; i < scene_.posed_cage.rows(); ++i) {
    if (hidden(int(i))) continue;
    bool front = false;
    const glm::vec3 s = camera_.project(to_glm(scene_.posed_cage.row(i).transpose()), view_w_, view_h_, &front);
    if (!front || s.z < -1.0f || s.z > 1.0f) continue;
    const float d = std::hypot(s.x - p.x, s.y - p.y);
    if (d <= radius && s.z < best_depth) {  // front-most handle under the cursor
      best_depth = s.z;
      best = int(i);
    }
  }
  return best;
}

void Editor::select(const std::vector<int>& indices, bool add) {
  for (int i : indices)
    if (i < 0 || i >= scene_.cage_vertex_count())
      throw Error("cage vertex " + std::to_string(i) + " does not exist (the cage has " +
                  std::to_string(scene_.cage_vertex_count()) + " vertices)");
  if (!add) scene_.selection.clear();
  for (int i : indices)
    if (!hidden(i)) scene_.selection.push_back(i);  // box, all, linked, grow, invert: never a hidden one
  scene_.sanitize_selection();
}

void Editor::select_box(float x0, float y0, float x1, float y1, bool add) {
  const glm::vec2 a = to_view(std::min(x0, x1), std::min(y0, y1));
  const glm::vec2 b = to_view(std::max(x0, x1), std::max(y0, y1));
  std::vector<int> inside;
  for (Eigen::Index i = 0; i < (skin_.present() || previewing_cage() ? 0 : scene_.posed_cage.rows()); ++i) {
    bool front = false;
    const glm::vec3 s = camera_.project(to_glm(scene_.posed_cage.row(i).transpose()), view_w_, view_h_, &front);
    if (front && s.z >= -1.0f && s.z <= 1.0f && s.x >= a.x && s.x <= b.x && s.y >= a.y && s.y <= b.y)
      inside.push_back(int(i));
  }
  select(inside, add);
}

void Editor::click(float x, float y, bool shift) {
  const int hit = pick_handle(x, y);
  if (hit < 0) {
    if (!shift) scene_.selection.clear();
    return;
  }
  auto& sel = scene_.selection;
  auto it = std::find(sel.begin(), sel.end(), hit);
  if (shift) {
    if (it != sel.end()) sel.erase(it);
    else select({hit}, true);
  } else if (it == sel.end()) {
    select({hit}, false);
  }
}

Eigen::Vector3d Editor::selection_centroid() const {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i : scene_.selection) c += scene_.posed_cage.row(i).transpose();
  return scene_.selection.empty() ? c : Eigen::Vector3d(c / double(scene_.selection.size()));
}

std::optional<Eigen::Vector3d> Editor::view_plane_point(const glm::vec2& p, const Eigen::Vector3d& anchor) const {
  const Ray ray = camera_.pixel_ray(p.x, p.y, view_w_, view_h_);
  const glm::vec3 n = camera_.forward();
  const float denom = glm::dot(ray.direction, n);
  if (std::abs(denom) < 1e-6f) return std::nullopt;
  const float t = glm::dot(to_glm(anchor) - ray.origin, n) / denom;
  if (t <= 0) return std::nullopt;
  return to_eigen(ray.origin + t * ray.direction);
}

void Editor::drag_screen(float dx, float dy) {
  if (scene_.selection.empty()) throw Error("drag-screen: no handles selected");
  if (unlocked(scene_.selection).empty()) throw Error("drag-screen: the selected handles are locked");
  const Eigen::Vector3d anchor = selection_centroid();
  bool front = false;
  const glm::vec3 s = camera_.project(to_glm(anchor), view_w_, view_h_, &front);
  if (!front) throw Error("drag-screen: the selection is behind the camera");
  auto a = view_plane_point({s.x, s.y}, anchor);
  auto b = view_plane_point({s.x + dx, s.y + dy}, anchor);
  if (!a || !b) throw Error("drag-screen: cannot place the drag in the view plane");
  // Applied in steps, merged into one command, as a mouse drag over several frames would be.
  const int steps = 4;
  const Eigen::Vector3d step = (*b - *a) / steps;
  for (int k = 0; k < steps; ++k) execute(make_move_handles(scene_, unlocked(scene_.selection), step), true);
  history_.close_merge();
}

void Editor::frame_all() {
  Eigen::MatrixXd P = current_positions();
  if (scene_.has_cage() && !skin_.present()) {
    Eigen::MatrixXd both(P.rows() + scene_.posed_cage.rows(), 3);
    both << P, scene_.posed_cage;
    P = both;
  }
  const float panels = comparing() ? float(compare_panels().size()) : 1.0f;  // each comparison panel's aspect
  camera_.frame(to_glm(bbox_min(P)), to_glm(bbox_max(P)), view_w_ / panels / std::max(view_h_, 1.0f));
}

void Editor::frame_selection() {
  if (scene_.selection.empty()) return frame_all();
  Eigen::MatrixXd P(scene_.selection.size(), 3);
  for (size_t k = 0; k < scene_.selection.size(); ++k) P.row(Eigen::Index(k)) = scene_.posed_cage.row(scene_.selection[k]);
  Eigen::Vector3d lo = bbox_min(P), hi = bbox_max(P);
  const double pad = std::max(0.05 * bbox_diagonal(scene_.mesh->V), 0.5 * (hi - lo).norm());
  lo.array() -= pad;
  hi.array() += pad;
  const float keep_radius = std::max(camera_.scene_radius, float(0.5 * bbox_diagonal(scene_.mesh->V)));
  camera_.frame(to_glm(lo), to_glm(hi), view_w_ / std::max(view_h_, 1.0f));
  camera_.scene_radius = keep_radius;  // near/far still cover the whole scene
}

// ---- per-frame synchronisation ----

void Editor::sync_binding() {
  auto result = binder_.poll();
  if (result && (!have_request_ || !result->inputs.same_as(requested_))) result.reset();  // a superseded bind
  if (result) {
    if (result->binding) {
      scene_.binding = result->binding;
      scene_.binding_inputs = result->inputs;
      bind_seconds_ = result->seconds;
      bind_error_.clear();
      show_info("Bound with " + coord_method_name(result->inputs.method) + " in " +
                std::to_string(int(result->seconds * 1000)) + " ms");
    } else {
      bind_error_ = result->error;
      const std::string keep = scene_.binding_usable() ? " — keeping the previous binding" : "";
      show_error(result->cancelled ? "Bind cancelled" + keep : "Bind failed: " + result->error + keep);
    }
  }
  if (!scene_.has_cage()) return;
  const BindInputs wanted = scene_.current_bind_inputs();
  if (scene_.binding && scene_.binding_inputs.same_as(wanted)) {  // e.g. undo back to a bound state
    have_request_ = true;
    requested_ = wanted;
    return;
  }
  if (!have_request_ || !requested_.same_as(wanted)) {
    requested_ = wanted;
    have_request_ = true;
    bind_error_.clear();
    binder_.start(wanted);
  }
}

bool Editor::fast_gpu_weights(const CageBinding& binding) const {
  const WeightMatrix& W = binding.W;
  if (W.is_sparse() || W.cols() <= kDragTopK || gpu_weights_mode_ == GpuWeights::Exact) return false;
  return gpu_weights_mode_ == GpuWeights::Fast || static_cast<long long>(W.rows()) * W.cols() > exact_gpu_weight_limit();
}

long long Editor::exact_gpu_weight_limit() const { return renderer_.software_rasterizer() ? 1'000'000 : 32'000'000; }

void Editor::sync_renderer() {
  sync_mesh_and_cage();
  renderer_.set_hidden_handles(previewing_cage() ? std::vector<int>{} : hidden_handles());
  if (comparing()) {  // draw_comparison uploads each panel's positions itself
    if (shown_heatmap_column_ != -1) renderer_.set_heatmap_column(-1);
    shown_heatmap_column_ = -1;
    if (shown_selection_ != scene_.selection) {
      renderer_.set_selected_handles(scene_.selection);
      shown_selection_ = scene_.selection;
    }
    renderer_.set_hovered_handle(-1);
    return;
  }
  if (compare_shown_) leave_comparison();
  const bool use_stack = sync_stack_state();
  const bool usable = scene_.binding_usable();
  const bool skinned = skin_active();
  if (seen_skin_ != skin_.binding || shown_skin_pose_.rows() != skin_.pose.rows() ||
      shown_skin_pose_.cols() != skin_.pose.cols() || shown_skin_pose_ != skin_.pose) {
    seen_skin_ = skin_.binding;  // a new chain, pose, undo or playback step
    shown_skin_pose_ = skin_.pose;
    positions_dirty_ = true;
  }
  if (use_stack) {
    if (positions_dirty_) upload_stack_deformation();
  } else if (skinned) {
    // LBS through the same W-in-TBO path: W once per chain, C = lbs_controls(pose) per pose change.
    if (shown_skin_ != skin_.binding) {
      renderer_.set_weights(skin_.binding->W);
      shown_skin_ = skin_.binding;
      shown_binding_.reset();
      shown_heatmap_column_ = -2;
      positions_dirty_ = true;
    }
    if (positions_dirty_) renderer_.set_controls(skin_controls(skin_));
  } else if (usable) {
    upload_cage_binding();
  } else if (shown_binding_ || shown_skin_) {
    // The binding no longer fits (new cage or mesh): show the rest mesh until the new one is ready.
    show_scene_mesh();
    shown_binding_.reset();
    shown_skin_.reset();
    shown_heatmap_column_ = -2;
    shown_selection_ = {-1};
  }
  positions_dirty_ = false;
  sync_heatmap(usable, use_stack, skinned);
  const std::vector<int> selection = previewing_cage() ? std::vector<int>{} : scene_.selection;
  if (shown_selection_ != selection) {
    renderer_.set_selected_handles(selection);
    shown_selection_ = selection;
  }
  renderer_.set_hovered_handle(hidden(hovered_) ? -1 : hovered_);
}

// The scene's mesh into the renderer, with its materials (read once per mesh; their warnings go to the
// status line and stderr).
void Editor::show_scene_mesh() {
  renderer_.set_mesh(*scene_.mesh);
  if (materials_mesh_ != scene_.mesh) {
    materials_ = read_mesh_materials(*scene_.mesh);
    materials_mesh_ = scene_.mesh;
    for (const std::string& w : materials_.warnings) std::fprintf(stderr, "cagewarp: warning: %s\n", w.c_str());
    if (!materials_.warnings.empty()) show_error(materials_.warnings.front());
  }
  renderer_.set_materials(*scene_.mesh, materials_);
}

// The renderer's mesh and cage as in the scene (a new mesh resends everything; a posed cage only its
// positions).
void Editor::sync_mesh_and_cage() {
  if (shown_mesh_ != scene_.mesh) {
    show_scene_mesh();
    shown_mesh_ = scene_.mesh;
    shown_binding_.reset();
    shown_skin_.reset();
    shown_lattice_.reset();
    shown_heatmap_column_ = -2;
    shown_selection_ = {-1};  // set_mesh clears the renderer's selection: resend it
    positions_dirty_ = true;
  }
  // Under a skeleton the cage is hidden: it does not move the mesh (app/editor_skin.h). A generated
  // cage's preview is drawn at rest instead of the scene's cage until it is accepted or discarded.
  const bool preview = previewing_cage();
  const std::shared_ptr<const Mesh> cage = preview ? cage_preview_->cage : skin_.present() ? nullptr : scene_.cage;
  const Eigen::MatrixXd& posed = preview ? cage->V : scene_.posed_cage;
  if (shown_cage_ != cage) {
    if (cage) renderer_.set_cage(posed, cage->F);
    else renderer_.clear_cage();
    shown_cage_ = cage;
    shown_pose_ = posed;
    positions_dirty_ = true;
  } else if (cage && shown_pose_ != posed) {
    renderer_.set_cage_positions(posed);
    shown_pose_ = posed;
    positions_dirty_ = true;
  }
}

// Back from the comparison: the renderer holds identity W and CPU positions.
void Editor::leave_comparison() {
  compare_shown_ = false;
  show_scene_mesh();
  shown_binding_.reset();
  shown_skin_.reset();
  shown_lattice_.reset();
  shown_stack_ = false;
  shown_heatmap_column_ = -2;
  shown_selection_ = {-1};
  shown_falloff_key_.clear();
  positions_dirty_ = true;
}

// Notes an edited, undone or redone deformer stack and whether it applies; returns whether it does.
bool Editor::sync_stack_state() {
  if (scene_.stack != shown_stack_ptr_) {  // an edited, undone or redone deformer stack
    shown_stack_ptr_ = scene_.stack;
    positions_dirty_ = true;
    shown_falloff_key_.clear();
  }
  const bool use_stack = scene_.stack && scene_.stack->size() > 0 && apply_stack_;
  if (use_stack != shown_stack_) {
    shown_stack_ = use_stack;
    positions_dirty_ = true;
    if (!use_stack) shown_binding_.reset(), shown_skin_.reset(), shown_lattice_.reset();  // back to the cage's or skin's W
  }
  return use_stack;
}

// A stack ending in a lattice keeps that lattice's W on the GPU: dragging its points uploads only the
// controls. Any other stack is drawn from CPU positions (W = identity).
void Editor::upload_stack_deformation() {
  try {
    const Eigen::MatrixXd input = stack_input_of(scene_, skin_);
    const auto tail = scene_.stack->linear_tail(input, scene_.mesh->F);
    if (tail) {
      if (shown_lattice_ != tail->binding) {
        renderer_.set_weights(tail->binding->W);
        shown_lattice_ = tail->binding;
        shown_heatmap_column_ = -2;
      }
      renderer_.set_controls(tail->controls);
    } else {
      renderer_.set_deformed_positions(scene_.stack->apply(input, scene_.mesh->F));  // = current_positions()
      shown_lattice_.reset();
    }
  } catch (const Error& e) {
    show_error(e.what());
    apply_stack_ = false;
    shown_lattice_.reset();
  }
  shown_binding_.reset();
  shown_skin_.reset();
}

// The cage binding's W once per binding and C per pose; for a big dense W (fast_gpu_weights) the
// drag weights instead: the GPU draws B + W_M (C_M - C0_M) with B = W C0 from the CPU.
void Editor::upload_cage_binding() {
  const CageBinding& binding = *scene_.binding;
  const bool fast = fast_gpu_weights(binding);
  if (shown_binding_ != scene_.binding || fast != drag_fast_) {
    drag_fast_ = fast;
    drag_columns_.clear();
    base_controls_.resize(0, 3);
    base_positions_.resize(0, 3);
    if (fast) {
      if (drag_floor_for_ != scene_.binding) {  // kept across switches to a stack or skin and back
        drag_floor_ = binding.W.row_kth_magnitudes(kDragTopK);
        drag_floor_for_ = scene_.binding;
      }
      renderer_.set_weights(WeightMatrix::from_sparse(SparseRowMatrix(binding.W.rows(), 1)));  // no column yet
    } else {
      drag_floor_ = Eigen::VectorXf();
      drag_floor_for_.reset();
      renderer_.set_weights(binding.W);
    }
    shown_binding_ = scene_.binding;
    shown_skin_.reset();
    shown_heatmap_column_ = -2;
    positions_dirty_ = true;
  }
  if (shown_poisson_ratio_ != scene_.bind_options.poisson_ratio) {  // Somigliana: a control change, no rebind
    shown_poisson_ratio_ = scene_.bind_options.poisson_ratio;
    positions_dirty_ = true;
  }
  if (!positions_dirty_ && !fast) return;
  const Eigen::MatrixXd C = binding.controls(scene_.posed_cage, scene_.bind_options.poisson_ratio);
  if (fast) upload_drag_weights(binding, C);
  else if (positions_dirty_) renderer_.set_controls(C);
}

// Fast GPU weights. Without a live handle drag (and at the start of one that began before this binding
// was shown) C0 = C and B = W C exactly. During a drag, M holds the controls moved since C0, their
// columns kept where a weight is among its vertex's 16 largest (drag_floor_): one uploaded column per
// moved handle, and only the vertices those weights reach are re-deformed (Renderer's partial updates).
// A drag moving more than kDragTopK controls re-bases every frame (B = W C, nothing truncated).
void Editor::upload_drag_weights(const CageBinding& binding, const Eigen::MatrixXd& C) {
  const bool live = dragging_tool(Tool::Cage) || transform_;
  const auto rebase = [&] {
    base_controls_ = C;
    base_positions_ = binding.W.apply(C);
    renderer_.set_vertex_offsets(base_positions_);
    renderer_.set_controls(Eigen::MatrixXd::Zero(std::max<Eigen::Index>(1, Eigen::Index(drag_columns_.size())), 3));
  };
  if (!live) drag_columns_started_ = false;
  if (base_controls_.rows() != C.rows() || (!live && base_controls_ != C)) return rebase();
  if (!live) return;
  std::vector<Eigen::Index> moved;
  for (Eigen::Index j = 0; j < C.rows(); ++j)
    if (C.row(j) != base_controls_.row(j)) moved.push_back(j);
  if (moved.empty()) return;
  // A new drag starts from its own columns; within a drag they only grow.
  std::vector<Eigen::Index> columns = moved;
  if (drag_columns_started_) {
    columns.insert(columns.end(), drag_columns_.begin(), drag_columns_.end());
    std::sort(columns.begin(), columns.end());
    columns.erase(std::unique(columns.begin(), columns.end()), columns.end());
  }
  drag_columns_started_ = true;
  if (columns.size() > static_cast<size_t>(kDragTopK)) return rebase();
  if (!std::includes(drag_columns_.begin(), drag_columns_.end(), columns.begin(), columns.end())) {
    drag_columns_ = columns;
    renderer_.set_weights(WeightMatrix::from_sparse(binding.W.columns_at_least(drag_columns_, drag_floor_)));
    renderer_.set_vertex_offsets(base_positions_);
  }
  Eigen::MatrixXd delta(drag_columns_.size(), 3);
  for (size_t k = 0; k < drag_columns_.size(); ++k) delta.row(Eigen::Index(k)) = C.row(drag_columns_[k]) - base_controls_.row(drag_columns_[k]);
  renderer_.set_controls(delta);
}

// The heatmap: the pending pull's falloff, else the weight column of the selected handle, bone or
// lattice point.
void Editor::sync_heatmap(bool usable, bool use_stack, bool skinned) {
  // Pick-and-pull shows the next pull's falloff S on the mesh instead of a weight column.
  if (tool_ == Tool::Pull && pick_vertex_ >= 0 && pick_vertex_ < scene_.mesh->num_vertices()) {
    const std::string key = std::to_string(pick_vertex_) + ":" + std::to_string(pick_rings_) + ":" +
                            std::to_string(pick_exponent_) + ":" + std::to_string(pick_euclidean_) + ":" +
                            std::to_string(pick_radius_);
    if (key != shown_falloff_key_ || shown_heatmap_column_ != -3) {
      renderer_.set_heatmap_values(falloff_values(), 0.0, 1.0);
      shown_falloff_key_ = key;
      shown_heatmap_column_ = -3;
    }
  } else if (shown_heatmap_column_ == -3) {
    shown_heatmap_column_ = -2;  // back to the weight heatmap (or none)
    shown_falloff_key_.clear();
  }
  // Heatmap: the first selected handle's weights, or the selected bone's (W column 4b+3 = w_ib * 1).
  int column = (show_heatmap_ && usable && !use_stack && !scene_.selection.empty()) ? scene_.selection[0] : -1;
  if (skinned) column = (show_heatmap_ && !use_stack && joint_ >= 0 && joint_ < skin_.bones()) ? 4 * joint_ + 3 : -1;
  if (shown_lattice_ && use_stack) {  // the selected point's weights when it belongs to the tail lattice
    column = (show_heatmap_ && tool_ == Tool::Lattice && lattice_entry_ == scene_.stack->last_enabled() &&
              lattice_point_ >= 0 &&
              lattice_point_ < shown_lattice_->lattice.num_points())
                 ? lattice_point_
                 : -1;
  }
  if (shown_heatmap_column_ != -3 && column != shown_heatmap_column_) {
    if (column >= 0 && drag_fast_ && shown_binding_ && !use_stack && !skinned) {
      // The GPU holds truncated weights: show the binding's own column.
      const Eigen::VectorXd values = shown_binding_->W.column(column);
      renderer_.set_heatmap_values(values, std::min(0.0, values.minCoeff()), values.maxCoeff());
    } else {
      renderer_.set_heatmap_column(column);
    }
    shown_heatmap_column_ = column;
  }
}

// ---- input ----

// Mouse buttons come from the queue (queue_mouse_event), each at the position where it happened; the
// cursor position of the frame moves a live drag.
void Editor::handle_viewport_input() {
  ImGuiIO& io = ImGui::GetIO();
  const glm::vec2 mouse(io.MousePos.x, io.MousePos.y);
  const bool mouse_valid = io.MousePos.x > -1e30f;
  const bool over_view = mouse_valid && in_view(mouse.x, mouse.y) && !io.WantCaptureMouse;
  hovered_ = hovered_joint_ = -1;
  // Comparison panels are for looking: handles are edited in the single view.
  if (over_view && drag_ == Drag::None && !comparing()) {
    ToolInput in;
    in.mouse = mouse;
    tools_.at(tool_)->hover(in);
  }
  std::vector<MouseEvent> events;
  events.swap(mouse_events_);
  for (const MouseEvent& e : events) {
    if (e.kind == MouseEvent::Kind::Press && drag_ == Drag::None) {
      // ImGui knows only the frame's cursor: a press where the cursor still is goes to ImGui when it wants it.
      const bool to_imgui = io.WantCaptureMouse && glm::length(e.position - mouse) < 2.0f;
      if (in_view(e.position.x, e.position.y) && !to_imgui) viewport_press(e);
    } else if (e.kind == MouseEvent::Kind::Move && drag_ != Drag::None) {
      viewport_motion(e.position, nullptr);
    } else if (e.kind == MouseEvent::Kind::Release && drag_ != Drag::None && e.button == drag_button_) {
      viewport_motion(e.position, &e);
    }
  }
  // Scripts move the mouse by queued events only; the real cursor (wherever the window system has it)
  // would pull a scripted drag back to it every frame.
  if (drag_ != Drag::None && mouse_valid && !scripted_) viewport_motion(mouse, nullptr, io.MouseWheel);
  // A release the queue never saw (focus lost while dragging): end the drag where the cursor is.
  if (drag_ != Drag::None && !scripted_ && !ImGui::IsMouseDown(drag_button_)) {
    MouseEvent release;
    release.kind = MouseEvent::Kind::Release;
    release.button = drag_button_;
    release.position = mouse;
    viewport_motion(mouse, &release);
  }
  if (over_view && drag_ == Drag::None && io.MouseWheel != 0.0f) camera_.zoom(std::pow(0.88f, io.MouseWheel));
}

void Editor::viewport_press(const MouseEvent& e) {
  press_pos_ = last_mouse_ = e.position;
  drag_moved_ = false;
  drag_button_ = e.button;
  if (e.button == 2 || (e.button == 1 && e.shift)) {
    drag_ = Drag::Pan;
    return;
  }
  if (e.button == 1) {
    drag_ = Drag::Orbit;
    return;
  }
  ToolInput in;
  in.mouse = e.position;
  in.shift = e.shift;
  in.ctrl = e.ctrl;
  in.alt = e.alt;
  ViewportTool::Press took = ViewportTool::Press::Ignored;
  ViewportTool* target = tools_.at(tool_).get();
  if (e.ctrl || ImGui::IsKeyDown(GLFW_KEY_B)) {
    target = box_tool_.get();
    took = target->press(in);
  } else if (!e.alt && !comparing()) {
    took = target->press(in);
  }
  if (took == ViewportTool::Press::Dragging) {
    drag_ = Drag::Tool;
    tool_dragging_ = target;
  } else if (took == ViewportTool::Press::Ignored) {
    drag_ = Drag::Orbit;
  }
}

// The live drag follows `mouse`; with `release`, the drag ends there.
void Editor::viewport_motion(const glm::vec2& mouse, const MouseEvent* release, float wheel) {
  if (glm::length(mouse - press_pos_) > 3.0f) drag_moved_ = true;
  const glm::vec2 delta = mouse - last_mouse_;
  last_mouse_ = mouse;
  if (drag_ == Drag::Orbit) {
    if (view_2d_) camera_.pan(delta.x, delta.y, view_h_);  // 2D: no rotation out of the plane
    else camera_.orbit(-0.35f * delta.x, 0.35f * delta.y);
    if (release && !drag_moved_ && !release->shift && drag_button_ == 0) {  // click on empty space
      scene_.selection.clear();
      if (tool_ == Tool::Skin) joint_ = -1;
    }
  } else if (drag_ == Drag::Pan) {
    camera_.pan(delta.x, delta.y, view_h_);
  } else if (drag_ == Drag::Tool) {
    const ImGuiIO& io = ImGui::GetIO();
    ToolInput in;
    in.mouse = mouse;
    in.shift = release ? release->shift : io.KeyShift;
    in.ctrl = io.KeyCtrl;
    in.alt = io.KeyAlt;
    in.moved = drag_moved_;
    in.wheel = wheel;
    tool_dragging_->drag(in);
    if (release) tool_dragging_->release(in);
  }
  if (release) {
    tool_dragging_ = nullptr;
    drag_ = Drag::None;
  }
}

void Editor::handle_shortcuts() {
  ImGuiIO& io = ImGui::GetIO();
  if (io.WantTextInput) return;
  const bool ctrl = io.KeyCtrl || io.KeySuper;
  auto pressed = [](int key) { return ImGui::IsKeyPressed(key, false); };
  if (ctrl && pressed(GLFW_KEY_Z)) io.KeyShift ? redo() : undo();
  if (ctrl && pressed(GLFW_KEY_Y)) redo();
  if (ctrl && pressed(GLFW_KEY_O)) open_file_dialog(FileAction::Open);
  if (ctrl && pressed(GLFW_KEY_S)) {
    if (io.KeyShift || scene_.path.empty()) open_file_dialog(FileAction::SaveScene);
    else attempt([&] { save_scene_as(scene_.path); }, true);
  }
  if (ctrl && pressed(GLFW_KEY_E)) open_file_dialog(FileAction::Export);
  if (ctrl && pressed(GLFW_KEY_Q)) request(GuardedAction::Quit);
  if (ctrl && pressed(GLFW_KEY_A) && !skin_.present()) {  // the cage is hidden under a skeleton
    std::vector<int> all(size_t(scene_.cage_vertex_count()));
    for (size_t i = 0; i < all.size(); ++i) all[i] = int(i);
    select(all, false);
  }
  if (ctrl || io.WantCaptureKeyboard) return;
  if (pressed(GLFW_KEY_F) || pressed(GLFW_KEY_HOME)) frame_all();
  if (pressed(GLFW_KEY_PERIOD) || pressed(GLFW_KEY_KP_DECIMAL)) frame_selection();
  if (pressed(GLFW_KEY_ESCAPE)) {
    scene_.selection.clear();
    joint_ = -1;
  }
  if (pressed(GLFW_KEY_W)) show_heatmap_ = !show_heatmap_;
  if (pressed(GLFW_KEY_H) && tool_ == Tool::Cage && !transform_) io.KeyAlt ? unhide_all() : hide_selection();
  if (!ImGui::IsKeyDown(GLFW_KEY_B)) {  // G / R / S: grab, rotate, scale (Blender's keys)
    if (pressed(GLFW_KEY_G)) attempt([&] { begin_transform(TransformKind::Translate); });
    if (pressed(GLFW_KEY_R)) attempt([&] { begin_transform(TransformKind::Rotate); });
    if (pressed(GLFW_KEY_S)) attempt([&] { begin_transform(TransformKind::Resize); });
  }
}

void Editor::handle_drops() {
  if (dropped_.empty()) return;
  std::vector<std::string> files;
  files.swap(dropped_);
  for (const std::string& path : files) {
    if (lower_extension(path) == "json") {
      attempt([&] { request(GuardedAction::Open, path); }, true);
    } else if (is_mesh_extension(path)) {
      drop_pending_ = path;  // ask: mesh, cage or pose?
    } else {
      show_error(path + ": not a scene (.json) or mesh (.obj, .gltf, .glb)", true);
    }
  }
}

// ---- frame ----

void Editor::layout() {
  const ImGuiIO& io = ImGui::GetIO();
  view_x_ = 0.0f;
  view_y_ = ImGui::GetFrameHeight();  // below the main menu bar
  view_w_ = std::max(io.DisplaySize.x - panel_w_, 64.0f);
  view_h_ = std::max(io.DisplaySize.y - view_y_, 64.0f);
}

void Editor::frame() {
  const auto frame_start = std::chrono::steady_clock::now();
  if (!screenshot_request_.empty()) screenshot_path_.swap(screenshot_request_);
  screenshot_request_.clear();
  if (glfwWindowShouldClose(window_.window())) on_window_close();  // e.g. the script's close-window
  document_tick();

  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
  layout();
  if (frame_pending_) {
    frame_all();
    frame_pending_ = false;
  }
  handle_drops();
  if (playing_) {  // scripts step one frame per frame, so their playback is deterministic
    const auto now = std::chrono::steady_clock::now();
    const double dt = scripted_ ? 1.0 / scene_.timeline.fps : std::chrono::duration<double>(now - last_tick_).count();
    last_tick_ = now;
    advance_playback(std::min(dt, 0.25));
  }
  draw_ui();
  const bool modal = transforming();  // a modal transform takes this frame's mouse and keys
  handle_transform_input();
  if (!modal) {
    handle_shortcuts();
    handle_viewport_input();
  }
  sync_binding();
  sync_cage_generation();
  sync_skin();
  scene_.sanitize_selection();
  if (!hidden_.empty()) select(std::vector<int>(scene_.selection), false);  // an undo may bring a hidden one back
  try {
    sync_renderer();
  } catch (const std::exception& e) {
    show_error(e.what());
  }
  ImGui::Render();

  int fb_w = 0, fb_h = 0;
  window_.framebuffer_size(fb_w, fb_h);
  const ImGuiIO& io = ImGui::GetIO();
  const float sx = io.DisplaySize.x > 0 ? fb_w / io.DisplaySize.x : 1.0f;
  const float sy = io.DisplaySize.y > 0 ? fb_h / io.DisplaySize.y : 1.0f;
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glViewport(0, 0, fb_w, fb_h);
  glClearColor(0.09f, 0.095f, 0.11f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  // The 3D view fills the window left of the inspector, from the bottom edge to the menu bar
  // (GL's viewport origin is bottom-left); the status bar overlays its bottom strip.
  // Aliased but about twice as fast on software GL while something is being dragged; smooth when still.
  renderer_.set_multisample(drag_ == Drag::None && !transform_);
  if (comparing()) draw_comparison(sx, sy);
  else renderer_.draw(camera_, std::max(1, int(view_w_ * sx)), std::max(1, int(view_h_ * sy)));
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  if (!screenshot_path_.empty()) capture_screenshot(fb_w, fb_h);
  window_.swap_buffers();
  // Work time of a frame (not the idle wait between frames), smoothed for the status bar.
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - frame_start).count();
  frame_ms_ = frame_ms_ == 0.0 ? ms : 0.9 * frame_ms_ + 0.1 * ms;
  last_frame_ms_ = ms;
}

void Editor::capture_screenshot(int fb_width, int fb_height) {
  const std::string path = screenshot_path_;
  screenshot_path_.clear();
  Image image;
  image.width = fb_width;
  image.height = fb_height;
  image.rgba.resize(size_t(fb_width) * fb_height * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, fb_width, fb_height, GL_RGBA, GL_UNSIGNED_BYTE, image.rgba.data());
  // GL rows start at the bottom; PNG rows at the top.
  const size_t row = size_t(fb_width) * 4;
  for (int y = 0; y < fb_height / 2; ++y)
    std::swap_ranges(image.rgba.begin() + y * row, image.rgba.begin() + (y + 1) * row,
                     image.rgba.begin() + (fb_height - 1 - y) * row);
  for (size_t i = 3; i < image.rgba.size(); i += 4) image.rgba[i] = 255;
  try {
    write_png(path, image);
    show_info("Saved screenshot " + path);
  } catch (const Error& e) {
    screenshot_error_ = e.what();
    show_error(e.what(), true);
  }
}

// ---- scripted mode ----

// Renders frames until no bind or cage generation is pending (both run off the UI thread, as in
// interactive use).
void Editor::settle_frames(int frames) {
  for (int f = 0; f < frames || binder_.pending() || cage_job_.pending(); ++f) {
    window_.poll_events();
    frame();
    if (binder_.busy() || cage_job_.pending()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

int Editor::run_script(const std::vector<ScriptCommand>& commands, const std::string& script_path) {
  scripted_ = true;
  offer_box_cage_ = false;
  settle_frames(3);
  for (const ScriptCommand& c : commands) {
    const std::string where = script_path + ":" + std::to_string(c.line);
    try {
      if (!bind_error_.empty() && scene_.has_cage() && !scene_.binding_usable())
        throw Error("the scene could not be bound: " + bind_error_);
      const std::string& v = c.verb;
      if (v == "quit") return 0;  // at once, as a script's end does (no prompt)
      if (transforming() && !allowed_during_transform(v))
        throw Error(v + ": a transform is running (transform-confirm or transform-cancel first)");
      if (v == "wait") {
        settle_frames(int(c.numbers[0]));
      } else if (v == "print-frame-ms") {  // the last frame's work time, for measurements
        std::printf("frame-ms %.3f\n", last_frame_ms_);
        std::fflush(stdout);
      } else if (v == "add-deformer" || v == "set-param" || v == "toggle-deformer" || v == "move-deformer" ||
                 v == "remove-deformer" || v == "expect-deformers" || v == "tool" || v == "pick" ||
                 v == "pick-at" || v == "pull" || v == "set-falloff" || v == "falloff-euclidean" ||
                 v == "move-lattice-point") {
        run_deformer_script_command(c);
      } else if (!run_scene_script_command(c) && !run_view_script_command(c) && !run_skin_script_command(c) &&
                 !run_timeline_script_command(c) && !run_cage_script_command(c) &&
                 !run_document_script_command(c) && !run_transform_script_command(c)) {
        throw Error("command '" + v + "' is not implemented");
      }
      settle_frames(1);
      if (quit_) return 0;  // a request or prompt answer that quits
    } catch (const std::exception& e) {
      std::fprintf(stderr, "cagewarp: %s: %s\n", where.c_str(), e.what());
      return 1;
    }
  }
  return 0;
}

// Script verbs that select and edit: select, select-add, select-none, select-box, click, click-handle,
// expect-selected, drag, drag-screen, set-position, reset-pose, undo, redo, method, box-cage, open,
// load-cage, load-pose. Returns false for any other verb.
bool Editor::run_scene_script_command(const ScriptCommand& c) {
  const auto& n = c.numbers;
  const std::string& v = c.verb;
  if (v == "select" || v == "select-add") {
    std::vector<int> idx;
    for (double x : n) idx.push_back(int(x));
    select(idx, v == "select-add");
  } else if (v == "select-none") {
    scene_.selection.clear();
  } else if (v == "select-box") {
    select_box(float(n[0]), float(n[1]), float(n[2]), float(n[3]), false);
  } else if (v == "click") {
    click(float(n[0]), float(n[1]), c.text == "shift");
  } else if (v == "click-handle") {
    const int i = int(n[0]);
    if (i >= scene_.cage_vertex_count()) throw Error("cage vertex " + std::to_string(i) + " does not exist");
    bool front = false;
    const glm::vec3 s =
        camera_.project(to_glm(scene_.posed_cage.row(i).transpose()), view_w_, view_h_, &front);
    if (!front) throw Error("handle " + std::to_string(i) + " is behind the camera");
    click(s.x + view_x_ + 1.0f, s.y + view_y_ - 1.0f, false);  // a pixel off centre, as a hand would
    if (scene_.selection.empty()) throw Error("click on handle " + std::to_string(i) + " picked nothing");
  } else if (v == "mouse-gesture" || v == "drag-handle-gesture") {
    // Press, four moves and release queued as GLFW would deliver them within one slow frame.
    glm::vec2 from{float(n[0]), float(n[1])};
    glm::vec2 by{float(n[2]) - from.x, float(n[3]) - from.y};
    if (v == "drag-handle-gesture") {
      from = handle_press_point(int(n[0]));
      by = {float(n[1]), float(n[2])};
    }
    MouseEvent e;
    e.shift = c.text == "shift";
    e.ctrl = c.text == "ctrl";
    e.kind = MouseEvent::Kind::Press;
    e.position = from;
    queue_mouse_event(e);
    e.kind = MouseEvent::Kind::Move;
    for (int k = 1; k <= 4; ++k) {
      e.position = from + by * (float(k) / 4.0f);
      queue_mouse_event(e);
    }
    e.kind = MouseEvent::Kind::Release;
    queue_mouse_event(e);
    settle_frames(1);  // all of it in one frame
    if (!mouse_events_.empty()) throw Error(v + ": the queued events were not handled");
  } else if (v == "drag-handle-frames") {
    drag_handle_frames(int(n[0]), glm::vec2(float(n[1]), float(n[2])), int(n[3]));
  } else if (v == "expect-selected") {
    if (scene_.selection.size() != size_t(n[0]))
      throw Error("expected " + std::to_string(int(n[0])) + " selected handles, have " +
                  std::to_string(scene_.selection.size()));
  } else if (v == "drag" && (soft_.on || mirror_axis_ >= 0)) {  // the soft / mirrored motion: one transform
    if (scene_.selection.empty()) throw Error("drag: no handles selected");
    transform_selection(translate_by(transform_pivot(), Eigen::Vector3d(n[0], n[1], n[2])), "move");
  } else if (v == "drag") {
    if (scene_.selection.empty()) throw Error("drag: no handles selected");
    if (unlocked(scene_.selection).empty()) throw Error("drag: the selected handles are locked");
    const Eigen::Vector3d step = Eigen::Vector3d(n[0], n[1], n[2]) / 4.0;
    for (int k = 0; k < 4; ++k) {  // several merged steps, like a mouse drag
      execute(make_move_handles(scene_, unlocked(scene_.selection), step), true);
      settle_frames(1);
    }
    history_.close_merge();
  } else if (v == "drag-screen") {
    drag_screen(float(n[0]), float(n[1]));
  } else if (v == "set-position") {
    execute(make_set_position(scene_, int(n[0]), Eigen::Vector3d(n[1], n[2], n[3])));
  } else if (v == "reset-pose") {
    if (skin_.present()) reset_skeleton_pose();  // the skeleton is the control source while present
    else execute(make_reset_pose(scene_));
  } else if (v == "undo") {
    if (!history_.can_undo()) throw Error("undo: nothing to undo");
    undo();
  } else if (v == "redo") {
    if (!history_.can_redo()) throw Error("redo: nothing to redo");
    redo();
  } else if (v == "method") {
    execute(make_set_method(scene_, parse_coord_method(c.text)));
    settle_frames(2);
    if (!bind_error_.empty()) throw Error("method " + c.text + ": " + bind_error_);
  } else if (v == "poisson-ratio") {
    BindOptions o = scene_.bind_options;
    o.poisson_ratio = n[0];
    check_poisson_ratio(o.poisson_ratio);
    execute(make_set_bind_options(scene_, o));
  } else if (v == "box-cage") {
    box_subdivisions_ = int(n[0]);
    execute(make_create_box_cage(scene_, box_subdivisions_));
  } else if (v == "open") {
    open_path(c.text);
  } else if (v == "load-cage") {
    execute(make_load_cage(scene_, c.text));
  } else if (v == "load-pose") {
    execute(make_load_pose(scene_, c.text));
  } else {
    return false;
  }
  return true;
}

// Where a script's press on handle i lands: a pixel off the drawn centre, as a hand would.
glm::vec2 Editor::handle_press_point(int i) const {
  if (i >= scene_.cage_vertex_count()) throw Error("cage vertex " + std::to_string(i) + " does not exist");
  bool front = false;
  const glm::vec3 s = camera_.project(to_glm(scene_.posed_cage.row(i).transpose()), view_w_, view_h_, &front);
  if (!front) throw Error("handle " + std::to_string(i) + " is behind the camera");
  return {s.x + view_x_ + 1.0f, s.y + view_y_ - 1.0f};
}

namespace {
double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}
}  // namespace

// A mouse drag of handle i over `frames` frames, one move each (the drag frames a user sees), then the
// release in a frame of its own. Prints the drag frames' median, min and max work time and the
// release frame's, in ms, then the median of each render pass (timed with glFinish around each).
void Editor::drag_handle_frames(int i, glm::vec2 by, int frames) {
  if (frames < 1) throw Error("drag-handle-frames: at least one frame");
  MouseEvent e;
  e.kind = MouseEvent::Kind::Press;
  e.position = handle_press_point(i);
  const glm::vec2 from = e.position;
  queue_mouse_event(e);
  settle_frames(1);
  if (drag_ == Drag::None) throw Error("drag-handle-frames: the press on handle " + std::to_string(i) + " started no drag");
  std::vector<double> ms, deform, normals, mesh, overlays;
  int moved = 0;  // frames whose move changed the pose
  renderer_.set_pass_timing(true);
  e.kind = MouseEvent::Kind::Move;
  for (int k = 1; k <= frames; ++k) {
    e.position = from + by * (float(k) / float(frames));
    queue_mouse_event(e);
    const Eigen::MatrixXd before = scene_.posed_cage;
    settle_frames(1);
    moved += scene_.posed_cage != before;
    ms.push_back(last_frame_ms_);
    const PassTimes& t = renderer_.last_pass_times();
    deform.push_back(t.deform_ms), normals.push_back(t.normals_ms), mesh.push_back(t.mesh_ms);
    overlays.push_back(t.overlays_ms);
  }
  renderer_.set_pass_timing(false);
  e.kind = MouseEvent::Kind::Release;
  queue_mouse_event(e);
  settle_frames(1);
  const double release_ms = last_frame_ms_;
  std::printf("drag-frames-ms median %.3f min %.3f max %.3f release %.3f (%d frames, %d moved); passes: deform %.3f "
              "normals %.3f mesh %.3f overlays %.3f\n",
              median_of(ms), *std::min_element(ms.begin(), ms.end()), *std::max_element(ms.begin(), ms.end()),
              release_ms, frames, moved, median_of(deform), median_of(normals), median_of(mesh), median_of(overlays));
  std::fflush(stdout);
}

// Script verbs for the view and what it shows or writes: camera, frame-all, frame-selection, heatmap,
// gpu-weights, expect-gpu-weights, compare, view-2d, check-gpu, screenshot, export, export-animation(-skin),
// save-scene. Returns false for any other verb.
bool Editor::run_view_script_command(const ScriptCommand& c) {
  const auto& n = c.numbers;
  const std::string& v = c.verb;
  if (v == "camera") {
    camera_.yaw = float(n[0]);
    camera_.pitch = float(std::clamp(n[1], -89.0, 89.0));
    if (n.size() > 2) camera_.distance = float(n[2]);
  } else if (v == "frame-all") {
    frame_all();
  } else if (v == "frame-selection") {
    frame_selection();
  } else if (v == "heatmap") {
    show_heatmap_ = c.text == "on";
  } else if (v == "materials") {
    renderer_.style().show_materials = c.text == "on";
  } else if (v == "gpu-weights") {
    gpu_weights_mode_ = c.text == "fast" ? GpuWeights::Fast : c.text == "exact" ? GpuWeights::Exact : GpuWeights::Auto;
  } else if (v == "expect-gpu-weights") {
    settle_frames(1);
    const std::string held = drag_fast_ ? "top-" + std::to_string(kDragTopK) : "full";
    if (held != c.text) throw Error("expected GPU weights " + c.text + ", the renderer holds " + held);
  } else if (v == "compare") {
    std::istringstream words(c.text);
    bool original = false;
    std::vector<CoordMethod> methods;
    for (std::string w; words >> w;) {
      if (w == "off") continue;
      if (w == "original") original = true;
      else methods.push_back(parse_coord_method(w));
    }
    set_comparison(original, methods);
  } else if (v == "view-2d") {
    set_view_2d(c.text == "on");
  } else if (v == "check-gpu") {
    // What is drawn (GPU skinning by W) must be what export writes (CPU W*C).
    const Eigen::MatrixXd cpu = current_positions();
    const Eigen::MatrixXd gpu = renderer_.read_back_deformed_positions().cast<double>();
    if (gpu.rows() != cpu.rows()) throw Error("check-gpu: the renderer holds a different mesh");
    const double err = (gpu - cpu).cwiseAbs().maxCoeff();
    const double tol = 1e-4 * std::max(bbox_diagonal(cpu), 1e-9);
    if (!(err <= tol))
      throw Error("check-gpu: GPU and CPU positions differ by " + std::to_string(err) + " (tolerance " +
                  std::to_string(tol) + ")");
  } else if (v == "screenshot") {
    screenshot_error_.clear();
    request_screenshot(c.text);  // captured at the end of the next frame, UI included
    settle_frames(1);
    if (!screenshot_error_.empty()) throw Error(screenshot_error_);
  } else if (v == "export") {
    export_deformed(c.text);
  } else if (v == "export-animation") {
    export_animation(c.text);
  } else if (v == "export-animation-skin") {  // "4 PATH" or "8 PATH"
    const size_t space = c.text.find(' ');
    const std::string k = c.text.substr(0, space);
    if ((k != "4" && k != "8") || space == std::string::npos)
      throw Error("export-animation-skin: expected 4|8 PATH, got '" + c.text + "'");
    export_animation(c.text.substr(space + 1), std::stoi(k));
  } else if (v == "save-scene") {
    save_scene_as(c.text);
  } else {
    return false;
  }
  return true;
}

// ---- entry point ----

namespace {

Editor* g_editor = nullptr;
bool g_input_seen = true;  // set by every GLFW input or window callback (main thread only)
int g_buttons_held = 0;    // mouse buttons down, as the callbacks saw them

void on_drop(GLFWwindow*, int count, const char** paths) {
  g_input_seen = true;
  if (!g_editor) return;
  for (int i = 0; i < count; ++i) g_editor->queue_dropped_file(paths[i]);
}

// Installed before ImGui's GLFW backend, which calls them from its own callbacks (1.86 chains to the
// callbacks it finds), so the main loop knows whether anything happened while it slept.
void watch_input(GLFWwindow* window) {
  glfwSetMouseButtonCallback(window, [](GLFWwindow* w, int button, int action, int mods) {
    g_input_seen = true;
    if (!g_editor || button < 0 || button > 2) return;
    double x = 0, y = 0;
    glfwGetCursorPos(w, &x, &y);
    Editor::MouseEvent e;
    e.kind = action == GLFW_PRESS ? Editor::MouseEvent::Kind::Press : Editor::MouseEvent::Kind::Release;
    e.button = button;
    e.shift = mods & GLFW_MOD_SHIFT;
    e.ctrl = mods & GLFW_MOD_CONTROL;
    e.alt = mods & GLFW_MOD_ALT;
    e.position = {float(x), float(y)};
    g_buttons_held += action == GLFW_PRESS ? 1 : -1;
    g_buttons_held = std::max(g_buttons_held, 0);
    g_editor->queue_mouse_event(e);
  });
  glfwSetScrollCallback(window, [](GLFWwindow*, double, double) { g_input_seen = true; });
  glfwSetKeyCallback(window, [](GLFWwindow*, int, int, int, int) { g_input_seen = true; });
  glfwSetCharCallback(window, [](GLFWwindow*, unsigned int) { g_input_seen = true; });
  glfwSetWindowFocusCallback(window, [](GLFWwindow*, int) { g_input_seen = true; });
  glfwSetCursorEnterCallback(window, [](GLFWwindow*, int) { g_input_seen = true; });
  glfwSetCursorPosCallback(window, [](GLFWwindow*, double x, double y) {
    g_input_seen = true;
    if (!g_editor || g_buttons_held == 0) return;  // moves matter only within a press
    Editor::MouseEvent e;
    e.position = {float(x), float(y)};
    g_editor->queue_mouse_event(e);
  });
  glfwSetFramebufferSizeCallback(window, [](GLFWwindow*, int, int) { g_input_seen = true; });
  glfwSetWindowRefreshCallback(window, [](GLFWwindow*) { g_input_seen = true; });
  glfwSetWindowCloseCallback(window, [](GLFWwindow*) {
    g_input_seen = true;
    if (g_editor) g_editor->on_window_close();  // asks first when there are unsaved changes
  });
  glfwSetWindowContentScaleCallback(window, [](GLFWwindow*, float, float) { g_input_seen = true; });
}

struct ImGuiSession {
  explicit ImGuiSession(GLFWwindow* window) {
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;  // layout is fixed; do not litter the working directory
    watch_input(window);
    ImGui_ImplGlfw_InitForOpenGL(window, true);
    ImGui_ImplOpenGL3_Init("#version 410");
  }
  ~ImGuiSession() {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
  }
};

void print_editor_usage() {
  std::printf(
      "usage: cagewarp [SCENE.json | MESH [--cage CAGE] [--pose POSED]] [--script FILE] [--size WxH]\n"
      "  no arguments: the bundled default scene\n"
      "  --script FILE  run editor commands from FILE (see app/script.h) and exit\n"
      "  --size WxH     window size in screen coordinates\n"
      "  --autosave S   autosave to the recovery folder after S seconds idle after a change (default 30, 0 = off)\n");
}

}  // namespace

int run_editor_main(int argc, char** argv) {
  std::string input, cage, pose, script;
  int width = 1600, height = 1000;
  bool size_given = false;
  double autosave = AutosaveSchedule::kDefaultDelay;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* flag) -> std::string {
      if (i + 1 >= argc) throw Error(std::string(flag) + " needs a value");
      return argv[++i];
    };
    if (a == "--cage") cage = value("--cage");
    else if (a == "--pose") pose = value("--pose");
    else if (a == "--script") script = value("--script");
    else if (a == "--autosave") {
      const std::string s = value("--autosave");
      char* end = nullptr;
      autosave = std::strtod(s.c_str(), &end);
      if (!end || *end != '\0' || end == s.c_str()) throw Error("--autosave", "expected seconds, got '" + s + "'");
      AutosaveSchedule().set_delay(autosave, "--autosave");  // checks the range
    }
    else if (a == "--size") {
      const std::string s = value("--size");
      if (std::sscanf(s.c_str(), "%dx%d", &width, &height) != 2 || width < 320 || height < 240 || width > 16384 ||
          height > 16384)
        throw Error("--size", "expected WxH such as 1280x800, got '" + s + "'");
      size_given = true;
    } else if (a == "--help" || a == "-h") {
      print_editor_usage();
      return 0;
    } else if (!a.empty() && a[0] == '-') {
      throw Error("unknown option '" + a + "' (see cagewarp --help)");
    } else if (input.empty()) {
      input = a;
    } else {
      throw Error("unexpected argument '" + a + "' (one scene or mesh at a time)");
    }
  }
  if (input.empty()) {
    if (!cage.empty() || !pose.empty()) throw Error("--cage/--pose need a MESH");
    input = resource_path("assets/default_scene.json");
  }
  if (lower_extension(input) == "json" && (!cage.empty() || !pose.empty()))
    throw Error(input, "--cage/--pose go with a mesh, not a scene file");
  if (!pose.empty() && cage.empty()) throw Error("--pose needs --cage");

  // Load (and validate) the document before opening a window, so bad input fails fast.
  Scene scene;
  if (lower_extension(input) == "json") {
    scene = load_scene(input);
  } else {
    check_mesh_extension(input);
    scene = scene_from_files(input, cage);
    if (!pose.empty()) scene.posed_cage = load_pose(pose, *scene.cage);
  }
  const std::vector<ScriptCommand> commands = script.empty() ? std::vector<ScriptCommand>{} : parse_script(script);

  const char* display = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  if ((!display || !*display) && (!wayland || !*wayland)) {
    std::fprintf(stderr,
                 "cagewarp: no display; use `cagewarp render …` for headless images or run under `xvfb-run cagewarp`\n");
    return 1;
  }
  if (!glfwInit()) {
    std::fprintf(stderr,
                 "cagewarp: no display; use `cagewarp render …` for headless images or run under `xvfb-run cagewarp`\n");
    return 1;
  }
  if (!size_given) {  // fit the monitor's work area
    if (GLFWmonitor* monitor = glfwGetPrimaryMonitor()) {
      int x = 0, y = 0, w = 0, h = 0;
      glfwGetMonitorWorkarea(monitor, &x, &y, &w, &h);
      if (w > 0 && h > 0) {
        width = std::min(width, w);
        height = std::min(height, h);
      }
    }
  }

  WindowContext::Options options;
  options.width = width;
  options.height = height;
  options.vsync = script.empty();
  WindowContext window(options);
  ImGuiSession imgui(window.window());
  const float ui_scale = std::clamp(window.content_scale(), 1.0f, 3.0f);
  apply_editor_theme(ui_scale);

  int code = 0;
  {
    Renderer renderer;
    Editor editor(window, renderer, ui_scale);
    g_editor = &editor;
    glfwSetDropCallback(window.window(), on_drop);
    editor.open_document(std::move(scene));
    editor.start_recovery(autosave);
    if (!commands.empty() || !script.empty()) {
      code = editor.run_script(commands, script);
    } else {
      // Draw while a bind runs (progress bar), a drag is live or playback runs; after input, a few
      // more frames so ImGui settles; a focused text field blinks at 2 Hz; otherwise sleep and keep
      // the last frame on screen (an idle editor uses no CPU).
      int settle = 0;
      while (!editor.wants_quit()) {
        const bool busy = editor.animating();
        const bool typing = ImGui::GetIO().WantTextInput;
        window.wait_events(busy ? 1.0 / 60.0 : settle > 0 ? 1.0 / 30.0 : typing ? 0.5 : 1.0);
        editor.document_tick();  // autosave while idle too
        const bool input = g_input_seen;
        g_input_seen = false;
        if (!(input || busy || settle > 0 || typing)) continue;
        settle = input || busy ? 3 : std::max(0, settle - 1);
        editor.frame();
      }
    }
    glfwSetDropCallback(window.window(), nullptr);
    g_editor = nullptr;
  }
  return code;
}

int run_editor(int argc, char** argv) { return run_editor_main(argc, argv); }

}  // namespace cw::app
