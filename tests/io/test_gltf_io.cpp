// glTF 2.0 import/export: world-space import through node hierarchies, instancing, round trips of
// deformed positions through .gltf and .glb (inverse transforms on export), UVs/materials/textures
// surviving, OBJ -> glTF vertex splitting, and clear errors for truncated or inconsistent files.
#include <gtest/gtest.h>

#include "tests/test_util.h"
#include <tiny_gltf.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "core/base/error.h"
#include "core/io/gltf_io.h"
#include "core/io/mesh_io.h"
#include "core/io/obj_io.h"
#include "core/base/resources.h"
#include "tests/gltf_fixtures.h"

namespace fs = std::filesystem;
using namespace cw;
using cw_test::GltfBuilder;
using cw_test::TexturedScene;

namespace {

using cw_test::error_of;

struct TempDir {
  fs::path dir = fs::temp_directory_path() / ("cagewarp_test_gltf_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(dir); }
  ~TempDir() { fs::remove_all(dir); }
  std::string file(const std::string& name, const std::string& bytes = "") const {
    const fs::path p = dir / name;
    if (!bytes.empty()) std::ofstream(p, std::ios::binary) << bytes;
    return p.string();
  }
};

tinygltf::Model load_model(const std::string& path) {
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  const bool ok = lower_extension(path) == "glb" ? loader.LoadBinaryFromFile(&model, &err, &warn, path)
                                                : loader.LoadASCIIFromFile(&model, &err, &warn, path);
  EXPECT_TRUE(ok) << err;
  return model;
}

// A deformation that is not affine, so a wrong transform order cannot pass by accident.
Eigen::MatrixXd bend(const Eigen::MatrixXd& V) {
  Eigen::MatrixXd D = V;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    D(i, 0) += 0.1 * V(i, 1) * V(i, 1);
    D(i, 2) += 0.05 * V(i, 0) + 0.3;
  }
  return D;
}

}  // namespace

TEST(GltfIo, ImportAppliesHierarchicalTransformsAndInstances) {
  TexturedScene scene;
  const Mesh m = parse_gltf(scene.b.gltf_text(), "scene.gltf", ".");
  ASSERT_EQ(m.num_vertices(), 8);  // two instances of a 4-vertex quad
  EXPECT_LT((m.V - scene.expected_world()).cwiseAbs().maxCoeff(), 1e-6);
  // Spot check against the TRS formula by hand: vertex (1,0,0) of the child: S=2 -> (2,0,0),
  // R=90deg z -> (0,2,0), child z+5 scaled -> (0,2,10), + T -> (1,4,13).
  EXPECT_NEAR(m.V(1, 0), 1.0, 1e-9);
  EXPECT_NEAR(m.V(1, 1), 4.0, 1e-9);
  EXPECT_NEAR(m.V(1, 2), 13.0, 1e-9);
  ASSERT_EQ(m.num_faces(), 4);
  EXPECT_EQ(m.F[2], (std::vector<int>{4, 5, 6}));
  // UVs flipped to OBJ convention (v up): glTF (0,1) -> (0,0).
  ASSERT_EQ(m.UV.rows(), 8);
  EXPECT_DOUBLE_EQ(m.UV(0, 1), 0.0);
  EXPECT_DOUBLE_EQ(m.UV(2, 1), 1.0);
  EXPECT_EQ(m.FUV, m.F);
  // Normals in world space: rotation about z keeps +z.
  ASSERT_EQ(m.N.rows(), 8);
  EXPECT_NEAR(m.N(0, 2), 1.0, 1e-9);
  ASSERT_TRUE(m.gltf);
  ASSERT_EQ(m.gltf->blocks.size(), 2u);
  EXPECT_EQ(m.gltf->blocks[0].node, 1);
  EXPECT_EQ(m.gltf->blocks[1].node, 2);
}

TEST(GltfIo, GlbAndGltfParseToTheSameMesh) {
  TexturedScene scene;
  const Mesh a = parse_gltf(scene.b.gltf_text(), "scene.gltf", ".");
  const Mesh b = parse_gltf(scene.b.glb_bytes(), "scene.glb", ".");
  EXPECT_EQ((a.V - b.V).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(a.F, b.F);
}

TEST(GltfIo, DeformedExportReimportsToTheDeformedWorldPositions) {
  TempDir tmp;
  TexturedScene scene;
  const Mesh m = read_gltf(tmp.file("scene.glb", scene.b.glb_bytes()));
  Mesh deformed = m;
  deformed.V = bend(m.V);
  for (const char* name : {"out.gltf", "out.glb"}) {
    SCOPED_TRACE(name);
    const std::string out = tmp.file(name);
    save_mesh(out, deformed);
    const Mesh r = load_mesh(out);
    ASSERT_EQ(r.num_vertices(), 8);
    EXPECT_LT((r.V - deformed.V).cwiseAbs().maxCoeff(), 1e-5);
    EXPECT_EQ(r.F, m.F);
    EXPECT_LT((r.UV - m.UV).cwiseAbs().maxCoeff(), 1e-7);  // UVs survive

    const tinygltf::Model model = load_model(out);
    ASSERT_EQ(model.nodes.size(), 3u);
    EXPECT_EQ(model.nodes[0].children, std::vector<int>{1});
    EXPECT_EQ(model.nodes[0].scale, (std::vector<double>{2, 2, 2}));  // hierarchy and transforms kept
    // The instanced mesh was duplicated so both instances carry their own deformation.
    ASSERT_EQ(model.meshes.size(), 2u);
    EXPECT_NE(model.nodes[1].mesh, model.nodes[2].mesh);
    // Material and texture survive, with the image bytes unchanged.
    ASSERT_EQ(model.materials.size(), 1u);
    EXPECT_EQ(model.materials[0].name, "painted");
    EXPECT_EQ(model.materials[0].pbrMetallicRoughness.baseColorTexture.index, 0);
    EXPECT_EQ(model.meshes[1].primitives[0].material, 0);
    ASSERT_EQ(model.images.size(), 1u);
    ASSERT_GE(model.images[0].bufferView, 0);
    const auto& view = model.bufferViews[static_cast<size_t>(model.images[0].bufferView)];
    const auto png = cw_test::tiny_png();
    ASSERT_EQ(view.byteLength, png.size());
    EXPECT_EQ(std::memcmp(model.buffers[0].data.data() + view.byteOffset, png.data(), png.size()), 0);
    // POSITION accessors have exact min/max of their (local-space) data.
    for (const auto& gm : model.meshes) {
      const auto& acc = model.accessors[static_cast<size_t>(gm.primitives[0].attributes.at("POSITION"))];
      const auto& pv = model.bufferViews[static_cast<size_t>(acc.bufferView)];
      const size_t stride = pv.byteStride ? pv.byteStride : 12;
      std::vector<double> lo(3, 1e300), hi(3, -1e300);
      for (size_t i = 0; i < acc.count; ++i)
        for (int c = 0; c < 3; ++c) {
          float x;
          std::memcpy(&x, model.buffers[0].data.data() + pv.byteOffset + acc.byteOffset + i * stride + 4 * c, 4);
          lo[c] = std::min<double>(lo[c], x);
          hi[c] = std::max<double>(hi[c], x);
        }
      EXPECT_EQ(acc.minValues, lo);
      EXPECT_EQ(acc.maxValues, hi);
    }
    // NORMAL recomputed from the deformed surface, in local space, unit length.
    const auto& nacc = model.accessors[static_cast<size_t>(model.meshes[1].primitives[0].attributes.at("NORMAL"))];
    const auto& nv = model.bufferViews[static_cast<size_t>(nacc.bufferView)];
    float n[3];
    std::memcpy(n, model.buffers[0].data.data() + nv.byteOffset + nacc.byteOffset, 12);
    EXPECT_NEAR(std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), 1.0, 1e-6);
    EXPECT_LT(n[2], 0.9999);  // the bend tilts the quad
  }
}

TEST(GltfIo, IdentityExportKeepsPositionsAndNormals) {
  TempDir tmp;
  TexturedScene scene;
  const Mesh m = parse_gltf(scene.b.gltf_text(), "scene.gltf", ".");
  const std::string out = tmp.file("same.glb");
  save_mesh(out, m);
  const Mesh r = load_mesh(out);
  EXPECT_LT((r.V - m.V).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((r.N - m.N).cwiseAbs().maxCoeff(), 1e-6);  // flat quad: recomputed normals equal the originals
}

TEST(GltfIo, ReadsNonIndexedStridedUint8Uint32StripsAndFans) {
  GltfBuilder b;
  // Interleaved position + padding (stride 16) for 4 vertices.
  std::vector<float> inter = {0, 0, 0, 9, 1, 0, 0, 9, 1, 1, 0, 9, 0, 1, 0, 9};
  const int view = b.add_view(inter.data(), inter.size() * 4, 34962, 16);
  const int pos = b.add_accessor(view, 5126, 4, "VEC3");
  b.j["accessors"][pos]["min"] = {0, 0, 0};
  b.j["accessors"][pos]["max"] = {1, 1, 0};
  const int i8 = b.add_indices(std::vector<uint8_t>{0, 1, 2});
  const int i32 = b.add_indices(std::vector<uint32_t>{0, 2, 3});
  const int strip = b.add_indices(std::vector<uint16_t>{0, 1, 3, 2});
  b.j["meshes"].push_back({{"primitives",
                            {{{"attributes", {{"POSITION", pos}}}, {"indices", i8}},
                             {{"attributes", {{"POSITION", pos}}}, {"indices", i32}},
                             {{"attributes", {{"POSITION", pos}}}, {"indices", strip}, {"mode", 5}},
                             {{"attributes", {{"POSITION", pos}}}, {"mode", 6}},
                             {{"attributes", {{"POSITION", pos}}}, {"mode", 4}, {"indices", i8}}}}});
  b.j["nodes"].push_back({{"mesh", 0}});
  b.j["scenes"].push_back({{"nodes", {0}}});
  const Mesh m = parse_gltf(b.gltf_text(), "prims.gltf", ".");
  ASSERT_EQ(m.num_vertices(), 4);  // primitives sharing one POSITION accessor share vertices
  EXPECT_DOUBLE_EQ(m.V(2, 0), 1.0);
  EXPECT_DOUBLE_EQ(m.V(2, 1), 1.0);
  ASSERT_EQ(m.num_faces(), 1 + 1 + 2 + 2 + 1);
  EXPECT_EQ(m.F[0], (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(m.F[1], (std::vector<int>{0, 2, 3}));
  EXPECT_EQ(m.F[2], (std::vector<int>{0, 1, 3}));  // strip: (0,1,3) then (1,3,2) flipped to (3,1,2)
  EXPECT_EQ(m.F[3], (std::vector<int>{3, 1, 2}));
  EXPECT_EQ(m.F[4], (std::vector<int>{0, 1, 2}));  // fan
  EXPECT_EQ(m.F[5], (std::vector<int>{0, 2, 3}));
}

TEST(GltfIo, MirroringNodeKeepsFacesOutward) {
  GltfBuilder b;
  const int pos = b.add_floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, 3, "VEC3", true);
  b.j["meshes"].push_back({{"primitives", {{{"attributes", {{"POSITION", pos}}}}}}});
  b.j["nodes"].push_back({{"mesh", 0}, {"scale", {-1.0, 1.0, 1.0}}});
  b.j["scenes"].push_back({{"nodes", {0}}});
  const Mesh m = parse_gltf(b.gltf_text(), "mirror.gltf", ".");
  ASSERT_EQ(m.num_faces(), 1);
  const Eigen::Vector3d a = m.V.row(m.F[0][0]), p = m.V.row(m.F[0][1]), c = m.V.row(m.F[0][2]);
  // Local triangle faces +z; the mirror would turn it to -z without the winding fix.
  EXPECT_GT((p - a).cross(c - a).z(), 0.0);
}

TEST(GltfIo, SparseAccessorIsApplied) {
  GltfBuilder b;
  const int pos = b.add_floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, 3, "VEC3", false);
  std::vector<uint16_t> sparse_idx = {2};
  std::vector<float> sparse_val = {0, 3, 0};
  const int iv = b.add_view(sparse_idx.data(), 2);
  const int vv = b.add_view(sparse_val.data(), 12);
  b.j["accessors"][pos]["min"] = {0, 0, 0};
  b.j["accessors"][pos]["max"] = {1, 3, 0};
  b.j["accessors"][pos]["sparse"] = {{"count", 1},
                                     {"indices", {{"bufferView", iv}, {"componentType", 5123}}},
                                     {"values", {{"bufferView", vv}}}};
  b.j["meshes"].push_back({{"primitives", {{{"attributes", {{"POSITION", pos}}}}}}});
  b.j["nodes"].push_back({{"mesh", 0}});
  b.j["scenes"].push_back({{"nodes", {0}}});
  const Mesh m = parse_gltf(b.gltf_text(), "sparse.gltf", ".");
  EXPECT_DOUBLE_EQ(m.V(2, 1), 3.0);
  // Export of a sparse POSITION writes a plain accessor; re-import agrees.
  TempDir tmp;
  Mesh d = m;
  d.V.col(2).array() += 1.0;
  const std::string out = tmp.file("sparse_out.gltf");
  save_mesh(out, d);
  EXPECT_LT((load_mesh(out).V - d.V).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(GltfIo, ObjToGltfSplitsCornersWithDifferentUvs) {
  TempDir tmp;
  // Two triangles sharing edge (1,3) but with different UVs on vertex 3: 4 positions -> 5 glTF vertices.
  const Mesh m = parse_obj(
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\n"
      "f 1/1 2/2 3/3\nf 1/1 3/5 4/4\n",
      "split.obj");
  for (const char* name : {"split.gltf", "split.glb"}) {
    const std::string out = tmp.file(name);
    save_mesh(out, m);
    const tinygltf::Model model = load_model(out);
    ASSERT_EQ(model.meshes.size(), 1u);
    const auto& prim = model.meshes[0].primitives[0];
    EXPECT_EQ(model.accessors[static_cast<size_t>(prim.attributes.at("POSITION"))].count, 5u);
    EXPECT_EQ(model.accessors[static_cast<size_t>(prim.indices)].componentType, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT);
    EXPECT_EQ(prim.material, 0);
    EXPECT_EQ(model.materials.size(), 1u);
    ASSERT_TRUE(prim.attributes.count("TEXCOORD_0"));
    ASSERT_TRUE(prim.attributes.count("NORMAL"));
    const Mesh r = load_mesh(out);
    ASSERT_EQ(r.num_faces(), 2);
    for (int f = 0; f < 2; ++f)
      for (int k = 0; k < 3; ++k) {
        EXPECT_LT((r.V.row(r.F[f][k]) - m.V.row(m.F[f][k])).norm(), 1e-7);
        EXPECT_LT((r.UV.row(r.FUV[f][k]) - m.UV.row(m.FUV[f][k])).norm(), 1e-7);
      }
  }
}

TEST(GltfIo, BadFilesGiveClearErrorsNamingTheFile) {
  TempDir tmp;
  TexturedScene scene;
  struct Case {
    std::string name;
    std::string bytes;
    std::string expected;
  };
  std::vector<Case> cases;
  {
    const std::string glb = scene.b.glb_bytes();
    cases.push_back({"truncated.glb", glb.substr(0, glb.size() - 40), ""});
    cases.push_back({"header_only.glb", glb.substr(0, 12), ""});
  }
  {
    TexturedScene s;
    s.b.j["accessors"][0]["count"] = 400;  // past the end of its bufferView
    cases.push_back({"accessor_range.gltf", s.b.gltf_text(), "bufferView"});
  }
  {
    TexturedScene s;
    s.b.j["accessors"][0]["count"] = 4294967295u;  // would overflow count * stride
    cases.push_back({"huge_count.gltf", s.b.gltf_text(), "bufferView"});
  }
  {
    TexturedScene s;
    s.b.j["accessors"][1]["byteOffset"] = 1099511627776u;  // 1 TiB past the start
    cases.push_back({"huge_offset.gltf", s.b.gltf_text(), ""});
  }
  {
    TexturedScene s;
    s.b.j["accessors"][2]["bufferView"] = 77;
    cases.push_back({"bad_view_index.gltf", s.b.gltf_text(), ""});
  }
  {
    TexturedScene s;
    s.b.j["bufferViews"][1]["byteLength"] = 100000;  // longer than the buffer
    cases.push_back({"view_length.gltf", s.b.gltf_text(), ""});
  }
  {
    TexturedScene s;
    nlohmann::json j = nlohmann::json::parse(s.b.gltf_text());
    j["buffers"][0]["uri"] = "missing.bin";
    cases.push_back({"missing_buffer.gltf", j.dump(), "missing"});
  }
  {
    TexturedScene s;
    s.b.j["meshes"][0]["primitives"][0]["indices"] = s.b.add_indices(std::vector<uint16_t>{0, 1, 9});
    cases.push_back({"bad_index.gltf", s.b.gltf_text(), "index 9 is out of range"});
  }
  {
    TexturedScene s;
    s.b.j["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 42;
    cases.push_back({"bad_accessor.gltf", s.b.gltf_text(), ""});
  }
  {
    TexturedScene s;
    s.b.j["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = s.b.add_floats({0, 0, 1, 1}, 2, "VEC2", false);
    cases.push_back({"uv_count.gltf", s.b.gltf_text(), "TEXCOORD_0 has 2 elements but POSITION has 4"});
  }
  {
    TexturedScene s;
    s.b.j["nodes"][1]["children"] = {0};  // cycle
    cases.push_back({"cycle.gltf", s.b.gltf_text(), "reached twice"});
  }
  {
    GltfBuilder b;
    b.j["scenes"].push_back({{"nodes", nlohmann::json::array()}});
    cases.push_back({"empty.gltf", b.gltf_text(), "mesh is empty"});
  }
  {
    GltfBuilder b;
    const int pos = b.add_floats({0, 0, 0, NAN, 0, 0, 0, 1, 0}, 3, "VEC3", false);
    b.j["meshes"].push_back({{"primitives", {{{"attributes", {{"POSITION", pos}}}}}}});
    b.j["nodes"].push_back({{"mesh", 0}});
    b.j["scenes"].push_back({{"nodes", {0}}});
    cases.push_back({"nan.gltf", b.gltf_text(), "NaN"});
  }
  cases.push_back({"not_json.gltf", "{ this is not json", ""});
  cases.push_back({"binary_junk.glb", std::string("glTF\x02\0\0\0\xff\xff\xff\x7f", 12) + "junk", ""});
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = tmp.file(c.name, c.bytes);
    const std::string e = error_of([&] { load_mesh(path); });
    EXPECT_EQ(e.rfind(path + ": ", 0), 0u) << e;
    EXPECT_NE(e, "(no error)");
    if (!c.expected.empty()) EXPECT_NE(e.find(c.expected), std::string::npos) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
  const std::string empty = tmp.file("zero.gltf");
  std::ofstream(empty).close();
  EXPECT_EQ(error_of([&] { load_mesh(empty); }).rfind(empty + ": ", 0), 0u);
}

TEST(GltfIo, ExportRefusesAMeshThatNoLongerMatchesItsSource) {
  TexturedScene scene;
  Mesh m = parse_gltf(scene.b.gltf_text(), "scene.gltf", ".");
  m.V.conservativeResize(5, 3);
  const std::string e = error_of([&] { format_gltf(m, true); });
  EXPECT_NE(e.find("glTF source has 8"), std::string::npos) << e;
}

TEST(GltfIo, ExternalBufferAndImageFilesAreEmbeddedOnExport) {
  TempDir tmp;
  TexturedScene scene;
  nlohmann::json j = nlohmann::json::parse(scene.b.gltf_text());
  // Move the buffer and the image out into side files, as many exporters do.
  std::ofstream(tmp.dir / "scene.bin", std::ios::binary)
      .write(reinterpret_cast<const char*>(scene.b.bin.data()), static_cast<std::streamsize>(scene.b.bin.size()));
  const auto png = cw_test::tiny_png();
  std::ofstream(tmp.dir / "paint.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  j["buffers"][0]["uri"] = "scene.bin";
  j["images"][0] = {{"uri", "paint.png"}};
  const std::string in = tmp.file("external.gltf", j.dump());
  const Mesh m = load_mesh(in);
  EXPECT_LT((m.V - scene.expected_world()).cwiseAbs().maxCoeff(), 1e-6);
  fs::create_directories(tmp.dir / "elsewhere");
  const std::string out = (tmp.dir / "elsewhere" / "embedded.glb").string();
  save_mesh(out, m);
  const tinygltf::Model model = load_model(out);
  ASSERT_EQ(model.images.size(), 1u);
  EXPECT_TRUE(model.images[0].uri.empty());
  EXPECT_EQ(model.images[0].mimeType, "image/png");
  const auto& view = model.bufferViews[static_cast<size_t>(model.images[0].bufferView)];
  ASSERT_EQ(view.byteLength, png.size());
  EXPECT_EQ(std::memcmp(model.buffers[0].data.data() + view.byteOffset, png.data(), png.size()), 0);
  EXPECT_EQ(model.buffers.size(), 1u);
  EXPECT_TRUE(model.buffers[0].uri.empty());
}

// Tangents of the source do not fit a deformed surface: exporting with recomputed normals drops
// TANGENT (viewers then derive it); keeping the source normals keeps the tangents too.
TEST(GltfIo, DeformedExportDropsStaleTangents) {
  TempDir tmp;
  TexturedScene scene;
  const int tangents = scene.b.add_floats({1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1}, 4, "VEC4", false);
  scene.b.j["meshes"][0]["primitives"][0]["attributes"]["TANGENT"] = tangents;
  Mesh m = parse_gltf(scene.b.gltf_text(), "scene.gltf", ".");
  m.V = bend(m.V);
  const std::string recomputed = tmp.file("recomputed.glb"), kept = tmp.file("kept.glb");
  write_gltf(recomputed, m);
  GltfWriteOptions keep_normals;
  keep_normals.recompute_normals = false;
  write_gltf(kept, m, keep_normals);
  const tinygltf::Model deformed = load_model(recomputed);
  for (const auto& prim : deformed.meshes.at(0).primitives) {
    EXPECT_EQ(prim.attributes.count("TANGENT"), 0u);
    EXPECT_EQ(prim.attributes.count("NORMAL"), 1u);
  }
  EXPECT_EQ(load_model(kept).meshes.at(0).primitives.at(0).attributes.count("TANGENT"), 1u);
}
