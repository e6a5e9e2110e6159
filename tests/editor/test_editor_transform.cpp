// End to end under Xvfb: the editor's transforms driven by scripts on the bundled bar and creature
// scenes, each result read back from save-scene's inline "posed_cage" and checked against its formula:
// rotation and scale about the centroid, soft selection weights S(r) over the cage's polygon-edge
// rings, mirror partners, the modal transform (typed value, axis, cancel restores bit for bit), undo /
// redo, select linked / grow / shrink, hidden handles, and check-gpu (GPU W*C = CPU) after the edits.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/base/resources.h"
#include "core/io/mesh_io.h"
#include "core/scene/scene.h"
#include "render/image.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace {

class EditorTransform : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = cw_test::fresh_test_dir("cagewarp_editor_transform");
    ASSERT_TRUE(cw_test::on_path("xvfb-run")) << "the editor tests need xvfb-run (apt-get install xvfb xauth)";
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir);
  }
  cw_test::CommandResult run(const std::string& scene, const std::string& script) {
    const fs::path file = dir / "script.txt";
    std::ofstream(file) << script;
    return cw_test::run_command(cw_test::xvfb_prefix() + "\"" CAGEWARP_BINARY "\" \"" + scene +
                                "\" --size 800x500 --script \"" + file.string() + "\"");
  }
  Eigen::MatrixXd saved_pose(const std::string& name) { return cw::load_scene((dir / name).string()).posed_cage; }
  std::string save(const std::string& name) { return "save-scene " + (dir / name).string() + "\n"; }
  fs::path dir;
};

Eigen::Vector3d centroid(const Eigen::MatrixXd& P, const std::vector<int>& sel) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i : sel) c += P.row(i).transpose();
  return c / double(sel.size());
}

// Expected: the selected rows mapped by p -> c + L (p - c), the others unchanged.
Eigen::MatrixXd about_centroid(const Eigen::MatrixXd& P, const std::vector<int>& sel, const Eigen::Matrix3d& L) {
  const Eigen::Vector3d c = centroid(P, sel);
  Eigen::MatrixXd out = P;
  for (int i : sel) out.row(i) = (c + L * (P.row(i).transpose() - c)).transpose();
  return out;
}

Eigen::Matrix3d rotation(const Eigen::Vector3d& axis, double degrees) {
  return Eigen::AngleAxisd(degrees * M_PI / 180.0, axis.normalized()).toRotationMatrix();
}

// Breadth-first ring distance over the faces' edges (consecutive corners), written out here.
std::vector<int> rings_from(const cw::Mesh& cage, int seed) {
  std::vector<std::set<int>> next(size_t(cage.V.rows()));
  for (const auto& f : cage.F)
    for (size_t k = 0; k < f.size(); ++k) {
      next[size_t(f[k])].insert(f[(k + 1) % f.size()]);
      next[size_t(f[(k + 1) % f.size()])].insert(f[k]);
    }
  std::vector<int> ring(next.size(), -1);
  std::vector<int> queue = {seed};
  ring[size_t(seed)] = 0;
  for (size_t q = 0; q < queue.size(); ++q)
    for (int w : next[size_t(queue[q])])
      if (ring[size_t(w)] < 0) ring[size_t(w)] = ring[size_t(queue[q])] + 1, queue.push_back(w);
  return ring;
}

std::string list(const std::vector<int>& v) {
  std::string s;
  for (int i : v) s += " " + std::to_string(i);
  return s;
}

}  // namespace

TEST_F(EditorTransform, BarRotateScaleSoftMirrorModalUndo) {
  const std::string scene_path = cw::resource_path("assets/bar_scene.json");
  const cw::Scene scene = cw::load_scene(scene_path);
  const Eigen::MatrixXd& rest = scene.posed_cage;
  std::vector<int> top;  // the handles at the bar's +z end
  for (Eigen::Index i = 0; i < rest.rows(); ++i)
    if (rest(i, 2) > 0.8) top.push_back(int(i));
  ASSERT_GE(top.size(), 9u);
  // A handle in the middle of a side (x = +0.35), for soft selection and mirror.
  int side = -1;
  for (Eigen::Index i = 0; i < rest.rows(); ++i)
    if (std::abs(rest(i, 0) - 0.35) < 1e-9 && std::abs(rest(i, 1)) < 1e-9 && std::abs(rest(i, 2)) < 0.2) side = int(i);
  ASSERT_GE(side, 0);
  const std::vector<int> ring = rings_from(*scene.cage, side);
  int neighbours = 0;
  for (int r : ring) neighbours += r == 1;

  std::ostringstream s;
  s << std::setprecision(17);
  s << "frame-all\n"
    << "select" << list(top) << "\n"
    << "rotate 0.2 0.3 1 30\n" << save("rotated.json") << "check-gpu\n"
    << "scale 1.5\n" << save("scaled.json")
    << "scale 1 2 0.5\n" << save("scaled3.json")
    << "undo\n" << save("undone.json")
    << "redo\n" << save("redone.json")
    << "reset-pose\nselect " << side << "\n"
    << "grow\nexpect-selected " << 1 + neighbours << "\nshrink\nexpect-selected 1\n"
    << "select " << side << "\nselect-linked\nexpect-selected " << rest.rows() << "\n"
    << "select " << side << "\n"
    << "soft-select 3 1\ndrag 0 0.1 0.05\n" << save("soft.json") << "check-gpu\n"
    << "soft-select off\nreset-pose\n"
    << "mirror x\nexpect-mirror-partners " << rest.rows() << "\n"
    << "drag 0.05 0.1 0\n" << save("mirror.json")
    << "mirror off\nreset-pose\n" << save("reset.json")
    << "select" << list(top) << "\n"
    << "transform rotate\ntransform-mouse 60 -40\n"
    << "export " << (dir / "during.obj").string() << "\n"
    << "transform-cancel\n" << save("cancelled.json")
    << "transform rotate\ntransform-axis z\ntransform-type 45\ntransform-mouse 30 10\ntransform-confirm\n"
    << save("modal.json") << "check-gpu\n"
    << "undo\n" << save("modal_undone.json")
    << "select" << list({top[0], top[1]}) << "\nlock\nselect" << list(top) << "\n"
    << "rotate 0.2 0.3 1 30\n" << save("locked.json") << "unlock\n"
    << "quit\n";
  const auto r = run(scene_path, s.str());
  ASSERT_EQ(r.status, 0) << r.output;

  const double tol = 1e-12;
  const Eigen::MatrixXd rotated = about_centroid(rest, top, rotation({0.2, 0.3, 1}, 30));
  EXPECT_LT((saved_pose("rotated.json") - rotated).cwiseAbs().maxCoeff(), tol);
  EXPECT_GT((rotated - rest).cwiseAbs().maxCoeff(), 0.05) << "the rotation moves the handles";
  const Eigen::MatrixXd scaled = about_centroid(rotated, top, 1.5 * Eigen::Matrix3d::Identity());
  EXPECT_LT((saved_pose("scaled.json") - scaled).cwiseAbs().maxCoeff(), tol);
  const Eigen::MatrixXd scaled3 = about_centroid(scaled, top, Eigen::Vector3d(1, 2, 0.5).asDiagonal().toDenseMatrix());
  EXPECT_LT((saved_pose("scaled3.json") - scaled3).cwiseAbs().maxCoeff(), tol);
  EXPECT_TRUE(saved_pose("undone.json") == saved_pose("scaled.json")) << "undo restores exactly";
  EXPECT_TRUE(saved_pose("redone.json") == saved_pose("scaled3.json"));

  // Soft selection: handle i moves by S(r_i) (0, 0.1, 0.05), n = 3, k = 1: S(r) = 1 - (r/4)^2.
  const Eigen::MatrixXd soft = saved_pose("soft.json");
  int affected = 0;
  for (Eigen::Index i = 0; i < rest.rows(); ++i) {
    const int r_i = ring[size_t(i)];
    const double S = r_i <= 3 ? 1.0 - std::pow(r_i / 4.0, 2) : 0.0;
    EXPECT_LT((soft.row(i) - rest.row(i) - S * Eigen::RowVector3d(0, 0.1, 0.05)).norm(), tol) << "handle " << i;
    affected += S > 0;
  }
  EXPECT_GT(affected, 1 + neighbours) << "more than one ring";

  // Mirror across x = 0 (the rest cage's centre): the partner at -x moves by (-0.05, 0.1, 0).
  const Eigen::MatrixXd mirror = saved_pose("mirror.json");
  int partner = -1;
  for (Eigen::Index i = 0; i < rest.rows(); ++i)
    if ((rest.row(i) - Eigen::RowVector3d(-rest(side, 0), rest(side, 1), rest(side, 2))).norm() < 1e-9) partner = int(i);
  ASSERT_GE(partner, 0);
  EXPECT_LT((mirror.row(side) - rest.row(side) - Eigen::RowVector3d(0.05, 0.1, 0)).norm(), tol);
  EXPECT_LT((mirror.row(partner) - rest.row(partner) - Eigen::RowVector3d(-0.05, 0.1, 0)).norm(), tol);
  int moved = 0;
  for (Eigen::Index i = 0; i < rest.rows(); ++i) moved += mirror.row(i) != rest.row(i);
  EXPECT_EQ(moved, 2);

  // Modal: the preview moved the mesh, cancel restored the handles bit for bit, a typed 45 about Z
  // (the mouse does not matter once a number is typed) equals rotate 0 0 1 45; undo restores.
  const Eigen::MatrixXd reset = saved_pose("reset.json");
  EXPECT_TRUE(reset == rest);
  const cw::Mesh during = cw::load_mesh((dir / "during.obj").string());
  cw::Scene bound = scene;
  cw::bind_scene(bound);
  EXPECT_GT((during.V - bound.deformed_vertices()).cwiseAbs().maxCoeff(), 1e-3) << "the preview shows the transform";
  EXPECT_TRUE(saved_pose("cancelled.json") == rest) << "cancel restores the handles bit for bit";
  EXPECT_LT((saved_pose("modal.json") - about_centroid(rest, top, rotation({0, 0, 1}, 45))).cwiseAbs().maxCoeff(), tol);
  EXPECT_TRUE(saved_pose("modal_undone.json") == rest);

  // Locked handles keep their positions; the others turn about the whole selection's centroid.
  const Eigen::MatrixXd locked = saved_pose("locked.json");
  for (size_t k = 0; k < top.size(); ++k) {
    const int i = top[k];
    if (k < 2) EXPECT_TRUE(locked.row(i) == rest.row(i)) << "locked handle " << i;
    else EXPECT_LT((locked.row(i) - rotated.row(i)).norm(), tol) << "handle " << i;
  }
}

TEST_F(EditorTransform, CreatureRotateAndScaleAboutTheCentroid) {
  const std::string scene_path = cw::resource_path("assets/default_scene.json");
  const cw::Scene scene = cw::load_scene(scene_path);
  const Eigen::MatrixXd& posed = scene.posed_cage;
  std::vector<int> sel;  // the upper third of the handles
  const double y_cut = posed.col(1).minCoeff() + 0.66 * (posed.col(1).maxCoeff() - posed.col(1).minCoeff());
  for (Eigen::Index i = 0; i < posed.rows(); ++i)
    if (posed(i, 1) > y_cut) sel.push_back(int(i));
  ASSERT_GT(sel.size(), 3u);
  std::ostringstream s;
  s << "select" << list(sel) << "\nrotate 1 1 0 25\n" << save("rotated.json") << "check-gpu\n"
    << "scale 0.8\n" << save("scaled.json") << "check-gpu\nquit\n";
  const auto r = run(scene_path, s.str());
  ASSERT_EQ(r.status, 0) << r.output;
  const Eigen::MatrixXd rotated = about_centroid(posed, sel, rotation({1, 1, 0}, 25));
  EXPECT_LT((saved_pose("rotated.json") - rotated).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((saved_pose("scaled.json") - about_centroid(rotated, sel, 0.8 * Eigen::Matrix3d::Identity()))
                .cwiseAbs().maxCoeff(), 1e-12);
}

TEST_F(EditorTransform, BadTransformCommandsNameTheLine) {
  const std::string scene_path = cw::resource_path("assets/bar_scene.json");
  auto r = run(scene_path, "select-none\nrotate 0 0 1 30\nquit\n");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("script.txt:2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no handles selected"), std::string::npos) << r.output;
  r = run(scene_path, "select 0\nrotate 0 0 0 30\nquit\n");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("has no direction"), std::string::npos) << r.output;
  r = run(scene_path, "scale 1 2\nquit\n");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("wrong number of arguments"), std::string::npos) << r.output;
  r = run(scene_path, "soft-select 2.5 1\nquit\n");
  EXPECT_NE(r.status, 0);
  r = run(scene_path, "select 0\ntransform rotate\nundo\nquit\n");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("a transform is running"), std::string::npos) << r.output;
  r = run(scene_path, "select-none\nhide\nquit\n");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("hide: no handles selected"), std::string::npos) << r.output;
  r = run(scene_path, "transform-confirm\nquit\n");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("no transform is running"), std::string::npos) << r.output;
}

// A press, move and release delivered within one frame (queued as GLFW sends them): the press picks
// the handle under the press position, the drag moves it, the release ends it: one undo step.
TEST_F(EditorTransform, PressMoveReleaseWithinOneFrameIsNotLost) {
  const std::string scene_path = cw::resource_path("assets/bar_scene.json");
  const cw::Scene scene = cw::load_scene(scene_path);
  const Eigen::MatrixXd& rest = scene.posed_cage;
  Eigen::Index handle = 0;
  rest.col(2).maxCoeff(&handle);  // an end handle, in front in the framed view
  std::ostringstream s;
  s << "camera 30 20\nframe-all\nselect-none\n"
    << "drag-handle-gesture " << handle << " 60 -40\nexpect-selected 1\n" << save("gesture.json") << "check-gpu\n"
    << "undo\n" << save("undone.json") << "quit\n";
  const auto r = run(scene_path, s.str());
  ASSERT_EQ(r.status, 0) << r.output;
  const Eigen::MatrixXd moved = saved_pose("gesture.json");
  int changed = 0;
  for (Eigen::Index i = 0; i < rest.rows(); ++i) changed += moved.row(i) != rest.row(i);
  EXPECT_EQ(changed, 1) << "only the pressed handle moves";
  EXPECT_GT((moved.row(handle) - rest.row(handle)).norm(), 0.05) << "the drag within the frame is applied";
  EXPECT_TRUE(saved_pose("undone.json") == rest) << "the gesture is one undo step";
}

// The same drag spread over frames, one move each (drag-handle-frames, the editor's drag-frame
// measurement): it ends where the one-frame gesture ends, is one undo step, and reports the frames.
TEST_F(EditorTransform, DragOverFramesEndsWhereTheGestureEnds) {
  const std::string scene_path = cw::resource_path("assets/bar_scene.json");
  const cw::Scene scene = cw::load_scene(scene_path);
  const Eigen::MatrixXd& rest = scene.posed_cage;
  Eigen::Index handle = 0;
  rest.col(2).maxCoeff(&handle);
  std::ostringstream s;
  s << "camera 30 20\nframe-all\nselect-none\n"
    << "drag-handle-gesture " << handle << " 60 -40\n" << save("gesture.json") << "undo\n"
    << "drag-handle-frames " << handle << " 60 -40 5\nexpect-selected 1\n" << save("frames.json") << "check-gpu\n"
    << "undo\n" << save("undone.json") << "quit\n";
  const auto r = run(scene_path, s.str());
  ASSERT_EQ(r.status, 0) << r.output;
  const Eigen::MatrixXd moved = saved_pose("frames.json");
  EXPECT_GT((moved.row(handle) - rest.row(handle)).norm(), 0.05) << "the drag moves the handle";
  EXPECT_LT((moved - saved_pose("gesture.json")).cwiseAbs().maxCoeff(), 1e-6) << "the same end point";
  EXPECT_TRUE(saved_pose("undone.json") == rest) << "the drag is one undo step";
  double median = -1, lo = -1, hi = -1, release = -1, deform = -1;
  int frames = 0, moving_frames = 0;
  const auto at = r.output.find("drag-frames-ms");
  ASSERT_NE(at, std::string::npos) << r.output;
  ASSERT_EQ(std::sscanf(r.output.c_str() + at,
                        "drag-frames-ms median %lf min %lf max %lf release %lf (%d frames, %d moved); passes: deform %lf",
                        &median, &lo, &hi, &release, &frames, &moving_frames, &deform),
            7)
      << r.output;
  EXPECT_EQ(frames, 5);
  EXPECT_EQ(moving_frames, 5) << "every frame's move drags the handle further";
  EXPECT_GT(deform, 0.0) << "and the mesh is deformed again in the drag frames";
  EXPECT_GT(lo, 0.0);
  EXPECT_LE(lo, median);
  EXPECT_LE(median, hi);
  EXPECT_GT(release, 0.0);
}

// The same transform system on lattice points (the Points tool): a grab along Y by a typed 0.1 with
// soft selection n = 1, k = 0 moves the picked point by 0.1 and its grid neighbours by S(1) = 1/2.
TEST_F(EditorTransform, LatticePointsGrabWithSoftSelection) {
  const std::string scene_path = cw::resource_path("assets/bar_scene.json");
  std::ostringstream s;
  s << "add-deformer lattice dims=3,3,3\nmove-lattice-point 0 13 0 0 0\n"
    << "soft-select 1 0\ntransform grab\ntransform-axis y\ntransform-type 0.1\ntransform-confirm\n"
    << save("lattice.json") << "check-gpu\nundo\n" << save("lattice_undone.json") << "quit\n";
  const auto r = run(scene_path, s.str());
  ASSERT_EQ(r.status, 0) << r.output;
  auto points = [&](const std::string& name) {
    std::ifstream in(dir / name);
    const nlohmann::json doc = nlohmann::json::parse(in);
    const nlohmann::json& list = doc.at("stack").at("deformers").at(0).at("points");
    Eigen::MatrixXd P(Eigen::Index(list.size()), 3);
    for (size_t i = 0; i < list.size(); ++i)
      for (int a = 0; a < 3; ++a) P(Eigen::Index(i), a) = list[i][size_t(a)].get<double>();
    return P;
  };
  const Eigen::MatrixXd moved = points("lattice.json"), rest = points("lattice_undone.json");
  ASSERT_EQ(moved.rows(), 27);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) {
        const int ring = std::abs(i - 1) + std::abs(j - 1) + std::abs(k - 1);
        const double S = ring == 0 ? 1.0 : ring == 1 ? 0.5 : 0.0;
        const int index = (i * 3 + j) * 3 + k;
        EXPECT_LT((moved.row(index) - rest.row(index) - Eigen::RowVector3d(0, 0.1 * S, 0)).norm(), 1e-12)
            << "point " << index << " ring " << ring;
      }
}

// Hidden handles: not drawn (the view's pixels change when they are hidden and come back exactly when
// they are shown again), not picked by a press, box-select, select-all-like invert or linked; they stay
// put under drags, soft selection included, while the mesh still follows the posed cage (check-gpu);
// unhide brings them back selected.
TEST_F(EditorTransform, HiddenHandlesAreNotDrawnPickedOrMoved) {
  const std::string scene_path = cw::resource_path("assets/bar_scene.json");
  const cw::Scene scene = cw::load_scene(scene_path);
  const Eigen::MatrixXd& rest = scene.posed_cage;
  const int n = int(rest.rows());
  std::vector<int> top;  // the handles at the bar's +z end: hidden
  for (Eigen::Index i = 0; i < rest.rows(); ++i)
    if (rest(i, 2) > 0.8) top.push_back(int(i));
  ASSERT_GE(top.size(), 9u);
  const std::set<int> hidden(top.begin(), top.end());
  Eigen::Index end_handle = 0;
  rest.col(2).maxCoeff(&end_handle);  // in front in the framed view
  ASSERT_TRUE(hidden.count(int(end_handle)));
  const std::vector<int> ring = rings_from(*scene.cage, top[0]);
  int beside = -1;  // a visible handle next to the hidden ones
  for (int i = 0; i < n; ++i)
    if (ring[size_t(i)] == 1 && !hidden.count(i)) beside = i;
  ASSERT_GE(beside, 0);
  const int visible = n - int(top.size());

  std::ostringstream s;
  s << std::setprecision(17) << "camera 30 20\nframe-all\nselect-none\n"
    << "screenshot " << (dir / "shown.png").string() << "\n"
    << "select" << list(top) << "\nhide\nexpect-selected 0\n"
    << "screenshot " << (dir / "hidden.png").string() << "\n"
    << "unhide\nexpect-selected " << top.size() << "\nselect-none\n"
    << "screenshot " << (dir / "unhidden.png").string() << "\n"
    << "select" << list(top) << "\nhide\n"
    << "select" << list(top) << "\nexpect-selected 0\n"  // a script cannot select them either
    << "drag-handle-gesture " << end_handle << " 60 -40\nexpect-selected 0\n" << save("pressed.json")
    << "frame-all\nselect-box 0 0 800 500\nexpect-selected " << visible << "\n"
    << "select-invert\nexpect-selected 0\n"
    << "select " << beside << "\nselect-linked\nexpect-selected " << visible << "\n"
    << "drag 0.1 0 0\n" << save("dragged.json") << "check-gpu\n"
    << "reset-pose\nselect " << beside << "\nsoft-select 3 1\ndrag 0 0.1 0\n" << save("soft.json")
    << "soft-select off\nreset-pose\nselect-none\n"
    << "unhide\nexpect-selected " << top.size() << "\ndrag 0 0 0.1\n" << save("unhidden.json") << "check-gpu\n"
    << "quit\n";
  const auto r = run(scene_path, s.str());
  ASSERT_EQ(r.status, 0) << r.output;

  // The 3D view's pixels (left of the 360-pixel panel, below the menu bar, above the status line).
  const cw::Image shown = cw::read_png((dir / "shown.png").string());
  const cw::Image hidden_shot = cw::read_png((dir / "hidden.png").string());
  const cw::Image unhidden_shot = cw::read_png((dir / "unhidden.png").string());
  ASSERT_EQ(shown.width, 800);
  auto differing = [&](const cw::Image& a, const cw::Image& b) {
    int count = 0;
    for (int y = 30; y < 460; ++y)
      for (int x = 0; x < 430; ++x)
        for (int c = 0; c < 3; ++c)
          if (a.pixel(x, y)[c] != b.pixel(x, y)[c]) {
            ++count;
            break;
          }
    return count;
  };
  EXPECT_GT(differing(shown, hidden_shot), 100) << "the hidden handles are not drawn";
  EXPECT_EQ(differing(shown, unhidden_shot), 0) << "unhide draws them again";

  EXPECT_TRUE(saved_pose("pressed.json") == rest) << "a press on a hidden handle picks nothing";
  const Eigen::MatrixXd dragged = saved_pose("dragged.json"), soft = saved_pose("soft.json");
  const Eigen::MatrixXd unhidden = saved_pose("unhidden.json");
  int soft_moved = 0;
  for (int i = 0; i < n; ++i) {
    if (hidden.count(i)) {
      EXPECT_TRUE(dragged.row(i) == rest.row(i)) << "hidden handle " << i << " stays";
      EXPECT_TRUE(soft.row(i) == rest.row(i)) << "hidden handle " << i << " stays under soft selection";
      EXPECT_LT((unhidden.row(i) - rest.row(i) - Eigen::RowVector3d(0, 0, 0.1)).norm(), 1e-12) << i;
    } else {
      EXPECT_LT((dragged.row(i) - rest.row(i) - Eigen::RowVector3d(0.1, 0, 0)).norm(), 1e-12) << i;
      EXPECT_TRUE(unhidden.row(i) == rest.row(i)) << "only the unhidden (selected) handles move";
      soft_moved += soft.row(i) != rest.row(i);
    }
  }
  EXPECT_GT(soft_moved, 1) << "soft selection moves the visible neighbours";
}
