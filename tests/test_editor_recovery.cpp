// No lost work, end to end with the real process: the editor under Xvfb edits, autosaves and is
// killed with SIGKILL (script command simulate-crash) while its unsaved-changes prompt is open; the next
// start restores the session and saves it back to the document's file. The prompts of Quit, Open, New
// and the window's close button (Save / Discard / Cancel). And a large export killed in the middle of
// writing leaves the previous file intact (write_file_atomic: temp + fsync + rename).
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <thread>

#include "core/base/resources.h"
#include "core/geometry/box_cage.h"
#include "core/io/mesh_io.h"
#include "core/scene/scene.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;
using cw_test::read_text;

namespace {

class EditorRecovery : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = cw_test::fresh_test_dir("cagewarp_editor_recovery");
    state = dir / "state";  // $XDG_STATE_HOME of the editors started here
    folder = state / "cagewarp";
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir);
  }
  // The bundled default scene saved as dir/NAME (its mesh and cage stay where they are).
  fs::path scene_copy(const std::string& name) {
    cw::Scene s = cw::load_scene(cw::resource_path("assets/default_scene.json"));
    const fs::path p = dir / name;
    cw::save_scene(s, p.string());
    return p;
  }
  // Runs the editor on `scene` with `script` under Xvfb; the exit status (137 when killed by SIGKILL).
  int run_editor(const fs::path& scene, const std::string& script, std::string* err = nullptr) {
    const fs::path script_file = dir / "script.txt", err_file = dir / "stderr.txt";
    std::ofstream(script_file) << script;
    const std::string cmd = "XDG_STATE_HOME=\"" + state.string() + "\" " + cw_test::xvfb_prefix() + "\"" +
                            CAGEWARP_BINARY + "\" \"" + scene.string() + "\" --size 800x600 --script \"" +
                            script_file.string() + "\" > /dev/null 2> \"" + err_file.string() + "\"";
    const int status = std::system(cmd.c_str());
    if (err) *err = read_text(err_file);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::vector<fs::path> sessions() const {
    std::vector<fs::path> out;
    std::error_code ec;
    for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec))
      if (it->path().filename().string().rfind("session-", 0) == 0) out.push_back(it->path());
    return out;
  }
  fs::path dir, state, folder;
};

double max_difference(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() ? (a - b).cwiseAbs().maxCoeff() : 1e30;
}

}  // namespace

TEST_F(EditorRecovery, KilledWhileAskingThenRestoredAndSavedBack) {
  ASSERT_TRUE(cw_test::on_path("xvfb-run")) << "needs a virtual X server (Debian: apt-get install xvfb xauth)";
  const fs::path scene = scene_copy("scene.json");
  const std::string original = read_text(scene);
  Eigen::MatrixXd expected = cw::load_scene(scene.string()).posed_cage;
  expected.row(0) += Eigen::RowVector3d(0.1, 0.2, 0.3);
  expected.row(1) += Eigen::RowVector3d(0.1, 0.2, 0.3);

  std::string err;
  const int killed = run_editor(scene,
                                "autosave 1\n"
                                "select 0 1\n"
                                "drag 0.1 0.2 0.3\n"
                                "expect-modified yes\n"
                                "wait-autosave\n"
                                "close-window\n"
                                "expect-prompt yes\n"
                                "simulate-crash\n"
                                "save-scene " + (dir / "never.json").string() + "\n",
                                &err);
  EXPECT_EQ(killed, 128 + SIGKILL) << err;
  EXPECT_FALSE(fs::exists(dir / "never.json")) << "nothing runs after the kill";
  EXPECT_EQ(read_text(scene), original) << "the document's own file is untouched until saved";
  const auto left = sessions();
  ASSERT_FALSE(left.empty()) << "the kill leaves the recovery files in " << folder;
  fs::path autosaved;
  for (const auto& p : left)
    if (p.extension() == ".json") autosaved = p;
  ASSERT_FALSE(autosaved.empty());
  EXPECT_LT(max_difference(cw::load_scene(autosaved.string()).posed_cage, expected), 1e-12)
      << "the recovery file is a scene file holding the edited cage";

  const int restored = run_editor(scene,
                                  "expect-recovery offered\n"
                                  "restore-session\n"
                                  "expect-recovery none\n"
                                  "expect-modified yes\n"
                                  "request quit\n"
                                  "expect-prompt yes\n"
                                  "answer save\n"
                                  "export " + (dir / "never.glb").string() + "\n",
                                  &err);
  ASSERT_EQ(restored, 0) << err;
  EXPECT_FALSE(fs::exists(dir / "never.glb")) << "Save then quit: the script ends there";
  EXPECT_LT(max_difference(cw::load_scene(scene.string()).posed_cage, expected), 1e-12)
      << "the restored cage equals the edited one and is saved back to the document's file";
  EXPECT_TRUE(sessions().empty()) << "restored and quit cleanly: no recovery files left";

  EXPECT_EQ(run_editor(scene, "expect-recovery none\nexpect-modified no\nquit\n", &err), 0) << err;
}

TEST_F(EditorRecovery, QuitOpenNewAndCloseAskFirst) {
  ASSERT_TRUE(cw_test::on_path("xvfb-run")) << "needs a virtual X server (Debian: apt-get install xvfb xauth)";
  const fs::path scene = scene_copy("scene.json"), other = scene_copy("other.json");
  const std::string scene_text = read_text(scene);
  Eigen::MatrixXd expected = cw::load_scene(other.string()).posed_cage;
  expected.row(2) += Eigen::RowVector3d(0.5, 0, 0);

  std::string err;
  const int code = run_editor(scene,
                              "expect-modified no\n"
                              "select 0\n"
                              "drag 0 0.5 0\n"
                              "expect-modified yes\n"
                              "undo\n"
                              "expect-modified no\n"
                              "redo\n"
                              "close-window\n"
                              "expect-prompt yes\n"
                              "answer cancel\n"
                              "expect-prompt no\n"
                              "expect-modified yes\n"
                              "request open " + other.string() + "\n"
                              "expect-prompt yes\n"
                              "answer discard\n"
                              "expect-modified no\n"
                              "select 2\n"
                              "drag 0.5 0 0\n"
                              "request new\n"
                              "expect-prompt yes\n"
                              "answer cancel\n"
                              "request quit\n"
                              "answer save\n"
                              "save-scene " + (dir / "never.json").string() + "\n",
                              &err);
  ASSERT_EQ(code, 0) << err;
  EXPECT_EQ(read_text(scene), scene_text) << "the discarded edit never reached the file";
  EXPECT_LT(max_difference(cw::load_scene(other.string()).posed_cage, expected), 1e-12) << "Save, then quit";
  EXPECT_FALSE(fs::exists(dir / "never.json"));
  EXPECT_TRUE(sessions().empty());

  // A clean document quits without asking; an untitled one (New) cannot be saved from a script prompt.
  EXPECT_EQ(run_editor(scene, "request quit\nsave-scene " + (dir / "never.json").string() + "\n", &err), 0) << err;
  EXPECT_FALSE(fs::exists(dir / "never.json"));
  EXPECT_EQ(run_editor(scene, "request new\nexpect-modified no\nselect 0\ndrag 0 0 1\nrequest quit\nanswer save\n", &err), 1);
  EXPECT_NE(err.find("script.txt:6: the document has no file yet"), std::string::npos) << err;
}

// `cagewarp deform` writing a large .glb is killed while its temporary file exists: the previous output
// stays byte for byte; a run left alone replaces it and leaves no temporary behind.
TEST(AtomicWrite, ExportKilledInTheMiddleKeepsTheOldFile) {
  const fs::path dir = cw_test::fresh_test_dir("cagewarp_atomic_export");
  const int n = 600;  // 360k vertices: a 17 MB glb, long enough to write that the kill lands inside
  cw::Mesh grid;
  grid.V.resize(n * n, 3);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) grid.V.row(i * n + j) << i / double(n), j / double(n), 0.1 * std::sin(i * 0.05 + j * 0.03);
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j + 1 < n; ++j) grid.F.push_back({i * n + j, (i + 1) * n + j, (i + 1) * n + j + 1, i * n + j + 1});
  const fs::path mesh = dir / "grid.obj", cage = dir / "cage.obj", pose = dir / "pose.obj", out = dir / "out.glb";
  cw::save_mesh(mesh.string(), grid);
  cw::Mesh box = cw::make_box_cage(Eigen::AlignedBox3d(Eigen::Vector3d(-0.1, -0.1, -0.3), Eigen::Vector3d(1.1, 1.1, 0.3)), 1, 0.0);
  cw::save_mesh(cage.string(), box);
  box.V.row(0) += Eigen::RowVector3d(0.2, 0, 0);
  cw::save_mesh(pose.string(), box);
  const std::string old_bytes = "the previous export, which must survive\n";

  auto temporaries = [&] {
    std::vector<fs::path> t;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().filename().string().rfind(".out.glb.tmp", 0) == 0) t.push_back(e.path());
    return t;
  };
  auto start = [&] {
    const pid_t pid = ::fork();
    if (pid == 0) {
      const int null = ::open("/dev/null", O_WRONLY);
      ::dup2(null, 1);
      ::dup2(null, 2);
      ::execl(CAGEWARP_BINARY, "cagewarp", "deform", mesh.c_str(), "--cage", cage.c_str(), "--pose", pose.c_str(),
              "--coords", "mvc", "-o", out.c_str(), static_cast<char*>(nullptr));
      std::_Exit(127);
    }
    return pid;
  };

  bool killed_mid_write = false;
  for (int attempt = 0; attempt < 5 && !killed_mid_write; ++attempt) {
    std::ofstream(out, std::ios::binary) << old_bytes;
    const pid_t pid = start();
    int status = 0;
    while (::waitpid(pid, &status, WNOHANG) == 0) {
      // Writing has begun: a temporary exists, or (a writer that is not atomic) the output changed.
      std::error_code ec;
      if (!temporaries().empty() || fs::file_size(out, ec) != old_bytes.size()) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
        killed_mid_write = WIFSIGNALED(status);
        break;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    ASSERT_TRUE(killed_mid_write || (WIFEXITED(status) && WEXITSTATUS(status) == 0)) << "deform failed";
  }
  ASSERT_TRUE(killed_mid_write) << "the export finished before it could be killed in 5 tries";
  const std::string after_kill = read_text(out);
  EXPECT_TRUE(after_kill == old_bytes) << "a killed export must leave the previous file intact (it has "
                                       << after_kill.size() << " bytes)";
  for (const auto& t : temporaries()) fs::remove(t);  // what a kill leaves: hidden, never the output itself

  const pid_t pid = start();
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_TRUE(temporaries().empty()) << "a normal run leaves no temporary file";
  const cw::Mesh written = cw::load_mesh(out.string());
  EXPECT_EQ(written.V.rows(), grid.V.rows());
  fs::remove_all(dir);
}
