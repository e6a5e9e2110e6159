// Materials users already have: OBJ + MTL (+ PNG) through `cagewarp deform` into GLB (texture embedded
// byte for byte, UVs kept, the documented PBR mapping, validator clean), the default material of
// every export, and a missing texture or library as a warning with the export going on untextured.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "core/io/gltf_io.h"
#include "core/io/mesh_io.h"
#include "core/io/mtl_io.h"
#include "core/io/obj_io.h"
#include "tests/gltf_fixtures.h"
#include "tests/gltf_reread.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;
using namespace cw;

namespace {

// Unit cube with per-face UVs: four faces painted (textured), two of glass.
const char* kCubeObj =
    "mtllib materials/cube.mtl\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.25 0.75\n"
    "usemtl painted\n"
    "f 1/1 4/2 3/3 2/4\nf 5/1 6/2 7/3 8/5\nf 1/1 2/2 6/3 5/4\nf 2/1 3/2 7/3 6/4\n"
    "usemtl glass\n"
    "f 3/1 4/2 8/3 7/4\nf 4/1 1/2 5/3 8/4\n";

const char* kCubeMtl =
    "# two materials\n"
    "newmtl painted\nKd 0.64 0.64 0.64\nKs 0.5 0.5 0.5\nNs 250\nd 1\nmap_Kd -s 1 1 1 textures\\checker.png\n"
    "newmtl glass\nKd 0.2 0.4 0.8\nNs 900\nd 0.5\n";

const tinygltf::Material* material_named(const tinygltf::Model& m, const std::string& name) {
  for (const auto& material : m.materials)
    if (material.name == name) return &material;
  return nullptr;
}

void expect_clean(const std::string& file) {
  const cw_test::ValidatorReport report = cw_test::validator_report(file);
  EXPECT_EQ(report.errors, 0) << file << "\n" << report.output;
  EXPECT_EQ(report.warnings, 0) << file << "\n" << report.output;
}

class ObjMaterials : public ::testing::Test {
 protected:
  fs::path dir = cw_test::fresh_test_dir("cagewarp_test_obj_materials");
  std::vector<uint8_t> png = cw_test::tiny_png();
  std::string path(const std::string& name) const { return (dir / name).string(); }
  void TearDown() override { fs::remove_all(dir); }

  void SetUp() override {
    fs::create_directories(dir / "materials" / "textures");
    std::ofstream(path("cube.obj")) << kCubeObj;
    std::ofstream(path("materials/cube.mtl")) << kCubeMtl;
    std::ofstream(path("materials/textures/checker.png"), std::ios::binary)
        .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
    // Cage: the cube scaled by 2 about its centre; pose: stretched along x (an affine map, which MVC
    // reproduce exactly, so the deformed corners are known).
    Mesh cage = parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                          "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n",
                          "cage.obj");
    cage.V = (cage.V.array() - 0.5) * 2.0 + 0.5;
    write_obj(path("cage.obj"), cage);
    Mesh pose = cage;
    pose.V.col(0) = (pose.V.col(0).array() - 0.5) * 1.5 + 0.5;
    write_obj(path("pose.obj"), pose);
  }

  // Runs from another folder, so every path is resolved against its file, not the working directory.
  cw_test::CommandResult deform(const std::string& in, const std::string& out) {
    return cw_test::run_command("cd / && '" + std::string(CAGEWARP_BINARY) + "' deform '" + in + "' --cage '" +
                                path("cage.obj") + "' --pose '" + path("pose.obj") + "' -o '" + out + "'");
  }
};

}  // namespace

TEST_F(ObjMaterials, TexturedObjBecomesAValidGlbWithTheTextureAndUvs) {
  const std::string out = path("cube.glb");
  const cw_test::CommandResult r = deform(path("cube.obj"), out);
  ASSERT_EQ(r.status, 0) << r.output;
  // The one warning is the quad cage's triangulation for mvc: nothing about the materials or the texture.
  std::istringstream lines(r.output);
  for (std::string line; std::getline(lines, line);)
    if (line.find("warning") != std::string::npos)
      EXPECT_NE(line.find("polygon faces of the cage are split"), std::string::npos) << line;
  expect_clean(out);

  // The PNG is in the GLB byte for byte, as the image of the painted material's base colour texture.
  const std::string glb = cw_test::read_text(out);
  EXPECT_NE(glb.find(std::string(png.begin(), png.end())), std::string::npos);
  const tinygltf::Model m = cw_test::load_gltf(out, true);
  ASSERT_EQ(m.images.size(), 1u);
  const tinygltf::BufferView& view = m.bufferViews.at(static_cast<size_t>(m.images[0].bufferView));
  EXPECT_EQ(std::vector<uint8_t>(m.buffers[0].data.begin() + static_cast<long>(view.byteOffset),
                                 m.buffers[0].data.begin() + static_cast<long>(view.byteOffset + view.byteLength)),
            png);
  EXPECT_EQ(m.images[0].mimeType, "image/png");

  // The mapping (mtl_io.h, README "Materials").
  const tinygltf::Material* painted = material_named(m, "painted");
  const tinygltf::Material* glass = material_named(m, "glass");
  ASSERT_TRUE(painted && glass);
  EXPECT_EQ(painted->pbrMetallicRoughness.baseColorTexture.index, 0);
  EXPECT_EQ(painted->pbrMetallicRoughness.baseColorFactor, (std::vector<double>{1, 1, 1, 1}));
  EXPECT_DOUBLE_EQ(painted->pbrMetallicRoughness.metallicFactor, 0.0);
  EXPECT_NEAR(painted->pbrMetallicRoughness.roughnessFactor, 0.5, 1e-12);  // 1 - sqrt(250 / 1000)
  EXPECT_EQ(painted->alphaMode, "OPAQUE");
  ASSERT_TRUE(painted->extensions.count("KHR_materials_specular"));
  EXPECT_DOUBLE_EQ(painted->extensions.at("KHR_materials_specular").Get("specularColorFactor").Get(0).GetNumberAsDouble(), 0.5);
  EXPECT_EQ(glass->pbrMetallicRoughness.baseColorTexture.index, -1);
  EXPECT_EQ(glass->pbrMetallicRoughness.baseColorFactor, (std::vector<double>{0.2, 0.4, 0.8, 0.5}));
  EXPECT_NEAR(glass->pbrMetallicRoughness.roughnessFactor, 1 - std::sqrt(0.9), 1e-12);
  EXPECT_EQ(glass->alphaMode, "BLEND");

  // UVs kept: every triangle corner of the output (material, deformed position, uv) is one of the
  // OBJ's corners deformed by the pose (x stretched 1.5 about 0.5), uv flipped to glTF's v down.
  std::multiset<std::tuple<std::string, long, long, long, long, long>> expected, got;
  auto key = [](const std::string& material, double x, double y, double z, double u, double v) {
    auto q = [](double a) { return std::lround(a * 1e4); };
    return std::make_tuple(material, q(x), q(y), q(z), q(u), q(v));
  };
  const Mesh obj = read_obj(path("cube.obj"));
  for (size_t f = 0; f < obj.F.size(); ++f)
    for (size_t k = 1; k + 1 < obj.F[f].size(); ++k)
      for (size_t c : {size_t{0}, k, k + 1}) {
        const Eigen::RowVector3d p = obj.V.row(obj.F[f][c]);
        const Eigen::RowVector2d uv = obj.UV.row(obj.FUV[f][c]);
        expected.insert(key(f < 4 ? "painted" : "glass", (p.x() - 0.5) * 1.5 + 0.5, p.y(), p.z(), uv.x(), 1 - uv.y()));
      }
  ASSERT_EQ(m.meshes.size(), 1u);
  EXPECT_EQ(m.meshes[0].primitives.size(), 2u);
  for (const auto& prim : m.meshes[0].primitives) {
    const std::vector<double> pos = cw_test::read_accessor(m, prim.attributes.at("POSITION"));
    const std::vector<double> uv = cw_test::read_accessor(m, prim.attributes.at("TEXCOORD_0"));
    for (double index : cw_test::read_accessor(m, prim.indices)) {
      const size_t i = static_cast<size_t>(index);
      got.insert(key(m.materials.at(static_cast<size_t>(prim.material)).name, pos[3 * i], pos[3 * i + 1], pos[3 * i + 2],
                     uv[2 * i], uv[2 * i + 1]));
    }
  }
  EXPECT_EQ(got, expected);
}

TEST_F(ObjMaterials, ObjWithoutMtlGetsAPlainNonMetallicMaterial) {
  std::ofstream(path("plain.obj")) << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 0.5\nf 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\n";
  const std::string out = path("plain.glb");
  const cw_test::CommandResult r = deform(path("plain.obj"), out);
  ASSERT_EQ(r.status, 0) << r.output;
  expect_clean(out);
  const tinygltf::Model m = cw_test::load_gltf(out, true);
  ASSERT_EQ(m.materials.size(), 1u);
  const auto& pbr = m.materials[0].pbrMetallicRoughness;
  EXPECT_DOUBLE_EQ(pbr.metallicFactor, 0.0);
  EXPECT_DOUBLE_EQ(pbr.roughnessFactor, 0.6);
  EXPECT_EQ(pbr.baseColorFactor, (std::vector<double>{0.8, 0.8, 0.8, 1.0}));
  for (const auto& prim : m.meshes.at(0).primitives) EXPECT_EQ(prim.material, 0);
}

TEST_F(ObjMaterials, GltfPrimitivesWithoutMaterialGetTheDefault) {
  cw_test::TexturedScene scene;
  scene.b.j["meshes"][0]["primitives"][0].erase("material");
  scene.b.j.erase("materials");
  scene.b.j.erase("textures");
  scene.b.j.erase("images");
  scene.b.j.erase("samplers");
  const std::string in = path("scene.gltf");
  std::ofstream(in) << scene.b.gltf_text();
  Mesh mesh = load_mesh(in);
  mesh.V.array() += 0.1;
  save_mesh(path("scene.glb"), mesh);
  const tinygltf::Model m = cw_test::load_gltf(path("scene.glb"), true);
  ASSERT_EQ(m.materials.size(), 1u);
  EXPECT_DOUBLE_EQ(m.materials[0].pbrMetallicRoughness.metallicFactor, 0.0);
  for (const auto& gm : m.meshes)
    for (const auto& prim : gm.primitives) EXPECT_EQ(prim.material, 0);
}

TEST_F(ObjMaterials, MissingTextureIsAWarningAndTheExportGoesOnUntextured) {
  fs::remove(path("materials/textures/checker.png"));
  const std::string out = path("untextured.glb");
  const cw_test::CommandResult r = deform(path("cube.obj"), out);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("warning"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("checker.png"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("untextured"), std::string::npos) << r.output;
  expect_clean(out);
  const tinygltf::Model m = cw_test::load_gltf(out, true);
  EXPECT_TRUE(m.images.empty());
  EXPECT_TRUE(m.textures.empty());
  const tinygltf::Material* painted = material_named(m, "painted");
  ASSERT_TRUE(painted);
  EXPECT_EQ(painted->pbrMetallicRoughness.baseColorTexture.index, -1);
  EXPECT_EQ(painted->pbrMetallicRoughness.baseColorFactor, (std::vector<double>{0.64, 0.64, 0.64, 1}));  // Kd
}

TEST_F(ObjMaterials, MissingLibraryUnknownMaterialAndNonPngTextureAreWarnings) {
  std::ofstream(path("nolib.obj")) << "mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl nowhere\nf 1 2 3\n";
  Mesh m = read_obj(path("nolib.obj"));
  ASSERT_TRUE(m.gltf);
  ASSERT_EQ(m.gltf->warnings.size(), 2u);
  EXPECT_NE(m.gltf->warnings[0].find("missing.mtl"), std::string::npos) << m.gltf->warnings[0];
  EXPECT_NE(m.gltf->warnings[1].find("material 'nowhere' is not defined"), std::string::npos) << m.gltf->warnings[1];
  save_mesh(path("nolib.glb"), m);
  expect_clean(path("nolib.glb"));

  std::ofstream(path("materials/textures/checker.png"), std::ios::binary) << "BM not a png";
  const Mesh bmp = read_obj(path("cube.obj"));
  ASSERT_EQ(bmp.gltf->warnings.size(), 1u);
  EXPECT_NE(bmp.gltf->warnings[0].find("neither PNG nor JPEG"), std::string::npos) << bmp.gltf->warnings[0];
  save_mesh(path("bmp.glb"), bmp);
  expect_clean(path("bmp.glb"));
  // parse_obj is geometry only: no files read, no materials.
  EXPECT_FALSE(parse_obj(kCubeObj, path("cube.obj")).gltf);
}

TEST(MtlMapping, FollowsTheDocumentedRules) {
  std::vector<std::string> warnings;
  const std::vector<MtlMaterial> mats = parse_mtl(
      "Kd 1 0 0\n"  // before newmtl: warned, ignored
      "newmtl a\nKd 0.5\nTr 0.25\nNs 4000\n"
      "newmtl b\nPr 0.3\nPm 1\nd 0.9\nTr 0.5\nmap_Kd -o 0.5 0.5 -bm 2 -clamp on sub dir\\my tex.png\nKd x y z\n"
      "newmtl c\n",
      "/data/lib.mtl", warnings);
  ASSERT_EQ(mats.size(), 3u);
  EXPECT_EQ(warnings.size(), 2u);
  EXPECT_EQ(mats[1].map_Kd, "/data/sub dir/my tex.png");
  const PbrMaterial a = mtl_to_pbr(mats[0]), b = mtl_to_pbr(mats[1]), c = mtl_to_pbr(mats[2]);
  EXPECT_EQ(a.base_color, Eigen::Vector4d(0.5, 0.5, 0.5, 0.75));  // Kd grey, alpha = 1 - Tr
  EXPECT_DOUBLE_EQ(a.roughness, 0.0);                               // Ns clamped to 1000
  EXPECT_DOUBLE_EQ(a.metallic, 0.0);
  EXPECT_EQ(b.base_color, Eigen::Vector4d(0.8, 0.8, 0.8, 0.9));    // d wins over Tr; no texture bytes read
  EXPECT_DOUBLE_EQ(b.roughness, 0.3);
  EXPECT_DOUBLE_EQ(b.metallic, 1.0);
  EXPECT_DOUBLE_EQ(c.roughness, 0.6);  // no Ns
  EXPECT_FALSE(c.has_specular);
}
