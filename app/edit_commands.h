#pragma once
// Every edit the editor makes to the Scene is an EditCommand pushed onto one History, so undo/redo
// is a single mechanism for the UI, the keyboard shortcuts and scripts. A command is built with
// everything it needs (files are read when it is made, not when it runs), so apply/revert cannot
// fail and a failed load leaves the scene and the history untouched.
// Continuous edits (a drag, a DragFloat3) are mergeable: while the history's merge window is open,
// a command that merges into the top entry extends it instead of adding a new one; close_merge()
// (mouse release, item deactivated) ends the window, so one drag is one undo step.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "core/geometry/box_cage.h"
#include "core/scene/scene.h"

namespace cw::app {

class EditCommand {
 public:
  virtual ~EditCommand() = default;
  virtual std::string name() const = 0;  // shown in Edit menu: "Undo Move 3 handles"
  virtual void apply(Scene& scene) = 0;   // do / redo
  virtual void revert(Scene& scene) = 0;  // undo
  // `next` has already been applied; absorb it so that revert() undoes both. false = cannot merge.
  virtual bool merge(const EditCommand& /*next*/) { return false; }
};

class History {
 public:
  // Applies the command and records it; clears the redo list. Merges into the top entry when the
  // merge window is open and the top entry accepts it. Opens the merge window when `mergeable`.
  void execute(std::unique_ptr<EditCommand> command, Scene& scene, bool mergeable = false);
  bool undo(Scene& scene);  // false when there is nothing to undo
  bool redo(Scene& scene);
  void close_merge() { merge_open_ = false; }
  void clear();

  bool can_undo() const { return !done_.empty(); }
  bool can_redo() const { return !undone_.empty(); }
  std::string undo_name() const { return can_undo() ? done_.back()->name() : ""; }
  std::string redo_name() const { return can_redo() ? undone_.back()->name() : ""; }
  size_t undo_count() const { return done_.size(); }
  size_t redo_count() const { return undone_.size(); }
  // Bumped by every execute/undo/redo; the editor compares it to know the scene changed.
  unsigned long revision() const { return revision_; }
  // Names the document state the history is at: every execute (and merge) makes a new state, undo and
  // redo return to earlier ones. Equal values mean equal documents, so "modified since saved" is
  // state() != the state at the save (undo back to it = clean).
  unsigned long state() const { return done_ids_.empty() ? base_state_ : done_ids_.back(); }

 private:
  std::vector<std::unique_ptr<EditCommand>> done_;
  std::vector<std::unique_ptr<EditCommand>> undone_;
  std::vector<unsigned long> done_ids_, undone_ids_;  // the state after each command
  unsigned long base_state_ = 0;                      // the state below the oldest kept command
  unsigned long next_state_ = 1;
  bool merge_open_ = false;
  unsigned long revision_ = 0;
  size_t max_entries_ = 512;
};

// ---- the editor's commands -------------------------------------------------------------------
// Posed positions of some cage vertices go from `before` to `after` (rows match `indices`).
// Used for dragging handles, numeric edits, transforms and reset ("move", "set", "rotate", "scale",
// "reset" name the step). Merges with a command of the same `kind` on
// the same indices (a drag updates `after`, keeps the first `before`).
std::unique_ptr<EditCommand> make_set_cage_positions(const Scene& scene, std::vector<int> indices,
                                                     const Eigen::MatrixXd& after, const std::string& kind);
// Translate the given handles by `delta` (world units). Mergeable ("move").
std::unique_ptr<EditCommand> make_move_handles(const Scene& scene, const std::vector<int>& indices,
                                               const Eigen::Vector3d& delta);
// One handle to an absolute position. Mergeable ("set").
std::unique_ptr<EditCommand> make_set_position(const Scene& scene, int index, const Eigen::Vector3d& position);
// Every handle back to the rest cage.
std::unique_ptr<EditCommand> make_reset_pose(const Scene& scene);

std::unique_ptr<EditCommand> make_set_method(const Scene& scene, CoordMethod method);
std::unique_ptr<EditCommand> make_set_bind_options(const Scene& scene, const BindOptions& options);

// Replaces the cage (rest and posed = rest). `cage_file` "" for a generated cage.
std::unique_ptr<EditCommand> make_replace_cage(const Scene& scene, std::shared_ptr<const Mesh> cage,
                                               const std::string& cage_file, const std::string& name);
// Box cage around the current mesh (closed, outward quads).
std::unique_ptr<EditCommand> make_create_box_cage(const Scene& scene, int subdivisions, double padding = 0.05);
// Loads a cage file now (throws cw::Error on a bad file) and returns the command that installs it.
std::unique_ptr<EditCommand> make_load_cage(const Scene& scene, const std::string& path);
// Loads a pose file now (vertex count checked) and returns the command that poses the cage with it.
std::unique_ptr<EditCommand> make_load_pose(const Scene& scene, const std::string& path);
// Loads a mesh file now and returns the command that swaps it in (the cage is kept).
std::unique_ptr<EditCommand> make_load_mesh(const Scene& scene, const std::string& path);

// Replaces the deformer stack (twist/taper/bend, picks, lattices: app/editor_deformers.h builds the
// new stack). The stack is then owned by the scene (saved inline), so stack_file is cleared. Merges
// with the next command of the same non-empty `kind` (a slider drag, a pull, a lattice point drag).
std::unique_ptr<EditCommand> make_set_stack(const Scene& scene, std::shared_ptr<const DeformerStack> stack,
                                            const std::string& name, const std::string& kind = "");

// Replaces the timeline's keys (cage pose track and stack parameter tracks); time/fps/loop untouched.
std::unique_ptr<EditCommand> make_set_keys(const Scene& scene, KeyframeTrack pose,
                                           std::map<std::string, KeyframeTrack> params, const std::string& name);

}  // namespace cw::app
