#pragma once
// The interactive editor: a GLFW window (render/context.h), the shared Renderer, Dear ImGui panels
// and the Scene/History model. Panels are thin: they read the Scene and turn user actions into
// EditCommands. Scripts (app/script.h) drive the same actions between real frames.
#include <Eigen/Core>
#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/autosave.h"
#include "app/cage_generator_job.h"
#include "app/document_state.h"
#include "app/edit_commands.h"
#include "app/editor_binder.h"
#include "app/editor_skin.h"
#include "app/recovery_files.h"
#include "app/script.h"
#include "core/io/mesh_materials.h"
#include "app/tools/viewport_tool.h"
#include "app/transform/transform.h"
#include "app/transform/transform_convert.h"
#include "core/scene/scene.h"
#include "render/camera.h"
#include "render/context.h"
#include "render/renderer.h"

namespace cw::app {

class Editor {
 public:
  Editor(WindowContext& window, Renderer& renderer, float ui_scale);
  ~Editor();

  // Replaces the document (history cleared). The camera frames the scene unless it has one.
  void open_document(Scene scene);
  // One frame: events already polled; builds the UI, handles input, draws, swaps.
  void frame();
  bool wants_quit() const { return quit_; }
  // True while something changes on its own (a bind or cage generation in progress, a drag): keep drawing frames.
  bool animating() const {
    return binder_.pending() || cage_job_.pending() || drag_ != Drag::None || playing_ || transform_;
  }

  // Scripted mode: runs `commands` one per frame (waiting for binds), then returns the exit code.
  int run_script(const std::vector<ScriptCommand>& commands, const std::string& script_path);

  // ---- no lost work (app/editor_document.cpp) ----
  // Quit, New (the bundled default scene, untitled) and Open (a path, or the file dialog) ask Save /
  // Discard / Cancel first while the document is modified (DocumentState: follows the undo history).
  enum class GuardedAction { Quit, New, Open };
  void request(GuardedAction action, const std::string& path = "");
  enum class PromptAnswer { Save, Discard, Cancel };
  void answer_prompt(PromptAnswer answer);  // throws cw::Error when no prompt is open or saving fails
  // The window's close button: the window stays open (glfwSetWindowShouldClose(false)) until answered.
  void on_window_close();
  // Starts this process's recovery session (app/recovery_files.h) in the recovery folder and looks for
  // a crashed one to offer; autosave after `autosave_delay` idle seconds (0 = off). Never throws: a
  // folder that cannot be used turns autosave off with a status message.
  void start_recovery(double autosave_delay);
  // The window title and the autosave, every frame and every idle wake-up of the main loop.
  void document_tick();
  // The crashed session on offer becomes the document (modified, saved back to its own file); our own
  // recovery file is written before the old one is removed. Throws cw::Error when there is none.
  void restore_crashed_session();
  void discard_crashed_session();

  // Files dropped on the window (GLFW drop callback) are queued and handled next frame.
  void queue_dropped_file(const std::string& path) { dropped_.push_back(path); }
  // Mouse buttons as GLFW reports them (button callback; moves while a button is held), queued with
  // the cursor position of the moment: Dear ImGui 1.86 polls once per frame, so a press would be
  // picked where the cursor is at the next frame and a press, move and release within one slow frame
  // would be lost. The next frame handles every queued event in order.
  struct MouseEvent {
    enum class Kind { Press, Move, Release } kind = Kind::Move;
    int button = 0;  // 0 left, 1 right, 2 middle
    bool shift = false, ctrl = false, alt = false;
    glm::vec2 position{0};  // window pixels
  };
  void queue_mouse_event(const MouseEvent& event) { mouse_events_.push_back(event); }

  // ---- actions (UI, keyboard and scripts use these; they throw cw::Error) ----
  void execute(std::unique_ptr<EditCommand> command, bool mergeable = false);
  void undo();
  void redo();
  void open_path(const std::string& path);  // .json scene, or a mesh as a new document
  void export_deformed(const std::string& path);
  // The timeline as an animated glTF (.glb/.gltf): the mesh exactly as shown at every frame from 0 to
  // the last key at the timeline's fps, as morph targets (core/animation/gltf_animation_export), or,
  // with influences 4 or 8 and an animation of the cage pose alone, as a skin with one joint per cage
  // vertex and fitted weights (core/animation/cage_skin). The scene is sampled on a copy, so the
  // current time and pose stay as they are.
  void export_animation(const std::string& path, int influences = 0);
  void save_scene_as(const std::string& path);
  // Captured at the end of the next frame (so a closing dialog is not in the picture).
  void request_screenshot(const std::string& path) { screenshot_request_ = path; }
  void select(const std::vector<int>& indices, bool add);
  void select_box(float x0, float y0, float x1, float y1, bool add);  // window pixels
  int pick_handle(float x, float y) const;                              // window pixels, -1 = none
  void click(float x, float y, bool shift);
  void drag_screen(float dx, float dy);  // selection in the view plane, window pixels
  void frame_all();
  void frame_selection();
  void set_heatmap(bool on) { show_heatmap_ = on; }

  // ---- automatic cages (app/editor_cage.cpp): generated off the UI thread, previewed, then accepted ----
  // Starts cw::generate_cage for the current mesh (a running generation is cancelled). When it is
  // done, the cage is shown as a preview (not the scene's cage) until accepted or discarded; a failure
  // becomes the status message and leaves the scene as it was.
  void start_cage_generation(const CageGenerationOptions& options);
  void cancel_cage_generation() { cage_job_.cancel(); }
  // The previewed cage becomes the rest cage, the pose reset to it (like a box cage): one undo step.
  void accept_generated_cage();
  void discard_generated_cage();

  // ---- deformer stack, pick-and-pull, lattices (app/editor_deformers.h builds the new stacks) ----
  // Installs a new stack through the History (`kind` non-empty + mergeable: one undo step per drag).
  void execute_stack(std::shared_ptr<const DeformerStack> stack, const std::string& name,
                     const std::string& kind = "", bool mergeable = false);
  // Front-most mesh vertex under a window pixel: CPU ray cast against the deformed mesh as shown
  // (nearest corner of the hit face); -1 = none.
  int pick_mesh_vertex(float x, float y) const;
  // Pick-and-pull: `pick` chooses the vertex; `pull` adds a pick entry (vertex, n, k, delta) to the
  // stack or, while a pull drag is live, replaces that entry's delta (merged into one undo step).
  void pick_vertex(int vertex);
  void pull(const Eigen::Vector3d& delta, bool continuing);
  void set_falloff(int rings, double exponent);
  // Lattice point `point` of stack entry `entry` by `delta` (mergeable "lattice-point" steps).
  void move_lattice_point(int entry, int point, const Eigen::Vector3d& delta, bool mergeable);

  // ---- timeline (keys are EditCommands; the current time and playback are view state) ----
  void set_time(double t);        // evaluates the keyed pose / parameters at t
  void key_pose(double t);        // key the current cage pose at t
  void key_param(int entry, const std::string& field, double t);  // key a stack parameter's value
  void delete_keys_at(double t);  // every track's key at t
  void set_playing(bool playing);

  // ---- skinning: a bone chain that replaces the cage as the control source (app/editor_skin.h) ----
  void create_bone_chain(const BoneChainParams& chain);  // also re-binds an existing chain
  void remove_skeleton();
  int pick_joint(float x, float y) const;  // window pixels, -1 = none
  void select_joint(int joint);           // -1 = none
  void set_joint_rotation(int joint, const Eigen::Vector4d& axis_angle, bool mergeable);
  // As a mouse would: press on joint `joint`, move to where its bone tip is drawn plus (dx, dy) pixels
  // in a few steps, release (one undo step). The joint turns about the view axis so the tip follows.
  void drag_joint(int joint, float dx, float dy);
  void reset_skeleton_pose();
  const SkinState& skin() const { return skin_; }

  // ---- transforms of the active tool's points (app/editor_transform.cpp, app/transform/) ----
  // G / R / S: a modal transform of the selected handles (Cage tool) or lattice / polyline point
  // (Points tool) about the pivot, with soft selection and mirror; confirm = one undo step, cancel
  // restores the points exactly. Throws when there is nothing to transform.
  void begin_transform(TransformKind kind);
  void confirm_transform();
  void cancel_transform();
  bool transforming() const { return transform_ != nullptr; }
  TransformSession* transform_session() { return transform_.get(); }
  void update_transform_mouse(const glm::vec2& mouse);  // window pixels
  // Scripts and panels: the same transform applied at once (one undo step); verb move|rotate|scale.
  void transform_selection(const AffineMap& map, const std::string& verb);
  Eigen::Vector3d transform_pivot() const;  // the selection's centroid, or the active (last selected) point
  void set_soft_selection(bool on, int rings, double k);
  void set_mirror(int axis);  // 0..2, -1 = off
  int mirror_partner_count() const;
  // Cage handle selection by the cage's polygon edges.
  void select_linked();
  void grow_selection();
  void shrink_selection();
  void invert_selection();
  void select_face_at(float x, float y, bool add);  // the front-most cage face under a window pixel
  // Locked handles keep their positions through every drag and transform (soft selection and mirror
  // included); view state like the selection.
  void lock_selection();
  void unlock_all() { locked_.clear(); }
  bool locked(int handle) const { return handle >= 0 && size_t(handle) < locked_.size() && locked_[size_t(handle)]; }
  std::vector<int> unlocked(const std::vector<int>& handles) const;
  // Hidden handles (H / Alt+H) are not drawn, picked, hovered or selected, and stay put like locked
  // ones, yet still deform the mesh at their positions; view state of the current cage, not saved
  // (like the locks). Unhiding selects the handles it brings back, as Blender does.
  void hide_selection();
  void unhide_all();
  bool hidden(int handle) const {
    return hidden_cage_ == scene_.cage && handle >= 0 && size_t(handle) < hidden_.size() && hidden_[size_t(handle)];
  }
  std::vector<int> hidden_handles() const;

  // ---- comparison view / 2D view ----
  // Side-by-side panels with one synchronised camera: "original" (the rest mesh and cage) and/or
  // coordinate methods on the same posed cage (bound off-thread on first use). Empty = off.
  void set_comparison(bool original, const std::vector<CoordMethod>& methods);
  // 2D mode for planar meshes and cages: the camera looks down -z with a 1-degree field of view
  // (orthographic to within 1e-4 of the view size), orbiting is replaced by panning.
  void set_view_2d(bool on);

 private:
  // per-frame pieces
  void sync_binding();
  void sync_renderer();
  // sync_renderer's steps (app/editor.cpp)
  void sync_mesh_and_cage();
  void show_scene_mesh();  // renderer_.set_mesh + the mesh's materials
  void leave_comparison();
  bool sync_stack_state();
  void upload_stack_deformation();
  void upload_cage_binding();
  void sync_heatmap(bool usable, bool use_stack, bool skinned);
  void layout();
  void handle_viewport_input();
  void handle_shortcuts();
  void handle_drops();
  void draw_ui();
  void draw_menu_bar();
  void draw_inspector();
  // the inspector's panels, top to bottom (app/editor_ui.cpp)
  void draw_scene_panel();
  void draw_cage_panel();
  // "Generate cage" in the Cage panel: options, progress + Cancel, preview report + Accept / Discard.
  void draw_cage_generation();
  bool draw_cage_generation_options(const char* button, float width);  // shared with the No-cage dialog; true = start
  void draw_cage_preview_label();                         // over the view while a preview is shown
  void draw_coordinates_panel();
  void draw_selection_panel();
  void draw_display_panel();
  void draw_history_panel();
  void draw_status_bar();
  void draw_heatmap_legend();
  void draw_deformer_panel();
  void draw_add_deformer_buttons();                                                   // in draw_deformer_panel
  void draw_deformer_params(int i, const nlohmann::json& e, const std::string& type);  // of stack entry i
  void draw_pick_panel();  // the Tools section: the tool choice and the active tool's panel
  void draw_skin_panel();
  void draw_skin_overlay();
  void draw_timeline();
  void draw_comparison_labels();
  void draw_comparison(float sx, float sy);
  struct ComparePanel {
    std::string label;
    bool original = false;
    CoordMethod method = CoordMethod::MeanValue;
  };
  std::vector<ComparePanel> compare_panels() const;
  void advance_playback(double seconds);
  bool timeline_has_keys() const;  // cage pose, parameter or skeleton keys
  double timeline_end() const;     // latest key of any of them
  // The skeleton drives the mesh (bound to the current mesh; sync_skin re-binds after a mesh change).
  bool skin_active() const { return skin_.present() && skin_.binding->mesh == scene_.mesh; }
  void sync_skin();
  bool begin_joint_drag(const glm::vec2& mouse);  // left press in the Skin tool
  void update_joint_drag(const glm::vec2& mouse);  // window pixels
  // Lattice of stack entry `entry` (editor-placed, "fit": "box") and its posed points; false if none.
  bool lattice_points(int entry, Eigen::MatrixXd& points, std::array<int, 3>& dims) const;
  int pick_lattice_point(float x, float y) const;
  void run_deformer_script_command(const ScriptCommand& c);  // add-deformer, set-param, pick, ...
  // run_script's other verbs by theme; each returns false for a verb that is not its own
  bool run_scene_script_command(const ScriptCommand& c);     // select, drag, undo, method, open, ...
  bool run_view_script_command(const ScriptCommand& c);      // camera, heatmap, compare, export, ...
  bool run_skin_script_command(const ScriptCommand& c);      // app/editor_skin_ui.cpp
  bool run_timeline_script_command(const ScriptCommand& c);  // app/editor_timeline.cpp
  bool run_cage_script_command(const ScriptCommand& c);      // generate-cage (app/editor_cage.cpp)
  bool run_document_script_command(const ScriptCommand& c);  // autosave, restore, prompts (app/editor_document.cpp)
  bool run_transform_script_command(const ScriptCommand& c);  // rotate, scale, soft-select, ... (app/editor_transform.cpp)
  static bool allowed_during_transform(const std::string& verb);
  void sync_cage_generation();  // per frame: takes the finished generation's result
  // A generated cage for the current mesh is on screen instead of the scene's (handles not pickable).
  bool previewing_cage() const {
    return cage_preview_ && cage_preview_->mesh == scene_.mesh && !skin_.present() && !comparing();
  }
  glm::vec2 handle_press_point(int i) const;
  void drag_handle_frames(int i, glm::vec2 by, int frames);
  void settle_frames(int frames);  // renders frames until no bind is pending (at least `frames`)
  Eigen::VectorXd falloff_values() const;  // the pending pick's falloff per vertex
  void draw_file_dialog();
  void draw_popups();
  void draw_document_prompts();  // unsaved changes, crash recovery (app/editor_document.cpp)
  void draw_autosave_setting();  // in the File menu
  void perform(GuardedAction action, const std::string& path);
  void write_recovery();
  // The document as a file would hold it: the camera as shown, the skeleton in "animation".
  Scene document_snapshot() const;
  void capture_screenshot(int fb_width, int fb_height);

  // helpers
  Eigen::MatrixXd current_positions() const;  // deformed mesh as shown (cage W*C, then the stack)
  // The same for another scene state (export_animation samples copies of scene_ and skin_).
  Eigen::MatrixXd positions_of(const Scene& scene, const SkinState& skin) const;
  // What the deformer stack receives: the skinned mesh while a skeleton drives it, else cage W*C.
  Eigen::MatrixXd stack_input_of(const Scene& scene, const SkinState& skin) const;
  glm::vec2 to_view(float x, float y) const { return {x - view_x_, y - view_y_}; }
  bool in_view(float x, float y) const;
  Eigen::Vector3d selection_centroid() const;
  // World point on the plane through `anchor` facing the camera under view pixel p.
  std::optional<Eigen::Vector3d> view_plane_point(const glm::vec2& p, const Eigen::Vector3d& anchor) const;
  void show_info(const std::string& message);
  void show_error(const std::string& message, bool modal = false);
  // Runs an action; a failure becomes the status message (and a modal when asked), never a crash.
  void attempt(const std::function<void()>& action, bool modal = false);

  WindowContext& window_;
  Renderer& renderer_;
  float ui_scale_ = 1.0f;
  Camera camera_;
  Scene scene_;
  History history_;
  BackgroundBinder binder_;

  // binding
  BindInputs requested_;
  bool have_request_ = false;
  std::string bind_error_;
  double bind_seconds_ = 0.0;

  // what the renderer currently holds
  std::shared_ptr<const Mesh> shown_mesh_, shown_cage_;
  std::shared_ptr<const Mesh> materials_mesh_;  // the mesh materials_ was read from
  MeshMaterials materials_;
  std::shared_ptr<const CageBinding> shown_binding_;
  Eigen::MatrixXd shown_pose_;
  double shown_poisson_ratio_ = kDefaultPoissonRatio;  // Somigliana nu of the uploaded controls
  bool shown_stack_ = false;
  std::shared_ptr<const DeformerStack> shown_stack_ptr_;
  std::string shown_falloff_key_;
  int shown_heatmap_column_ = -2;
  std::vector<int> shown_selection_;
  bool positions_dirty_ = true;

  // GPU weights of the cage binding. Fast: the GPU draws B + W_M (C_M - C0_M), B = W C0 computed on
  // the CPU from W whenever no handle drag is live (so every still frame shows W C exactly, and W is
  // held once, on the CPU), W_M the columns of the controls a drag moves, each weight kept where it is
  // among its vertex's 16 largest (errs only by the dropped part of those columns times C - C0).
  // Auto: fast for dense W of more than exact_gpu_weight_limit() weights: 1M on a software
  // rasteriser (llvmpipe runs the deform pass on one CPU thread; a handle drag re-deforms only the
  // vertices its column reaches), 32M on a GPU (where only memory matters).
 public:
  enum class GpuWeights { Auto, Exact, Fast };
  long long exact_gpu_weight_limit() const;
  static constexpr int kDragTopK = 16;
 private:
  GpuWeights gpu_weights_mode_ = GpuWeights::Auto;
  bool drag_fast_ = false;                         // the GPU holds drag weights, not W
  Eigen::VectorXf drag_floor_;                     // per vertex: its 16th largest |w| (W.row_kth_magnitudes)
  std::shared_ptr<const CageBinding> drag_floor_for_;
  std::vector<Eigen::Index> drag_columns_;         // M, sorted: the controls whose columns the GPU holds
  bool drag_columns_started_ = false;              // a live drag has chosen its columns
  Eigen::MatrixXd base_controls_, base_positions_; // C0 and B = W C0
  void upload_drag_weights(const CageBinding& binding, const Eigen::MatrixXd& C);
  bool fast_gpu_weights(const CageBinding& binding) const;

  // view / UI state
  float view_x_ = 0, view_y_ = 0, view_w_ = 1, view_h_ = 1;  // 3D viewport in window pixels
  float panel_w_ = 360;
  bool show_heatmap_ = false;
  bool apply_stack_ = true;
  int box_subdivisions_ = 2;
  int hovered_ = -1;
  bool quit_ = false;
  bool scripted_ = false;  // no modal offers while a script drives the editor
  bool offer_box_cage_ = false;

  // automatic cages
  CageGeneratorJob cage_job_;
  CageGenerationOptions cage_options_;                     // the panel's parameters (view state)
  std::optional<CageGeneratorJob::Result> cage_preview_;  // generated, not accepted yet
  std::string cage_error_;                                 // why the last generation failed
  bool frame_pending_ = false;
  std::vector<std::string> dropped_;
  std::string drop_pending_;  // a mesh file waiting for "open as mesh / cage / pose"
  std::string screenshot_request_, screenshot_path_;
  std::string screenshot_error_;
  std::string status_;
  bool status_is_error_ = false;
  std::string modal_error_;
  double frame_ms_ = 0.0;
  double last_frame_ms_ = 0.0;

  // no lost work
  DocumentState document_;
  AutosaveSchedule autosave_;
  std::unique_ptr<RecoverySession> recovery_;  // null: autosave off (no usable folder)
  std::unique_ptr<CrashedSession> crashed_;    // on offer for restoring
  std::string recovery_folder_, autosave_error_, shown_title_;
  struct PendingAction {
    GuardedAction action;
    std::string path;
  };
  std::optional<PendingAction> prompt_;     // waiting for Save / Discard / Cancel
  std::optional<PendingAction> save_then_;  // after the Save dialog of an untitled document

  // comparison / 2D view
  bool compare_original_ = false;
  std::vector<CoordMethod> compare_methods_;
  bool compare_shown_ = false;  // the renderer holds comparison positions (identity W)
  std::map<int, std::shared_future<std::shared_ptr<const CageBinding>>> compare_bindings_;
  std::shared_ptr<const Mesh> compare_mesh_, compare_cage_;
  bool view_2d_ = false;
  bool comparing() const { return compare_original_ || !compare_methods_.empty(); }

  // timeline
  bool playing_ = false;
  std::chrono::steady_clock::time_point last_tick_{};
  float timeline_h_ = 0.0f;  // height of the timeline strip at the bottom of the view

  // skinning
  SkinState skin_;                 // edited only through make_set_skin commands
  BoneChainParams chain_ui_;       // the Skin panel's chain parameters before "Create"
  int joint_ = -1;                 // selected joint (view state, like the handle selection)
  // The Euler field's last triple (display hint, not state): the pose's triple nearest to it is shown.
  Eigen::Vector3d joint_euler_hint_ = Eigen::Vector3d::Zero();
  int joint_euler_hint_for_ = -1;
  int hovered_joint_ = -1;
  Eigen::MatrixXd joint_drag_pose_;  // pose at the start of a joint drag
  glm::vec2 joint_drag_dir_{1, 0};   // joint -> tip on screen at the start of the drag
  bool joint_drag_started_ = false;
  std::shared_ptr<const SkinBinding> shown_skin_, seen_skin_;
  std::shared_ptr<const LatticeBinding> shown_lattice_;  // W of the stack's lattice tail on the GPU
  Eigen::MatrixXd shown_skin_pose_;

  // pick-and-pull / lattice editing
  enum class Tool { Cage, Pull, Lattice, Skin };
  Tool tool_ = Tool::Cage;
  int pick_vertex_ = -1;       // vertex the next pull starts from
  int pick_rings_ = 4;         // n
  float pick_exponent_ = 1.0f; // k
  bool pick_euclidean_ = false;
  float pick_radius_ = 0.0f;   // Euclidean mode; 0 = 10% of the mesh diagonal
  int pull_entry_ = -1;        // stack entry of the live pull, -1 = none
  Eigen::Vector3d pull_total_ = Eigen::Vector3d::Zero();
  int lattice_entry_ = -1;     // stack entry whose points are shown/dragged
  int lattice_point_ = -1;     // selected lattice point

  // The viewport tools (app/tools/), one per Tool, and box select; a left drag goes to one of them.
  friend class CageHandlesTool;
  friend class PickPullTool;
  friend class PointsTool;
  friend class SkinJointsTool;
  friend class BoxSelectTool;
  std::map<Tool, std::unique_ptr<ViewportTool>> tools_;
  // transforms (app/editor_transform.cpp)
  std::unique_ptr<PointConverter> transform_converter() const;  // the active tool's kind of point
  std::vector<int> transform_indices() const;                     // its selected points
  Eigen::VectorXd transform_weights(const PointConverter& kind, const std::vector<int>& selection) const;
  MirrorPairs mirror_pairs(const PointConverter& kind) const;
  void handle_transform_input();  // while transforming: mouse, keys, wheel
  void draw_transform_overlay();  // the gizmo and the soft selection's weights
  void draw_transform_panel();    // in the Cage and Points tools' panels
  std::array<glm::vec2, 3> gizmo_tips(const Eigen::Vector3d& pivot, std::array<bool, 3>& front) const;
  int gizmo_axis_at(const glm::vec2& mouse) const;  // the gizmo axis tip under a window pixel, -1 none
  void begin_gizmo_drag(int axis);                  // a constrained grab, confirmed on release
  std::unique_ptr<TransformSession> transform_;
  std::unique_ptr<PointConverter> transform_kind_;
  std::string transform_verb_;
  Eigen::MatrixXd transform_saved_pose_;               // the scene as it was: restored bit for bit on cancel
  std::shared_ptr<const DeformerStack> transform_saved_stack_;
  glm::vec2 transform_mouse_start_{0};
  bool transform_from_drag_ = false;                   // started by a gizmo drag: confirmed on release
  glm::vec2 script_mouse_offset_{0};                   // transform-mouse: the mouse from where it started
  struct SoftSelection {
    bool on = false;
    int rings = 2;       // n
    double k = 1.0;
    bool euclidean = false;
    double radius = 0.0;  // Euclidean mode; 0 = 20% of the points' diagonal
  } soft_;
  int mirror_axis_ = -1;
  std::vector<char> locked_;  // per cage handle
  std::vector<char> hidden_;  // per handle of hidden_cage_ (another cage: none hidden)
  std::shared_ptr<const Mesh> hidden_cage_;
  bool pivot_active_ = false;  // pivot = the last selected point instead of the centroid
  std::unique_ptr<ViewportTool> box_tool_;
  ViewportTool* tool_dragging_ = nullptr;  // set while drag_ == Drag::Tool
  bool dragging_tool(Tool tool) const { return drag_ == Drag::Tool && tool_dragging_ == tools_.at(tool).get(); }
  void end_tool_drag();  // cancels a live tool drag (new document)

  enum class Drag { None, Orbit, Pan, Tool };
  Drag drag_ = Drag::None;
  int drag_button_ = 0;
  std::vector<MouseEvent> mouse_events_;  // since the last frame
  void viewport_press(const MouseEvent& press);  // handle_viewport_input's steps
  void viewport_motion(const glm::vec2& mouse, const MouseEvent* release, float wheel = 0.0f);
  glm::vec2 press_pos_{0}, last_mouse_{0};
  bool drag_moved_ = false;

  // file dialog
  enum class FileAction { Open, LoadMesh, LoadCage, LoadPose, SaveScene, Export, Screenshot, ExportAnimation };
  struct FileDialog {
    bool requested = false;
    FileAction action = FileAction::Open;
    std::string folder;
    std::string name;
    std::string error;
    int animation_format = 0;  // Export animation: 0 morph targets, 1 skin (4 influences), 2 skin (8)
  } dialog_;
  void open_file_dialog(FileAction action);
  void run_file_action(FileAction action, const std::string& path);
};

// Parses `cagewarp [SCENE.json | MESH [--cage CAGE]] [--script FILE] [--size WxH] [--autosave SECONDS]`
// and runs the editor.
int run_editor_main(int argc, char** argv);

}  // namespace cw::app
