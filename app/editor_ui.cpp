// The editor's ImGui panels: theme, main menu, inspector, status bar, heatmap legend, file dialog
// and popups. Panels read the Scene and act through Editor's actions / EditCommands only.
#include <imgui.h>
#include <imgui_stdlib.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "app/editor.h"
#include "core/base/error.h"
#include "core/io/mesh_io.h"
#include "core/base/resources.h"
#include "render/colormap.h"

namespace fs = std::filesystem;

namespace cw::app {

void apply_editor_theme(float ui_scale) {
  ImGuiIO& io = ImGui::GetIO();
  const float size = std::round(16.0f * ui_scale);
  bool font_loaded = false;
  for (const char* f : {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
                        "/usr/share/fonts/truetype/noto/NotoSans-Regular.ttf",
                        "/usr/share/fonts/truetype/droid/DroidSans.ttf"}) {
    std::error_code ec;
    // Latin-1 plus general punctuation (en dash, ellipsis) used in labels.
    static const ImWchar ranges[] = {0x0020, 0x00FF, 0x2010, 0x2027, 0};
    if (fs::exists(f, ec) && io.Fonts->AddFontFromFileTTF(f, size, nullptr, ranges)) {
      font_loaded = true;
      break;
    }
  }
  if (!font_loaded) {
    ImFontConfig cfg;
    cfg.SizePixels = std::round(13.0f * ui_scale);
    io.Fonts->AddFontDefault(&cfg);
  }

  ImGui::StyleColorsDark();
  ImGuiStyle& s = ImGui::GetStyle();
  s.WindowRounding = 0.0f;
  s.ChildRounding = 4.0f;
  s.FrameRounding = 4.0f;
  s.PopupRounding = 4.0f;
  s.GrabRounding = 4.0f;
  s.TabRounding = 4.0f;
  s.ScrollbarRounding = 6.0f;
  s.WindowBorderSize = 0.0f;
  s.FrameBorderSize = 0.0f;
  s.WindowPadding = ImVec2(12, 10);
  s.FramePadding = ImVec2(8, 5);
  s.ItemSpacing = ImVec2(8, 7);
  s.ItemInnerSpacing = ImVec2(6, 5);
  s.IndentSpacing = 14.0f;
  s.ScrollbarSize = 12.0f;
  s.GrabMinSize = 10.0f;
  ImVec4* c = s.Colors;
  const ImVec4 bg(0.105f, 0.11f, 0.125f, 1.0f);
  const ImVec4 panel(0.135f, 0.14f, 0.16f, 1.0f);
  const ImVec4 frame(0.19f, 0.20f, 0.23f, 1.0f);
  const ImVec4 accent(0.26f, 0.56f, 0.96f, 1.0f);
  c[ImGuiCol_Text] = ImVec4(0.90f, 0.91f, 0.93f, 1.0f);
  c[ImGuiCol_TextDisabled] = ImVec4(0.52f, 0.54f, 0.58f, 1.0f);
  c[ImGuiCol_WindowBg] = panel;
  c[ImGuiCol_ChildBg] = bg;
  c[ImGuiCol_PopupBg] = ImVec4(0.12f, 0.125f, 0.145f, 0.98f);
  c[ImGuiCol_MenuBarBg] = bg;
  c[ImGuiCol_Border] = ImVec4(0.24f, 0.25f, 0.28f, 1.0f);
  c[ImGuiCol_FrameBg] = frame;
  c[ImGuiCol_FrameBgHovered] = ImVec4(0.24f, 0.26f, 0.30f, 1.0f);
  c[ImGuiCol_FrameBgActive] = ImVec4(0.28f, 0.30f, 0.35f, 1.0f);
  c[ImGuiCol_TitleBg] = bg;
  c[ImGuiCol_TitleBgActive] = bg;
  c[ImGuiCol_Header] = ImVec4(0.20f, 0.22f, 0.26f, 1.0f);
  c[ImGuiCol_HeaderHovered] = ImVec4(0.25f, 0.28f, 0.33f, 1.0f);
  c[ImGuiCol_HeaderActive] = ImVec4(0.28f, 0.32f, 0.38f, 1.0f);
  c[ImGuiCol_Button] = ImVec4(0.22f, 0.24f, 0.28f, 1.0f);
  c[ImGuiCol_ButtonHovered] = ImVec4(0.28f, 0.31f, 0.37f, 1.0f);
  c[ImGuiCol_ButtonActive] = accent;
  c[ImGuiCol_CheckMark] = accent;
  c[ImGuiCol_SliderGrab] = accent;
  c[ImGuiCol_SliderGrabActive] = ImVec4(0.40f, 0.66f, 1.0f, 1.0f);
  c[ImGuiCol_PlotHistogram] = accent;
  c[ImGuiCol_Separator] = ImVec4(0.24f, 0.25f, 0.28f, 1.0f);
  c[ImGuiCol_TextSelectedBg] = ImVec4(0.26f, 0.56f, 0.96f, 0.35f);
  c[ImGuiCol_ModalWindowDimBg] = ImVec4(0.0f, 0.0f, 0.0f, 0.45f);
  s.ScaleAllSizes(ui_scale);
}

namespace {

struct MethodInfo {
  CoordMethod method;
  const char* label;
  const char* hint;
};

const MethodInfo kMethods[] = {
    {CoordMethod::MeanValue, "Mean value (mvc)", "Floater et al. 2005 / Ju et al. 2005: smooth, closed form, any closed triangle cage."},
    {CoordMethod::Harmonic, "Harmonic (hc)", "Joshi et al. 2007: solve Laplace's equation on a grid; positive and local, slower to bind."},
    {CoordMethod::Green, "Green (gc)", "Lipman et al. 2008: vertices and face normals; quasi-conformal, preserves detail."},
    {CoordMethod::Barycentric, "Barycentric (bary)", "Tetrahedral barycentric coordinates: piecewise linear."},
    {CoordMethod::MeanValue2D, "Mean value 2D (mvc2d)", "2D mean value coordinates for planar cages (xy)."},
    {CoordMethod::QuadMeanValue, "Quad mean value (qmvc)", "Thiery et al. 2018: MVC with quads as bilinear patches; no diagonal, symmetric, smooth."},
    {CoordMethod::SphericalMeanValue, "Spherical mean value (smvc)", "Langer et al. 2006: MVC for polygon faces of any size."},
    {CoordMethod::MaximumEntropy, "Maximum entropy (mec)", "Hormann & Sukumar 2008: closest to the QMVC prior; non-negative inside."},
    {CoordMethod::Somigliana, "Somigliana (somig)", "Chen et al. 2023: elasticity-derived matrix coordinates; the Poisson ratio controls volume and bulging."},
};

// The label and hint of a method; a method without a row shows its short name.
MethodInfo method_info(CoordMethod m) {
  for (const auto& i : kMethods)
    if (i.method == m) return i;
  return {m, nullptr, ""};
}
std::string method_label(CoordMethod m) {
  const MethodInfo info = method_info(m);
  return info.label ? info.label : coord_method_name(m);
}

constexpr size_t kMaxCompareMethods = 4;

std::string file_name(const std::string& path) { return path.empty() ? "" : fs::path(path).filename().string(); }

}  // namespace

void Editor::draw_ui() {
  // A modal transform owns the scene until it is confirmed or cancelled: no other edit meanwhile.
  const bool modal = transforming();
  ImGui::BeginDisabled(modal);
  draw_menu_bar();
  draw_inspector();
  ImGui::EndDisabled();
  draw_status_bar();
  draw_heatmap_legend();
  for (const auto& [tool, t] : tools_) t->overlay();
  draw_transform_overlay();
  draw_skin_overlay();
  ImGui::BeginDisabled(modal);
  draw_timeline();
  ImGui::EndDisabled();
  draw_comparison_labels();
  draw_cage_preview_label();
  draw_file_dialog();
  draw_popups();
}

void Editor::draw_menu_bar() {
  if (!ImGui::BeginMainMenuBar()) return;
  if (ImGui::BeginMenu("File")) {
    if (ImGui::MenuItem("New")) request(GuardedAction::New);
    if (ImGui::MenuItem("Open scene or mesh…", "Ctrl+O")) open_file_dialog(FileAction::Open);
    ImGui::Separator();
    if (ImGui::MenuItem("Load mesh…")) open_file_dialog(FileAction::LoadMesh);
    if (ImGui::MenuItem("Load cage…")) open_file_dialog(FileAction::LoadCage);
    if (ImGui::MenuItem("Load pose…", nullptr, false, scene_.has_cage())) open_file_dialog(FileAction::LoadPose);
    ImGui::Separator();
    if (ImGui::MenuItem("Save scene", "Ctrl+S")) {
      if (scene_.path.empty()) open_file_dialog(FileAction::SaveScene);
      else attempt([&] { save_scene_as(scene_.path); }, true);
    }
    if (ImGui::MenuItem("Save scene as…", "Ctrl+Shift+S")) open_file_dialog(FileAction::SaveScene);
    if (ImGui::MenuItem("Export deformed mesh…", "Ctrl+E")) open_file_dialog(FileAction::Export);
    if (ImGui::MenuItem("Export animation…", nullptr, false, timeline_has_keys()))
      open_file_dialog(FileAction::ExportAnimation);
    if (ImGui::MenuItem("Save screenshot…")) open_file_dialog(FileAction::Screenshot);
    ImGui::Separator();
    draw_autosave_setting();
    ImGui::Separator();
    if (ImGui::MenuItem("Quit", "Ctrl+Q")) request(GuardedAction::Quit);
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Edit")) {
    const std::string u = history_.can_undo() ? "Undo " + history_.undo_name() : "Undo";
    const std::string r = history_.can_redo() ? "Redo " + history_.redo_name() : "Redo";
    if (ImGui::MenuItem(u.c_str(), "Ctrl+Z", false, history_.can_undo())) undo();
    if (ImGui::MenuItem(r.c_str(), "Ctrl+Shift+Z", false, history_.can_redo())) redo();
    ImGui::Separator();
    if (ImGui::MenuItem("Select all", "Ctrl+A", false, scene_.has_cage())) {
      std::vector<int> all(size_t(scene_.cage_vertex_count()));
      for (size_t i = 0; i < all.size(); ++i) all[i] = int(i);
      select(all, false);
    }
    if (ImGui::MenuItem("Select none", "Esc")) scene_.selection.clear();
    if (ImGui::MenuItem(skin_.present() ? "Reset skeleton pose" : "Reset pose", nullptr, false,
                        scene_.has_cage() || skin_.present()))
      attempt([&] { skin_.present() ? reset_skeleton_pose() : execute(make_reset_pose(scene_)); });
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("View")) {
    if (ImGui::MenuItem("Frame all", "F")) frame_all();
    if (ImGui::MenuItem("Frame selection", ".", false, !scene_.selection.empty())) frame_selection();
    ImGui::Separator();
    if (ImGui::MenuItem("Front")) camera_.set_view(StandardView::Front);
    if (ImGui::MenuItem("Side")) camera_.set_view(StandardView::Side);
    if (ImGui::MenuItem("Top")) camera_.set_view(StandardView::Top);
    if (ImGui::MenuItem("Three-quarter")) camera_.set_view(StandardView::ThreeQuarter);
    ImGui::Separator();
    RenderStyle& st = renderer_.style();
    ImGui::MenuItem("Mesh", nullptr, &st.show_mesh);
    ImGui::MenuItem("Wireframe", nullptr, &st.show_wireframe);
    ImGui::MenuItem("Cage", nullptr, &st.show_cage);
    ImGui::MenuItem("Handles", nullptr, &st.show_handles);
    ImGui::MenuItem("Ground grid", nullptr, &st.show_grid);
    ImGui::MenuItem("Weight heatmap", "W", &show_heatmap_);
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Help")) {
    ImGui::TextUnformatted(
        "Left drag on empty space / Alt+left: orbit      Middle drag / Shift+right: pan      Wheel: zoom\n"
        "Click a handle: select      Shift+click: add/remove      Ctrl+drag or B+drag: box select\n"
        "Drag a selected handle: move in the view plane (hold X, Y or Z for that axis)\n"
        "Skin tool: click a joint to select it, drag it to turn the bone about the view axis\n"
        "F / Home: frame all      .: frame selection      W: heatmap      Esc: select none\n"
        "H: hide the selected handles      Alt+H: unhide all (selected)\n"
        "Ctrl+Z: undo      Ctrl+Shift+Z / Ctrl+Y: redo      Drop a .json or mesh file on the window to open it");
    ImGui::EndMenu();
  }
  ImGui::EndMainMenuBar();
}

void Editor::draw_inspector() {
  const ImGuiIO& io = ImGui::GetIO();
  const float status_h = ImGui::GetFrameHeight() + 6.0f * ui_scale_;
  ImGui::SetNextWindowPos(ImVec2(io.DisplaySize.x - panel_w_, view_y_));
  ImGui::SetNextWindowSize(ImVec2(panel_w_, io.DisplaySize.y - view_y_ - status_h));
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                                 ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoBringToFrontOnFocus;
  ImGui::Begin("Inspector", nullptr, flags);
  draw_scene_panel();
  draw_cage_panel();
  if (!skin_.present()) draw_coordinates_panel();
  if (!skin_.present()) draw_selection_panel();
  draw_pick_panel();
  if (!skin_.present()) draw_skin_panel();  // "Create bone chain" below the cage's panels
  draw_deformer_panel();
  draw_display_panel();
  draw_history_panel();
  ImGui::End();
}

// Scene: the open files and Open / Save as / Export.
void Editor::draw_scene_panel() {
  if (!ImGui::CollapsingHeader("Scene", ImGuiTreeNodeFlags_DefaultOpen)) return;
  ImGui::Text("Mesh   %s", file_name(scene_.mesh_file).c_str());
  ImGui::SameLine(panel_w_ - 110 * ui_scale_);
  ImGui::TextDisabled("%d verts", scene_.mesh ? scene_.mesh->num_vertices() : 0);
  if (scene_.has_cage()) {
    ImGui::Text("Cage   %s", scene_.cage_file.empty() ? "(made in the editor)" : file_name(scene_.cage_file).c_str());
    ImGui::SameLine(panel_w_ - 110 * ui_scale_);
    ImGui::TextDisabled("%d verts", scene_.cage_vertex_count());
  } else {
    ImGui::TextDisabled("No cage");
  }
  if (ImGui::Button("Open…")) open_file_dialog(FileAction::Open);
  ImGui::SameLine();
  if (ImGui::Button("Save as…")) open_file_dialog(FileAction::SaveScene);
  ImGui::SameLine();
  if (ImGui::Button("Export…")) open_file_dialog(FileAction::Export);
}

// Cage: create a box cage, generate a cage (app/editor_cage.cpp), load a cage or pose; while a skeleton
// drives the mesh, the skin panel instead.
void Editor::draw_cage_panel() {
  if (skin_.present()) {
    // The skeleton replaces the cage as the control source: the cage's panels come back with
    // "Remove skeleton" (app/editor_skin.h).
    if (ImGui::CollapsingHeader("Cage", ImGuiTreeNodeFlags_DefaultOpen))
      ImGui::TextDisabled(scene_.has_cage() ? "Kept but hidden: the skeleton drives the mesh"
                                            : "The skeleton drives the mesh");
    draw_skin_panel();
  } else if (ImGui::CollapsingHeader("Cage", ImGuiTreeNodeFlags_DefaultOpen)) {
    ImGui::AlignTextToFramePadding();
    ImGui::TextUnformatted("Box cage");
    ImGui::SameLine();
    ImGui::SetNextItemWidth(96 * ui_scale_);
    if (ImGui::InputInt("##subdiv", &box_subdivisions_)) box_subdivisions_ = std::clamp(box_subdivisions_, 1, 8);
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("Subdivisions per side (1-8)");
    ImGui::SameLine();
    if (ImGui::Button(scene_.has_cage() ? "Replace" : "Create"))
      attempt([&] { execute(make_create_box_cage(scene_, box_subdivisions_)); });
    draw_cage_generation();
    ImGui::Separator();
    if (ImGui::Button("Load cage…")) open_file_dialog(FileAction::LoadCage);
    ImGui::SameLine();
    ImGui::BeginDisabled(!scene_.has_cage());
    if (ImGui::Button("Load pose…")) open_file_dialog(FileAction::LoadPose);
    ImGui::SameLine();
    if (ImGui::Button("Reset pose")) attempt([&] { execute(make_reset_pose(scene_)); });
    ImGui::EndDisabled();
  }
}

// Coordinates: the binding method and its grid, bind progress / status, GPU weights, comparison and 2D view.
void Editor::draw_coordinates_panel() {
  if (!ImGui::CollapsingHeader("Coordinates", ImGuiTreeNodeFlags_DefaultOpen)) return;
  ImGui::SetNextItemWidth(-1);
  if (ImGui::BeginCombo("##method", method_label(scene_.method).c_str())) {
    for (CoordMethod m : all_coord_methods()) {
      if (ImGui::Selectable(method_label(m).c_str(), m == scene_.method) && m != scene_.method)
        attempt([&] { execute(make_set_method(scene_, m)); });
      if (ImGui::IsItemHovered() && *method_info(m).hint) ImGui::SetTooltip("%s", method_info(m).hint);
    }
    ImGui::EndCombo();
  }
  if (scene_.method == CoordMethod::Somigliana) {
    // nu lives in the controls only: dragging re-evaluates W * C, it does not rebind.
    float nu = float(scene_.bind_options.poisson_ratio);
    ImGui::SetNextItemWidth(-1);
    if (ImGui::SliderFloat("##poisson_ratio", &nu, float(kMinPoissonRatio), float(kMaxPoissonRatio),
                           "Poisson ratio %.3f")) {
      BindOptions o = scene_.bind_options;
      o.poisson_ratio = std::clamp(double(nu), kMinPoissonRatio, kMaxPoissonRatio);
      attempt([&] { execute(make_set_bind_options(scene_, o), true); });
    }
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip("Higher keeps volume more: a stretched part thins, a squashed one bulges.");
    if (ImGui::IsItemDeactivated()) history_.close_merge();
  }
  if (scene_.method == CoordMethod::Harmonic) {
    int grid = scene_.bind_options.grid;
    ImGui::SetNextItemWidth(-1);
    if (ImGui::SliderInt("##grid", &grid, 16, 256, "grid %d cells")) {
      BindOptions o = scene_.bind_options;
      o.grid = grid;
      attempt([&] { execute(make_set_bind_options(scene_, o), true); });
    }
    if (ImGui::IsItemDeactivated()) history_.close_merge();
  }
  if (binder_.busy()) {
    char label[64];
    std::snprintf(label, sizeof label, "binding… %.0f%%  (%.1f s)", binder_.progress() * 100.0, binder_.elapsed());
    ImGui::ProgressBar(float(binder_.progress()), ImVec2(-90 * ui_scale_, 0), label);
    ImGui::SameLine();
    if (ImGui::Button("Cancel", ImVec2(-1, 0))) binder_.cancel();
  } else if (scene_.binding_usable()) {
    ImGui::TextDisabled("Active: %s, bound in %.0f ms", coord_method_name(scene_.binding->method).c_str(),
                        bind_seconds_ * 1000.0);
    ImGui::TextDisabled("W %lld x %lld, %s", (long long)scene_.binding->W.rows(), (long long)scene_.binding->W.cols(),
                        scene_.binding->W.is_sparse() ? "sparse" : "dense");
    // Big dense W: top-16 on the GPU while a handle is dragged, W itself on every still frame.
    static const char* const modes[] = {"GPU weights: auto", "GPU weights: exact", "GPU weights: top-16 while dragging"};
    int mode = int(gpu_weights_mode_);
    ImGui::SetNextItemWidth(-1);
    if (ImGui::Combo("##gpu_weights", &mode, modes, 3)) gpu_weights_mode_ = GpuWeights(mode);
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip("Top-16: a drag uploads only the cage and draws the 16 largest weights per vertex,\n"
                        "corrected to W C exactly whenever the mouse is released. Auto: top-16 above %lld weights.",
                        exact_gpu_weight_limit());
    if (drag_fast_) ImGui::TextDisabled("GPU: moved handles' top-%d weights while dragging, exact when still", kDragTopK);
  } else if (scene_.has_cage()) {
    ImGui::TextDisabled("Not bound");
  }
  if (!bind_error_.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.45f, 0.40f, 1.0f));
    ImGui::TextWrapped("%s", bind_error_.c_str());
    ImGui::PopStyleColor();
    if (ImGui::SmallButton("Retry bind")) have_request_ = false;
  }
  // Side by side: the original and up to four methods, one camera for all of them.
  ImGui::TextDisabled("Compare side by side (up to %zu methods)", kMaxCompareMethods);
  bool original = compare_original_;
  bool changed = ImGui::Checkbox("original", &original);
  std::vector<CoordMethod> methods = compare_methods_;
  const auto& all = all_coord_methods();
  for (size_t k = 0; k < all.size(); ++k) {
    const CoordMethod m = all[k];
    if ((k + 1) % 4 != 0) ImGui::SameLine();  // rows of four, "original" first
    bool on = std::find(methods.begin(), methods.end(), m) != methods.end();
    const bool full = !on && methods.size() >= kMaxCompareMethods;
    if (full) ImGui::BeginDisabled();
    if (ImGui::Checkbox(coord_method_name(m).c_str(), &on)) {
      changed = true;
      if (on) methods.push_back(m);
      else methods.erase(std::find(methods.begin(), methods.end(), m));
    }
    if (full) ImGui::EndDisabled();
    if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled)) ImGui::SetTooltip("%s", method_label(m).c_str());
  }
  if (changed) attempt([&] { set_comparison(original, methods); });
  bool flat = view_2d_;
  if (ImGui::Checkbox("2D view (looking down z)", &flat)) set_view_2d(flat);
}

// Selection: the selected handles' position (centroid), framing, select none.
void Editor::draw_selection_panel() {
  if (!ImGui::CollapsingHeader("Selection", ImGuiTreeNodeFlags_DefaultOpen)) return;
  const auto& sel = scene_.selection;
  if (sel.empty()) {
    ImGui::TextDisabled("Click a cage handle to select it");
  } else {
    if (sel.size() == 1) ImGui::Text("Handle %d", sel[0]);
    else ImGui::Text("%zu handles (centroid)", sel.size());
    const Eigen::Vector3d c = selection_centroid();
    float v[3] = {float(c.x()), float(c.y()), float(c.z())};
    const float speed = float(0.002 * bbox_diagonal(scene_.mesh->V));
    ImGui::SetNextItemWidth(-1);
    if (ImGui::DragFloat3("##pos", v, speed, 0, 0, "%.3f")) {
      const Eigen::Vector3d delta = Eigen::Vector3d(v[0], v[1], v[2]) - c;
      if (sel.size() == 1 && !locked(sel[0]))
        attempt([&] { execute(make_set_position(scene_, sel[0], Eigen::Vector3d(v[0], v[1], v[2])), true); });
      else if (sel.size() > 1)
        attempt([&] { execute(make_move_handles(scene_, unlocked(sel), delta), true); });
    }
    if (ImGui::IsItemDeactivated()) history_.close_merge();
    if (ImGui::Button("Frame selection")) frame_selection();
    ImGui::SameLine();
    if (ImGui::Button("Select none")) scene_.selection.clear();
  }
}

// Display: what is drawn, the heatmap's colormap, whether the deformer stack applies.
void Editor::draw_display_panel() {
  if (!ImGui::CollapsingHeader("Display", ImGuiTreeNodeFlags_DefaultOpen)) return;
  RenderStyle& st = renderer_.style();
  ImGui::Checkbox("Mesh", &st.show_mesh);
  ImGui::SameLine(panel_w_ * 0.5f);
  ImGui::Checkbox("Wireframe", &st.show_wireframe);
  ImGui::Checkbox("Cage", &st.show_cage);
  ImGui::SameLine(panel_w_ * 0.5f);
  ImGui::Checkbox("Handles", &st.show_handles);
  ImGui::Checkbox("Ground grid", &st.show_grid);
  ImGui::SameLine(panel_w_ * 0.5f);
  ImGui::Checkbox("Heatmap (W)", &show_heatmap_);
  if (renderer_.has_materials()) {
    ImGui::Checkbox("Materials", &st.show_materials);
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("The mesh's own base colours and textures; off: clay. A heatmap replaces both.");
  }
  if (show_heatmap_) {
    int cm = st.colormap == Colormap::Viridis ? 0 : 1;
    ImGui::SetNextItemWidth(-1);
    if (ImGui::Combo("##colormap", &cm, "Viridis\0Turbo\0")) {
      st.colormap = cm == 0 ? Colormap::Viridis : Colormap::Turbo;
      shown_heatmap_column_ = -2;
    }
    if (scene_.selection.empty()) ImGui::TextDisabled("Select a handle to see its weights");
  }
  if (scene_.stack) {
    const std::string label = scene_.stack_file.empty() ? std::string("Apply deformers")
                                                        : "Deformer stack: " + file_name(scene_.stack_file);
    if (ImGui::Checkbox(label.c_str(), &apply_stack_))
      positions_dirty_ = true;
  }
}

// History: undo / redo.
void Editor::draw_history_panel() {
  if (!ImGui::CollapsingHeader("History")) return;
  ImGui::TextDisabled("%zu undo / %zu redo steps", history_.undo_count(), history_.redo_count());
  ImGui::BeginDisabled(!history_.can_undo());
  if (ImGui::Button("Undo")) undo();
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(!history_.can_redo());
  if (ImGui::Button("Redo")) redo();
  ImGui::EndDisabled();
  if (history_.can_undo()) ImGui::TextDisabled("Last: %s", history_.undo_name().c_str());
}

void Editor::draw_status_bar() {
  const ImGuiIO& io = ImGui::GetIO();
  const float h = ImGui::GetFrameHeight() + 6.0f * ui_scale_;
  ImGui::SetNextWindowPos(ImVec2(0, io.DisplaySize.y - h));
  ImGui::SetNextWindowSize(ImVec2(io.DisplaySize.x, h));
  ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(10 * ui_scale_, 3 * ui_scale_));
  ImGui::PushStyleColor(ImGuiCol_WindowBg, ImVec4(0.085f, 0.09f, 0.10f, 1.0f));
  ImGui::Begin("##status", nullptr,
               ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoSavedSettings |
                   ImGuiWindowFlags_NoBringToFrontOnFocus | ImGuiWindowFlags_NoFocusOnAppearing);
  ImGui::AlignTextToFramePadding();
  if (!status_.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, status_is_error_ ? ImVec4(1.0f, 0.45f, 0.40f, 1.0f)
                                                          : ImVec4(0.75f, 0.78f, 0.82f, 1.0f));
    ImGui::TextUnformatted(status_.c_str());
    ImGui::PopStyleColor();
  }
  char right[256];
  const int mv = scene_.mesh ? scene_.mesh->num_vertices() : 0;
  const int mf = scene_.mesh ? scene_.mesh->num_faces() : 0;
  const int cv = scene_.cage_vertex_count();
  const int cf = scene_.cage ? scene_.cage->num_faces() : 0;
  const bool bound = scene_.binding_usable();
  std::snprintf(right, sizeof right, "mesh %d v / %d f   cage %d v / %d f   outside %s   bind %s   %.1f ms/frame", mv, mf,
                cv, cf, bound ? std::to_string(scene_.binding->outside_count).c_str() : "–",
                binder_.busy() ? "…" : bound ? (std::to_string(int(bind_seconds_ * 1000)) + " ms").c_str() : "–",
                frame_ms_);
  if (skin_.present())  // the skeleton is the control source: say so instead of the cage's numbers
    std::snprintf(right, sizeof right, "mesh %d v / %d f   skeleton %d bones (LBS, cage hidden)   %.1f ms/frame", mv,
                  mf, skin_.bones(), frame_ms_);
  const float w = ImGui::CalcTextSize(right).x;
  ImGui::SameLine(std::max(ImGui::GetCursorPosX() + 20.0f, io.DisplaySize.x - w - 12 * ui_scale_));
  ImGui::TextDisabled("%s", right);
  ImGui::End();
  ImGui::PopStyleColor();
  ImGui::PopStyleVar();
}

void Editor::draw_heatmap_legend() {
  if (!show_heatmap_ || shown_heatmap_column_ < 0) return;
  double lo = 0, hi = 1;
  renderer_.heatmap_range(lo, hi);
  const float s = ui_scale_;
  const ImVec2 size(260 * s, 64 * s);
  const float status_h = ImGui::GetFrameHeight() + 6.0f * s;
  // Above the timeline strip (drawn after this window; its height is last frame's).
  ImGui::SetNextWindowPos(
      ImVec2(view_x_ + 14 * s, ImGui::GetIO().DisplaySize.y - status_h - timeline_h_ - size.y - 8 * s));
  ImGui::SetNextWindowSize(size);
  ImGui::SetNextWindowBgAlpha(0.80f);
  ImGui::Begin("##legend", nullptr, ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoInputs |
                                        ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing);
  if (shown_lattice_ && shown_stack_)
    ImGui::Text("Weights of lattice point %d", shown_heatmap_column_);
  else if (skin_active() && shown_heatmap_column_ % 4 == 3 && shown_heatmap_column_ / 4 < skin_.bones())
    ImGui::Text("Weights of %s", skin_.binding->skeleton.joints[size_t(shown_heatmap_column_ / 4)].name.c_str());
  else
    ImGui::Text("Weights of handle %d", shown_heatmap_column_);
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const ImVec2 p = ImGui::GetCursorScreenPos();
  const float w = ImGui::GetContentRegionAvail().x, h = 10 * s;
  const int steps = 48;
  const Colormap map = renderer_.style().colormap;
  for (int k = 0; k < steps; ++k) {
    const glm::vec3 a = colormap(map, float(k) / steps), b = colormap(map, float(k + 1) / steps);
    dl->AddRectFilledMultiColor(ImVec2(p.x + w * k / steps, p.y), ImVec2(p.x + w * (k + 1) / steps, p.y + h),
                                ImGui::GetColorU32(ImVec4(a.r, a.g, a.b, 1)), ImGui::GetColorU32(ImVec4(b.r, b.g, b.b, 1)),
                                ImGui::GetColorU32(ImVec4(b.r, b.g, b.b, 1)), ImGui::GetColorU32(ImVec4(a.r, a.g, a.b, 1)));
  }
  ImGui::Dummy(ImVec2(w, h));
  ImGui::Text("%.3g", lo);
  char hi_text[32];
  std::snprintf(hi_text, sizeof hi_text, "%.3g", hi);
  ImGui::SameLine(w - ImGui::CalcTextSize(hi_text).x + ImGui::GetStyle().WindowPadding.x);
  ImGui::TextUnformatted(hi_text);
  ImGui::End();
}

// ---- file dialog ----

void Editor::open_file_dialog(FileAction action) {
  dialog_.requested = true;
  dialog_.action = action;
  dialog_.error.clear();
  std::error_code ec;
  const std::string base = !scene_.path.empty() ? scene_.path : scene_.mesh_file;
  dialog_.folder = base.empty() ? fs::current_path(ec).string() : fs::path(base).parent_path().string();
  switch (action) {
    case FileAction::SaveScene: dialog_.name = scene_.path.empty() ? "scene.json" : file_name(scene_.path); break;
    case FileAction::Export: dialog_.name = fs::path(scene_.mesh_file).stem().string() + "_deformed.glb"; break;
    case FileAction::ExportAnimation: dialog_.name = fs::path(scene_.mesh_file).stem().string() + "_animation.glb"; break;
    case FileAction::Screenshot: dialog_.name = "screenshot.png"; break;
    default: dialog_.name.clear(); break;
  }
}

void Editor::run_file_action(FileAction action, const std::string& path) {
  switch (action) {
    case FileAction::Open: request(GuardedAction::Open, path); break;  // asks first when modified
    case FileAction::LoadMesh: execute(make_load_mesh(scene_, path)); break;
    case FileAction::LoadCage: execute(make_load_cage(scene_, path)); break;
    case FileAction::LoadPose: execute(make_load_pose(scene_, path)); break;
    case FileAction::SaveScene: save_scene_as(path); break;
    case FileAction::Export: export_deformed(path); break;
    case FileAction::ExportAnimation: export_animation(path, dialog_.animation_format * 4); break;
    case FileAction::Screenshot: request_screenshot(path); break;
  }
}

void Editor::draw_file_dialog() {
  static const char* titles[] = {"Open scene or mesh", "Load mesh", "Load cage", "Load pose",
                                 "Save scene",         "Export deformed mesh", "Save screenshot", "Export animation"};
  const bool saving = dialog_.action == FileAction::SaveScene || dialog_.action == FileAction::Export ||
                      dialog_.action == FileAction::Screenshot || dialog_.action == FileAction::ExportAnimation;
  if (dialog_.requested) {
    ImGui::OpenPopup("File##dialog");
    dialog_.requested = false;
  }
  const ImGuiIO& io = ImGui::GetIO();
  ImGui::SetNextWindowSize(ImVec2(std::min(720 * ui_scale_, io.DisplaySize.x * 0.9f),
                                  std::min(520 * ui_scale_, io.DisplaySize.y * 0.8f)),
                           ImGuiCond_Appearing);
  ImGui::SetNextWindowPos(ImVec2(io.DisplaySize.x * 0.5f, io.DisplaySize.y * 0.5f), ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
  if (!ImGui::BeginPopupModal("File##dialog", nullptr, ImGuiWindowFlags_NoSavedSettings)) return;
  ImGui::TextUnformatted(titles[int(dialog_.action)]);
  ImGui::Separator();
  if (ImGui::Button("Up")) dialog_.folder = fs::path(dialog_.folder).parent_path().string();
  ImGui::SameLine();
  ImGui::SetNextItemWidth(-1);
  ImGui::InputText("##folder", &dialog_.folder);

  auto wanted = [&](const fs::path& p) {
    const std::string ext = lower_extension(p.string());
    switch (dialog_.action) {
      case FileAction::Open: return ext == "json" || is_mesh_extension(p.string());
      case FileAction::SaveScene: return ext == "json";
      case FileAction::Screenshot: return ext == "png";
      default: return is_mesh_extension(p.string());
    }
  };
  bool accept = false;
  const float footer = ImGui::GetFrameHeightWithSpacing() * ((dialog_.error.empty() ? 2.2f : 3.2f) +
                                                             (dialog_.action == FileAction::ExportAnimation ? 1.0f : 0.0f));
  ImGui::BeginChild("##entries", ImVec2(0, -footer), true);
  std::error_code ec;
  std::vector<fs::directory_entry> dirs, files;
  for (fs::directory_iterator it(dialog_.folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    std::error_code e2;
    if (it->is_directory(e2)) dirs.push_back(*it);
    else if (wanted(it->path())) files.push_back(*it);
  }
  if (ec) ImGui::TextDisabled("cannot list this folder: %s", ec.message().c_str());
  auto by_name = [](const fs::directory_entry& a, const fs::directory_entry& b) { return a.path().filename() < b.path().filename(); };
  std::sort(dirs.begin(), dirs.end(), by_name);
  std::sort(files.begin(), files.end(), by_name);
  for (const auto& d : dirs) {
    if (ImGui::Selectable(("[" + d.path().filename().string() + "]").c_str(), false, ImGuiSelectableFlags_AllowDoubleClick) &&
        ImGui::IsMouseDoubleClicked(0))
      dialog_.folder = d.path().string();
  }
  for (const auto& f : files) {
    const std::string name = f.path().filename().string();
    if (ImGui::Selectable(name.c_str(), name == dialog_.name, ImGuiSelectableFlags_AllowDoubleClick)) {
      dialog_.name = name;
      if (ImGui::IsMouseDoubleClicked(0)) accept = true;
    }
  }
  ImGui::EndChild();
  if (dialog_.action == FileAction::ExportAnimation) {  // skin: a cage-pose animation only (Editor::export_animation)
    ImGui::RadioButton("Morph targets", &dialog_.animation_format, 0);
    ImGui::SameLine();
    ImGui::RadioButton("Skin, 4 influences", &dialog_.animation_format, 1);
    ImGui::SameLine();
    ImGui::RadioButton("Skin, 8 influences", &dialog_.animation_format, 2);
  }
  ImGui::SetNextItemWidth(-200 * ui_scale_);
  if (ImGui::InputText("##name", &dialog_.name, ImGuiInputTextFlags_EnterReturnsTrue)) accept = true;
  ImGui::SameLine();
  if (ImGui::Button(saving ? "Save" : "Open", ImVec2(90 * ui_scale_, 0))) accept = true;
  ImGui::SameLine();
  if (ImGui::Button("Cancel", ImVec2(-1, 0)) || ImGui::IsKeyPressed(GLFW_KEY_ESCAPE)) ImGui::CloseCurrentPopup();
  if (!dialog_.error.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.45f, 0.40f, 1.0f));
    ImGui::TextWrapped("%s", dialog_.error.c_str());
    ImGui::PopStyleColor();
  }
  if (accept && !dialog_.name.empty()) {
    fs::path p(dialog_.name);
    if (p.is_relative()) p = fs::path(dialog_.folder) / p;
    std::error_code e3;
    if (fs::is_directory(p, e3)) {
      dialog_.folder = p.string();
      dialog_.name.clear();
    } else {
      try {
        run_file_action(dialog_.action, p.string());
        ImGui::CloseCurrentPopup();
      } catch (const std::exception& e) {
        dialog_.error = e.what();
        show_error(e.what());
      }
    }
  }
  ImGui::EndPopup();
}

void Editor::draw_popups() {
  const ImGuiIO& io = ImGui::GetIO();
  const ImVec2 centre(io.DisplaySize.x * 0.5f, io.DisplaySize.y * 0.5f);
  if (!modal_error_.empty() && !ImGui::IsPopupOpen("Error##modal")) ImGui::OpenPopup("Error##modal");
  ImGui::SetNextWindowPos(centre, ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
  ImGui::SetNextWindowSizeConstraints(ImVec2(360 * ui_scale_, 0), ImVec2(720 * ui_scale_, 600 * ui_scale_));
  if (ImGui::BeginPopupModal("Error##modal", nullptr, ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings)) {
    ImGui::PushTextWrapPos(680 * ui_scale_);
    ImGui::TextUnformatted(modal_error_.c_str());
    ImGui::PopTextWrapPos();
    ImGui::Spacing();
    if (ImGui::Button("OK", ImVec2(120 * ui_scale_, 0)) || ImGui::IsKeyPressed(GLFW_KEY_ENTER)) {
      modal_error_.clear();
      ImGui::CloseCurrentPopup();
    }
    ImGui::EndPopup();
  }

  if (!drop_pending_.empty() && !ImGui::IsPopupOpen("Open dropped file")) ImGui::OpenPopup("Open dropped file");
  ImGui::SetNextWindowPos(centre, ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
  if (ImGui::BeginPopupModal("Open dropped file", nullptr, ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings)) {
    ImGui::Text("%s", file_name(drop_pending_).c_str());
    ImGui::TextDisabled("Use this file as…");
    const ImVec2 b(110 * ui_scale_, 0);
    auto finish = [&](FileAction action) {
      const std::string path = drop_pending_;
      drop_pending_.clear();
      ImGui::CloseCurrentPopup();
      attempt([&] { run_file_action(action, path); }, true);
    };
    if (ImGui::Button("New mesh", b)) finish(FileAction::Open);
    ImGui::SameLine();
    if (ImGui::Button("Replace mesh", b)) finish(FileAction::LoadMesh);
    if (ImGui::Button("Cage", b)) finish(FileAction::LoadCage);
    ImGui::SameLine();
    ImGui::BeginDisabled(!scene_.has_cage());
    if (ImGui::Button("Pose", b)) finish(FileAction::LoadPose);
    ImGui::EndDisabled();
    if (ImGui::Button("Cancel", ImVec2(-1, 0))) {
      drop_pending_.clear();
      ImGui::CloseCurrentPopup();
    }
    ImGui::EndPopup();
  }

  if (offer_box_cage_ && !ImGui::IsPopupOpen("No cage")) ImGui::OpenPopup("No cage");
  ImGui::SetNextWindowPos(centre, ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
  if (ImGui::BeginPopupModal("No cage", nullptr, ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings)) {
    auto close = [&] {
      offer_box_cage_ = false;
      ImGui::CloseCurrentPopup();
    };
    ImGui::TextUnformatted("This mesh has no cage. Put one around it?");
    ImGui::Spacing();
    ImGui::TextDisabled("Box cage (quads)");
    ImGui::SetNextItemWidth(220 * ui_scale_);
    ImGui::SliderInt("subdivisions", &box_subdivisions_, 1, 8);
    const int n = box_subdivisions_;
    ImGui::TextDisabled("%d handles, %d quads", (n + 1) * (n + 1) * (n + 1) - (n - 1) * (n - 1) * (n - 1), 6 * n * n);
    if (ImGui::Button("Create box cage", ImVec2(160 * ui_scale_, 0))) {
      close();
      attempt([&] { execute(make_create_box_cage(scene_, box_subdivisions_)); });
    }
    ImGui::Spacing();
    ImGui::TextDisabled("Automatic cage (tight, triangles; preview in the Cage panel)");
    if (draw_cage_generation_options("Generate cage", 400 * ui_scale_)) {
      close();
      attempt([&] { start_cage_generation(cage_options_); });
    }
    ImGui::Separator();
    if (ImGui::Button("Load a cage…", ImVec2(130 * ui_scale_, 0))) {
      close();
      open_file_dialog(FileAction::LoadCage);
    }
    ImGui::SameLine();
    if (ImGui::Button("Not now", ImVec2(100 * ui_scale_, 0))) close();
    ImGui::EndPopup();
  }
  draw_document_prompts();
}

}  // namespace cw::app
