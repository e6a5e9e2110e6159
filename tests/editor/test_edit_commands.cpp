// The undo/redo mechanism and the editor's commands: do/undo/redo sequences, drag merging, the redo
// list cleared by a new command, failed commands leaving scene and history untouched.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "app/edit_commands.h"
#include "app/script.h"
#include "core/base/error.h"

using cw::app::History;

namespace {

cw::Scene small_scene() {
  cw::Scene s;
  auto mesh = std::make_shared<cw::Mesh>();
  mesh->V.resize(4, 3);
  mesh->V << 0, 0, 0, 0.5, 0, 0, 0, 0.5, 0, 0, 0, 0.5;
  mesh->F = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  s.mesh = mesh;
  s.mesh_file = "/tmp/tetra.obj";
  s.cage = std::make_shared<const cw::Mesh>(
      cw::make_box_cage(Eigen::AlignedBox3d(Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 1, 1)), 1, 0.0));
  s.posed_cage = s.cage->V;
  return s;
}

}  // namespace

TEST(History, DoUndoRedoSequence) {
  cw::Scene s = small_scene();
  const Eigen::MatrixXd rest = s.posed_cage;
  History h;
  EXPECT_FALSE(h.can_undo());
  EXPECT_FALSE(h.undo(s));

  h.execute(cw::app::make_move_handles(s, {0, 3}, Eigen::Vector3d(0.5, 0, 0)), s);
  h.execute(cw::app::make_set_position(s, 5, Eigen::Vector3d(4, 5, 6)), s);
  EXPECT_EQ(h.undo_count(), 2u);
  EXPECT_DOUBLE_EQ(s.posed_cage(0, 0), rest(0, 0) + 0.5);
  EXPECT_DOUBLE_EQ(s.posed_cage(3, 0), rest(3, 0) + 0.5);
  EXPECT_EQ(Eigen::Vector3d(s.posed_cage.row(5)), Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(h.undo_name(), "Set position of 1 handle");

  EXPECT_TRUE(h.undo(s));
  EXPECT_EQ(Eigen::Vector3d(s.posed_cage.row(5)), Eigen::Vector3d(rest.row(5)));
  EXPECT_DOUBLE_EQ(s.posed_cage(0, 0), rest(0, 0) + 0.5);
  EXPECT_TRUE(h.undo(s));
  EXPECT_EQ(s.posed_cage, rest);
  EXPECT_FALSE(h.undo(s));
  EXPECT_EQ(h.redo_count(), 2u);

  EXPECT_TRUE(h.redo(s));
  EXPECT_DOUBLE_EQ(s.posed_cage(3, 0), rest(3, 0) + 0.5);
  EXPECT_TRUE(h.redo(s));
  EXPECT_EQ(Eigen::Vector3d(s.posed_cage.row(5)), Eigen::Vector3d(4, 5, 6));
  EXPECT_FALSE(h.redo(s));
}

TEST(History, DragMergesIntoOneStepUntilClosed) {
  cw::Scene s = small_scene();
  const Eigen::MatrixXd rest = s.posed_cage;
  History h;
  for (int frame = 0; frame < 10; ++frame)
    h.execute(cw::app::make_move_handles(s, {1, 2}, Eigen::Vector3d(0, 0.1, 0)), s, /*mergeable=*/true);
  EXPECT_EQ(h.undo_count(), 1u) << "a drag is one command";
  EXPECT_NEAR(s.posed_cage(1, 1), rest(1, 1) + 1.0, 1e-12);
  h.close_merge();  // mouse released
  h.execute(cw::app::make_move_handles(s, {1, 2}, Eigen::Vector3d(0, 0, 0.2)), s, true);
  EXPECT_EQ(h.undo_count(), 2u) << "a new drag after release is a new step";
  h.undo(s);
  EXPECT_NEAR(s.posed_cage(1, 1), rest(1, 1) + 1.0, 1e-12);
  EXPECT_NEAR(s.posed_cage(1, 2), rest(1, 2), 1e-12);
  h.undo(s);
  EXPECT_TRUE(s.posed_cage.isApprox(rest, 1e-14));
}

TEST(History, DifferentHandlesOrKindsDoNotMerge) {
  cw::Scene s = small_scene();
  History h;
  h.execute(cw::app::make_move_handles(s, {1}, Eigen::Vector3d(0, 0.1, 0)), s, true);
  h.execute(cw::app::make_move_handles(s, {2}, Eigen::Vector3d(0, 0.1, 0)), s, true);
  h.execute(cw::app::make_set_position(s, 2, Eigen::Vector3d(0, 0, 0)), s, true);
  EXPECT_EQ(h.undo_count(), 3u);
  // A non-mergeable command in between closes the window.
  h.execute(cw::app::make_set_method(s, cw::CoordMethod::Green), s);
  h.execute(cw::app::make_set_position(s, 2, Eigen::Vector3d(1, 0, 0)), s, true);
  EXPECT_EQ(h.undo_count(), 5u);
}

TEST(History, NewCommandClearsRedo) {
  cw::Scene s = small_scene();
  History h;
  h.execute(cw::app::make_move_handles(s, {0}, Eigen::Vector3d(1, 0, 0)), s);
  h.execute(cw::app::make_move_handles(s, {0}, Eigen::Vector3d(1, 0, 0)), s);
  h.undo(s);
  ASSERT_TRUE(h.can_redo());
  h.execute(cw::app::make_move_handles(s, {0}, Eigen::Vector3d(0, 1, 0)), s);
  EXPECT_FALSE(h.can_redo());
  EXPECT_FALSE(h.redo(s));
  EXPECT_EQ(h.undo_count(), 2u);
}

TEST(History, UndoAfterMergeThenRedoRestoresTheFinalDragPosition) {
  cw::Scene s = small_scene();
  History h;
  for (int k = 0; k < 3; ++k) h.execute(cw::app::make_move_handles(s, {4}, Eigen::Vector3d(0.25, 0, 0)), s, true);
  const Eigen::MatrixXd dragged = s.posed_cage;
  h.undo(s);
  // Undo closes the merge window: the next drag must not merge into a redone entry.
  h.redo(s);
  EXPECT_EQ(s.posed_cage, dragged);
  h.execute(cw::app::make_move_handles(s, {4}, Eigen::Vector3d(0.25, 0, 0)), s, true);
  EXPECT_EQ(h.undo_count(), 2u);
}

TEST(History, RevisionChangesOnEveryEdit) {
  cw::Scene s = small_scene();
  History h;
  const auto r0 = h.revision();
  h.execute(cw::app::make_reset_pose(s), s);
  const auto r1 = h.revision();
  EXPECT_NE(r0, r1);
  h.undo(s);
  EXPECT_NE(h.revision(), r1);
}

TEST(EditCommands, ResetPoseIsUndoable) {
  cw::Scene s = small_scene();
  const Eigen::MatrixXd rest = s.posed_cage;
  History h;
  h.execute(cw::app::make_move_handles(s, {0, 1, 2, 3, 4, 5, 6, 7}, Eigen::Vector3d(0, 0, 3)), s);
  const Eigen::MatrixXd posed = s.posed_cage;
  h.execute(cw::app::make_reset_pose(s), s);
  EXPECT_EQ(s.posed_cage, rest);
  EXPECT_EQ(h.undo_name(), "Reset pose");
  h.undo(s);
  EXPECT_EQ(s.posed_cage, posed);
}

TEST(EditCommands, MethodAndBindOptionsAreUndoable) {
  cw::Scene s = small_scene();
  History h;
  h.execute(cw::app::make_set_method(s, cw::CoordMethod::Harmonic), s);
  cw::BindOptions o = s.bind_options;
  o.grid = 32;
  h.execute(cw::app::make_set_bind_options(s, o), s, true);
  o.grid = 48;
  h.execute(cw::app::make_set_bind_options(s, o), s, true);  // slider drag: merged
  EXPECT_EQ(s.method, cw::CoordMethod::Harmonic);
  EXPECT_EQ(s.bind_options.grid, 48);
  EXPECT_EQ(h.undo_count(), 2u);
  h.undo(s);
  EXPECT_EQ(s.bind_options.grid, 64);
  h.undo(s);
  EXPECT_EQ(s.method, cw::CoordMethod::MeanValue);
  EXPECT_NE(s.current_bind_inputs().method, cw::CoordMethod::Harmonic);
}

TEST(EditCommands, BoxCageReplacesTheCageAndUndoRestoresIt) {
  cw::Scene s = small_scene();
  s.posed_cage(0, 0) = -5;  // a posed old cage
  s.selection = {0, 7};
  const auto old_cage = s.cage;
  const Eigen::MatrixXd old_pose = s.posed_cage;
  History h;
  h.execute(cw::app::make_create_box_cage(s, 3), s);
  ASSERT_NE(s.cage, old_cage);
  EXPECT_EQ(s.cage_vertex_count(), 56);
  EXPECT_EQ(s.posed_cage, s.cage->V);
  EXPECT_TRUE(s.cage_file.empty());
  EXPECT_EQ(s.selection, (std::vector<int>{0, 7}));  // still in range of the new cage
  // The new cage encloses the mesh.
  for (int c = 0; c < 3; ++c) {
    EXPECT_LT(s.cage->V.col(c).minCoeff(), s.mesh->V.col(c).minCoeff());
    EXPECT_GT(s.cage->V.col(c).maxCoeff(), s.mesh->V.col(c).maxCoeff());
  }
  s.selection = {40, 55};
  h.undo(s);
  EXPECT_EQ(s.cage, old_cage);
  EXPECT_EQ(s.posed_cage, old_pose);
  EXPECT_TRUE(s.selection.empty()) << "indices beyond the old cage are dropped";
}

TEST(EditCommands, InvalidEditsThrowAndChangeNothing) {
  cw::Scene s = small_scene();
  const Eigen::MatrixXd rest = s.posed_cage;
  History h;
  EXPECT_THROW(h.execute(cw::app::make_set_position(s, 8, Eigen::Vector3d::Zero()), s), cw::Error);
  EXPECT_THROW(h.execute(cw::app::make_move_handles(s, {}, Eigen::Vector3d::Ones()), s), cw::Error);
  EXPECT_THROW(h.execute(cw::app::make_set_position(s, 0, Eigen::Vector3d(NAN, 0, 0)), s), cw::Error);
  EXPECT_THROW(h.execute(cw::app::make_load_mesh(s, "/nonexistent/mesh.obj"), s), cw::Error);
  EXPECT_THROW(h.execute(cw::app::make_load_cage(s, "/nonexistent/cage.obj"), s), cw::Error);
  EXPECT_EQ(s.posed_cage, rest);
  EXPECT_EQ(h.undo_count(), 0u);
  cw::Scene no_cage = small_scene();
  no_cage.cage.reset();
  no_cage.posed_cage.resize(0, 3);
  EXPECT_THROW(cw::app::make_reset_pose(no_cage), cw::Error);
}

TEST(EditCommands, LoadMeshAndPoseFromFiles) {
  const auto dir = std::filesystem::temp_directory_path() / ("cagewarp_cmd_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "tri.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  std::ofstream(dir / "pose.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  cw::Scene s = small_scene();
  const auto old_mesh = s.mesh;
  History h;
  h.execute(cw::app::make_load_mesh(s, (dir / "tri.obj").string()), s);
  EXPECT_EQ(s.mesh->num_vertices(), 3);
  EXPECT_EQ(std::filesystem::path(s.mesh_file).filename(), "tri.obj");
  EXPECT_FALSE(s.binding_usable());
  EXPECT_THROW(cw::app::make_load_pose(s, (dir / "pose.obj").string()), cw::Error) << "3 vertices vs 8";
  h.undo(s);
  EXPECT_EQ(s.mesh, old_mesh);
  std::filesystem::remove_all(dir);
}

// ---- script parsing (the execution is tested end to end in test_editor_script) ----

TEST(Script, ParsesCommandsAndSkipsCommentsAndBlankLines) {
  const auto cmds = cw::app::parse_script_text(
      "# a comment\n\nselect 3 7 12\r\ndrag 0.1 -0.2 3e-1\nclick 10 20 shift\nexport out dir/x.glb\nmethod mvc\nquit\n",
      "s.txt");
  ASSERT_EQ(cmds.size(), 6u);
  EXPECT_EQ(cmds[0].verb, "select");
  EXPECT_EQ(cmds[0].line, 3);
  EXPECT_EQ(cmds[0].numbers, (std::vector<double>{3, 7, 12}));
  EXPECT_EQ(cmds[1].numbers, (std::vector<double>{0.1, -0.2, 0.3}));
  EXPECT_EQ(cmds[2].text, "shift");
  EXPECT_EQ(cmds[2].numbers.size(), 2u);
  EXPECT_EQ(cmds[3].text, "out dir/x.glb");
  EXPECT_EQ(cmds[4].text, "mvc");
  EXPECT_EQ(cmds[5].line, 8);
}

TEST(Script, ErrorsNameFileAndLine) {
  auto expect = [](const std::string& text, const std::string& needle) {
    try {
      cw::app::parse_script_text(text, "s.txt");
      ADD_FAILURE() << "no error for: " << text;
    } catch (const cw::Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect("select 1\nfly away\n", "s.txt:2: unknown command 'fly'");
  expect("drag 1 2\n", "s.txt:1: wrong number of arguments");
  expect("select 1.5\n", "non-negative integer");
  expect("select -1\n", "non-negative integer");
  expect("set-position 2 x 0 0\n", "'x' is not a number");
  expect("undo now\n", "takes no arguments");
  expect("export\n", "missing argument");
  expect("heatmap maybe\n", "on' or 'off");
  expect("click 1 2 ctrl\n", "modifier");
  EXPECT_THROW(cw::app::parse_script("/nonexistent/script.txt"), cw::Error);
}

// ---- background binding (the editor binds off the UI thread) ----

#include <chrono>
#include <thread>

#include "app/editor_binder.h"

namespace {

// A small closed mesh inside a box cage: an octahedron.
cw::Scene bindable_scene() {
  cw::Scene s;
  auto mesh = std::make_shared<cw::Mesh>();
  mesh->V.resize(6, 3);
  mesh->V << 0.5, 0, 0, -0.5, 0, 0, 0, 0.5, 0, 0, -0.5, 0, 0, 0, 0.5, 0, 0, -0.5;
  mesh->F = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  s.mesh = mesh;
  s.cage = std::make_shared<const cw::Mesh>(
      cw::make_box_cage(Eigen::AlignedBox3d(Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 1, 1)), 2, 0.0));
  s.posed_cage = s.cage->V;
  return s;
}

std::optional<cw::app::BackgroundBinder::Result> wait_for(cw::app::BackgroundBinder& binder) {
  for (int k = 0; k < 2000; ++k) {
    if (auto r = binder.poll()) return r;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return std::nullopt;
}

}  // namespace

TEST(BackgroundBinder, DeliversTheSameBindingAsASynchronousBind) {
  cw::Scene s = bindable_scene();
  cw::app::BackgroundBinder binder;
  binder.start(s.current_bind_inputs());
  EXPECT_TRUE(binder.pending());
  auto r = wait_for(binder);
  ASSERT_TRUE(r.has_value());
  ASSERT_TRUE(r->binding) << r->error;
  EXPECT_FALSE(binder.pending());
  EXPECT_FALSE(binder.poll().has_value()) << "a result is handed back once";
  EXPECT_TRUE(r->inputs.same_as(s.current_bind_inputs()));
  cw::Scene sync = s;
  cw::bind_scene(sync);
  // The editor keeps W once, in single precision: the synchronous double W rounded to float.
  EXPECT_TRUE(r->binding->W.is_single_precision());
  EXPECT_EQ(r->binding->W.to_dense(), sync.binding->W.to_dense().cast<float>().cast<double>().eval());
  // The bound deformation reproduces the rest mesh (linear precision of cage coordinates).
  EXPECT_LT((r->binding->deform(s.posed_cage) - s.mesh->V).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(BackgroundBinder, ANewStartSupersedesTheRunningBind) {
  cw::Scene s = bindable_scene();
  cw::app::BackgroundBinder binder;
  binder.start(s.current_bind_inputs());
  s.method = cw::CoordMethod::Green;  // the user picks another method before the first bind is done
  binder.start(s.current_bind_inputs());
  auto r = wait_for(binder);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->inputs.method, cw::CoordMethod::Green) << "only the newest request is delivered";
  EXPECT_FALSE(binder.poll().has_value());
}

TEST(BackgroundBinder, FailuresComeBackAsMessages) {
  cw::Scene s = bindable_scene();
  s.method = cw::CoordMethod::MeanValue2D;  // needs a planar cage: a clear error, not a crash
  cw::app::BackgroundBinder binder;
  binder.start(s.current_bind_inputs());
  auto r = wait_for(binder);
  ASSERT_TRUE(r.has_value());
  EXPECT_FALSE(r->binding);
  EXPECT_FALSE(r->cancelled);
  EXPECT_FALSE(r->error.empty());
  cw::BindInputs no_cage = s.current_bind_inputs();
  no_cage.cage.reset();
  binder.start(no_cage);
  r = wait_for(binder);
  ASSERT_TRUE(r.has_value());
  EXPECT_NE(r->error.find("no cage"), std::string::npos) << r->error;
}

TEST(BackgroundBinder, DestructionWhileBindingJoinsCleanly) {
  cw::Scene s = bindable_scene();
  for (int k = 0; k < 3; ++k) {
    cw::app::BackgroundBinder binder;
    binder.start(s.current_bind_inputs());
    binder.cancel();
    EXPECT_FALSE(binder.busy());
  }  // each destructor cancels and joins its worker
}
