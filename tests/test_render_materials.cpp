// The mesh's own look: glTF materials read by core/io/mesh_materials (base colour factor, base colour
// texture through TEXCOORD_0, per primitive; embedded in a GLB, as a data URI, or an external file;
// bad or missing images as warnings) and drawn by the renderer's material pass, deformed by W * C.
// The scene is generated here: a textured quad (a 4x4 checker, 9x9 vertices) and, beside it, a second
// primitive with only a base colour factor, both in the plane z = 0, facing a front camera, deformed by
// bilinear weights of 4 control points (a real W: partition of unity, linear precision).
// Goldens: tests/golden/materials_*.png (regenerate: CAGEWARP_UPDATE_GOLDENS=1, see image_compare.h).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/io/mesh_io.h"
#include "core/io/mesh_materials.h"
#include "core/weights/weight_matrix.h"
#include "render/camera.h"
#include "render/context.h"
#include "render/image.h"
#include "render/renderer.h"
#include "tests/gltf_fixtures.h"
#include "tests/image_compare.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace {

constexpr int kWidth = 160, kHeight = 120;
constexpr int kCells = 4, kCellPixels = 8;  // the checker: 4x4 cells of 8x8 pixels
const std::uint8_t kWarm[3] = {230, 80, 30}, kCool[3] = {30, 90, 220};  // sRGB
const double kFactor[4] = {0.05, 0.6, 0.1, 1.0};                        // linear green, the second primitive
constexpr double kX0 = -1.0, kX1 = 0.3, kY0 = -0.8, kY1 = 0.8;          // the textured quad

// Cell (i, j) (column, row from the image's top) is warm when i + j is even.
cw::Image checker_image() {
  cw::Image image;
  image.width = image.height = kCells * kCellPixels;
  image.rgba.resize(static_cast<size_t>(image.width) * image.height * 4);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const std::uint8_t* c = ((x / kCellPixels + y / kCellPixels) % 2 == 0) ? kWarm : kCool;
      std::uint8_t* p = image.pixel(x, y);
      p[0] = c[0], p[1] = c[1], p[2] = c[2], p[3] = 255;
    }
  return image;
}

std::vector<uint8_t> file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

enum class ImageStore { BufferView, DataUri, ExternalFile };

// Writes the two-primitive scene into `dir` as scene.gltf / scene.glb; `image` holds the texture's bytes
// (a PNG normally; anything for the bad-input tests). Returns the path.
fs::path write_scene(const fs::path& dir, ImageStore store, const std::vector<uint8_t>& image, bool binary = false,
                     const std::function<void(nlohmann::json&)>& edit = {}) {
  cw_test::GltfBuilder b;
  // Textured quad: (n x n) grid, glTF UVs with v = 0 at the top (y = kY1).
  const int n = 9;
  std::vector<float> pos, uv;
  std::vector<uint16_t> idx;
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      const double s = c / double(n - 1), t = r / double(n - 1);
      pos.insert(pos.end(), {float(kX0 + s * (kX1 - kX0)), float(kY1 - t * (kY1 - kY0)), 0.0f});
      uv.insert(uv.end(), {float(s), float(t)});
    }
  for (int r = 0; r + 1 < n; ++r)
    for (int c = 0; c + 1 < n; ++c) {
      const uint16_t a = uint16_t(r * n + c), right = uint16_t(a + 1), down = uint16_t(a + n), diag = uint16_t(a + n + 1);
      idx.insert(idx.end(), {a, down, diag, a, diag, right});  // counter-clockwise seen from +z
    }
  const int p0 = b.add_floats(pos, 3, "VEC3", true);
  const int u0 = b.add_floats(uv, 2, "VEC2", false);
  const int i0 = b.add_indices(idx);
  // Colour-factor quad beside it.
  const int p1 = b.add_floats({0.45f, -0.8f, 0, 1.05f, -0.8f, 0, 1.05f, 0.8f, 0, 0.45f, 0.8f, 0}, 3, "VEC3", true);
  const int i1 = b.add_indices(std::vector<uint16_t>{0, 1, 2, 0, 2, 3});

  nlohmann::json img = {{"name", "checker"}};
  if (store == ImageStore::BufferView) {
    img["bufferView"] = b.add_view(image.data(), image.size());
    img["mimeType"] = "image/png";
  } else if (store == ImageStore::DataUri) {
    img["uri"] = "data:image/png;base64," + cw_test::base64(image);
  } else {
    img["uri"] = "checker.png";
    if (!image.empty()) {
      std::ofstream(dir / "checker.png", std::ios::binary).write(reinterpret_cast<const char*>(image.data()),
                                                                  static_cast<std::streamsize>(image.size()));
    }
  }
  b.j["images"].push_back(img);
  b.j["samplers"].push_back({{"magFilter", 9728}, {"wrapS", 33071}, {"wrapT", 33071}});  // NEAREST, clamp
  b.j["textures"].push_back({{"source", 0}, {"sampler", 0}});
  b.j["materials"].push_back({{"name", "checker"}, {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}});
  b.j["materials"].push_back(
      {{"name", "green"}, {"pbrMetallicRoughness", {{"baseColorFactor", {kFactor[0], kFactor[1], kFactor[2], kFactor[3]}}}}});
  b.j["meshes"].push_back({{"primitives",
                            {{{"attributes", {{"POSITION", p0}, {"TEXCOORD_0", u0}}}, {"indices", i0}, {"material", 0}},
                             {{"attributes", {{"POSITION", p1}}}, {"indices", i1}, {"material", 1}}}}});
  b.j["nodes"].push_back({{"mesh", 0}});
  b.j["scenes"].push_back({{"nodes", {0}}});
  b.j["scene"] = 0;
  if (edit) edit(b.j);
  const fs::path path = dir / (binary ? "scene.glb" : "scene.gltf");
  const std::string bytes = binary ? b.glb_bytes() : b.gltf_text();
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

std::vector<uint8_t> checker_png(const fs::path& dir) {
  const fs::path png = dir / "checker_source.png";
  cw::write_png(png.string(), checker_image());
  return file_bytes(png);
}

// Bilinear weights of the 4 corners of [-1.2, 1.2] x [-1, 1] (order: (-,-), (+,-), (-,+), (+,+)).
const double kBoxX = 1.2, kBoxY = 1.0;
cw::WeightMatrix bilinear_weights(const Eigen::MatrixXd& V) {
  Eigen::MatrixXd W(V.rows(), 4);
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const double s = (V(i, 0) + kBoxX) / (2 * kBoxX), t = (V(i, 1) + kBoxY) / (2 * kBoxY);
    W.row(i) << (1 - s) * (1 - t), s * (1 - t), (1 - s) * t, s * t;
  }
  return cw::WeightMatrix::from_dense(W);
}
Eigen::MatrixXd rest_controls() {
  Eigen::MatrixXd C(4, 3);
  C << -kBoxX, -kBoxY, 0, kBoxX, -kBoxY, 0, -kBoxX, kBoxY, 0, kBoxX, kBoxY, 0;
  return C;
}
// The top corners slide right and up: a shear that moves every checker cell by a different amount.
Eigen::MatrixXd posed_controls() {
  Eigen::MatrixXd C = rest_controls();
  C.row(2) += Eigen::RowVector3d(0.35, 0.0, 0.0);
  C.row(3) += Eigen::RowVector3d(0.35, 0.15, 0.0);
  return C;
}
Eigen::Vector3d deform(const Eigen::Vector3d& p, const Eigen::MatrixXd& C) {
  const double s = (p.x() + kBoxX) / (2 * kBoxX), t = (p.y() + kBoxY) / (2 * kBoxY);
  return ((1 - s) * (1 - t) * C.row(0) + s * (1 - t) * C.row(1) + (1 - s) * t * C.row(2) + s * t * C.row(3)).transpose();
}

// Centre of checker cell (i, j) on the rest quad.
Eigen::Vector3d cell_centre(int i, int j) {
  const double s = (i + 0.5) / kCells, t = (j + 0.5) / kCells;
  return Eigen::Vector3d(kX0 + s * (kX1 - kX0), kY1 - t * (kY1 - kY0), 0.0);
}

bool warm(const std::uint8_t* p) { return p[0] > 120 && p[0] > p[2] + 60; }
bool cool(const std::uint8_t* p) { return p[2] > 120 && p[2] > p[0] + 60; }
bool green(const std::uint8_t* p) { return p[1] > 120 && p[1] > p[0] + 40 && p[1] > p[2] + 40; }

void keep(const cw::Image& img, const std::string& name) {
  if (const char* dir = std::getenv("CAGEWARP_TEST_IMAGE_DIR")) cw::write_png((fs::path(dir) / name).string(), img);
}

// ---- reading (core/io/mesh_materials) -------------------------------------------------------------

void expect_scene_materials(const cw::Mesh& mesh, const cw::MeshMaterials& m) {
  EXPECT_TRUE(m.warnings.empty()) << (m.warnings.empty() ? "" : m.warnings.front());
  ASSERT_EQ(m.materials.size(), 2u);
  ASSERT_EQ(m.face_material.size(), mesh.F.size());
  ASSERT_EQ(mesh.F.size(), 8u * 8u * 2u + 2u);
  for (size_t f = 0; f < mesh.F.size(); ++f) EXPECT_EQ(m.face_material[f], f < 128 ? 0 : 1) << "face " << f;
  EXPECT_EQ(m.materials[0].name, "checker");
  EXPECT_TRUE(m.materials[0].factor.isOnes());  // glTF's default factor
  ASSERT_TRUE(m.materials[0].texture);
  const cw::TextureImage& t = *m.materials[0].texture;
  ASSERT_EQ(t.width, kCells * kCellPixels);
  ASSERT_EQ(t.height, kCells * kCellPixels);
  const cw::Image expected = checker_image();
  EXPECT_EQ(t.rgba, expected.rgba);  // PNG is lossless: the texels exactly
  EXPECT_EQ(m.materials[0].wrap_s, cw::TextureWrap::ClampToEdge);
  EXPECT_TRUE(m.materials[0].nearest);
  EXPECT_FALSE(m.materials[1].texture);
  for (int c = 0; c < 4; ++c) EXPECT_DOUBLE_EQ(m.materials[1].factor[c], kFactor[c]);
  // TEXCOORD_0 reached the mesh (OBJ convention, v up) for the textured primitive's vertices.
  ASSERT_EQ(mesh.UV.rows(), mesh.V.rows());
  EXPECT_NEAR(mesh.UV(0, 1), 1.0, 1e-7);  // top-left vertex: glTF v = 0
}

TEST(MeshMaterials, ReadFromGlbBufferViewDataUriAndExternalFile) {
  const fs::path dir = cw_test::fresh_test_dir("materials");
  const std::vector<uint8_t> png = checker_png(dir);
  for (ImageStore store : {ImageStore::BufferView, ImageStore::DataUri, ImageStore::ExternalFile}) {
    SCOPED_TRACE(static_cast<int>(store));
    const fs::path path = write_scene(dir, store, png, store == ImageStore::BufferView);
    const cw::Mesh mesh = cw::load_mesh(path.string());
    expect_scene_materials(mesh, cw::read_mesh_materials(mesh));
  }
}

TEST(MeshMaterials, ObjMtlKdAndMapKdArriveAsBaseColours) {
  const fs::path dir = cw_test::fresh_test_dir("materials");
  const std::vector<uint8_t> png = checker_png(dir);
  std::ofstream(dir / "tex.png", std::ios::binary).write(reinterpret_cast<const char*>(png.data()),
                                                          static_cast<std::streamsize>(png.size()));
  std::ofstream(dir / "lib.mtl") << "newmtl painted\nKd 0.2 0.2 0.2\nmap_Kd tex.png\n"
                                    "newmtl green\nKd 0.05 0.6 0.1\n";
  std::ofstream(dir / "two.obj") << "mtllib lib.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\n"
                                    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                                    "f 1/1 2/1 3/1\nusemtl painted\nf 1/1 2/2 3/3 4/4\nusemtl green\nf 2 5 6 3\n";
  const cw::Mesh mesh = cw::load_mesh((dir / "two.obj").string());
  const cw::MeshMaterials m = cw::read_mesh_materials(mesh);
  EXPECT_TRUE(m.warnings.empty()) << (m.warnings.empty() ? "" : m.warnings.front());
  ASSERT_EQ(m.materials.size(), 2u);
  EXPECT_EQ(m.face_material, (std::vector<int>{-1, 0, 1}));  // the face before any usemtl: none (clay)
  ASSERT_TRUE(m.materials[0].texture);
  EXPECT_EQ(m.materials[0].texture->rgba, checker_image().rgba);
  EXPECT_TRUE(m.materials[0].factor.isOnes());  // mtl_io: the texture is the colour
  EXPECT_FALSE(m.materials[1].texture);
  EXPECT_NEAR(m.materials[1].factor[1], 0.6, 1e-12);
}

TEST(MeshMaterials, MeshWithoutMaterialsHasNone) {
  cw::Mesh mesh;
  mesh.V = Eigen::MatrixXd::Identity(3, 3);
  mesh.F = {{0, 1, 2}};
  const cw::MeshMaterials m = cw::read_mesh_materials(mesh);
  EXPECT_TRUE(m.empty());
  EXPECT_TRUE(m.warnings.empty());
}

TEST(MeshMaterials, MissingOrCorruptTextureWarnsAndKeepsTheFactor) {
  const fs::path dir = cw_test::fresh_test_dir("materials");
  {
    const fs::path path = write_scene(dir, ImageStore::ExternalFile, {});  // checker.png not written
    const cw::Mesh mesh = cw::load_mesh(path.string());
    const cw::MeshMaterials m = cw::read_mesh_materials(mesh);
    ASSERT_EQ(m.warnings.size(), 1u);
    EXPECT_NE(m.warnings[0].find(path.string()), std::string::npos) << m.warnings[0];
    EXPECT_NE(m.warnings[0].find("checker.png"), std::string::npos) << m.warnings[0];
    EXPECT_NE(m.warnings[0].find("base colour factor"), std::string::npos) << m.warnings[0];
    ASSERT_EQ(m.materials.size(), 2u);
    EXPECT_FALSE(m.materials[0].texture);
    EXPECT_EQ(m.warnings[0].find('\n'), std::string::npos);
  }
  {
    const std::vector<uint8_t> junk = {0x89, 'P', 'N', 'G', 1, 2, 3, 4, 5, 6, 7, 8, 9};
    const fs::path path = write_scene(dir, ImageStore::DataUri, junk);
    const cw::Mesh mesh = cw::load_mesh(path.string());
    const cw::MeshMaterials m = cw::read_mesh_materials(mesh);
    ASSERT_EQ(m.warnings.size(), 1u);
    EXPECT_NE(m.warnings[0].find("cannot decode image"), std::string::npos) << m.warnings[0];
    EXPECT_NE(m.warnings[0].find("'checker'"), std::string::npos) << m.warnings[0];
    ASSERT_EQ(m.materials.size(), 2u);
    EXPECT_FALSE(m.materials[0].texture);
    EXPECT_DOUBLE_EQ(m.materials[1].factor[1], kFactor[1]);
  }
}

TEST(MeshMaterials, UnreadableTextureReferencesWarnOnce) {
  const fs::path dir = cw_test::fresh_test_dir("materials");
  const std::vector<uint8_t> png = checker_png(dir);
  struct Case {
    std::function<void(nlohmann::json&)> edit;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {[](nlohmann::json& j) { j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = 1; },
       "uses TEXCOORD_1, only TEXCOORD_0 is read"},
      {[](nlohmann::json& j) { j["meshes"][0]["primitives"][0]["attributes"].erase("TEXCOORD_0"); },
       "has a base colour texture but the mesh has no TEXCOORD_0"},
      {[](nlohmann::json& j) { j["textures"][0].erase("source"); }, "texture 0 has no image"},
  };
  for (const Case& c : cases) {
    const fs::path path = write_scene(dir, ImageStore::BufferView, png, true, c.edit);
    const cw::Mesh mesh = cw::load_mesh(path.string());
    const cw::MeshMaterials m = cw::read_mesh_materials(mesh);
    ASSERT_EQ(m.warnings.size(), 1u) << c.expected;
    EXPECT_NE(m.warnings[0].find(path.string() + ": material 0 ('checker')"), std::string::npos) << m.warnings[0];
    EXPECT_NE(m.warnings[0].find(c.expected), std::string::npos) << m.warnings[0];
    ASSERT_EQ(m.materials.size(), 2u);
    EXPECT_FALSE(m.materials[0].texture);
  }
}

// ---- drawing (render/material_pass) ---------------------------------------------------------------

class MaterialRender : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { context_ = std::make_unique<cw::OffscreenContext>(); }
  static void TearDownTestSuite() { context_.reset(); }

  void SetUp() override {
    context_->make_current();
    dir_ = cw_test::fresh_test_dir("materials");
    path_ = write_scene(dir_, ImageStore::BufferView, checker_png(dir_), true);
    mesh_ = cw::load_mesh(path_.string());
    materials_ = cw::read_mesh_materials(mesh_);
    renderer_ = std::make_unique<cw::Renderer>();
    renderer_->set_mesh(mesh_);
    renderer_->set_weights(bilinear_weights(mesh_.V));
    renderer_->set_controls(rest_controls());
    renderer_->style().show_grid = false;
    camera_.set_view(cw::StandardView::Front);
    camera_.frame(glm::vec3(-1.2f, -1.0f, -0.1f), glm::vec3(1.2f, 1.0f, 0.1f), float(kWidth) / kHeight);
  }
  void TearDown() override { renderer_.reset(); }

  cw::Image render() { return renderer_->render_image(camera_, kWidth, kHeight); }
  const std::uint8_t* pixel_at(const cw::Image& img, const Eigen::Vector3d& p) {
    const glm::vec3 q = camera_.project(glm::vec3(p.x(), p.y(), p.z()), kWidth, kHeight);
    return img.pixel(static_cast<int>(q.x), static_cast<int>(q.y));
  }

  static std::unique_ptr<cw::OffscreenContext> context_;
  fs::path dir_, path_;
  cw::Mesh mesh_;
  cw::MeshMaterials materials_;
  std::unique_ptr<cw::Renderer> renderer_;
  cw::Camera camera_;
};
std::unique_ptr<cw::OffscreenContext> MaterialRender::context_;

TEST_F(MaterialRender, TextureAndFactorAtRestMatchGolden) {
  renderer_->set_materials(mesh_, materials_);
  ASSERT_TRUE(renderer_->has_materials());
  const cw::Image img = render();
  keep(img, "materials_rest.png");
  cw_test::expect_matches_golden(img, "materials_rest.png");
  // Independent of the golden: every checker cell shows its colour, the second primitive its factor.
  for (int j = 0; j < kCells; ++j)
    for (int i = 0; i < kCells; ++i) {
      const std::uint8_t* p = pixel_at(img, cell_centre(i, j));
      EXPECT_TRUE((i + j) % 2 == 0 ? warm(p) : cool(p))
          << "cell " << i << "," << j << ": " << int(p[0]) << " " << int(p[1]) << " " << int(p[2]);
    }
  EXPECT_TRUE(green(pixel_at(img, Eigen::Vector3d(0.75, 0.0, 0.0))));
}

TEST_F(MaterialRender, DeformedMeshKeepsItsTextureCoordinates) {
  renderer_->set_materials(mesh_, materials_);
  const Eigen::MatrixXd posed = posed_controls();
  renderer_->set_controls(posed);
  const cw::Image img = render();
  keep(img, "materials_posed.png");
  cw_test::expect_matches_golden(img, "materials_posed.png");
  // Each cell's colour is where W * C carried the cell's centre, and (for the cells the shear moves far
  // enough) no longer where the centre was at rest.
  int moved_off = 0;
  for (int j = 0; j < kCells; ++j)
    for (int i = 0; i < kCells; ++i) {
      const bool is_warm = (i + j) % 2 == 0;
      const std::uint8_t* p = pixel_at(img, deform(cell_centre(i, j), posed));
      EXPECT_TRUE(is_warm ? warm(p) : cool(p)) << "cell " << i << "," << j;
      const std::uint8_t* old = pixel_at(img, cell_centre(i, j));
      moved_off += is_warm ? !warm(old) : !cool(old);
    }
  EXPECT_GE(moved_off, 6);
  // The GPU positions are the CPU's W * C.
  const Eigen::MatrixXf gpu = renderer_->read_back_deformed_positions();
  for (Eigen::Index v = 0; v < mesh_.V.rows(); v += 7)
    EXPECT_LT((gpu.row(v).cast<double>().transpose() - deform(mesh_.V.row(v).transpose(), posed)).norm(), 1e-5);
}

TEST_F(MaterialRender, ClayToggleGivesTheUntexturedLook) {
  const cw::Image without = render();  // no materials given: today's clay
  renderer_->set_materials(mesh_, materials_);
  const cw::Image with = render();
  renderer_->style().show_materials = false;
  const cw::Image clay = render();
  EXPECT_EQ(clay.rgba, without.rgba);
  const cw::ImageDifference d = cw::compare_images(with, clay, cw_test::kChannelThreshold);
  EXPECT_GT(d.differing_fraction, 0.2);
  EXPECT_FALSE(warm(pixel_at(clay, cell_centre(0, 0))) || cool(pixel_at(clay, cell_centre(1, 0))));
  // set_mesh drops the materials (a new mesh has its own).
  renderer_->style().show_materials = true;
  renderer_->set_mesh(mesh_);
  EXPECT_FALSE(renderer_->has_materials());
}

TEST_F(MaterialRender, HeatmapReplacesTheMaterials) {
  renderer_->set_heatmap_column(3);
  const cw::Image heat_only = render();
  renderer_->set_materials(mesh_, materials_);
  renderer_->set_heatmap_column(3);
  const cw::Image heat_over_materials = render();
  EXPECT_EQ(heat_over_materials.rgba, heat_only.rgba);
  renderer_->set_heatmap_column(-1);
  EXPECT_TRUE(warm(pixel_at(render(), cell_centre(0, 0))));
}

TEST_F(MaterialRender, MaterialsOfAnotherMeshAreRefused) {
  cw::Mesh other = mesh_;
  other.F.pop_back();
  cw::MeshMaterials m = materials_;
  m.face_material.pop_back();
  const std::string message = cw_test::error_of([&] { renderer_->set_materials(other, m); });
  EXPECT_NE(message.find(path_.string()), std::string::npos) << message;
  EXPECT_NE(message.find("faces"), std::string::npos) << message;
}

TEST_F(MaterialRender, MissingTextureDrawsTheFactorColour) {
  const fs::path path = write_scene(dir_, ImageStore::ExternalFile, {});
  const cw::Mesh mesh = cw::load_mesh(path.string());
  const cw::MeshMaterials m = cw::read_mesh_materials(mesh);
  ASSERT_EQ(m.warnings.size(), 1u);
  renderer_->set_mesh(mesh);
  renderer_->set_materials(mesh, m);
  const cw::Image img = render();
  // The textured quad falls back to its factor (white): no checker colours, light and neutral.
  const std::uint8_t* p = pixel_at(img, cell_centre(0, 0));
  const std::uint8_t* q = pixel_at(img, cell_centre(1, 0));
  EXPECT_FALSE(warm(p) || cool(q));
  EXPECT_GT(p[1], 150);
  EXPECT_LT(std::abs(int(p[0]) - int(q[0])) + std::abs(int(p[2]) - int(q[2])), 10);
  EXPECT_TRUE(green(pixel_at(img, Eigen::Vector3d(0.75, 0.0, 0.0))));
}

// ---- `cagewarp render` ----------------------------------------------------------------------------

int run_render(const std::string& args, std::string& output) {
  const fs::path log = fs::temp_directory_path() / ("cagewarp_materials_log_" + std::to_string(::getpid()));
  const std::string cmd = std::string("\"") + CAGEWARP_BINARY + "\" render " + args + " > \"" + log.string() + "\" 2>&1";
  const int status = std::system(cmd.c_str());
  output = cw_test::read_text(log);
  fs::remove(log);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(MaterialRenderCommand, ShowsMaterialsUnlessClay) {
  const fs::path dir = cw_test::fresh_test_dir("materials_cli");
  const fs::path scene = write_scene(dir, ImageStore::ExternalFile, checker_png(dir));
  const std::string common = "\"" + scene.string() + "\" --size 160x120 --view front --no-grid -o ";
  std::string out;
  ASSERT_EQ(run_render(common + "\"" + (dir / "m.png").string() + "\"", out), 0) << out;
  ASSERT_EQ(run_render(common + "\"" + (dir / "c.png").string() + "\" --clay", out), 0) << out;
  const cw::Image materials = cw::read_png((dir / "m.png").string());
  const cw::Image clay = cw::read_png((dir / "c.png").string());
  int warm_pixels = 0, cool_pixels = 0, green_pixels = 0, clay_coloured = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      warm_pixels += warm(materials.pixel(x, y));
      cool_pixels += cool(materials.pixel(x, y));
      green_pixels += green(materials.pixel(x, y));
      clay_coloured += warm(clay.pixel(x, y)) || cool(clay.pixel(x, y)) || green(clay.pixel(x, y));
    }
  EXPECT_GT(warm_pixels, 1000);
  EXPECT_GT(cool_pixels, 1000);
  EXPECT_GT(green_pixels, 500);
  EXPECT_EQ(clay_coloured, 0);

  // A missing texture: one warning line naming the file, the image still rendered.
  fs::remove(dir / "checker.png");
  ASSERT_EQ(run_render(common + "\"" + (dir / "w.png").string() + "\"", out), 0) << out;
  EXPECT_NE(out.find("cagewarp: warning: " + scene.string()), std::string::npos) << out;
  EXPECT_NE(out.find("checker.png"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(dir / "w.png"));
}

// ---- the editor: the Display panel's Materials toggle (script `materials on|off`) -------------------

TEST(MaterialEditor, ScriptTogglesMaterialsAndClay) {
  ASSERT_TRUE(cw_test::on_path("xvfb-run")) << "the editor test needs xvfb-run (Debian: xvfb xauth)";
  const fs::path dir = cw_test::fresh_test_dir("materials_editor");
  const fs::path scene = write_scene(dir, ImageStore::BufferView, checker_png(dir), true);
  const fs::path on = dir / "on.png", off = dir / "off.png", script = dir / "script.txt";
  std::ofstream(script) << "screenshot " << on.string() << "\nmaterials off\nscreenshot " << off.string()
                        << "\nmaterials on\nquit\n";
  const cw_test::CommandResult r = cw_test::run_command(cw_test::xvfb_prefix() + "\"" + CAGEWARP_BINARY + "\" \"" +
                                                        scene.string() + "\" --size 800x500 --script \"" +
                                                        script.string() + "\"");
  ASSERT_EQ(r.status, 0) << r.output;
  const cw::Image with = cw::read_png(on.string()), without = cw::read_png(off.string());
  auto count = [](const cw::Image& img, bool (*is)(const std::uint8_t*)) {  // in the viewport, left of the panels
    int n = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width / 2; ++x) n += is(img.pixel(x, y));
    return n;
  };
  EXPECT_GT(count(with, warm), 2000);
  EXPECT_GT(count(with, cool), 2000);
  EXPECT_GT(count(with, green), 1000);
  // Clay: the checker and the green are gone.
  EXPECT_LT(count(without, warm) + count(without, cool) + count(without, green), 50);
  // A bad argument is a script error naming the line.
  std::ofstream(script) << "materials maybe\n";
  const cw_test::CommandResult bad = cw_test::run_command(cw_test::gui_env() + "\"" + CAGEWARP_BINARY + "\" \"" +
                                                          scene.string() + "\" --script \"" + script.string() + "\"");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find(script.string() + ":1"), std::string::npos) << bad.output;
}

}  // namespace
