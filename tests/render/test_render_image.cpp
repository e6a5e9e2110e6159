// Image-level tests of the renderer with small geometry built in code (a sphere in a box cage):
// what is drawn where (mesh under the projected centre, cage lines in the cage colour, selected
// handles, heatmap), determinism, PNG round trips and the image comparison used by the golden tests.
// Set CAGEWARP_TEST_IMAGE_DIR to keep the rendered images for inspection.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <unistd.h>

#include "core/base/error.h"
#include "core/geometry/mesh.h"
#include "core/weights/weight_matrix.h"
#include "render/colormap.h"
#include "render/context.h"
#include "render/image.h"
#include "render/renderer.h"
#include "tests/test_meshes.h"

namespace fs = std::filesystem;

namespace {

using cw_test::uv_sphere;

// Axis-aligned box cage [-s, s]^3, outward quads.
void box_cage(double s, Eigen::MatrixXd& V, cw::Polygons& F) {
  V.resize(8, 3);
  for (int i = 0; i < 8; ++i) V.row(i) << ((i & 1) ? s : -s), ((i & 2) ? s : -s), ((i & 4) ? s : -s);
  F = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
}

// Trilinear weights of the box corners: a real (partition-of-unity, linear-precision) W.
cw::WeightMatrix trilinear_weights(const Eigen::MatrixXd& P, double s) {
  Eigen::MatrixXd W(P.rows(), 8);
  for (int i = 0; i < P.rows(); ++i) {
    const double u = (P(i, 0) + s) / (2 * s), v = (P(i, 1) + s) / (2 * s), w = (P(i, 2) + s) / (2 * s);
    for (int c = 0; c < 8; ++c)
      W(i, c) = ((c & 1) ? u : 1 - u) * ((c & 2) ? v : 1 - v) * ((c & 4) ? w : 1 - w);
  }
  return cw::WeightMatrix::from_dense(W);
}

bool near_color(const std::uint8_t* p, const glm::vec3& c, int tolerance) {
  for (int k = 0; k < 3; ++k)
    if (std::abs(int(p[k]) - int(std::lround(c[k] * 255.0f))) > tolerance) return false;
  return true;
}

int count_near(const cw::Image& img, const glm::vec3& c, int tolerance) {
  int n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) n += near_color(img.pixel(x, y), c, tolerance);
  return n;
}

void keep(const cw::Image& img, const std::string& name) {
  if (const char* dir = std::getenv("CAGEWARP_TEST_IMAGE_DIR")) cw::write_png((fs::path(dir) / name).string(), img);
}

class RenderImage : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { context_ = std::make_unique<cw::OffscreenContext>(); }
  static void TearDownTestSuite() { context_.reset(); }

  void SetUp() override {
    context_->make_current();
    mesh_ = uv_sphere(24, 32, 1.0);
    box_cage(1.3, cage_V_, cage_F_);
    renderer_ = std::make_unique<cw::Renderer>();
    renderer_->set_mesh(mesh_);
    renderer_->set_weights(trilinear_weights(mesh_.V, 1.3));
    renderer_->set_controls(cage_V_);
    renderer_->set_cage(cage_V_, cage_F_);
    camera_.set_view(cw::StandardView::ThreeQuarter);
    camera_.frame(glm::vec3(-1.3f), glm::vec3(1.3f), 1.0f);
  }
  void TearDown() override { renderer_.reset(); }

  static std::unique_ptr<cw::OffscreenContext> context_;
  cw::Mesh mesh_;
  Eigen::MatrixXd cage_V_;
  cw::Polygons cage_F_;
  std::unique_ptr<cw::Renderer> renderer_;
  cw::Camera camera_;
  static constexpr int kSize = 160;
};
std::unique_ptr<cw::OffscreenContext> RenderImage::context_;

TEST_F(RenderImage, MeshCoversTheProjectedCentreAndBackgroundTheCorners) {
  renderer_->style().show_grid = false;
  const cw::Image img = renderer_->render_image(camera_, kSize, kSize);
  keep(img, "sphere_in_cage.png");
  ASSERT_EQ(img.width, kSize);
  ASSERT_EQ(img.rgba.size(), static_cast<size_t>(kSize * kSize * 4));
  const glm::vec3 c = camera_.project(glm::vec3(0.0f), kSize, kSize);
  const std::uint8_t* centre = img.pixel(static_cast<int>(c.x), static_cast<int>(c.y));
  // Clay mesh colour is light and warm; the background is dark and cool.
  EXPECT_GT(centre[0], 120);
  EXPECT_GE(centre[0], centre[2]);
  const std::uint8_t* corner = img.pixel(1, kSize - 2);
  EXPECT_LT(corner[0], 60);
  // Top of the image is lighter than the bottom (gradient background).
  EXPECT_GT(int(img.pixel(1, 1)[2]), int(corner[2]));
  for (size_t i = 3; i < img.rgba.size(); i += 4) ASSERT_EQ(img.rgba[i], 255);
}

TEST_F(RenderImage, CageLinesAndSelectedHandlesAreVisible) {
  const auto& style = renderer_->style();
  const cw::Image with_cage = renderer_->render_image(camera_, kSize, kSize);
  EXPECT_GT(count_near(with_cage, style.cage_color, 30), 40);
  EXPECT_EQ(count_near(with_cage, style.selected_color, 30), 0);

  renderer_->set_selected_handles({6, 7});
  const cw::Image selected = renderer_->render_image(camera_, kSize, kSize);
  keep(selected, "sphere_selected.png");
  EXPECT_GT(count_near(selected, style.selected_color, 30), 20);
  // The selected handle sits where the camera projects the cage vertex.
  const glm::vec3 p = camera_.project(glm::vec3(1.3f, 1.3f, 1.3f), kSize, kSize);
  EXPECT_TRUE(near_color(selected.pixel(static_cast<int>(p.x), static_cast<int>(p.y)), style.selected_color, 40));

  renderer_->style().show_cage = false;
  renderer_->style().show_handles = false;
  const cw::Image no_cage = renderer_->render_image(camera_, kSize, kSize);
  EXPECT_EQ(count_near(no_cage, style.cage_color, 20), 0);
  EXPECT_EQ(count_near(no_cage, style.selected_color, 30), 0);
}

TEST_F(RenderImage, MovingTheCageMovesTheMesh) {
  renderer_->style().show_cage = false;
  renderer_->style().show_handles = false;
  const cw::Image rest = renderer_->render_image(camera_, kSize, kSize);
  Eigen::MatrixXd posed = cage_V_;
  for (int i = 0; i < 8; ++i)
    if (posed(i, 1) > 0) posed(i, 0) += 1.0;  // shear the top
  renderer_->set_controls(posed);
  const cw::Image sheared = renderer_->render_image(camera_, kSize, kSize);
  keep(sheared, "sphere_sheared.png");
  const cw::ImageDifference d = cw::compare_images(rest, sheared);
  EXPECT_GT(d.differing_fraction, 0.05);
  // Back at rest: identical to the first render (deterministic).
  renderer_->set_controls(cage_V_);
  const cw::Image again = renderer_->render_image(camera_, kSize, kSize);
  EXPECT_EQ(again.rgba, rest.rgba);
}

TEST_F(RenderImage, HeatmapColoursTheMeshByTheWeightColumn) {
  renderer_->style().show_cage = false;
  renderer_->style().show_handles = false;
  renderer_->style().show_grid = false;
  const cw::Image plain = renderer_->render_image(camera_, kSize, kSize);
  renderer_->set_heatmap_column(7);  // corner (+,+,+), nearest the camera's upper right
  const cw::Image heat = renderer_->render_image(camera_, kSize, kSize);
  keep(heat, "sphere_heatmap.png");
  renderer_->style().show_mesh = false;
  const cw::Image empty = renderer_->render_image(camera_, kSize, kSize);
  renderer_->style().show_mesh = true;
  // Most of the mesh's pixels change colour.
  EXPECT_GT(cw::compare_images(plain, heat).differing_fraction,
            0.7 * cw::compare_images(plain, empty).differing_fraction);
  // Near the corner's direction the weight is highest (yellow-green in viridis), on the far side
  // lowest (purple): compare hues at the projections of the two sphere points.
  const glm::vec3 hi = camera_.project(glm::normalize(glm::vec3(1, 1, 1)), kSize, kSize);
  const glm::vec3 lo = camera_.project(glm::vec3(-0.577f, -0.577f, 0.577f), kSize, kSize);
  const std::uint8_t* ph = heat.pixel(static_cast<int>(hi.x), static_cast<int>(hi.y));
  const std::uint8_t* pl = heat.pixel(static_cast<int>(lo.x), static_cast<int>(lo.y));
  EXPECT_GT(ph[1], ph[2]) << "high weight should be green/yellow";
  EXPECT_GT(pl[2], pl[1]) << "low weight should be blue/purple";
}

TEST_F(RenderImage, WireframeOverlayDarkensEdges) {
  renderer_->style().show_cage = false;
  renderer_->style().show_handles = false;
  const cw::Image plain = renderer_->render_image(camera_, kSize, kSize);
  renderer_->style().show_wireframe = true;
  const cw::Image wire = renderer_->render_image(camera_, kSize, kSize);
  const cw::ImageDifference d = cw::compare_images(plain, wire, 8);
  EXPECT_GT(d.differing_fraction, 0.05);
}

// Multisample rasterisation off (the editor's drag frames) on the 4x target renders what a target
// without MSAA renders, and differs from the antialiased image only along edges.
TEST_F(RenderImage, MultisampleOffMatchesNoMsaaAndOnlyEdgesDiffer) {
  const cw::Image smooth = renderer_->render_image(camera_, kSize, kSize);
  renderer_->set_multisample(false);
  const cw::Image aliased = renderer_->render_image(camera_, kSize, kSize);
  renderer_->set_multisample(true);
  renderer_->set_offscreen_samples(0);
  const cw::Image single = renderer_->render_image(camera_, kSize, kSize);
  renderer_->set_offscreen_samples(4);
  EXPECT_LT(cw::compare_images(aliased, single, 2).differing_fraction, 0.002);
  const cw::ImageDifference edges = cw::compare_images(smooth, aliased, 8);
  EXPECT_GT(edges.differing_fraction, 0.0) << "antialiasing changes edge pixels";
  EXPECT_LT(edges.differing_fraction, 0.15) << "and nothing else";
  EXPECT_EQ(cw::compare_images(smooth, renderer_->render_image(camera_, kSize, kSize), 0).differing_fraction, 0.0)
      << "back on, the image is the antialiased one again";
}

TEST(RenderPng, RoundTripAndErrors) {
  cw::Image img;
  img.width = 7;
  img.height = 5;
  img.rgba.resize(7 * 5 * 4);
  for (size_t i = 0; i < img.rgba.size(); ++i) img.rgba[i] = static_cast<std::uint8_t>((i * 37) % 256);
  const fs::path path = fs::temp_directory_path() / ("cagewarp_png_" + std::to_string(::getpid()) + ".png");
  cw::write_png(path.string(), img);
  const cw::Image back = cw::read_png(path.string());
  fs::remove(path);
  EXPECT_EQ(back.width, 7);
  EXPECT_EQ(back.height, 5);
  EXPECT_EQ(back.rgba, img.rgba);
  EXPECT_THROW(cw::write_png("/nonexistent-folder/x.png", img), cw::Error);
  EXPECT_THROW(cw::read_png("/nonexistent-folder/x.png"), cw::Error);
  cw::Image empty;
  EXPECT_THROW(cw::write_png(path.string(), empty), cw::Error);
}

TEST(RenderPng, CompareImagesCountsDifferences) {
  cw::Image a;
  a.width = 10;
  a.height = 10;
  a.rgba.assign(400, 100);
  cw::Image b = a;
  b.pixel(3, 4)[1] = 200;   // one pixel off by 100
  b.pixel(5, 5)[0] = 110;   // one pixel off by 10 (below threshold)
  const cw::ImageDifference d = cw::compare_images(a, b, 24);
  EXPECT_DOUBLE_EQ(d.differing_fraction, 0.01);
  EXPECT_EQ(d.max_channel_error, 100);
  EXPECT_NEAR(d.mean_abs_error, 110.0 / 300.0, 1e-12);
  cw::Image c;
  c.width = 5;
  c.height = 5;
  c.rgba.assign(100, 0);
  EXPECT_THROW(cw::compare_images(a, c), cw::Error);
}

TEST(RenderColormap, EndpointsAndMonotoneViridisLuminance) {
  const glm::vec3 v0 = cw::colormap(cw::Colormap::Viridis, 0.0f), v1 = cw::colormap(cw::Colormap::Viridis, 1.0f);
  EXPECT_NEAR(v0.r, 0.267f, 1e-3);
  EXPECT_NEAR(v0.b, 0.329f, 1e-3);
  EXPECT_NEAR(v1.r, 0.993f, 1e-3);
  EXPECT_NEAR(v1.g, 0.906f, 1e-3);
  float previous = -1.0f;
  for (int i = 0; i <= 100; ++i) {
    const glm::vec3 c = cw::colormap(cw::Colormap::Viridis, i / 100.0f);
    const float luminance = 0.2126f * c.r + 0.7152f * c.g + 0.0722f * c.b;
    EXPECT_GT(luminance, previous);
    previous = luminance;
  }
  // Clamped outside [0, 1].
  EXPECT_EQ(cw::colormap(cw::Colormap::Turbo, -1.0f), cw::colormap(cw::Colormap::Turbo, 0.0f));
  const glm::vec3 t_mid = cw::colormap(cw::Colormap::Turbo, 0.5f);
  EXPECT_GT(t_mid.g, t_mid.b);  // turbo is green-ish in the middle
  EXPECT_EQ(cw::parse_colormap("turbo"), cw::Colormap::Turbo);
  EXPECT_THROW(cw::parse_colormap("jet"), cw::Error);
}

}  // namespace
