// The editor's automatic cages: the worker (app/cage_generator_job) on its own, the generate-cage
// script command's parsing, and end to end the real editor under Xvfb: a mesh opened without a cage
// gets a generated cage (one undo step), saved in the scene and checked here from the saved file.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "app/cage_generator_job.h"
#include "app/script.h"
#include "core/base/resources.h"
#include "core/geometry/cage_generation.h"
#include "core/geometry/cage_validation.h"
#include "core/io/mesh_io.h"
#include "core/scene/scene.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace {

std::shared_ptr<const cw::Mesh> bar_mesh() {
  return std::make_shared<const cw::Mesh>(cw::load_mesh(cw::resource_path("assets/bar.obj")));
}

cw::CageGenerationOptions at_most(int triangles) {
  cw::CageGenerationOptions o;
  o.max_triangles = triangles;
  return o;
}

// Polls as the editor does each frame, for at most a minute.
std::optional<cw::app::CageGeneratorJob::Result> finished(cw::app::CageGeneratorJob& job) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(1);
  std::optional<cw::app::CageGeneratorJob::Result> r;
  while (!(r = job.poll()) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  return r;
}

// Every undirected edge of the triangles is used by exactly two of them.
bool every_edge_in_two_faces(const cw::Mesh& cage) {
  std::map<std::pair<int, int>, int> uses;
  for (const auto& f : cage.F)
    for (size_t k = 0; k < f.size(); ++k) {
      const int a = f[k], b = f[(k + 1) % f.size()];
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  for (const auto& [edge, count] : uses)
    if (count != 2) return false;
  return !uses.empty();
}

}  // namespace

TEST(CageGeneratorJob, DeliversAValidCageWithProgressOnce) {
  const auto mesh = bar_mesh();
  cw::app::CageGeneratorJob job;
  job.start(mesh, at_most(120));
  EXPECT_TRUE(job.pending());
  const auto r = finished(job);
  ASSERT_TRUE(r.has_value());
  ASSERT_TRUE(r->cage) << r->error;
  EXPECT_TRUE(r->error.empty());
  EXPECT_FALSE(job.pending());
  EXPECT_FALSE(job.poll().has_value()) << "a result is handed back once";
  EXPECT_EQ(r->mesh, mesh);
  EXPECT_EQ(r->options.max_triangles, 120);
  EXPECT_FALSE(job.progress().stage.empty()) << "the stages are reported";
  EXPECT_LE(int(r->cage->F.size()), 120);
  EXPECT_EQ(r->report.triangles, int(r->cage->F.size()));
  EXPECT_TRUE(every_edge_in_two_faces(*r->cage));
  EXPECT_EQ(cw::count_points_outside_cage(mesh->V, *r->cage), 0);
}

TEST(CageGeneratorJob, CancelAndFailuresComeBackAsMessages) {
  const auto mesh = bar_mesh();
  cw::app::CageGeneratorJob job;
  job.start(mesh, at_most(300));
  job.cancel();  // stops at the next progress report
  EXPECT_FALSE(job.busy());
  auto r = finished(job);
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(r->cancelled);
  EXPECT_FALSE(r->cage);
  EXPECT_NE(r->error.find("cancelled"), std::string::npos) << r->error;

  job.start(mesh, at_most(3));
  r = finished(job);
  ASSERT_TRUE(r.has_value());
  EXPECT_FALSE(r->cancelled);
  EXPECT_FALSE(r->cage);
  EXPECT_NE(r->error.find("at least 4 triangles"), std::string::npos) << r->error;
  EXPECT_THROW(job.start(nullptr, at_most(300)), cw::Error);
}

TEST(CageGeneratorJob, ANewStartSupersedesTheRunningOne) {
  const auto mesh = bar_mesh();
  cw::app::CageGeneratorJob job;
  job.start(mesh, at_most(400));
  job.start(mesh, at_most(150));  // the user moves the slider and generates again
  const auto r = finished(job);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->options.max_triangles, 150) << "only the newest job is delivered";
  ASSERT_TRUE(r->cage) << r->error;
  EXPECT_FALSE(job.poll().has_value());
}

TEST(CageGeneratorJob, ScriptCommandArguments) {
  const auto cmds = cw::app::parse_script_text(
      "generate-cage 200\ngenerate-cage 300 0.02 x\ngenerate-cage 150 none\n", "s.txt");
  ASSERT_EQ(cmds.size(), 3u);
  EXPECT_EQ(cmds[0].numbers, (std::vector<double>{200}));
  EXPECT_EQ(cmds[0].text, "");
  EXPECT_EQ(cmds[1].numbers, (std::vector<double>{300, 0.02}));
  EXPECT_EQ(cmds[1].text, "x");
  EXPECT_EQ(cmds[2].numbers, (std::vector<double>{150}));
  EXPECT_EQ(cmds[2].text, "none");
  EXPECT_EQ(cw::app::parse_cage_symmetry("z"), cw::CageSymmetry::z);
  EXPECT_STREQ(cw::app::cage_symmetry_name(cw::CageSymmetry::automatic), "auto");
  auto error = [](const std::string& text) {
    return cw_test::error_of([&] { cw::app::parse_script_text(text, "s.txt"); });
  };
  EXPECT_NE(error("generate-cage\n").find("s.txt:1: wrong number of arguments"), std::string::npos);
  EXPECT_NE(error("generate-cage 2.5\n").find("non-negative integer"), std::string::npos);
  EXPECT_NE(error("generate-cage 200 0.02 w\n").find("neither an offset nor a symmetry"), std::string::npos);
  EXPECT_NE(error("generate-cage 200 2\n").find("between 0 (automatic) and 1"), std::string::npos);
  EXPECT_NE(error("generate-cage 200 0.01 x 5\n").find("wrong number of arguments"), std::string::npos);
}

// ---- end to end: the editor under a virtual X server ----

class EditorCage : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = cw_test::fresh_test_dir("cagewarp_editor_cage");
    ASSERT_TRUE(cw_test::on_path("xvfb-run"))
        << "xvfb-run is not installed: the editor test needs a virtual X server (Debian: apt-get install xvfb xauth)";
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir);
  }
  // The editor on assets/bar.obj (no cage) running `script`; stdout and stderr together.
  cw_test::CommandResult run_script(const std::string& script) {
    const fs::path file = dir / "script.txt";
    std::ofstream(file) << script;
    return cw_test::run_command(cw_test::xvfb_prefix() + "\"" CAGEWARP_BINARY "\" \"" +
                                cw::resource_path("assets/bar.obj") + "\" --size 800x500 --script \"" +
                                file.string() + "\"");
  }
  fs::path dir;
};

TEST_F(EditorCage, GenerateCageIsOneUndoStepAndSavedInTheScene) {
  const fs::path box = dir / "box.json", generated = dir / "generated.json", undone = dir / "undone.json";
  const auto r = run_script("box-cage 1\n"
                            "save-scene " + box.string() + "\n"
                            "generate-cage 200\n"
                            "save-scene " + generated.string() + "\n"
                            "undo\n"
                            "save-scene " + undone.string() + "\n"
                            "quit\n");
  ASSERT_EQ(r.status, 0) << r.output;

  const cw::Scene scene = cw::load_scene(generated.string());
  ASSERT_TRUE(scene.has_cage());
  const cw::Mesh& cage = *scene.cage;
  EXPECT_TRUE(scene.cage_file.empty()) << "a generated cage is stored in the scene";
  EXPECT_LE(cage.F.size(), 200u);
  EXPECT_GE(cage.F.size(), 4u);
  for (const auto& f : cage.F) EXPECT_EQ(f.size(), 3u);
  EXPECT_TRUE(every_edge_in_two_faces(cage)) << "closed: every edge in exactly two faces";
  EXPECT_EQ(cw::count_points_outside_cage(scene.mesh->V, cage), 0) << "every mesh vertex inside";
  const cw::CageGuarantees g = cw::check_cage_guarantees(scene.mesh->V, cage, 0.0, 200);
  EXPECT_EQ(g.problem, "");
  EXPECT_LT((scene.posed_cage - cage.V).cwiseAbs().maxCoeff(), 1e-12) << "the pose is reset to the new cage";

  // One undo step brings the box cage back.
  const cw::Scene before = cw::load_scene(box.string());
  const cw::Scene after_undo = cw::load_scene(undone.string());
  ASSERT_TRUE(after_undo.has_cage());
  ASSERT_EQ(after_undo.cage->V.rows(), before.cage->V.rows());
  EXPECT_EQ(after_undo.cage->F, before.cage->F);
  EXPECT_LT((after_undo.cage->V - before.cage->V).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((after_undo.posed_cage - before.posed_cage).cwiseAbs().maxCoeff(), 1e-12);
}

TEST_F(EditorCage, TooFewTrianglesFailTheScriptWithTheReason) {
  const auto r = run_script("generate-cage 3\nquit\n");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("script.txt:1: generate-cage: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("a cage needs at least 4 triangles (asked for 3)"), std::string::npos) << r.output;
}
