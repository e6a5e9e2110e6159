// Screenshot coverage of the deformers, the cage-coordinate methods and animation through the real
// renderer (headless EGL, in-process: one context and one Renderer for the whole executable).
//  - space deformers (twist, taper, bend, lattice, pick-and-pull, polyline) on the bundled bar, each
//    run through cw::DeformerStack on the CPU and drawn with set_deformed_positions (the path of
//    `cagewarp render --stack`);
//  - every coordinate method: mvc, gc, hc (small grid) on the default scene's posed cage, bary and
//    mvc2d on a planar scene generated here, drawn on the GPU as W * C;
//  - frames of a deformation tool moving through the bar (animated FFD case b, core/scene/scene_animation.h).
// Each image is compared with a 192x192 golden under tests/golden/ (tolerance: tests/image_compare.h;
// regenerate with CAGEWARP_UPDATE_GOLDENS=1), the GPU's deformed positions are checked against the
// CPU deformer, and the deformed render must differ clearly from the undeformed one, so a mesh that
// stops moving fails. The last tests drive `cagewarp render --stack / --frames` as a process.
#include <gtest/gtest.h>

#include "tests/image_compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

#include "core/coordinates/cage_binding.h"
#include "core/deformers/deformer_stack.h"
#include "core/io/mesh_io.h"
#include "core/base/resources.h"
#include "core/scene/scene.h"
#include "core/scene/scene_animation.h"
#include "render/camera.h"
#include "render/context.h"
#include "render/image.h"
#include "render/renderer.h"

namespace fs = std::filesystem;
using cw_test::expect_matches_golden;
using cw_test::kChannelThreshold;
using cw_test::kMaxMeanError;

namespace {

constexpr int kSize = 192;

// Minimum share of pixels that must change between the undeformed and the deformed mesh.
constexpr double kMinMovedFraction = 0.03;

class DeformerScreenshots : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    context_ = std::make_unique<cw::OffscreenContext>();
    renderer_ = std::make_unique<cw::Renderer>();
    bar_ = std::make_unique<cw::Mesh>(cw::load_mesh(cw::resource_path("assets/bar.obj")));
  }
  static void TearDownTestSuite() {
    renderer_.reset();
    context_.reset();
    bar_.reset();
    creature_.reset();
  }
  void SetUp() override {
    ASSERT_TRUE(renderer_) << "renderer setup failed";
    context_->make_current();
    renderer_->style() = cw::RenderStyle{};
    renderer_->clear_cage();
  }

  static cw::Camera camera_for(const std::vector<const Eigen::MatrixXd*>& point_sets, cw::StandardView view) {
    Eigen::Index rows = 0;
    for (const auto* P : point_sets) rows += P->rows();
    Eigen::MatrixXd all(rows, 3);
    Eigen::Index at = 0;
    for (const auto* P : point_sets) {
      all.middleRows(at, P->rows()) = *P;
      at += P->rows();
    }
    cw::Camera camera;
    camera.set_view(view);
    camera.frame(all, 1.0f);
    return camera;
  }

  // The stack deforms the bar on the CPU; the renderer draws those positions. Checks the GPU's
  // positions against the CPU's, the golden, and that the mesh visibly moved.
  static void check_stack(const std::string& stack_json, const std::string& golden, cw::StandardView view,
                          bool wireframe = false) {
    const cw::DeformerStack stack =
        cw::DeformerStack::parse(stack_json, (fs::path(CAGEWARP_BUILD_DIR) / (golden + ".json")).string());
    const Eigen::MatrixXd deformed = stack.apply(*bar_);
    ASSERT_EQ(deformed.rows(), bar_->V.rows());
    ASSERT_GT((deformed - bar_->V).rowwise().norm().maxCoeff(), 0.05) << golden << ": the stack barely moves the bar";
    const cw::Camera camera = camera_for({&bar_->V, &deformed}, view);
    renderer_->set_mesh(*bar_);
    renderer_->style().show_wireframe = wireframe;
    renderer_->set_deformed_positions(bar_->V);
    const cw::Image rest = renderer_->render_image(camera, kSize, kSize);
    renderer_->set_deformed_positions(deformed);
    const Eigen::MatrixXf gpu = renderer_->read_back_deformed_positions();
    EXPECT_LT((gpu.cast<double>() - deformed).cwiseAbs().maxCoeff(), 1e-5) << golden;
    const cw::Image image = renderer_->render_image(camera, kSize, kSize);
    expect_matches_golden(image, golden);
    expect_moved(rest, image, golden);
  }

  static void expect_moved(const cw::Image& rest, const cw::Image& deformed, const std::string& name) {
    const cw::ImageDifference d = cw::compare_images(rest, deformed, kChannelThreshold);
    EXPECT_GT(d.differing_fraction, kMinMovedFraction) << name << ": the deformed render barely differs from rest";
    EXPECT_GT(d.mean_abs_error, kMaxMeanError) << name;
  }

  // Binds `mesh` to `cage` with `method`, poses the cage, draws W * C on the GPU with the posed cage.
  static void check_cage_method(const cw::Mesh& mesh, const cw::Mesh& cage, const Eigen::MatrixXd& posed,
                                cw::CoordMethod method, const std::string& golden, cw::StandardView view,
                                bool planar, const cw::BindOptions& options = {}) {
    const cw::CageBinding binding = cw::bind_cage(mesh.V, cage, method, options);
    const Eigen::MatrixXd deformed = binding.deform(posed);
    ASSERT_GT((deformed - mesh.V).rowwise().norm().maxCoeff(), 0.05) << golden << ": the pose barely moves the mesh";
    const cw::Camera camera = camera_for({&mesh.V, &cage.V, &deformed, &posed}, view);
    renderer_->set_mesh(mesh);
    renderer_->set_weights(binding.W);
    renderer_->set_cage(cage.V, cage.F);
    // Rest cage, mesh only: W * C(rest) must reproduce the rest mesh (linear precision) ...
    renderer_->style().show_cage = renderer_->style().show_handles = false;
    renderer_->set_controls(binding.controls(cage.V));
    const cw::Image rest = renderer_->render_image(camera, kSize, kSize);
    // ... and the posed cage moves it.
    renderer_->set_controls(binding.controls(posed));
    const cw::Image moved = renderer_->render_image(camera, kSize, kSize);
    expect_moved(rest, moved, golden);
    const Eigen::MatrixXf gpu = renderer_->read_back_deformed_positions();
    EXPECT_LT((gpu.cast<double>() - deformed).cwiseAbs().maxCoeff(), 1e-4) << golden;
    // Planar goldens show the posed cage and the mesh edges (straight across bary's triangles, curved
    // for mvc2d); the 3D cage would hide the creature at this size, so its goldens show the mesh only.
    if (planar) {
      renderer_->style().show_cage = renderer_->style().show_handles = true;
      renderer_->style().show_wireframe = true;
      renderer_->set_cage_positions(posed);
    }
    expect_matches_golden(renderer_->render_image(camera, kSize, kSize), golden);
  }

  static const cw::Mesh& creature() {
    if (!creature_) {
      creature_ = std::make_unique<cw::Scene>(cw::load_scene(cw::resource_path("assets/default_scene.json")));
    }
    return *creature_->mesh;
  }

  static std::unique_ptr<cw::OffscreenContext> context_;
  static std::unique_ptr<cw::Renderer> renderer_;
  static std::unique_ptr<cw::Mesh> bar_;
  static std::unique_ptr<cw::Scene> creature_;
};
std::unique_ptr<cw::OffscreenContext> DeformerScreenshots::context_;
std::unique_ptr<cw::Renderer> DeformerScreenshots::renderer_;
std::unique_ptr<cw::Mesh> DeformerScreenshots::bar_;
std::unique_ptr<cw::Scene> DeformerScreenshots::creature_;

// ---- space deformers on the bar (assets/bar.obj: 0.5 x 0.5 x 2 along +z) ------------------------

TEST_F(DeformerScreenshots, Twist) {
  // The bar is round, so a twist about its own axis barely shows (even in its dense wireframe);
  // twisting about an axis beside it winds the bar into a corkscrew, which does.
  check_stack(R"({"deformers": [{"type": "twist", "axis": "z", "origin": [0.3, 0, 0], "k": 3.0}]})",
              "deform_twist.png", cw::StandardView::Side);
}

TEST_F(DeformerScreenshots, Taper) {
  check_stack(R"({"deformers": [{"type": "taper", "profile": "linear", "s0": 1.0, "s1": 0.25}]})",
              "deform_taper.png", cw::StandardView::ThreeQuarter);
}

TEST_F(DeformerScreenshots, Bend) {
  // Bent about a centre below the bar with Barr's length-preserving rate 1/|y0|.
  check_stack(R"({"deformers": [{"type": "bend", "z_min": -0.6, "z_max": 1.0, "y0": -1.0, "rate": 1.0}]})",
              "deform_bend.png", cw::StandardView::Side);
}

TEST_F(DeformerScreenshots, LatticeEdit) {
  // A 3x3x3 trilinear lattice boxed around the bar; the far layer (k = 2) is shifted up and its
  // centre point pulled out sideways.
  const int l = 3, m = 3, n = 3;
  const Eigen::Vector3d origin(-0.3, -0.3, -1.05), size(0.6, 0.6, 2.1);
  std::string points;
  for (int i = 0; i < l; ++i)
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < n; ++k) {
        Eigen::Vector3d p = origin + Eigen::Vector3d(size.x() * i / (l - 1), size.y() * j / (m - 1), size.z() * k / (n - 1));
        if (k == 2) p.y() += 0.5;
        if (k == 1 && i == 2) p.x() += 0.3;
        char buf[96];
        std::snprintf(buf, sizeof buf, "%s[%.6f, %.6f, %.6f]", points.empty() ? "" : ", ", p.x(), p.y(), p.z());
        points += buf;
      }
  check_stack(R"({"deformers": [{"type": "lattice", "dims": [3, 3, 3], "interpolation": "trilinear", "fit": "box",
                  "origin": [-0.3, -0.3, -1.05], "size": [0.6, 0.6, 2.1], "points": [)" +
                  points + "]}]}",
              "deform_lattice.png", cw::StandardView::ThreeQuarter);
}

TEST_F(DeformerScreenshots, PickAndPull) {
  // The top vertex nearest the middle of the bar, dragged up with a euclidean falloff.
  Eigen::Index picked = 0;
  double best = 1e30;
  for (Eigen::Index i = 0; i < bar_->V.rows(); ++i) {
    const double score = (bar_->V.row(i) - Eigen::RowVector3d(0.0, 0.25, 0.0)).norm();
    if (score < best) best = score, picked = i;
  }
  check_stack(R"({"deformers": [{"type": "pick", "vertex": )" + std::to_string(picked) +
                  R"(, "mode": "euclidean", "radius": 0.7, "k": 1, "delta": [0, 0.45, 0]}]})",
              "deform_pick.png", cw::StandardView::Side);
}

TEST_F(DeformerScreenshots, PolylineBend) {
  check_stack(R"({"deformers": [{"type": "polyline", "rest": [[0, 0, -1.2], [0, 0, 0], [0, 0, 1.2]],
                                 "posed": [[0, 0, -1.2], [0, 0, 0], [0, 0.75, 0.936]]}]})",
              "deform_polyline.png", cw::StandardView::Side);
}

// ---- coordinate methods on the default scene's posed cage ---------------------------------------

TEST_F(DeformerScreenshots, MeanValueCoordinates) {
  creature();
  check_cage_method(*creature_->mesh, *creature_->cage, creature_->posed_cage, cw::CoordMethod::MeanValue,
                    "coords_mvc.png", cw::StandardView::ThreeQuarter, false);
}

TEST_F(DeformerScreenshots, GreenCoordinates) {
  creature();
  check_cage_method(*creature_->mesh, *creature_->cage, creature_->posed_cage, cw::CoordMethod::Green,
                    "coords_gc.png", cw::StandardView::ThreeQuarter, false);
}

TEST_F(DeformerScreenshots, HarmonicCoordinates) {
  creature();
  cw::BindOptions options;
  options.grid = 32;  // small grid: this test also runs under ASan
  check_cage_method(*creature_->mesh, *creature_->cage, creature_->posed_cage, cw::CoordMethod::Harmonic,
                    "coords_hc.png", cw::StandardView::ThreeQuarter, false, options);
}

// A planar scene: a triangulated 25x25 grid in z = 0 inside an 8-vertex polygon cage; the pose lifts
// the top-right corner and pulls the left edge's midpoint in.
struct PlanarScene {
  cw::Mesh mesh, cage;
  Eigen::MatrixXd posed;
};

PlanarScene planar_scene() {
  PlanarScene s;
  const int n = 25;
  s.mesh.path = "planar_grid";
  s.mesh.V.resize(n * n, 3);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      s.mesh.V.row(j * n + i) << -0.8 + 1.6 * i / (n - 1), -0.8 + 1.6 * j / (n - 1), 0.0;
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i, b = a + 1, c = a + n + 1, d = a + n;
      s.mesh.F.push_back({a, b, c});
      s.mesh.F.push_back({a, c, d});
    }
  s.cage.path = "planar_cage";
  s.cage.V.resize(8, 3);
  s.cage.V << -1, -1, 0,  0, -1, 0,  1, -1, 0,  1, 0, 0,  1, 1, 0,  0, 1, 0,  -1, 1, 0,  -1, 0, 0;
  s.cage.F = {{0, 1, 2, 3, 4, 5, 6, 7}};
  s.posed = s.cage.V;
  s.posed.row(4) << 1.5, 1.6, 0;   // top-right corner out
  s.posed.row(7) << -0.45, 0.1, 0;  // left midpoint in
  s.posed.row(1) << 0.2, -1.3, 0;  // bottom midpoint down
  return s;
}

TEST_F(DeformerScreenshots, BarycentricCoordinates2D) {
  const PlanarScene s = planar_scene();
  check_cage_method(s.mesh, s.cage, s.posed, cw::CoordMethod::Barycentric, "coords_bary.png", cw::StandardView::Front, true);
}

TEST_F(DeformerScreenshots, MeanValueCoordinates2D) {
  const PlanarScene s = planar_scene();
  check_cage_method(s.mesh, s.cage, s.posed, cw::CoordMethod::MeanValue2D, "coords_mvc2d.png", cw::StandardView::Front, true);
}

// ---- animation: a lattice tool moving through the bar (animated FFD case b) ---------------------

fs::path write_tool_scene(const std::string& tag) {
  const fs::path dir = fs::temp_directory_path() / ("cagewarp_deform_shots_" + tag + "_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path scene = dir / "tool_scene.json";
  std::ofstream out(scene);
  // The tool (a degree-2 Bernstein box, its centre point raised) travels along the bar: at 2 fps the
  // frames are t = 0, 0.5, ..., 2, and the tool's centre is at z = -1.6 + 1.6 t.
  out << R"({"mesh": ")" << cw::resource_path("assets/bar.obj") << R"(",
  "animation": {"fps": 2, "tool": {"size": [1.0, 1.0, 0.9], "degrees": [2, 2, 2],
    "displacements": [{"index": [1, 1, 1], "offset": [0, 1.8, 0]}],
    "path": {"translation": [{"time": 0, "value": [0, 0, -1.6]}, {"time": 2, "value": [0, 0, 1.6]}]}}}})";
  return scene;
}

TEST_F(DeformerScreenshots, ToolMovingThroughTheBar) {
  const fs::path file = write_tool_scene("inproc");
  cw::Scene scene = cw::load_scene(file.string());
  cw::SceneAnimation animation = cw::load_scene_animation(file.string(), scene);
  fs::remove_all(file.parent_path());
  ASSERT_EQ(animation.timeline.frame_count(), 5);
  animation.bind(scene);
  const std::vector<double> times = animation.timeline.frame_times(1, 3);
  std::vector<Eigen::MatrixXd> frames;
  for (double t : times) frames.push_back(animation.positions_at(t));
  // Frame 0: the tool sits beyond the bar's end, so nothing moves yet (the field is zero outside its box).
  EXPECT_EQ((animation.positions_at(animation.timeline.frame_time(0)) - scene.mesh->V).cwiseAbs().maxCoeff(), 0.0);
  // The frames are the lecture's case (b): v' = v + R d(T(t)^-1 v), untouched outside the tool's box.
  ASSERT_TRUE(animation.tool.has_value());
  for (size_t k = 0; k < frames.size(); ++k) {
    const Eigen::Affine3d pose = animation.tool_path.at(times[k]);
    EXPECT_EQ((frames[k] - animation.tool->apply(scene.mesh->V, pose)).cwiseAbs().maxCoeff(), 0.0);
    int outside = 0;
    for (Eigen::Index i = 0; i < scene.mesh->V.rows(); ++i) {
      const Eigen::Vector3d v = scene.mesh->V.row(i).transpose();
      const Eigen::Vector3d local = pose.inverse() * v;
      if (animation.tool->contains(local)) continue;
      ++outside;
      EXPECT_EQ((frames[k].row(i) - scene.mesh->V.row(i)).cwiseAbs().maxCoeff(), 0.0) << "vertex " << i;
    }
    EXPECT_GT(outside, 0);
  }
  const cw::Camera camera = camera_for({&scene.mesh->V, &frames[0], &frames[1], &frames[2]}, cw::StandardView::Side);
  renderer_->set_mesh(*scene.mesh);
  renderer_->set_deformed_positions(scene.mesh->V);
  const cw::Image rest = renderer_->render_image(camera, kSize, kSize);
  std::vector<cw::Image> images;
  for (size_t k = 0; k < frames.size(); ++k) {
    renderer_->set_deformed_positions(frames[k]);
    images.push_back(renderer_->render_image(camera, kSize, kSize));
    const std::string name = "anim_tool_frame" + std::to_string(k + 1) + ".png";
    expect_matches_golden(images.back(), name);
    expect_moved(rest, images.back(), name);
  }
  // The bump travels: consecutive frames differ from each other too.
  for (size_t k = 1; k < images.size(); ++k)
    EXPECT_GT(cw::compare_images(images[k - 1], images[k], kChannelThreshold).differing_fraction, 0.01) << k;
}

// ---- `cagewarp render --stack / --frames` -------------------------------------------------------

int run(const std::string& args, std::string* output = nullptr) {
  const fs::path log = fs::temp_directory_path() / ("cagewarp_deform_shots_log_" + std::to_string(::getpid()));
  const std::string cmd = std::string("\"") + CAGEWARP_BINARY + "\" render " + args + " > \"" + log.string() + "\" 2>&1";
  const int status = std::system(cmd.c_str());
  if (output) {
    std::ifstream in(log, std::ios::binary);
    output->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  fs::remove(log);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string in_quotes(const fs::path& p) { return "\"" + p.string() + "\""; }

TEST_F(DeformerScreenshots, RenderCommandWithStackMatchesInProcessRender) {
  const fs::path dir = fs::temp_directory_path() / ("cagewarp_deform_shots_cli_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path stack_file = dir / "taper.json", out = dir / "taper.png";
  std::ofstream(stack_file) << R"({"deformers": [{"type": "taper", "profile": "linear", "s1": 0.25}]})";
  std::string log;
  ASSERT_EQ(run(in_quotes(cw::resource_path("assets/bar.obj")) + " --stack " + in_quotes(stack_file) + " -o " + in_quotes(out) +
                    " --size 96x96",
                &log),
            0)
      << log;
  const cw::Image cli = cw::read_png(out.string());
  // The same image in-process: the command's camera (three-quarter, framing the deformed mesh), its
  // thumbnail line scale, no cage.
  const Eigen::MatrixXd deformed = cw::DeformerStack::load(stack_file.string()).apply(*bar_);
  fs::remove_all(dir);
  cw::Camera camera;
  camera.set_view(cw::StandardView::ThreeQuarter);
  camera.frame(deformed, 1.0f);
  renderer_->set_mesh(*bar_);
  renderer_->set_deformed_positions(deformed);
  renderer_->style().show_cage = renderer_->style().show_handles = false;
  renderer_->style().pixel_scale = 0.5f;
  const cw::Image expected = renderer_->render_image(camera, 96, 96);
  const cw::ImageDifference d = cw::compare_images(cli, expected, kChannelThreshold);
  EXPECT_LE(d.differing_fraction, cw_test::kMaxDifferingFraction);
  EXPECT_LE(d.mean_abs_error, kMaxMeanError);
  renderer_->set_deformed_positions(bar_->V);
  expect_moved(renderer_->render_image(camera, 96, 96), cli, "render --stack");
}

TEST_F(DeformerScreenshots, RenderCommandSceneStackEqualsStackOption) {
  const fs::path dir = fs::temp_directory_path() / ("cagewarp_deform_shots_scene_stack_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "bend.json") << R"({"deformers": [{"type": "bend", "z_min": -0.5, "z_max": 1, "y0": -1}]})";
  std::ofstream(dir / "scene.json") << R"({"mesh": ")" << cw::resource_path("assets/bar.obj") << R"(", "stack": "bend.json"})";
  std::string log;
  ASSERT_EQ(run(in_quotes(dir / "scene.json") + " -o " + in_quotes(dir / "a.png") + " --size 64x64", &log), 0) << log;
  ASSERT_EQ(run(in_quotes(cw::resource_path("assets/bar.obj")) + " --stack " + in_quotes(dir / "bend.json") + " -o " +
                    in_quotes(dir / "b.png") + " --size 64x64",
                &log),
            0)
      << log;
  ASSERT_EQ(run(in_quotes(cw::resource_path("assets/bar.obj")) + " -o " + in_quotes(dir / "rest.png") + " --size 64x64",
                &log),
            0)
      << log;
  // A weight heatmap still shows when a stack makes the GPU draw CPU positions (identity weights).
  const std::string cage_and_stack = in_quotes(cw::resource_path("assets/bar.obj")) + " --cage " +
                                     in_quotes(cw::resource_path("assets/bar_cage.obj")) + " --stack " +
                                     in_quotes(dir / "bend.json") + " --no-cage --size 64x64 -o ";
  ASSERT_EQ(run(cage_and_stack + in_quotes(dir / "c.png"), &log), 0) << log;
  ASSERT_EQ(run(cage_and_stack + in_quotes(dir / "heat.png") + " --heatmap 3", &log), 0) << log;
  const cw::Image a = cw::read_png((dir / "a.png").string()), b = cw::read_png((dir / "b.png").string());
  const cw::Image rest = cw::read_png((dir / "rest.png").string());
  const cw::Image c = cw::read_png((dir / "c.png").string()), heat = cw::read_png((dir / "heat.png").string());
  fs::remove_all(dir);
  EXPECT_EQ(a.rgba, b.rgba) << "the scene's \"stack\" and --stack must render the same image";
  expect_moved(rest, a, "scene stack");
  EXPECT_GT(cw::compare_images(c, heat, kChannelThreshold).differing_fraction, 0.05) << "heatmap not drawn";
}

// A cage-pose animation keeps W on the GPU and uploads C(t) per frame; frame 1 must match the CPU
// W * C(posed) drawn in-process with the command's camera (framing every frame, no cage drawn).
TEST_F(DeformerScreenshots, RenderCommandCagePoseFramesMatchTheBinding) {
  const fs::path dir = fs::temp_directory_path() / ("cagewarp_deform_shots_cage_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const cw::Mesh cage = cw::load_mesh(cw::resource_path("assets/bar_cage.obj"));
  Eigen::MatrixXd posed = cage.V;
  std::string points;
  for (Eigen::Index i = 0; i < posed.rows(); ++i) {
    if (posed(i, 2) > 0) posed.row(i).head<2>() *= 1.8;  // flare the far end
    posed(i, 1) += 0.3 * posed(i, 2);                     // and tilt it up
    char buf[96];
    std::snprintf(buf, sizeof buf, "%s[%.9g, %.9g, %.9g]", i ? ", " : "", posed(i, 0), posed(i, 1), posed(i, 2));
    points += buf;
  }
  {
    std::ofstream out(dir / "scene.json");
    out << R"({"mesh": ")" << cw::resource_path("assets/bar.obj") << R"(", "cage": ")"
        << cw::resource_path("assets/bar_cage.obj") << R"(", "coords": "mvc",
      "animation": {"fps": 1, "cage_pose": [{"time": 0, "pose": "rest"}, {"time": 1, "pose": [)"
        << points << "]}]}}";
  }
  std::string log;
  ASSERT_EQ(run(in_quotes(dir / "scene.json") + " --frames 0:1 --no-cage -o " + in_quotes(dir / "f%d.png") +
                    " --size 96x96",
                &log),
            0)
      << log;
  const cw::Image f0 = cw::read_png((dir / "f0.png").string()), f1 = cw::read_png((dir / "f1.png").string());
  cw::Scene scene = cw::load_scene((dir / "scene.json").string());
  cw::SceneAnimation animation = cw::load_scene_animation((dir / "scene.json").string(), scene);
  fs::remove_all(dir);
  ASSERT_TRUE(animation.cage_pose_only());
  animation.bind(scene);
  const Eigen::MatrixXd rest = animation.positions_at(0.0), moved = animation.positions_at(1.0);
  EXPECT_LT((rest - scene.mesh->V).cwiseAbs().maxCoeff(), 1e-5);  // MVC reproduce the rest mesh
  EXPECT_LT((moved - scene.binding->deform(animation.cage_at(1.0))).cwiseAbs().maxCoeff(), 1e-12);
  const cw::Camera camera = camera_for({&rest, &moved}, cw::StandardView::ThreeQuarter);
  renderer_->set_mesh(*scene.mesh);
  renderer_->style().show_cage = renderer_->style().show_handles = false;
  renderer_->style().pixel_scale = 0.5f;
  renderer_->set_deformed_positions(moved);
  const cw::ImageDifference d = cw::compare_images(f1, renderer_->render_image(camera, 96, 96), kChannelThreshold);
  EXPECT_LE(d.differing_fraction, cw_test::kMaxDifferingFraction);
  EXPECT_LE(d.mean_abs_error, kMaxMeanError);
  expect_moved(f0, f1, "cage pose frames");
}

TEST_F(DeformerScreenshots, RenderCommandFramesWritesOneImagePerFrame) {
  const fs::path scene = write_tool_scene("cli");
  const fs::path dir = scene.parent_path();
  std::string log;
  ASSERT_EQ(run(in_quotes(scene) + " --frames 1:3 -o " + in_quotes(dir / "f_%02d.png") + " --size 64x64 --view side", &log), 0)
      << log;
  EXPECT_FALSE(fs::exists(dir / "f_00.png"));
  EXPECT_FALSE(fs::exists(dir / "f_04.png"));
  std::vector<cw::Image> images;
  for (int f = 1; f <= 3; ++f) {
    const fs::path p = dir / ("f_0" + std::to_string(f) + ".png");
    ASSERT_TRUE(fs::exists(p)) << p << "\n" << log;
    images.push_back(cw::read_png(p.string()));
    EXPECT_EQ(images.back().width, 64);
  }
  EXPECT_GT(cw::compare_images(images[0], images[1], kChannelThreshold).differing_fraction, 0.01);
  EXPECT_GT(cw::compare_images(images[1], images[2], kChannelThreshold).differing_fraction, 0.01);
  // --fps resamples the timeline: at 4 fps there are 9 frames, so frame 8 exists.
  ASSERT_EQ(run(in_quotes(scene) + " --frames 8 --fps 4 -o " + in_quotes(dir / "g%d.png") + " --size 32x32", &log), 0) << log;
  EXPECT_TRUE(fs::exists(dir / "g8.png"));
  fs::remove_all(dir);
}

TEST_F(DeformerScreenshots, RenderCommandFrameErrorsAreOneClearLine) {
  const fs::path scene = write_tool_scene("errors");
  const fs::path dir = scene.parent_path();
  const std::string out = " -o " + in_quotes(dir / "f_%04d.png") + " --size 32x32";
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {in_quotes(scene) + " --frames 2:9" + out, "outside the timeline's frames 0:4"},
      {in_quotes(scene) + " --frames 0:1 --fps 0" + out, "--fps: expects a positive number"},
      {in_quotes(scene) + " --frames 0:1 --fps -3" + out, "--fps: expects a positive number"},
      {in_quotes(scene) + " --frames 3:1" + out, "ends before it starts"},
      {in_quotes(scene) + " --frames 0:1 -o " + in_quotes(dir / "f.png"), "exactly one frame number"},
      {in_quotes(scene) + " --frames 0:1 -o " + in_quotes(dir / "f_%d_%d.png"), "exactly one frame number"},
      {in_quotes(scene) + " --frames 0:1 -o " + in_quotes(dir / "f_%s.png"), "bad frame pattern"},
      {in_quotes(cw::resource_path("assets/bar_scene.json")) + " --frames 0:1" + out, "no \"animation\" section"},
      {in_quotes(cw::resource_path("assets/bar.obj")) + " --frames 0:1" + out, "SCENE.json"},
      {in_quotes(scene) + " --fps 4 -o " + in_quotes(dir / "x.png"), "--fps: goes with --frames"},
      {in_quotes(cw::resource_path("assets/bar.obj")) + " --stack " + in_quotes(dir / "missing.json") + " -o " +
           in_quotes(dir / "x.png"),
       "missing.json"},
  };
  for (const Case& c : cases) {
    std::string log;
    EXPECT_EQ(run(c.args, &log), 1) << c.args << "\n" << log;
    EXPECT_NE(log.find(c.message), std::string::npos) << c.args << "\n" << log;
    EXPECT_LE(std::count(log.begin(), log.end(), '\n'), 1) << log;
  }
  size_t pngs = 0;
  for (const auto& e : fs::directory_iterator(dir)) pngs += e.path().extension() == ".png";
  EXPECT_EQ(pngs, 0u) << "a failed command wrote an image";
  fs::remove_all(dir);
}

}  // namespace
