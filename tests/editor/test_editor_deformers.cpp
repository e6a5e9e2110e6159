// The editor's deformer tools: stack edits through the History (unit level, no window), and the real
// editor under Xvfb driven by scripts: a twist whose exported mesh is checked against the twist
// formula evaluated here, pick-and-pull (the picked vertex moves by delta, a vertex n+1 rings away not
// at all, ring i by S(i) delta), a lattice point drag, undo restoring the mesh, and the scene file
// keeping the edited stack inline.
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include "tests/test_util.h"
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <queue>
#include <set>
#include <tuple>
#include <sstream>

#include "app/edit_commands.h"
#include "app/editor_deformers.h"
#include "core/base/error.h"
#include "core/deformers/ffd_lattice.h"
#include "core/io/mesh_io.h"
#include "core/deformers/polyline_deformer.h"
#include "core/base/resources.h"
#include "core/scene/scene.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// A small closed mesh (a 2x2x4 box of quads, split into triangles) with a box cage around it.
cw::Scene small_scene() {
  cw::Scene scene;
  cw::Mesh mesh;
  const int nx = 3, ny = 3, nz = 5;  // grid points per side of a box made of its surface vertices
  std::vector<Eigen::Vector3d> points;
  std::map<std::tuple<int, int, int>, int> id;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k)
        if (i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1) {
          id[{i, j, k}] = int(points.size());
          points.emplace_back(0.5 * i - 0.5, 0.5 * j - 0.5, 0.5 * k - 1.0);
        }
  mesh.V.resize(Eigen::Index(points.size()), 3);
  for (size_t r = 0; r < points.size(); ++r) mesh.V.row(Eigen::Index(r)) = points[r].transpose();
  // Quads on the six faces of the grid box (orientation is irrelevant for these tests).
  auto quad = [&](std::tuple<int, int, int> a, std::tuple<int, int, int> b, std::tuple<int, int, int> c,
                  std::tuple<int, int, int> d) { mesh.F.push_back({id[a], id[b], id[c], id[d]}); };
  for (int j = 0; j + 1 < ny; ++j)
    for (int k = 0; k + 1 < nz; ++k)
      for (int i : {0, nx - 1}) quad({i, j, k}, {i, j + 1, k}, {i, j + 1, k + 1}, {i, j, k + 1});
  for (int i = 0; i + 1 < nx; ++i)
    for (int k = 0; k + 1 < nz; ++k)
      for (int j : {0, ny - 1}) quad({i, j, k}, {i + 1, j, k}, {i + 1, j, k + 1}, {i, j, k + 1});
  for (int i = 0; i + 1 < nx; ++i)
    for (int j = 0; j + 1 < ny; ++j)
      for (int k : {0, nz - 1}) quad({i, j, k}, {i + 1, j, k}, {i + 1, j + 1, k}, {i, j + 1, k});
  mesh.path = "grid box";
  scene.mesh = std::make_shared<const cw::Mesh>(mesh);
  scene.mesh_file = "/tmp/grid_box.obj";
  return scene;
}

Eigen::MatrixXd twist_about_z(const Eigen::MatrixXd& V, double k) {
  Eigen::MatrixXd out = V;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const double x = V(i, 0), y = V(i, 1), z = V(i, 2), c = std::cos(k * z), s = std::sin(k * z);
    out(i, 0) = x * c - y * s;
    out(i, 1) = x * s + y * c;
  }
  return out;
}

// Ring index of every vertex from `seed` over polygon edges (breadth first), -1 = unreachable.
std::vector<int> rings_from(const cw::Mesh& mesh, int seed) {
  std::vector<std::set<int>> adjacent(size_t(mesh.V.rows()));
  for (const auto& f : mesh.F)
    for (size_t c = 0; c < f.size(); ++c) {
      const int a = f[c], b = f[(c + 1) % f.size()];
      adjacent[size_t(a)].insert(b);
      adjacent[size_t(b)].insert(a);
    }
  std::vector<int> ring(adjacent.size(), -1);
  std::queue<int> queue;
  ring[size_t(seed)] = 0;
  queue.push(seed);
  while (!queue.empty()) {
    const int v = queue.front();
    queue.pop();
    for (int w : adjacent[size_t(v)])
      if (ring[size_t(w)] < 0) {
        ring[size_t(w)] = ring[size_t(v)] + 1;
        queue.push(w);
      }
  }
  return ring;
}

using cw_test::on_path;
using cw_test::read_text;

class EditorDeformers : public ::testing::Test {
 protected:
  void SetUp() override { dir = cw_test::fresh_test_dir("cagewarp_editor_deformers"); }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir);
  }
  // Runs the editor under a virtual X server on `scene` with `script`; returns the exit code.
  int run_script(const std::string& scene_path, const std::string& script, std::string& stderr_text) {
    const fs::path script_file = dir / "script.txt";
    std::ofstream(script_file) << script;
    const fs::path err = dir / "stderr.txt";
    const std::string cmd = cw_test::xvfb_prefix("1024x700x24") + "\"" + CAGEWARP_BINARY + "\" \"" + scene_path +
                            "\" --size 900x600 --script \"" + script_file.string() + "\" > \"" +
                            (dir / "stdout.txt").string() + "\" 2> \"" + err.string() + "\"";
    const int status = std::system(cmd.c_str());
    stderr_text = read_text(err);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  fs::path dir;
};

}  // namespace

// ---- model level: stack edits as commands ----

TEST_F(EditorDeformers, AddTwistSetParamUndoThroughHistory) {
  cw::Scene scene = small_scene();
  cw::app::History history;
  history.execute(cw::app::make_set_stack(scene, cw::app::add_deformer(scene, "twist", {{"k", 1.5}, {"origin", {0, 0, 0}}}),
                                          "Add twist"),
                  scene);
  ASSERT_TRUE(scene.stack);
  ASSERT_EQ(scene.stack->size(), 1);
  EXPECT_EQ(scene.stack->type(0), "twist");
  const Eigen::MatrixXd& V = scene.mesh->V;
  EXPECT_LT((scene.stack->apply(V, scene.mesh->F) - twist_about_z(V, 1.5)).cwiseAbs().maxCoeff(), 1e-12);

  // A slider drag: several mergeable set-param steps are one undo entry.
  for (double k : {1.0, 0.5, 0.25})
    history.execute(cw::app::make_set_stack(scene, cw::app::set_param(scene, 0, "k", k), "twist k", "param:0:k"),
                    scene, true);
  history.close_merge();
  EXPECT_EQ(history.undo_count(), 2u);
  EXPECT_LT((scene.stack->apply(V, scene.mesh->F) - twist_about_z(V, 0.25)).cwiseAbs().maxCoeff(), 1e-12);
  history.undo(scene);
  EXPECT_LT((scene.stack->apply(V, scene.mesh->F) - twist_about_z(V, 1.5)).cwiseAbs().maxCoeff(), 1e-12);

  // Disable, reorder and remove keep the JSON the truth.
  history.execute(cw::app::make_set_stack(scene, cw::app::add_deformer(scene, "taper"), "Add taper"), scene);
  history.execute(cw::app::make_set_stack(scene, cw::app::move_deformer(scene, 1, 0), "Move"), scene);
  EXPECT_EQ(scene.stack->type(0), "taper");
  history.execute(cw::app::make_set_stack(scene, cw::app::set_enabled(scene, 0, false), "Disable"), scene);
  EXPECT_FALSE(scene.stack->enabled(0));
  EXPECT_LT((scene.stack->apply(V, scene.mesh->F) - twist_about_z(V, 1.5)).cwiseAbs().maxCoeff(), 1e-12);
  history.execute(cw::app::make_set_stack(scene, cw::app::remove_deformer(scene, 0), "Remove"), scene);
  EXPECT_EQ(scene.stack->size(), 1);
  history.undo(scene);
  history.undo(scene);
  history.undo(scene);
  history.undo(scene);
  EXPECT_EQ(scene.stack->size(), 1);
  history.undo(scene);
  EXPECT_FALSE(scene.stack);
}

TEST_F(EditorDeformers, BadEditsThrowAndChangeNothing) {
  cw::Scene scene = small_scene();
  EXPECT_THROW(cw::app::add_deformer(scene, "twsit"), cw::Error);
  EXPECT_THROW(cw::app::add_deformer(scene, "pick", {{"vertex", 100000}, {"delta", {0, 1, 0}}}), cw::Error);
  EXPECT_THROW(cw::app::add_deformer(scene, "bend", {{"z_min", 1.0}, {"z_max", 0.5}}), cw::Error);
  EXPECT_THROW(cw::app::add_deformer(scene, "lattice", {{"dims", {1, 3, 3}}}), cw::Error);
  scene.stack = cw::app::add_deformer(scene, "twist", {{"k", 1.0}});
  EXPECT_THROW(cw::app::set_param(scene, 3, "k", 1.0), cw::Error);
  EXPECT_THROW(cw::app::set_param(scene, 0, "kk", 1.0), cw::Error);  // unknown field
  EXPECT_THROW(cw::app::set_param(scene, 0, "type", "taper"), cw::Error);
  EXPECT_THROW(cw::app::move_lattice_point(scene, 0, 0, Eigen::Vector3d(1, 0, 0)), cw::Error);  // not a lattice
  EXPECT_EQ(cw::app::parse_param_value("1.5").get<double>(), 1.5);
  EXPECT_EQ(cw::app::parse_param_value("0,1,2"), json::array({0.0, 1.0, 2.0}));
  EXPECT_EQ(cw::app::parse_param_value("z").get<std::string>(), "z");
  EXPECT_THROW(cw::app::parse_param_value("0,x,2"), cw::Error);
}

TEST_F(EditorDeformers, LatticePointMovesTheMeshAsTheFfdFormula) {
  cw::Scene scene = small_scene();
  scene.stack = cw::app::add_deformer(scene, "lattice", {{"dims", {3, 3, 3}}, {"interpolation", "bernstein"}});
  const Eigen::MatrixXd& V = scene.mesh->V;
  EXPECT_LT((scene.stack->apply(V, scene.mesh->F) - V).cwiseAbs().maxCoeff(), 1e-9) << "rest lattice = identity";
  const Eigen::Vector3d delta(0.3, -0.1, 0.2);
  scene.stack = cw::app::move_lattice_point(scene, 0, 26, delta);
  // Independent of the stack: the same fitted lattice bound directly.
  const cw::Lattice lattice = cw::fit_lattice(V, {3, 3, 3}, cw::LatticeInterpolation::Bernstein, 0.05);
  Eigen::MatrixXd P = lattice.rest_points();
  P.row(26) += delta.transpose();
  const Eigen::MatrixXd expected = cw::bind_lattice(V, lattice).deform(P);
  EXPECT_LT((scene.stack->apply(V, scene.mesh->F) - expected).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GT((expected - V).rowwise().norm().maxCoeff(), 0.01);
}

TEST_F(EditorDeformers, EditedStackIsSavedInlineAndReloads) {
  cw::Scene scene = small_scene();
  const fs::path mesh_path = dir / "box.obj";
  cw::save_mesh(mesh_path.string(), *scene.mesh);
  scene.mesh_file = mesh_path.string();
  scene.stack = cw::app::add_deformer(scene, "bend", {{"axis", "z"}});
  scene.stack = cw::app::add_deformer(scene, "twist", {{"k", 0.7}, {"enabled", false}});
  const fs::path saved = dir / "scene.json";
  cw::save_scene(scene, saved.string());
  const cw::Scene loaded = cw::load_scene(saved.string());
  ASSERT_TRUE(loaded.stack);
  ASSERT_EQ(loaded.stack->size(), 2);
  EXPECT_EQ(loaded.stack->type(0), "bend");
  EXPECT_FALSE(loaded.stack->enabled(1));
  EXPECT_LT((loaded.stack->apply(loaded.mesh->V, loaded.mesh->F) - scene.stack->apply(scene.mesh->V, scene.mesh->F))
                .cwiseAbs()
                .maxCoeff(),
            1e-9);
}

// ---- the real editor under Xvfb ----

TEST_F(EditorDeformers, ScriptedTwistPullLatticeAndUndoExportWhatTheFormulasSay) {
  ASSERT_TRUE(on_path("xvfb-run")) << "xvfb-run is not installed (Debian: apt-get install xvfb xauth)";
  // The bar scene is small; at rest its cage deformation is the identity (coordinates reproduce the
  // rest cage), so the exports can be compared with formulas applied to the rest mesh.
  const std::string scene_path = cw::resource_path("assets/bar_scene.json");
  cw::Scene scene = cw::load_scene(scene_path);
  cw::bind_scene(scene);
  const Eigen::MatrixXd base = scene.binding->deform(scene.posed_cage);
  const Eigen::MatrixXd& V = scene.mesh->V;
  ASSERT_LT((base - V).cwiseAbs().maxCoeff(), 1e-4);

  // A vertex in the middle of the bar for the pull, and its rings.
  Eigen::Index picked = 0;
  (V.rowwise() - Eigen::RowVector3d(0.25, 0.0, 0.0)).rowwise().squaredNorm().minCoeff(&picked);
  const std::vector<int> ring = rings_from(*scene.mesh, int(picked));
  const int n = 3;
  const double k = 1.0;
  const Eigen::Vector3d pull(0.05, 0.02, -0.03);

  const fs::path twist = dir / "twist.obj", half = dir / "half.obj", off = dir / "off.obj";
  const fs::path pulled = dir / "pulled.obj", lattice = dir / "lattice.obj", undone = dir / "undone.obj";
  const fs::path saved = dir / "saved.json", shot = dir / "shot.png";
  std::ostringstream s;
  s << std::setprecision(17) << "add-deformer twist k=1.5 axis=z origin=0,0,0\n"
    << "expect-deformers 1\n"
    << "export " << twist.string() << "\n"
    << "set-param 0 k 0.75\n"
    << "export " << half.string() << "\n"
    << "toggle-deformer 0\n"
    << "export " << off.string() << "\n"
    << "pick " << picked << "\n"
    << "set-falloff " << n << " " << k << "\n"
    << "pull " << pull.x() << " " << pull.y() << " " << pull.z() << "\n"
    << "expect-deformers 2\n"
    << "export " << pulled.string() << "\n"
    << "screenshot " << shot.string() << "\n"
    << "add-deformer lattice dims=3,3,3 interpolation=trilinear\n"
    << "move-lattice-point 26 0.2 0.1 0\n"
    << "export " << lattice.string() << "\n"
    << "wait 1\ncheck-gpu\n"  // the lattice tail's W on the GPU (sparse) = the CPU stack
    << "set-param 2 interpolation bernstein\nwait 1\ncheck-gpu\n"  // dense W
    << "undo\nundo\nundo\nundo\n"  // the interpolation, the lattice drag, the lattice, the pull
    << "export " << undone.string() << "\n"
    << "save-scene " << saved.string() << "\n"
    << "quit\n";
  std::string err;
  ASSERT_EQ(run_script(scene_path, s.str(), err), 0) << err;

  const double tol = 1e-6;
  EXPECT_LT((cw::load_mesh(twist.string()).V - twist_about_z(base, 1.5)).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((cw::load_mesh(half.string()).V - twist_about_z(base, 0.75)).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((cw::load_mesh(off.string()).V - base).cwiseAbs().maxCoeff(), tol) << "a disabled twist is skipped";

  const Eigen::MatrixXd got = cw::load_mesh(pulled.string()).V;
  ASSERT_EQ(got.rows(), base.rows());
  int checked_far = 0, checked_mid = 0;
  for (Eigen::Index v = 0; v < got.rows(); ++v) {
    const Eigen::Vector3d moved = (got.row(v) - base.row(v)).transpose();
    const int i = ring[size_t(v)];
    if (i == 0) {
      EXPECT_LT((moved - pull).norm(), tol) << "the picked vertex moves by delta";
    } else if (i < 0 || i > n) {
      EXPECT_LT(moved.norm(), tol) << "vertex " << v << " is " << i << " rings away";
      checked_far += i == n + 1;
    } else {
      const double S = 1.0 - std::pow(double(i) / (n + 1), k + 1);
      EXPECT_LT((moved - S * pull).norm(), tol) << "ring " << i;
      checked_mid += i == 2;
    }
  }
  EXPECT_GT(checked_far, 0);
  EXPECT_GT(checked_mid, 0);

  // Lattice fitted to the pulled mesh; point 26 (the +x +y +z corner) dragged.
  const cw::Lattice fitted = cw::fit_lattice(got, {3, 3, 3}, cw::LatticeInterpolation::Trilinear, 0.05);
  Eigen::MatrixXd P = fitted.rest_points();
  P.row(26) += Eigen::RowVector3d(0.2, 0.1, 0.0);
  const Eigen::MatrixXd expect_lattice = cw::bind_lattice(got, fitted).deform(P);
  const Eigen::MatrixXd got_lattice = cw::load_mesh(lattice.string()).V;
  EXPECT_LT((got_lattice - expect_lattice).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_GT((got_lattice - got).rowwise().norm().maxCoeff(), 0.02) << "the lattice drag moves the mesh";

  EXPECT_LT((cw::load_mesh(undone.string()).V - base).cwiseAbs().maxCoeff(), tol) << "undo restores";
  const cw::Scene reloaded = cw::load_scene(saved.string());
  ASSERT_TRUE(reloaded.stack);
  EXPECT_EQ(reloaded.stack->size(), 1);
  EXPECT_FALSE(reloaded.stack->enabled(0));
  EXPECT_TRUE(fs::exists(shot));
}

TEST_F(EditorDeformers, BadDeformerCommandNamesTheLine) {
  ASSERT_TRUE(on_path("xvfb-run"));
  const fs::path mesh = dir / "tetra.obj";
  std::ofstream(mesh) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  std::string err;
  EXPECT_NE(run_script(mesh.string(), "add-deformer twist k=1\nadd-deformer twsit k=1\nquit\n", err), 0);
  EXPECT_NE(err.find("script.txt:2"), std::string::npos) << err;
  EXPECT_NE(err.find("twsit"), std::string::npos) << err;
  EXPECT_NE(run_script(mesh.string(), "pick 7\nquit\n", err), 0);
  EXPECT_NE(err.find("does not exist"), std::string::npos) << err;
}

TEST_F(EditorDeformers, TimelineKeysInterpolatePoseAndParametersAndUndo) {
  ASSERT_TRUE(on_path("xvfb-run"));
  const std::string scene_path = cw::resource_path("assets/bar_scene.json");
  cw::Scene scene = cw::load_scene(scene_path);
  cw::bind_scene(scene);
  const Eigen::MatrixXd C0 = scene.posed_cage;
  Eigen::MatrixXd C1 = C0;
  const Eigen::RowVector3d drag(0.0, 0.3, 0.1);
  for (int h : {0, 1, 2}) C1.row(h) += drag;

  const fs::path mid = dir / "mid.obj", deleted = dir / "deleted.obj", again = dir / "again.obj";
  const fs::path saved = dir / "saved.json";
  std::ostringstream s;
  s << std::setprecision(17) << "add-deformer twist k=0 axis=z origin=0,0,0\n"
    << "key-pose 0\n"
    << "key-param 0 k 0\n"
    << "select 0 1 2\n"
    << "drag " << drag.x() << " " << drag.y() << " " << drag.z() << "\n"
    << "key-pose 2\n"
    << "set-param 0 k 2\n"
    << "key-param 0 k 2\n"
    << "time 1\n"
    << "export " << mid.string() << "\n"
    << "delete-key 2\n"
    << "time 1.5\n"
    << "export " << deleted.string() << "\n"
    << "undo\n"
    << "time 1\n"
    << "export " << again.string() << "\n"
    << "time 0\nplay\nwait 3\npause\n"
    << "save-scene " << saved.string() << "\n"
    << "quit\n";
  std::string err;
  ASSERT_EQ(run_script(scene_path, s.str(), err), 0) << err;

  // At t = 1: the pose halfway between the keys (linear), the twist factor halfway (k = 1).
  const Eigen::MatrixXd expect_mid = twist_about_z(scene.binding->deform(0.5 * (C0 + C1)), 1.0);
  EXPECT_LT((cw::load_mesh(mid.string()).V - expect_mid).cwiseAbs().maxCoeff(), 1e-6);
  // Without the keys at t = 2 only the rest keys remain: rest pose, k = 0.
  EXPECT_LT((cw::load_mesh(deleted.string()).V - scene.binding->deform(C0)).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((cw::load_mesh(again.string()).V - expect_mid).cwiseAbs().maxCoeff(), 1e-6) << "undo restores the keys";

  const cw::Scene reloaded = cw::load_scene(saved.string());
  ASSERT_EQ(reloaded.timeline.pose.size(), 2);
  EXPECT_LT((reloaded.timeline.pose.keys()[1].value - C1).cwiseAbs().maxCoeff(), 1e-12);
  ASSERT_EQ(reloaded.timeline.params.count("0.k"), 1u);
  EXPECT_EQ(reloaded.timeline.params.at("0.k").size(), 2);
  EXPECT_DOUBLE_EQ(reloaded.timeline.params.at("0.k").evaluate_scalar(1.0), 1.0);
}

TEST_F(EditorDeformers, TimelineKeysAreUndoableCommands) {
  cw::Scene scene = small_scene();
  cw::Mesh cage;
  cage.V = scene.mesh->V;
  scene.cage = std::make_shared<const cw::Mesh>(cage);
  scene.posed_cage = cage.V;
  cw::app::History history;
  history.execute(cw::app::make_set_keys(scene, cw::with_key(scene.timeline.pose, 0.0, scene.posed_cage), {}, "key"),
                  scene);
  Eigen::MatrixXd moved = scene.posed_cage;
  moved.array() += 1.0;
  history.execute(cw::app::make_set_keys(scene, cw::with_key(scene.timeline.pose, 4.0, moved), {}, "key"), scene);
  scene.timeline.time = 1.0;
  EXPECT_TRUE(cw::apply_timeline(scene));
  EXPECT_LT((scene.posed_cage - (scene.mesh->V.array() + 0.25).matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_FALSE(cw::apply_timeline(scene)) << "nothing changes at the same time";
  // Replacing a key at the same time keeps one key.
  EXPECT_EQ(cw::with_key(scene.timeline.pose, 4.0, scene.posed_cage).size(), 2);
  EXPECT_EQ(cw::without_key(scene.timeline.pose, 4.0).size(), 1);
  EXPECT_EQ(cw::without_key(scene.timeline.pose, 3.0).size(), 2);
  history.undo(scene);
  EXPECT_EQ(scene.timeline.pose.size(), 1);
  history.redo(scene);
  EXPECT_EQ(scene.timeline.pose.size(), 2);
}

TEST_F(EditorDeformers, ComparisonAnd2DViewsLeaveTheEditedMeshAlone) {
  ASSERT_TRUE(on_path("xvfb-run"));
  const std::string scene_path = cw::resource_path("assets/bar_scene.json");
  cw::Scene scene = cw::load_scene(scene_path);
  cw::bind_scene(scene);
  const fs::path shot = dir / "compare.png", out = dir / "out.obj";
  std::ostringstream s;
  s << "select 0 1 2\ndrag 0 0.2 0\n"
    << "compare original mvc bary\nwait 2\n"
    << "screenshot " << shot.string() << "\n"
    << "compare off\nview-2d on\nwait 1\ncheck-gpu\n"
    << "export " << out.string() << "\nquit\n";
  std::string err;
  ASSERT_EQ(run_script(scene_path, s.str(), err), 0) << err;
  Eigen::MatrixXd C = scene.posed_cage;
  for (int h : {0, 1, 2}) C(h, 1) += 0.2;
  EXPECT_LT((cw::load_mesh(out.string()).V - scene.binding->deform(C)).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_TRUE(fs::exists(shot));
  // Up to four methods (any of them, Somigliana included) beside the original; a fifth is refused.
  std::string err2;
  EXPECT_EQ(run_script(scene_path, "compare original mvc gc hc somig\nwait 2\ncompare off\nquit\n", err2), 0) << err2;
  EXPECT_NE(run_script(scene_path, "compare mvc gc hc somig bary\nquit\n", err2), 0);
  EXPECT_NE(err2.find("at most four"), std::string::npos) << err2;
  EXPECT_NE(run_script(scene_path, "compare gc gc\nquit\n", err2), 0);
  EXPECT_NE(err2.find("gc is listed twice"), std::string::npos) << err2;
}

TEST_F(EditorDeformers, SomiglianaPoissonRatioIsAnUndoableControlEdit) {
  // The bar bent by three handles; the Poisson ratio changes what is drawn and exported (GPU = CPU), and
  // undo brings the previous ratio back, all from one W.
  ASSERT_TRUE(on_path("xvfb-run"));
  const std::string scene_path = cw::resource_path("assets/bar_scene.json");
  cw::Scene scene = cw::load_scene(scene_path);
  const fs::path at_045 = dir / "nu045.obj", at_default = dir / "nu_default.obj";
  std::ostringstream s;
  s << "method somig\nselect 0 1 2\ndrag 0.3 0.2 0\n"
    << "poisson-ratio 0.45\nwait 2\ncheck-gpu\nexport " << at_045.string() << "\n"
    << "undo\nwait 2\ncheck-gpu\nexport " << at_default.string() << "\nquit\n";
  std::string err;
  ASSERT_EQ(run_script(scene_path, s.str(), err), 0) << err;
  Eigen::MatrixXd C = scene.posed_cage;
  for (int h : {0, 1, 2}) C.row(h) += Eigen::RowVector3d(0.3, 0.2, 0);
  const cw::CageBinding b = cw::bind_cage(scene.mesh->V, *scene.cage, cw::CoordMethod::Somigliana);
  const Eigen::MatrixXd expected_045 = b.W.apply_exact(b.controls(C, 0.45));
  const Eigen::MatrixXd expected_default = b.W.apply_exact(b.controls(C, cw::kDefaultPoissonRatio));
  EXPECT_GT((expected_045 - expected_default).cwiseAbs().maxCoeff(), 1e-3) << "the ratio must matter here";
  EXPECT_LT((cw::load_mesh(at_045.string()).V - expected_045).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((cw::load_mesh(at_default.string()).V - expected_default).cwiseAbs().maxCoeff(), 1e-5);
  std::string err2;
  EXPECT_NE(run_script(scene_path, "method somig\npoisson-ratio 0.5\nquit\n", err2), 0);
  EXPECT_NE(err2.find("Poisson ratio 0.5 is outside"), std::string::npos) << err2;
}

TEST_F(EditorDeformers, PickAtRayCastsTheShownMeshAndPullsOneVertexByDelta) {
  ASSERT_TRUE(on_path("xvfb-run"));
  const std::string scene_path = cw::resource_path("assets/bar_scene.json");
  cw::Scene scene = cw::load_scene(scene_path);
  cw::bind_scene(scene);
  const Eigen::MatrixXd base = scene.binding->deform(scene.posed_cage);
  const fs::path out = dir / "out.obj";
  // The view is framed on the bar, so the middle of the 3D view (left of the 360 px inspector) hits it.
  // n = 0 rings: only the picked vertex moves.
  const Eigen::Vector3d delta(0.0, 0.0, 0.15);
  std::ostringstream s;
  s << "frame-all\npick-at 270 300\nset-falloff 0 1\npull " << delta.x() << " " << delta.y() << " " << delta.z()
    << "\nexport " << out.string() << "\nquit\n";
  std::string err;
  ASSERT_EQ(run_script(scene_path, s.str(), err), 0) << err;
  const Eigen::MatrixXd got = cw::load_mesh(out.string()).V;
  ASSERT_EQ(got.rows(), base.rows());
  int moved = 0;
  for (Eigen::Index v = 0; v < got.rows(); ++v) {
    const Eigen::Vector3d d = (got.row(v) - base.row(v)).transpose();
    if (d.norm() > 1e-9) {
      ++moved;
      EXPECT_LT((d - delta).norm(), 1e-9) << "vertex " << v;
      EXPECT_NEAR(Eigen::Vector2d(base(v, 0), base(v, 1)).norm(), 0.25, 0.02) << "a vertex on the bar's surface";
    }
  }
  EXPECT_EQ(moved, 1);
}

// File > Export animation: the timeline sampled at its fps into morph targets; frame k re-read from
// the file (base + target k) is the twist with the keyed rate interpolated at t_k, and the file is
// valid glTF.
TEST_F(EditorDeformers, ScriptedAnimationExportSamplesTheTimeline) {
  ASSERT_TRUE(on_path("xvfb-run")) << "xvfb-run is not installed (Debian: apt-get install xvfb xauth)";
  const std::string scene_path = cw::resource_path("assets/bar_scene.json");
  const fs::path glb = dir / "twist_anim.glb", bad = dir / "anim.obj", saved = dir / "keyed.json", cli = dir / "cli.glb";
  std::ostringstream s;
  s << "add-deformer twist k=0 axis=z origin=0,0,0\n"
    << "key-param 0 k 0\n"
    << "set-param 0 k 1.2\n"
    << "key-param 0 k 1\n"
    << "fps 4\n"
    << "time 0.5\n"
    << "export-animation " << glb.string() << "\n"
    << "expect-time 0.5\n"  // sampling works on a copy: the editor stays where it was
    << "save-scene " << saved.string() << "\n"
    << "quit\n";
  std::string err;
  ASSERT_EQ(run_script(scene_path, s.str(), err), 0) << err;

  tinygltf::Model model, cli_model;
  tinygltf::TinyGLTF loader;
  std::string gerr, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &gerr, &warn, glb.string())) << gerr;
  // `cagewarp export-anim` of the saved scene samples the same animation (the stack and its keys).
  const cw_test::CommandResult e = cw_test::run_command("'" + std::string(CAGEWARP_BINARY) + "' export-anim '" +
                                                        saved.string() + "' --fps 4 -o '" + cli.string() + "'");
  ASSERT_EQ(e.status, 0) << e.output;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&cli_model, &gerr, &warn, cli.string())) << gerr;
  const auto floats_of = [](const tinygltf::Model& model, int accessor) {
    const tinygltf::Accessor& a = model.accessors.at(size_t(accessor));
    const tinygltf::BufferView& v = model.bufferViews.at(size_t(a.bufferView));
    const float* p = reinterpret_cast<const float*>(model.buffers.at(0).data.data() + v.byteOffset + a.byteOffset);
    const int n = a.type == TINYGLTF_TYPE_VEC3 ? 3 : 1;
    Eigen::MatrixXd M(Eigen::Index(a.count), n);
    for (size_t i = 0; i < a.count; ++i)
      for (int c = 0; c < n; ++c) M(Eigen::Index(i), c) = p[i * n + size_t(c)];
    return M;
  };
  const auto floats = [&](int accessor) { return floats_of(model, accessor); };
  const auto& prim = model.meshes.at(0).primitives.at(0);
  ASSERT_EQ(prim.targets.size(), 5u);  // t = 0, 0.25, 0.5, 0.75, 1
  const Eigen::MatrixXd base = floats(prim.attributes.at("POSITION"));
  const Eigen::MatrixXd times = floats(model.animations.at(0).samplers.at(0).input);
  for (int k = 0; k < 5; ++k) {
    EXPECT_NEAR(times(k, 0), 0.25 * k, 1e-6);
    const Eigen::MatrixXd frame = base + floats(prim.targets[size_t(k)].at("POSITION"));
    // The cage deformation at rest reproduces the mesh to ~1e-4 (see the test above).
    EXPECT_LT((frame - twist_about_z(base, 1.2 * 0.25 * k)).cwiseAbs().maxCoeff(), 3e-4) << "frame " << k;
  }
  EXPECT_GT((base + floats(prim.targets[4].at("POSITION")) - base).cwiseAbs().maxCoeff(), 0.05) << "the mesh moves";
  const auto& cli_prim = cli_model.meshes.at(0).primitives.at(0);
  ASSERT_EQ(cli_prim.targets.size(), prim.targets.size());
  for (size_t k = 0; k < prim.targets.size(); ++k)
    EXPECT_LT((floats_of(cli_model, cli_prim.attributes.at("POSITION")) +
               floats_of(cli_model, cli_prim.targets[k].at("POSITION")) - base - floats(prim.targets[k].at("POSITION")))
                  .cwiseAbs()
                  .maxCoeff(),
              1e-5)
        << "CLI frame " << k << " = editor frame";
  const cw_test::CommandResult v =
      cw_test::run_command("node '" + std::string(CAGEWARP_SOURCE_DIR) + "/tests/validate_gltf.js' '" + glb.string() + "'");
  EXPECT_EQ(v.status, 0) << v.output;

  // Bad input: a mesh extension, or nothing keyed, is one clear error and no file.
  std::ostringstream b1;
  b1 << "add-deformer twist k=0.5\nkey-param 0 k 0\nexport-animation " << bad.string() << "\nquit\n";
  EXPECT_NE(run_script(scene_path, b1.str(), err), 0);
  EXPECT_NE(err.find("animation export writes .glb or .gltf"), std::string::npos) << err;
  std::ostringstream b2;
  b2 << "export-animation " << glb.string() << "x.glb\nquit\n";
  EXPECT_NE(run_script(scene_path, b2.str(), err), 0);
  EXPECT_NE(err.find("no keys"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(bad));
}

// File > Export animation as a skin (script: export-animation-skin K PATH): a cage-pose timeline is
// written with one joint per cage vertex and K influences; with a deformer on the timeline it is
// refused (a skin holds the cage pose alone) and nothing is written.
TEST_F(EditorDeformers, ScriptedCagePoseAnimationExportsAsASkin) {
  ASSERT_TRUE(on_path("xvfb-run")) << "xvfb-run is not installed (Debian: apt-get install xvfb xauth)";
  const std::string scene_path = cw::resource_path("assets/bar_scene.json");
  const fs::path glb = dir / "skin_anim.glb", refused = dir / "refused.glb";
  std::string err;
  ASSERT_EQ(run_script(scene_path,
                       "key-pose 0\nselect 0 1\ndrag 0.2 0 0.1\nkey-pose 1\nfps 4\nexport-animation-skin 8 " +
                           glb.string() + "\nquit\n",
                       err),
            0)
      << err;
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string gerr, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &gerr, &warn, glb.string())) << gerr;
  const cw::Scene scene = cw::load_scene(scene_path);
  ASSERT_EQ(model.skins.size(), 1u);
  EXPECT_EQ(model.skins[0].joints.size(), size_t(scene.cage->V.rows()));
  EXPECT_EQ(model.meshes.at(0).primitives.at(0).attributes.count("WEIGHTS_1"), 1u);
  EXPECT_EQ(model.animations.at(0).channels.size(), size_t(scene.cage->V.rows()));
  const cw_test::CommandResult v =
      cw_test::run_command("node '" + std::string(CAGEWARP_SOURCE_DIR) + "/tests/validate_gltf.js' '" + glb.string() + "'");
  EXPECT_NE(v.output.find("errors: 0 warnings: 0"), std::string::npos) << v.output;

  EXPECT_NE(run_script(scene_path, "add-deformer twist k=0.5\nkey-param 0 k 0\nkey-pose 0\nexport-animation-skin 4 " +
                                       refused.string() + "\nquit\n",
                       err),
            0);
  EXPECT_NE(err.find("a skin export needs an animation of the cage pose alone"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(refused));
}

// Lattice points on the timeline: keyed at 0 and 1, the lattice at t = 0.5 has the mean points, and
// since a lattice is linear in its points the mesh there is the mean of the two keyed meshes. The
// keys survive a scene save (stack_keys "0.points": one [x, y, z] per point and key).
TEST_F(EditorDeformers, ScriptedLatticePointKeysInterpolate) {
  ASSERT_TRUE(on_path("xvfb-run")) << "xvfb-run is not installed (Debian: apt-get install xvfb xauth)";
  const std::string scene_path = cw::resource_path("assets/bar_scene.json");
  const fs::path a = dir / "t0.obj", b = dir / "t1.obj", mid = dir / "mid.obj", saved = dir / "keys.json";
  std::ostringstream s;
  s << "add-deformer lattice dims=3,3,4 interpolation=bernstein\n"
    << "key-param 0 points 0\n"
    << "move-lattice-point 0 30 0.15 -0.1 0.05\n"
    << "key-param 0 points 1\n"
    << "time 0\nexport " << a.string() << "\n"
    << "time 1\nexport " << b.string() << "\n"
    << "time 0.5\nexport " << mid.string() << "\n"
    << "save-scene " << saved.string() << "\n"
    << "quit\n";
  std::string err;
  ASSERT_EQ(run_script(scene_path, s.str(), err), 0) << err;
  const Eigen::MatrixXd A = cw::load_mesh(a.string()).V, B = cw::load_mesh(b.string()).V, M = cw::load_mesh(mid.string()).V;
  EXPECT_GT((B - A).cwiseAbs().maxCoeff(), 1e-2) << "the keyed drag moves the mesh";
  EXPECT_LT((M - 0.5 * (A + B)).cwiseAbs().maxCoeff(), 1e-5);
  const json doc = json::parse(cw_test::read_text(saved));
  ASSERT_TRUE(doc.contains("stack_keys")) << doc.dump();
  const json& keys = doc["stack_keys"]["0.points"];
  ASSERT_EQ(keys.size(), 2u);
  EXPECT_EQ(keys[1]["value"].size(), 36u);
  // Reloaded, the timeline evaluates the same mean at t = 0.5.
  cw::Scene loaded = cw::load_scene(saved.string());
  ASSERT_EQ(loaded.timeline.params.count("0.points"), 1u);
  loaded.timeline.time = 0.5;
  cw::apply_timeline(loaded);
  cw::bind_scene(loaded);
  const Eigen::MatrixXd again = loaded.stack->apply(loaded.binding->deform(loaded.posed_cage), loaded.mesh->F);
  EXPECT_LT((again - M).cwiseAbs().maxCoeff(), 1e-5);
}

// The polyline deformer in the editor: added along the mesh's longest side, its points dragged with
// the Points tool; the export equals cw::bind_polyline on the positions the polyline receives, the
// mesh bends without tearing (neighbouring vertices stay close), and undo restores the rest mesh.
TEST_F(EditorDeformers, ScriptedPolylineBendMatchesBindPolyline) {
  ASSERT_TRUE(on_path("xvfb-run")) << "xvfb-run is not installed (Debian: apt-get install xvfb xauth)";
  const std::string scene_path = cw::resource_path("assets/bar_scene.json");
  const fs::path bent = dir / "bent.obj", undone = dir / "undone.obj", saved = dir / "polyline.json";
  std::ostringstream s;
  s << "add-deformer polyline count=5\n"
    << "move-lattice-point 0 4 0.3 0.1 0\n"
    << "move-lattice-point 0 3 0.1 0 0\n"
    << "export " << bent.string() << "\n"
    << "save-scene " << saved.string() << "\n"
    << "undo\nundo\n"
    << "export " << undone.string() << "\n"
    << "quit\n";
  std::string err;
  ASSERT_EQ(run_script(scene_path, s.str(), err), 0) << err;

  cw::Scene scene = cw::load_scene(scene_path);
  cw::bind_scene(scene);
  const Eigen::MatrixXd input = scene.binding->deform(scene.posed_cage);  // what the stack receives
  const json doc = json::parse(cw_test::read_text(saved));
  const json& entry = doc["stack"]["deformers"][0];
  ASSERT_EQ(entry["type"], "polyline");
  auto points = [](const json& p) {
    Eigen::MatrixXd P(Eigen::Index(p.size()), 3);
    for (size_t i = 0; i < p.size(); ++i)
      for (int a = 0; a < 3; ++a) P(Eigen::Index(i), a) = p[i][size_t(a)].get<double>();
    return P;
  };
  const Eigen::MatrixXd rest = points(entry["rest"]), posed = points(entry["posed"]);
  ASSERT_EQ(rest.rows(), 5);
  // Along the bar's long axis (z, from -1 to 1), through its middle.
  EXPECT_NEAR(rest(0, 2), input.col(2).minCoeff(), 1e-6);
  EXPECT_NEAR(rest(4, 2), input.col(2).maxCoeff(), 1e-6);
  EXPECT_NEAR(posed(4, 0) - rest(4, 0), 0.3, 1e-9);
  const Eigen::MatrixXd expected = cw::bind_polyline(input, rest).deform(posed);
  const cw::Mesh got = cw::load_mesh(bent.string());
  EXPECT_LT((got.V - expected).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_GT((got.V - input).cwiseAbs().maxCoeff(), 0.1) << "the mesh bends";
  // No tearing: no mesh edge is stretched much more than the largest rest edge times the bend.
  double rest_max = 0, bent_max = 0;
  for (const auto& f : got.F)
    for (size_t c = 0; c < f.size(); ++c) {
      const int a = f[c], b = f[(c + 1) % f.size()];
      rest_max = std::max(rest_max, (input.row(a) - input.row(b)).norm());
      bent_max = std::max(bent_max, (got.V.row(a) - got.V.row(b)).norm());
    }
  EXPECT_LT(bent_max, 2.0 * rest_max);
  EXPECT_LT((cw::load_mesh(undone.string()).V - input).cwiseAbs().maxCoeff(), 1e-5);
}
