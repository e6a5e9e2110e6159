// End-to-end: the real editor window under Xvfb, driven by a script through the same command
// mechanism as the UI. Selects cage handles of the default scene, drags them, exports .glb files and
// checks the exported meshes against W*C computed here (and the physical expectations: vertices near
// the dragged handles follow the drag, far vertices barely move, undo restores the previous pose).
#include <gtest/gtest.h>

#include "tests/test_util.h"
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <tuple>
#include <sstream>

#include "core/io/mesh_io.h"
#include "core/base/resources.h"
#include "core/scene/scene.h"
#include "render/image.h"

namespace fs = std::filesystem;

namespace {

using cw_test::on_path;
using cw_test::read_text;

// The rows of P rounded to float and sorted: glTF stores float32 and may order vertices differently
// from the source OBJ (the writer splits/orders vertices by face corners), so exported glb files are
// compared with expected positions as point sets; files written from the same topology share an order.
std::vector<std::tuple<float, float, float>> float_point_set(const Eigen::MatrixXd& P) {
  std::vector<std::tuple<float, float, float>> out;
  for (Eigen::Index i = 0; i < P.rows(); ++i) out.emplace_back(float(P(i, 0)), float(P(i, 1)), float(P(i, 2)));
  std::sort(out.begin(), out.end());
  return out;
}

double max_point_set_difference(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  const auto a = float_point_set(A), b = float_point_set(B);
  if (a.size() != b.size()) return 1e30;
  double worst = 0;
  for (size_t i = 0; i < a.size(); ++i)
    worst = std::max({worst, double(std::abs(std::get<0>(a[i]) - std::get<0>(b[i]))),
                      double(std::abs(std::get<1>(a[i]) - std::get<1>(b[i]))),
                      double(std::abs(std::get<2>(a[i]) - std::get<2>(b[i])))});
  return worst;
}

struct EditorRun {
  int exit_code = -1;
  std::string stderr_text;
};

// Runs the editor (by default under a virtual X server, cw_test::xvfb_prefix); stderr is captured.
EditorRun run_editor(const std::string& args, const fs::path& dir,
                     const std::string& prefix = cw_test::xvfb_prefix()) {
  const fs::path err = dir / "stderr.txt";
  const std::string cmd = prefix + "\"" +
                          CAGEWARP_BINARY + "\" " + args + " > \"" + (dir / "stdout.txt").string() + "\" 2> \"" +
                          err.string() + "\"";
  const int status = std::system(cmd.c_str());
  EditorRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.stderr_text = read_text(err);
  return r;
}

class EditorScript : public ::testing::Test {
 protected:
  void SetUp() override { dir = cw_test::fresh_test_dir("cagewarp_editor_script"); }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir);
  }
  void require_xvfb() {
    ASSERT_TRUE(on_path("xvfb-run"))
        << "xvfb-run is not installed: the editor script test needs a virtual X server "
           "(Debian: apt-get install xvfb xauth)";
  }
  fs::path write_script(const std::string& text) {
    const fs::path p = dir / "script.txt";
    std::ofstream(p) << text;
    return p;
  }
  fs::path dir;
};

}  // namespace

TEST_F(EditorScript, DragExportUndoThroughTheRealWindow) {
  require_xvfb();
  const std::string scene_path = cw::resource_path("assets/default_scene.json");
  cw::Scene scene = cw::load_scene(scene_path);
  ASSERT_TRUE(scene.has_cage());
  cw::bind_scene(scene);  // the same binding the editor computes (mvc)
  const Eigen::MatrixXd& C = scene.posed_cage;
  const double diagonal = cw::bbox_diagonal(scene.mesh->V);

  // The top-most handle and its two nearest neighbours.
  Eigen::Index top = 0;
  C.col(1).maxCoeff(&top);
  std::vector<std::pair<double, int>> by_distance;
  for (Eigen::Index i = 0; i < C.rows(); ++i) by_distance.push_back({(C.row(i) - C.row(top)).norm(), int(i)});
  std::sort(by_distance.begin(), by_distance.end());
  const std::vector<int> handles = {by_distance[0].second, by_distance[1].second, by_distance[2].second};
  const Eigen::Vector3d drag(0.0, 0.08 * diagonal, 0.04 * diagonal);

  const fs::path moved = dir / "moved.glb", rest = dir / "rest.glb", redone = dir / "redone.glb";
  const fs::path moved_obj = dir / "moved.obj";
  const fs::path shot = dir / "shot.png", saved = dir / "saved.json";
  std::ostringstream script;
  script << std::setprecision(17);
  script << "# drag three handles, export, undo, export, redo, save\n"
         << "frame-all\n"
         << "select-box 0 0 1024 640\n"
         << "expect-selected " << C.rows() << "\n"
         << "select-none\n"
         << "click-handle " << handles[0] << "\n"
         << "expect-selected 1\n"
         << "select " << handles[0] << " " << handles[1] << " " << handles[2] << "\n"
         << "expect-selected 3\n"
         << "heatmap on\n"
         << "drag " << drag.x() << " " << drag.y() << " " << drag.z() << "\n"
         << "check-gpu\n"
         << "export " << moved.string() << "\n"
         << "export " << moved_obj.string() << "\n"
         << "screenshot " << shot.string() << "\n"
         << "undo\n"
         << "export " << rest.string() << "\n"
         << "redo\n"
         << "export " << redone.string() << "\n"
         << "save-scene " << saved.string() << "\n"
         << "quit\n";
  const fs::path script_file = write_script(script.str());

  // A smaller window than the virtual screen: fewer pixels for the software rasteriser per frame.
  const EditorRun r =
      run_editor("\"" + scene_path + "\" --size 1024x640 --script \"" + script_file.string() + "\"", dir);
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;

  // Expected positions: W * C with and without the drag (computed here, on the CPU).
  Eigen::MatrixXd C_moved = C;
  for (int h : handles) C_moved.row(h) += drag.transpose();
  const Eigen::MatrixXd expect_moved = scene.binding->deform(C_moved);
  const Eigen::MatrixXd expect_rest = scene.binding->deform(C);

  const cw::Mesh got_moved = cw::load_mesh(moved.string());
  const cw::Mesh got_rest = cw::load_mesh(rest.string());
  const cw::Mesh got_redone = cw::load_mesh(redone.string());
  const cw::Mesh got_moved_obj = cw::load_mesh(moved_obj.string());
  ASSERT_EQ(got_moved.V.rows(), scene.mesh->V.rows());
  ASSERT_EQ(got_rest.V.rows(), scene.mesh->V.rows());
  ASSERT_EQ(got_redone.V.rows(), scene.mesh->V.rows());
  ASSERT_EQ(got_moved_obj.V.rows(), scene.mesh->V.rows());
  const double tol = 1e-5 * diagonal + 1e-6;  // float32 in glb
  EXPECT_LT(max_point_set_difference(got_moved.V, expect_moved), tol);
  EXPECT_LT(max_point_set_difference(got_rest.V, expect_rest), tol) << "undo must restore the previous pose";
  EXPECT_GT(max_point_set_difference(got_rest.V, expect_moved), 0.01 * drag.norm()) << "the drag must show";
  EXPECT_LT((got_redone.V - got_moved.V).cwiseAbs().maxCoeff(), tol) << "redo must restore the drag";
  // OBJ keeps the vertex order and full precision: row by row equal to W * C.
  EXPECT_LT((got_moved_obj.V - expect_moved).cwiseAbs().maxCoeff(), 1e-9 * diagonal);

  // Physical expectations from the glb files alone (same writer, same order in both).
  const Eigen::MatrixXd displacement = got_moved.V - got_rest.V;
  Eigen::Index nearest = 0;
  (got_rest.V.rowwise() - C.row(top)).rowwise().squaredNorm().minCoeff(&nearest);
  const Eigen::Vector3d near_move = displacement.row(nearest).transpose();
  EXPECT_GT(near_move.dot(drag.normalized()), 0.3 * drag.norm()) << "the vertex nearest the handles follows the drag";
  EXPECT_LT(near_move.norm(), 1.1 * drag.norm());
  std::vector<double> far_moves;
  for (Eigen::Index v = 0; v < got_rest.V.rows(); ++v) {
    double to_handles = 1e30;
    for (int h : handles) to_handles = std::min(to_handles, (got_rest.V.row(v) - C.row(h)).norm());
    if (to_handles > 0.5 * diagonal) far_moves.push_back(displacement.row(v).norm());
  }
  ASSERT_GT(far_moves.size(), 100u);
  std::sort(far_moves.begin(), far_moves.end());
  EXPECT_LT(far_moves[far_moves.size() / 2], 0.05 * drag.norm()) << "far vertices barely move";

  // The screenshot is the whole window; the saved scene has the dragged pose inline.
  const cw::Image image = cw::read_png(shot.string());
  EXPECT_GE(image.width, 640);
  EXPECT_GE(image.height, 400);
  const cw::Scene reloaded = cw::load_scene(saved.string());
  EXPECT_LT((reloaded.posed_cage - C_moved).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(reloaded.mesh_file, scene.mesh_file);
}

TEST_F(EditorScript, ScriptErrorsExitNonZeroWithTheLine) {
  require_xvfb();
  const fs::path mesh = dir / "tetra.obj";  // small, so the run is about the script, not the scene
  std::ofstream(mesh) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  const std::string scene_path = mesh.string();
  const fs::path script_file = write_script("box-cage 1\nselect 999999\nquit\n");
  const EditorRun r = run_editor("\"" + scene_path + "\" --script \"" + script_file.string() + "\"", dir);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.stderr_text.find(script_file.string() + ":2"), std::string::npos) << r.stderr_text;
  EXPECT_NE(r.stderr_text.find("does not exist"), std::string::npos) << r.stderr_text;

  // A malformed script is rejected before the window opens.
  const fs::path bad = write_script("undo\nfly 1 2\n");
  const EditorRun r2 = run_editor("\"" + scene_path + "\" --script \"" + bad.string() + "\"", dir, cw_test::gui_env());
  EXPECT_NE(r2.exit_code, 0);
  EXPECT_NE(r2.stderr_text.find(bad.string() + ":2: unknown command 'fly'"), std::string::npos) << r2.stderr_text;
}

TEST_F(EditorScript, BoxCageForAMeshWithoutCage) {
  require_xvfb();
  // A mesh opened without a cage: the script creates a box cage, moves a corner and exports OBJ.
  const fs::path mesh = dir / "tetra.obj";
  std::ofstream(mesh) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  const fs::path out = dir / "out.obj";
  const fs::path script_file =
      write_script("box-cage 1\nselect 0 1 2 3 4 5 6 7\ndrag 0.5 0 0\nexport " + out.string() + "\nquit\n");
  const EditorRun r = run_editor("\"" + mesh.string() + "\" --script \"" + script_file.string() + "\"", dir);
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const cw::Mesh got = cw::load_mesh(out.string());
  ASSERT_EQ(got.V.rows(), 4);
  // Moving every cage vertex translates the mesh (coordinates reproduce affine maps).
  const Eigen::MatrixXd expected = (Eigen::MatrixXd(4, 3) << 0.5, 0, 0, 1.5, 0, 0, 0.5, 1, 0, 0.5, 0, 1).finished();
  EXPECT_LT((got.V - expected).cwiseAbs().maxCoeff(), 1e-6);
}

TEST_F(EditorScript, WithoutADisplayPrintsAHint) {
  const std::string scene_path = cw::resource_path("assets/default_scene.json");
  const EditorRun r = run_editor("\"" + scene_path + "\"", dir, cw_test::gui_env() + "env -u DISPLAY -u WAYLAND_DISPLAY ");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.stderr_text.find("cagewarp: no display; use `cagewarp render"), std::string::npos) << r.stderr_text;
}

// GPU weights "top-16 while dragging" on the default scene (3.4M dense weights; auto picks it on
// llvmpipe, exact on a GPU; a live drag draws B + the moved handle's column):
// every still frame, also right after a live handle drag and its undo, must still draw W C (check-gpu: GPU vs CPU within 1e-4 of the diagonal, which
// the top-16 truncation alone misses by about 2% at the posed cage), after scripted edits and undo.
TEST_F(EditorScript, FastGpuWeightsDrawWTimesCOnStillFrames) {
  require_xvfb();
  const std::string scene_path = cw::resource_path("assets/default_scene.json");
  const fs::path moved = dir / "moved.obj";
  const fs::path script_file = write_script(
      "gpu-weights exact\n"
      "expect-gpu-weights full\n"
      "check-gpu\n"
      "gpu-weights fast\n"
      "expect-gpu-weights top-16\n"
      "check-gpu\n"
      "drag-handle-frames 3 30 -20 4\n"
      "check-gpu\n"
      "undo\n"
      "check-gpu\n"
      "select 3 4 5\n"
      "heatmap on\n"
      "drag 0.3 0.2 0.1\n"
      "check-gpu\n"
      "export " + moved.string() + "\n"
      "undo\n"
      "check-gpu\n"
      "gpu-weights exact\n"
      "expect-gpu-weights full\n"
      "check-gpu\n"
      "gpu-weights auto\n"
      "check-gpu\n"
      "quit\n");
  const EditorRun r =
      run_editor("\"" + scene_path + "\" --size 800x500 --script \"" + script_file.string() + "\"", dir);
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  // Export is CPU W C whatever the GPU holds.
  cw::Scene scene = cw::load_scene(scene_path);
  cw::bind_scene(scene);
  Eigen::MatrixXd C = scene.posed_cage;
  for (int h : {3, 4, 5}) C.row(h) += Eigen::RowVector3d(0.3, 0.2, 0.1);
  EXPECT_LT((cw::load_mesh(moved.string()).V - scene.binding->deform(C)).cwiseAbs().maxCoeff(),
            1e-9 * cw::bbox_diagonal(scene.mesh->V));

  const fs::path bad = write_script("gpu-weights quick\n");
  const EditorRun r2 = run_editor("\"" + scene_path + "\" --script \"" + bad.string() + "\"", dir, cw_test::gui_env());
  EXPECT_NE(r2.exit_code, 0);
  EXPECT_NE(r2.stderr_text.find("expected 'auto', 'exact' or 'fast'"), std::string::npos) << r2.stderr_text;
}

// The editor keeps W in single precision only (app/editor_binder.h); its export of a pose must still
// be the CLI's one-shot `deform` of that pose (double precision, W never stored), up to float rounding
// of the weights, relative to the mesh size.
TEST_F(EditorScript, ExportEqualsTheCliDeformOfThePose) {
  require_xvfb();
  const std::string scene_path = cw::resource_path("assets/default_scene.json");
  cw::Scene scene = cw::load_scene(scene_path);
  ASSERT_TRUE(scene.has_cage());
  ASSERT_GT(scene.mesh->V.rows(), 4 * 1024) << "the editor binds block by block: more than one block";
  const double diagonal = cw::bbox_diagonal(scene.mesh->V);
  const Eigen::RowVector3d drag(0.05 * diagonal, 0.1 * diagonal, -0.03 * diagonal);
  const fs::path edited = dir / "edited.obj", posed = dir / "posed_cage.obj", cli = dir / "cli.obj";
  std::ostringstream script;
  script << std::setprecision(17) << "select 2 7\n"
         << "drag " << drag.x() << " " << drag.y() << " " << drag.z() << "\n"
         << "export " << edited.string() << "\nquit\n";
  const EditorRun r = run_editor("\"" + scene_path + "\" --size 640x400 --script \"" +
                                     write_script(script.str()).string() + "\"", dir);
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;

  cw::Mesh cage = *scene.cage;
  cage.V = scene.posed_cage;
  cage.V.row(2) += drag;
  cage.V.row(7) += drag;
  cw::save_mesh(posed.string(), cage);
  const std::string cmd = std::string("\"") + CAGEWARP_BINARY + "\" deform \"" + scene.mesh_file + "\" --cage \"" +
                          scene.cage_file + "\" --pose \"" + posed.string() + "\" --coords mvc -o \"" + cli.string() +
                          "\" > \"" + (dir / "cli.txt").string() + "\" 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << read_text(dir / "cli.txt");

  const cw::Mesh from_editor = cw::load_mesh(edited.string()), from_cli = cw::load_mesh(cli.string());
  ASSERT_EQ(from_editor.V.rows(), scene.mesh->V.rows());
  ASSERT_EQ(from_cli.V.rows(), scene.mesh->V.rows());
  EXPECT_LT((from_editor.V - from_cli.V).cwiseAbs().maxCoeff(), 2e-6 * diagonal);
  // The drag shows: equal results are not two copies of the scene's own pose.
  cw::bind_scene(scene);
  const Eigen::MatrixXd before = scene.binding->deform(scene.posed_cage);
  EXPECT_GT((from_cli.V - before).rowwise().norm().maxCoeff(), 0.3 * drag.norm());
}
