// No lost work, without a window: "modified" follows the undo history (History::state, DocumentState),
// the autosave schedule, the recovery folder and the recovery files, with a child process killed by
// SIGKILL for real (its session must be offered, a live one never).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "app/autosave.h"
#include "app/document_state.h"
#include "app/edit_commands.h"
#include "app/recovery_files.h"
#include "app/script.h"
#include "core/base/resources.h"
#include "core/io/mesh_io.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;
using cw::app::AutosaveSchedule;
using cw::app::CrashedSession;
using cw::app::DocumentState;
using cw::app::History;
using cw::app::RecoverySession;

namespace {

// The bundled default scene, its mesh copied into `dir` (so a test may delete it).
cw::Scene scene_in(const fs::path& dir) {
  cw::Scene s = cw::load_scene(cw::resource_path("assets/default_scene.json"));
  const fs::path mesh = dir / ("mesh." + cw::lower_extension(s.mesh_file));
  fs::copy_file(s.mesh_file, mesh, fs::copy_options::overwrite_existing);
  s.mesh_file = mesh.string();
  s.path = (dir / "scene.json").string();
  return s;
}

std::vector<std::string> session_files(const fs::path& folder) {
  std::vector<std::string> names;
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec))
    names.push_back(it->path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// Runs `body` in a child process, which kills itself with SIGKILL (die()) inside it, before any
// destructor runs; true when the child died that way.
bool run_and_kill(const std::function<void()>& body) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    body();
    std::_Exit(3);  // body() did not die
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
}

void die() { std::raise(SIGKILL); }

}  // namespace

TEST(DocumentModified, FollowsTheUndoHistory) {
  cw::Scene s = cw::load_scene(cw::resource_path("assets/default_scene.json"));
  History h;
  DocumentState doc;
  doc.opened(s.path, "default_scene.json", h.state());
  EXPECT_FALSE(doc.modified(h.state()));
  EXPECT_EQ(doc.title(h.state()), "default_scene.json — cagewarp");

  h.execute(cw::app::make_move_handles(s, {0}, Eigen::Vector3d(0.1, 0, 0)), s);
  EXPECT_TRUE(doc.modified(h.state()));
  EXPECT_EQ(doc.title(h.state()), "*default_scene.json — cagewarp");
  h.undo(s);
  EXPECT_FALSE(doc.modified(h.state())) << "undo back to the opened state is clean";
  h.redo(s);
  EXPECT_TRUE(doc.modified(h.state()));

  doc.saved("/somewhere/saved.json", h.state());
  EXPECT_FALSE(doc.modified(h.state()));
  EXPECT_EQ(doc.title(h.state()), "saved.json — cagewarp");
  h.undo(s);
  EXPECT_TRUE(doc.modified(h.state())) << "undo past the save differs from the file";
  h.redo(s);
  EXPECT_FALSE(doc.modified(h.state()));

  // A drag merges into the saved state's command: the document changed, so it is modified.
  h.execute(cw::app::make_move_handles(s, {1}, Eigen::Vector3d(0, 0.1, 0)), s, true);
  doc.saved("/somewhere/saved.json", h.state());
  h.execute(cw::app::make_move_handles(s, {1}, Eigen::Vector3d(0, 0.1, 0)), s, true);
  EXPECT_TRUE(doc.modified(h.state()));
  h.close_merge();

  // A new branch after undo never matches the saved state, even at the same depth.
  doc.saved("/somewhere/saved.json", h.state());
  h.undo(s);
  h.execute(cw::app::make_move_handles(s, {2}, Eigen::Vector3d(0, 0, 0.1)), s);
  EXPECT_TRUE(doc.modified(h.state()));

  // clear() (a new document) matches no state of the old one.
  const unsigned long before = h.state();
  h.clear();
  EXPECT_NE(h.state(), before);

  doc.restored("/somewhere/saved.json", "saved.json");
  EXPECT_TRUE(doc.modified(h.state())) << "a restored document is unsaved work";
}

TEST(DocumentModified, HistoryTrimmedBelowTheSavedState) {
  cw::Scene s = cw::load_scene(cw::resource_path("assets/default_scene.json"));
  History h;
  DocumentState doc;
  doc.opened("", "mesh.obj", h.state());
  EXPECT_EQ(doc.title(h.state()), "mesh.obj — cagewarp");
  for (int k = 0; k < 600; ++k) h.execute(cw::app::make_move_handles(s, {0}, Eigen::Vector3d(0.001, 0, 0)), s);
  while (h.undo(s)) EXPECT_TRUE(doc.modified(h.state()));  // the opened state was trimmed: never reached
  EXPECT_EQ(h.undo_count(), 0u);
}

TEST(Autosave, AfterTheDelayOfIdleOncePerState) {
  using namespace std::chrono_literals;
  AutosaveSchedule a;
  EXPECT_EQ(a.delay(), 30.0);
  const auto t0 = AutosaveSchedule::Clock::now();
  a.observe(1, t0);
  EXPECT_FALSE(a.due(true, t0 + 29s));
  EXPECT_TRUE(a.due(true, t0 + 30s));
  EXPECT_FALSE(a.due(false, t0 + 30s)) << "a clean document has nothing to save";
  a.observe(2, t0 + 20s);  // a change restarts the idle clock
  EXPECT_FALSE(a.due(true, t0 + 30s));
  a.observe(2, t0 + 45s);  // the same state: no restart
  EXPECT_TRUE(a.due(true, t0 + 50s));
  a.written(2);
  EXPECT_TRUE(a.holds(2));
  EXPECT_FALSE(a.due(true, t0 + 500s)) << "written once per state";
  a.observe(3, t0 + 60s);
  EXPECT_TRUE(a.due(true, t0 + 90s));
  a.set_delay(0);
  EXPECT_FALSE(a.due(true, t0 + 900s)) << "0 = off";
  a.set_delay(1);
  EXPECT_TRUE(a.due(true, t0 + 61s));
  EXPECT_NE(cw_test::error_of([&] { a.set_delay(-1); }).find("between 0 (off) and 86400"), std::string::npos);
  EXPECT_NE(cw_test::error_of([&] { a.set_delay(std::nan("")); }), "(no error)");
  EXPECT_NE(cw_test::error_of([&] { a.set_delay(1e9, "--autosave"); }).find("--autosave"), std::string::npos);
  EXPECT_EQ(a.delay(), 1.0) << "a refused delay leaves the setting as it was";
}

TEST(RecoveryFolder, XdgStateHomeElseHome) {
  const std::string home = std::getenv("HOME") ? std::getenv("HOME") : "";
  const char* old_state = std::getenv("XDG_STATE_HOME");
  const std::string saved_state = old_state ? old_state : "";
  ::setenv("XDG_STATE_HOME", "/var/state-test", 1);
  ::setenv("HOME", "/home/someone", 1);
  EXPECT_EQ(cw::app::recovery_folder(), "/var/state-test/cagewarp");
  ::setenv("XDG_STATE_HOME", "relative/state", 1);  // the spec: relative paths are ignored
  EXPECT_EQ(cw::app::recovery_folder(), "/home/someone/.local/state/cagewarp");
  ::unsetenv("XDG_STATE_HOME");
  EXPECT_EQ(cw::app::recovery_folder(), "/home/someone/.local/state/cagewarp");
  ::unsetenv("HOME");
  EXPECT_NE(cw_test::error_of([] { cw::app::recovery_folder(); }).find("neither $XDG_STATE_HOME nor $HOME"),
            std::string::npos);
  ::setenv("HOME", home.c_str(), 1);
  if (old_state) ::setenv("XDG_STATE_HOME", saved_state.c_str(), 1);
}

TEST(RecoveryFiles, AKilledSessionIsOfferedAndRestoresTheDocument) {
  const fs::path dir = cw_test::fresh_test_dir("cagewarp_recovery");
  const fs::path folder = dir / "state" / "cagewarp";
  cw::Scene scene = scene_in(dir);
  scene.posed_cage.row(0) += Eigen::RowVector3d(0.25, -0.5, 0.125);
  const cw::Scene edited = scene;

  ASSERT_TRUE(run_and_kill([&] {
    RecoverySession session(folder.string());
    session.write(edited, edited.path);
    die();
  }));
  const auto files = session_files(folder);
  ASSERT_EQ(files.size(), 3u) << "scene, info and lock stay after a kill";

  std::unique_ptr<CrashedSession> crashed = CrashedSession::find(folder.string());
  ASSERT_TRUE(crashed);
  EXPECT_EQ(crashed->document(), edited.path);
  EXPECT_NEAR(double(crashed->saved_at()), double(std::time(nullptr)), 60.0);
  EXPECT_FALSE(CrashedSession::find(folder.string())) << "claimed: a second editor is not offered the same session";
  const cw::Scene restored = crashed->load();
  EXPECT_EQ(restored.path, edited.path) << "saves back to the document's own file";
  EXPECT_EQ(restored.mesh_file, edited.mesh_file) << "a mesh that is on disk is referenced, not copied";
  ASSERT_EQ(restored.posed_cage.rows(), edited.posed_cage.rows());
  EXPECT_EQ((restored.posed_cage - edited.posed_cage).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(restored.mesh->V.rows(), edited.mesh->V.rows());

  crashed.reset();  // "not now": released, offered again
  crashed = CrashedSession::find(folder.string());
  ASSERT_TRUE(crashed);
  crashed->discard();
  EXPECT_TRUE(session_files(folder).empty());
  fs::remove_all(dir);
}

TEST(RecoveryFiles, ALiveSessionIsNeverOfferedAndACleanExitLeavesNothing) {
  const fs::path dir = cw_test::fresh_test_dir("cagewarp_recovery");
  const fs::path folder = dir / "cagewarp";
  const cw::Scene scene = scene_in(dir);
  {
    RecoverySession session(folder.string());
    session.write(scene, "");
    EXPECT_TRUE(fs::exists(session.scene_path()));
    EXPECT_FALSE(CrashedSession::find(folder.string())) << "its editor is running";
    RecoverySession second(folder.string());  // another editor of this process: its own files
    EXPECT_NE(second.scene_path(), session.scene_path());
    session.remove_document();  // the document became clean
    EXPECT_FALSE(fs::exists(session.scene_path()));
    EXPECT_EQ(session_files(folder).size(), 2u) << "only the two locks";
  }
  EXPECT_TRUE(session_files(folder).empty());
  // A crash before the first autosave leaves a lock alone: removed by the next look, nothing offered.
  ASSERT_TRUE(run_and_kill([&] {
    RecoverySession session(folder.string());
    die();
  }));
  EXPECT_EQ(session_files(folder).size(), 1u);
  EXPECT_FALSE(CrashedSession::find(folder.string()));
  EXPECT_TRUE(session_files(folder).empty());
  fs::remove_all(dir);
}

TEST(RecoveryFiles, UnsavedMeshIsCopiedAndAMissingCageGoesInline) {
  const fs::path dir = cw_test::fresh_test_dir("cagewarp_recovery");
  const fs::path folder = dir / "cagewarp";
  cw::Scene scene = scene_in(dir);
  const fs::path cage = dir / "cage.obj";
  cw::save_mesh(cage.string(), *scene.cage);
  scene.cage_file = cage.string();
  fs::remove(scene.mesh_file);  // the mesh is now only in memory
  fs::remove(cage);
  ASSERT_TRUE(run_and_kill([&] {
    RecoverySession session(folder.string());
    session.write(scene, "");
    die();
  }));
  auto crashed = CrashedSession::find(folder.string());
  ASSERT_TRUE(crashed);
  EXPECT_EQ(crashed->document(), "");
  const cw::Scene restored = crashed->load();
  EXPECT_EQ(restored.path, "");
  EXPECT_EQ(fs::path(restored.mesh_file).parent_path(), folder) << restored.mesh_file;
  EXPECT_EQ(restored.mesh->V.rows(), scene.mesh->V.rows());
  EXPECT_LT((restored.mesh->V - scene.mesh->V).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_EQ(restored.cage_file, "") << "the cage went inline";
  EXPECT_EQ(restored.cage->V, scene.cage->V);
  crashed->discard();
  EXPECT_TRUE(session_files(folder).empty()) << "the mesh copy goes with the session";
  fs::remove_all(dir);
}

TEST(RecoveryFiles, AnUnusableFolderIsOneClearError) {
  const fs::path dir = cw_test::fresh_test_dir("cagewarp_recovery");
  std::ofstream(dir / "file") << "x";
  const std::string message = cw_test::error_of([&] { RecoverySession session((dir / "file" / "cagewarp").string()); });
  EXPECT_NE(message.find("cannot create the recovery folder"), std::string::npos) << message;
  EXPECT_FALSE(CrashedSession::find((dir / "missing").string()));
  fs::remove_all(dir);
}

TEST(RecoveryScript, NewVerbsCheckTheirArguments) {
  const auto parsed = cw::app::parse_script_text(
      "autosave 1\nwait-autosave\nrequest open /tmp/a scene.json\nanswer discard\nexpect-modified yes\n", "s.txt");
  ASSERT_EQ(parsed.size(), 5u);
  EXPECT_EQ(parsed[2].text, "open /tmp/a scene.json");
  auto error = [](const std::string& text) {
    return cw_test::error_of([&] { cw::app::parse_script_text(text, "s.txt"); });
  };
  EXPECT_NE(error("answer maybe\n").find("s.txt:1: expected 'save', 'discard' or 'cancel'"), std::string::npos);
  EXPECT_NE(error("\nrequest open\n").find("s.txt:2: expected 'quit', 'new' or 'open PATH'"), std::string::npos);
  EXPECT_NE(error("request close\n").find("expected 'quit', 'new' or 'open PATH'"), std::string::npos);
  EXPECT_NE(error("expect-recovery maybe\n").find("expected 'offered' or 'none'"), std::string::npos);
  EXPECT_NE(error("expect-modified 1\n").find("expected 'yes' or 'no'"), std::string::npos);
  EXPECT_NE(error("simulate-crash now\n").find("takes no arguments"), std::string::npos);
  EXPECT_NE(error("autosave\n").find("wrong number of arguments"), std::string::npos);
}

TEST(RecoveryScript, AutosaveOptionIsCheckedBeforeAnyWindow) {
  for (const std::string& value : {"abc", "-1", "1e9", "nan"}) {
    const cw_test::CommandResult r =
        cw_test::run_command(std::string("\"") + CAGEWARP_BINARY + "\" --autosave " + value + " < /dev/null");
    EXPECT_EQ(r.status, 1) << value << ": " << r.output;
    EXPECT_NE(r.output.find("cagewarp: --autosave: "), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line: " << r.output;
  }
}

TEST(RecoveryFiles, LeavingByAnExceptionKeepsTheSessionAndAWriteFailureIsAnError) {
  const fs::path dir = cw_test::fresh_test_dir("cagewarp_recovery");
  const fs::path folder = dir / "cagewarp";
  const cw::Scene scene = scene_in(dir);
  try {
    RecoverySession session(folder.string());
    session.write(scene, scene.path);
    throw std::runtime_error("internal error");  // the editor's frame loop failing
  } catch (const std::runtime_error&) {
  }
  auto crashed = CrashedSession::find(folder.string());
  ASSERT_TRUE(crashed) << "the unsaved work stays on offer";
  EXPECT_EQ(crashed->document(), scene.path);
  crashed->discard();

  RecoverySession session(folder.string());
  session.write(scene, "");
  fs::remove_all(folder);  // the folder went away under the running editor
  const std::string message = cw_test::error_of([&] { session.write(scene, ""); });
  EXPECT_NE(message.find(session.scene_path() + ": output folder does not exist"), std::string::npos) << message;
  fs::remove_all(dir);
}
