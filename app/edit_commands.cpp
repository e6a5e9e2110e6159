#include "app/edit_commands.h"

#include <filesystem>

#include "core/base/error.h"
#include "core/io/mesh_io.h"

namespace cw::app {

// ---- History ----

void History::execute(std::unique_ptr<EditCommand> command, Scene& scene, bool mergeable) {
  if (!command) return;
  command->apply(scene);
  undone_.clear();
  undone_ids_.clear();
  ++revision_;
  if (mergeable && merge_open_ && !done_.empty() && done_.back()->merge(*command)) {
    done_ids_.back() = next_state_++;
    return;
  }
  done_.push_back(std::move(command));
  done_ids_.push_back(next_state_++);
  if (done_.size() > max_entries_) {
    done_.erase(done_.begin());
    base_state_ = done_ids_.front();
    done_ids_.erase(done_ids_.begin());
  }
  merge_open_ = mergeable;
}

bool History::undo(Scene& scene) {
  merge_open_ = false;
  if (done_.empty()) return false;
  done_.back()->revert(scene);
  undone_.push_back(std::move(done_.back()));
  done_.pop_back();
  undone_ids_.push_back(done_ids_.back());
  done_ids_.pop_back();
  ++revision_;
  return true;
}

bool History::redo(Scene& scene) {
  merge_open_ = false;
  if (undone_.empty()) return false;
  undone_.back()->apply(scene);
  done_.push_back(std::move(undone_.back()));
  undone_.pop_back();
  done_ids_.push_back(undone_ids_.back());
  undone_ids_.pop_back();
  ++revision_;
  return true;
}

void History::clear() {
  done_.clear();
  undone_.clear();
  done_ids_.clear();
  undone_ids_.clear();
  base_state_ = next_state_++;  // a new document: no state of the old one matches it
  merge_open_ = false;
  ++revision_;
}

// ---- commands ----

namespace {

std::string plural(size_t n, const char* word) {
  return std::to_string(n) + " " + word + (n == 1 ? "" : "s");
}

class SetCagePositions : public EditCommand {
 public:
  SetCagePositions(std::vector<int> indices, Eigen::MatrixXd before, Eigen::MatrixXd after, std::string kind)
      : indices_(std::move(indices)), before_(std::move(before)), after_(std::move(after)), kind_(std::move(kind)) {}

  std::string name() const override {
    if (kind_ == "reset") return "Reset pose";
    if (kind_ == "set") return "Set position of " + plural(indices_.size(), "handle");
    if (kind_ == "rotate") return "Rotate " + plural(indices_.size(), "handle");
    if (kind_ == "scale") return "Scale " + plural(indices_.size(), "handle");
    return "Move " + plural(indices_.size(), "handle");
  }
  void apply(Scene& scene) override { write(scene, after_); }
  void revert(Scene& scene) override { write(scene, before_); }
  bool merge(const EditCommand& next) override {
    auto* other = dynamic_cast<const SetCagePositions*>(&next);
    if (!other || other->kind_ != kind_ || other->indices_ != indices_ || kind_ == "reset") return false;
    after_ = other->after_;
    return true;
  }

 private:
  void write(Scene& scene, const Eigen::MatrixXd& rows) const {
    for (size_t k = 0; k < indices_.size(); ++k)
      if (indices_[k] < scene.posed_cage.rows())
        scene.posed_cage.row(indices_[k]) = rows.row(static_cast<Eigen::Index>(k));
  }
  std::vector<int> indices_;
  Eigen::MatrixXd before_, after_;
  std::string kind_;
};

class SetMethod : public EditCommand {
 public:
  SetMethod(CoordMethod before, CoordMethod after) : before_(before), after_(after) {}
  std::string name() const override { return "Coordinates: " + coord_method_name(after_); }
  void apply(Scene& scene) override { scene.method = after_; }
  void revert(Scene& scene) override { scene.method = before_; }

 private:
  CoordMethod before_, after_;
};

class SetBindOptions : public EditCommand {
 public:
  SetBindOptions(BindOptions before, BindOptions after) : before_(std::move(before)), after_(std::move(after)) {}
  std::string name() const override { return "Bind options"; }
  void apply(Scene& scene) override { scene.bind_options = after_; }
  void revert(Scene& scene) override { scene.bind_options = before_; }
  bool merge(const EditCommand& next) override {  // dragging a slider is one step
    auto* other = dynamic_cast<const SetBindOptions*>(&next);
    if (!other) return false;
    after_ = other->after_;
    return true;
  }

 private:
  BindOptions before_, after_;
};

struct CageState {
  std::shared_ptr<const Mesh> cage;
  std::string cage_file;
  Eigen::MatrixXd posed;
};

class ReplaceCage : public EditCommand {
 public:
  ReplaceCage(CageState before, CageState after, std::string name)
      : before_(std::move(before)), after_(std::move(after)), name_(std::move(name)) {}
  std::string name() const override { return name_; }
  void apply(Scene& scene) override { write(scene, after_); }
  void revert(Scene& scene) override { write(scene, before_); }

 private:
  static void write(Scene& scene, const CageState& s) {
    scene.cage = s.cage;
    scene.cage_file = s.cage_file;
    scene.posed_cage = s.posed;
    scene.sanitize_selection();
  }
  CageState before_, after_;
  std::string name_;
};

class ReplaceMesh : public EditCommand {
 public:
  ReplaceMesh(std::shared_ptr<const Mesh> before, std::string before_file, std::shared_ptr<const Mesh> after,
              std::string after_file)
      : before_(std::move(before)), after_(std::move(after)),
        before_file_(std::move(before_file)), after_file_(std::move(after_file)) {}
  std::string name() const override {
    return "Load mesh " + std::filesystem::path(after_file_).filename().string();
  }
  void apply(Scene& scene) override {
    scene.mesh = after_;
    scene.mesh_file = after_file_;
  }
  void revert(Scene& scene) override {
    scene.mesh = before_;
    scene.mesh_file = before_file_;
  }

 private:
  std::shared_ptr<const Mesh> before_, after_;
  std::string before_file_, after_file_;
};

CageState current_cage(const Scene& scene) { return {scene.cage, scene.cage_file, scene.posed_cage}; }

void check_index(const Scene& scene, int index) {
  if (index < 0 || index >= scene.cage_vertex_count())
    throw Error("cage vertex " + std::to_string(index) + " does not exist (the cage has " +
                std::to_string(scene.cage_vertex_count()) + " vertices)");
}

class SetStack : public EditCommand {
 public:
  SetStack(std::shared_ptr<const DeformerStack> before, std::string before_file,
           std::shared_ptr<const DeformerStack> after, std::string name, std::string kind)
      : before_(std::move(before)), before_file_(std::move(before_file)), after_(std::move(after)),
        name_(std::move(name)), kind_(std::move(kind)) {}
  std::string name() const override { return name_; }
  void apply(Scene& scene) override {
    scene.stack = after_;
    scene.stack_file.clear();
  }
  void revert(Scene& scene) override {
    scene.stack = before_;
    scene.stack_file = before_file_;
  }
  bool merge(const EditCommand& next) override {
    auto* other = dynamic_cast<const SetStack*>(&next);
    if (!other || kind_.empty() || other->kind_ != kind_) return false;
    after_ = other->after_;
    return true;
  }

 private:
  std::shared_ptr<const DeformerStack> before_;
  std::string before_file_;
  std::shared_ptr<const DeformerStack> after_;
  std::string name_, kind_;
};

class SetKeys : public EditCommand {
 public:
  SetKeys(const SceneTimeline& before, KeyframeTrack pose, std::map<std::string, KeyframeTrack> params,
          std::string name)
      : before_pose_(before.pose), before_params_(before.params), after_pose_(std::move(pose)),
        after_params_(std::move(params)), name_(std::move(name)) {}
  std::string name() const override { return name_; }
  void apply(Scene& scene) override {
    scene.timeline.pose = after_pose_;
    scene.timeline.params = after_params_;
  }
  void revert(Scene& scene) override {
    scene.timeline.pose = before_pose_;
    scene.timeline.params = before_params_;
  }

 private:
  KeyframeTrack before_pose_;
  std::map<std::string, KeyframeTrack> before_params_;
  KeyframeTrack after_pose_;
  std::map<std::string, KeyframeTrack> after_params_;
  std::string name_;
};

}  // namespace

std::unique_ptr<EditCommand> make_set_keys(const Scene& scene, KeyframeTrack pose,
                                           std::map<std::string, KeyframeTrack> params, const std::string& name) {
  return std::make_unique<SetKeys>(scene.timeline, std::move(pose), std::move(params), name);
}

std::unique_ptr<EditCommand> make_set_stack(const Scene& scene, std::shared_ptr<const DeformerStack> stack,
                                            const std::string& name, const std::string& kind) {
  return std::make_unique<SetStack>(scene.stack, scene.stack_file, std::move(stack), name, kind);
}

std::unique_ptr<EditCommand> make_set_cage_positions(const Scene& scene, std::vector<int> indices,
                                                     const Eigen::MatrixXd& after, const std::string& kind) {
  if (!scene.cage) throw Error("there is no cage to edit");
  if (after.rows() != static_cast<Eigen::Index>(indices.size()) || after.cols() != 3)
    throw Error("internal: positions do not match the handle count");
  Eigen::MatrixXd before(after.rows(), 3);
  for (size_t k = 0; k < indices.size(); ++k) {
    check_index(scene, indices[k]);
    before.row(static_cast<Eigen::Index>(k)) = scene.posed_cage.row(indices[k]);
  }
  if (!after.allFinite()) throw Error("positions must be finite numbers");
  return std::make_unique<SetCagePositions>(std::move(indices), std::move(before), after, kind);
}

std::unique_ptr<EditCommand> make_move_handles(const Scene& scene, const std::vector<int>& indices,
                                               const Eigen::Vector3d& delta) {
  if (indices.empty()) throw Error("no handles selected");
  Eigen::MatrixXd after(static_cast<Eigen::Index>(indices.size()), 3);
  for (size_t k = 0; k < indices.size(); ++k) {
    check_index(scene, indices[k]);
    after.row(static_cast<Eigen::Index>(k)) = scene.posed_cage.row(indices[k]) + delta.transpose();
  }
  return make_set_cage_positions(scene, indices, after, "move");
}

std::unique_ptr<EditCommand> make_set_position(const Scene& scene, int index, const Eigen::Vector3d& position) {
  check_index(scene, index);
  return make_set_cage_positions(scene, {index}, position.transpose(), "set");
}

std::unique_ptr<EditCommand> make_reset_pose(const Scene& scene) {
  if (!scene.cage) throw Error("there is no cage to reset");
  std::vector<int> all(static_cast<size_t>(scene.cage_vertex_count()));
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  return make_set_cage_positions(scene, std::move(all), scene.cage->V, "reset");
}

std::unique_ptr<EditCommand> make_set_method(const Scene& scene, CoordMethod method) {
  return std::make_unique<SetMethod>(scene.method, method);
}

std::unique_ptr<EditCommand> make_set_bind_options(const Scene& scene, const BindOptions& options) {
  return std::make_unique<SetBindOptions>(scene.bind_options, options);
}

std::unique_ptr<EditCommand> make_replace_cage(const Scene& scene, std::shared_ptr<const Mesh> cage,
                                               const std::string& cage_file, const std::string& name) {
  if (!cage) throw Error("internal: no cage given");
  CageState after{cage, cage_file, cage->V};
  return std::make_unique<ReplaceCage>(current_cage(scene), std::move(after), name);
}

std::unique_ptr<EditCommand> make_create_box_cage(const Scene& scene, int subdivisions, double padding) {
  if (!scene.mesh) throw Error("there is no mesh to put a cage around");
  const Eigen::AlignedBox3d box(bbox_min(scene.mesh->V), bbox_max(scene.mesh->V));
  auto cage = std::make_shared<const Mesh>(make_box_cage(box, subdivisions, padding));
  return make_replace_cage(scene, cage, "", "Create box cage (" + std::to_string(subdivisions) + ")");
}

std::unique_ptr<EditCommand> make_load_cage(const Scene& scene, const std::string& path) {
  auto cage = std::make_shared<const Mesh>(load_mesh(path));
  const std::string abs = std::filesystem::absolute(path).lexically_normal().string();
  return make_replace_cage(scene, cage, abs, "Load cage " + std::filesystem::path(path).filename().string());
}

std::unique_ptr<EditCommand> make_load_pose(const Scene& scene, const std::string& path) {
  if (!scene.cage) throw Error(path, "load a cage before loading a pose");
  Eigen::MatrixXd posed = load_pose(path, *scene.cage);
  std::vector<int> all(static_cast<size_t>(scene.cage_vertex_count()));
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  return make_set_cage_positions(scene, std::move(all), posed, "pose");
}

std::unique_ptr<EditCommand> make_load_mesh(const Scene& scene, const std::string& path) {
  auto mesh = std::make_shared<const Mesh>(load_mesh(path));
  const std::string abs = std::filesystem::absolute(path).lexically_normal().string();
  return std::make_unique<ReplaceMesh>(scene.mesh, scene.mesh_file, mesh, abs);
}

}  // namespace cw::app
