// Screenshot tests of the bundled default scene through headless EGL, compared with small golden
// PNGs under tests/golden/ (tolerance scheme: tests/image_compare.h).
//
// Regenerate the goldens after an intended visual change:
//   CAGEWARP_UPDATE_GOLDENS=1 ctest -R test_render_screenshot
// On a mismatch the rendered image is written to <build>/golden_failures/ for inspection.
#include <gtest/gtest.h>

#include "tests/image_compare.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "core/base/resources.h"
#include "core/scene/scene.h"
#include "render/context.h"
#include "render/image.h"
#include "render/renderer.h"

namespace fs = std::filesystem;

namespace {

constexpr int kSize = 256;
using cw_test::expect_matches_golden;
using cw_test::kChannelThreshold;
using cw_test::kMaxMeanError;

class DefaultSceneScreenshot : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    context_ = std::make_unique<cw::OffscreenContext>();
    scene_ = std::make_unique<cw::Scene>(cw::load_scene(cw::resource_path("assets/default_scene.json")));
    ASSERT_TRUE(scene_->has_cage());
    cw::bind_scene(*scene_);
    renderer_ = std::make_unique<cw::Renderer>();
    renderer_->set_mesh(*scene_->mesh);
    renderer_->set_weights(scene_->binding->W);
    renderer_->set_cage(scene_->cage->V, scene_->cage->F);
    // One fixed camera for rest and posed, framed on the rest mesh + cage, so motion shows.
    Eigen::MatrixXd points(scene_->mesh->V.rows() + scene_->cage->V.rows(), 3);
    points << scene_->mesh->V, scene_->cage->V;
    camera_.set_view(cw::StandardView::ThreeQuarter);
    camera_.frame(points, 1.0f);
  }
  static void TearDownTestSuite() {
    renderer_.reset();
    scene_.reset();
    context_.reset();
  }
  void SetUp() override {
    ASSERT_TRUE(renderer_) << "default scene setup failed";
    context_->make_current();
    renderer_->style() = cw::RenderStyle{};
  }

  static cw::Image render(bool posed, bool show_cage = true) {
    const Eigen::MatrixXd& cage = posed ? scene_->posed_cage : scene_->cage->V;
    renderer_->set_controls(scene_->binding->controls(cage));
    renderer_->set_cage_positions(cage);
    renderer_->style().show_cage = show_cage;
    renderer_->style().show_handles = show_cage;
    return renderer_->render_image(camera_, kSize, kSize);
  }

  static std::unique_ptr<cw::OffscreenContext> context_;
  static std::unique_ptr<cw::Scene> scene_;
  static std::unique_ptr<cw::Renderer> renderer_;
  static cw::Camera camera_;
};
std::unique_ptr<cw::OffscreenContext> DefaultSceneScreenshot::context_;
std::unique_ptr<cw::Scene> DefaultSceneScreenshot::scene_;
std::unique_ptr<cw::Renderer> DefaultSceneScreenshot::renderer_;
cw::Camera DefaultSceneScreenshot::camera_;

TEST_F(DefaultSceneScreenshot, RestMatchesGolden) { expect_matches_golden(render(false), "default_scene_rest.png"); }

TEST_F(DefaultSceneScreenshot, PosedMatchesGolden) { expect_matches_golden(render(true), "default_scene_posed.png"); }

TEST_F(DefaultSceneScreenshot, PosedMeshDiffersFromRestMesh) {
  // Without the cage drawn, so only the GPU-deformed mesh can make the difference.
  const cw::Image rest = render(false, false);
  const cw::Image posed = render(true, false);
  const cw::ImageDifference d = cw::compare_images(rest, posed, kChannelThreshold);
  EXPECT_GT(d.differing_fraction, 0.03) << "the mesh barely moved between rest and posed cage";
  EXPECT_GT(d.mean_abs_error, kMaxMeanError);
}

TEST_F(DefaultSceneScreenshot, RenderingIsDeterministic) {
  const cw::Image a = render(true);
  const cw::Image b = render(true);
  EXPECT_EQ(a.rgba, b.rgba);
}

// ---- the `cagewarp render` command --------------------------------------------------------------

int run(const std::string& args, std::string* output = nullptr) {
  const fs::path log = fs::temp_directory_path() / ("cagewarp_render_log_" + std::to_string(::getpid()));
  const std::string cmd = std::string("\"") + CAGEWARP_BINARY + "\" render " + args + " > \"" + log.string() + "\" 2>&1";
  const int status = std::system(cmd.c_str());
  if (output) {
    std::FILE* f = std::fopen(log.c_str(), "rb");
    output->clear();
    if (f) {
      char buf[4096];
      size_t n;
      while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) output->append(buf, n);
      std::fclose(f);
    }
  }
  fs::remove(log);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

fs::path temp_png(const std::string& tag) {
  return fs::temp_directory_path() / ("cagewarp_render_" + tag + "_" + std::to_string(::getpid()) + ".png");
}

TEST(RenderCommand, DefaultSceneWithoutDisplayMatchesGolden) {
  const fs::path out = temp_png("default");
  std::string log;
  ::unsetenv("DISPLAY");  // headless: EGL only
  ASSERT_EQ(run("-o \"" + out.string() + "\" --size 256x256", &log), 0) << log;
  const cw::Image image = cw::read_png(out.string());
  fs::remove(out);
  EXPECT_EQ(image.width, 256);
  EXPECT_EQ(image.height, 256);
  expect_matches_golden(image, "cli_default_scene.png");
}

TEST(RenderCommand, ViewsAndOptionsChangeTheImage) {
  const std::string scene = "\"" + cw::resource_path("assets/bar_scene.json") + "\"";
  const fs::path a = temp_png("front"), b = temp_png("front_nocage");
  ASSERT_EQ(run(scene + " -o \"" + a.string() + "\" --size 96x72 --view side"), 0);
  ASSERT_EQ(run(scene + " -o \"" + b.string() + "\" --size 96x72 --view side --no-cage --zoom 1.5"), 0);
  const cw::Image ia = cw::read_png(a.string()), ib = cw::read_png(b.string());
  fs::remove(a);
  fs::remove(b);
  EXPECT_EQ(ia.width, 96);
  EXPECT_EQ(ia.height, 72);
  EXPECT_GT(cw::compare_images(ia, ib).differing_fraction, 0.05);
}

TEST(RenderCommand, MeshCageFormBindsAndRenders) {
  const std::string bar = cw::resource_path("assets/bar.obj"), cage = cw::resource_path("assets/bar_cage.obj");
  const fs::path out = temp_png("bar");
  std::string log;
  ASSERT_EQ(run("\"" + bar + "\" --cage \"" + cage + "\" --pose \"" + cage + "\" --coords mvc -o \"" + out.string() +
                    "\" --size 80x60 --view side",
                &log),
            0)
      << log;
  EXPECT_EQ(cw::read_png(out.string()).width, 80);
  fs::remove(out);
  EXPECT_EQ(run("\"" + bar + "\" --pose \"" + cage + "\" -o x.png", &log), 1);
  EXPECT_NE(log.find("--pose"), std::string::npos) << log;
}

TEST(RenderCommand, BadInputIsOneClearLine) {
  std::string log;
  EXPECT_EQ(run("--size 64x64", &log), 1);
  EXPECT_NE(log.find("missing output"), std::string::npos) << log;
  EXPECT_EQ(run("-o x.jpg", &log), 1);
  EXPECT_NE(log.find("x.jpg: output must be a .png"), std::string::npos) << log;
  EXPECT_EQ(run("-o x.png --size 64by64", &log), 1);
  EXPECT_NE(log.find("--size"), std::string::npos) << log;
  EXPECT_EQ(run("-o x.png --view upside-down", &log), 1);
  EXPECT_NE(log.find("upside-down"), std::string::npos) << log;
  EXPECT_EQ(run("/nonexistent/mesh.obj -o x.png", &log), 1);
  EXPECT_NE(log.find("/nonexistent/mesh.obj"), std::string::npos) << log;
  const fs::path out = fs::temp_directory_path() / "no-such-folder-cagewarp" / "x.png";
  EXPECT_EQ(run("-o \"" + out.string() + "\" --size 32x32", &log), 1);
  EXPECT_NE(log.find("no-such-folder-cagewarp"), std::string::npos) << log;
  EXPECT_EQ(run("--help", &log), 0);
  EXPECT_NE(log.find("usage: cagewarp render"), std::string::npos);
}

}  // namespace
