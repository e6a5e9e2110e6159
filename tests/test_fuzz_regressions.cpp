// Inputs found by the fuzz targets (tests/fuzz), minimised, and the resource limits on declared counts:
// each must end in one clear cw::Error, before anything large is allocated. The same inputs are in the
// fuzz corpus (tests/fuzz/corpus/<target>/regression_*).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "app/cli_arguments.h"
#include "app/script.h"
#include "core/base/resource_limits.h"
#include "core/deformers/deformer_stack.h"
#include "core/io/gltf_io.h"
#include "core/io/mesh_io.h"
#include "core/io/obj_io.h"
#include "core/scene/scene.h"
#include "core/scene/scene_animation.h"
#include "tests/gltf_fixtures.h"
#include "tests/test_util.h"

namespace {

using cw_test::error_of;

cw::Mesh unit_box() {
  return cw::parse_obj(
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
      "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n",
      "box.obj");
}

// A glTF whose one mesh's POSITION accessor has `count` elements and no bufferView (zeros per the spec:
// nothing in the file backs the count), instanced by `nodes` nodes; with `uv_count`, a TEXCOORD_0 accessor
// of that many elements, also without a bufferView.
std::string zero_accessor_gltf(size_t count, int nodes, size_t uv_count = 0) {
  nlohmann::json j = {{"asset", {{"version", "2.0"}}}};
  j["accessors"].push_back({{"componentType", 5126}, {"count", count}, {"type", "VEC3"}});
  j["meshes"].push_back({{"primitives", {{{"attributes", {{"POSITION", 0}}}}}}});
  if (uv_count > 0) {
    j["accessors"].push_back({{"componentType", 5126}, {"count", uv_count}, {"type", "VEC2"}});
    j["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = 1;
  }
  for (int n = 0; n < nodes; ++n) {
    j["nodes"].push_back({{"mesh", 0}});
    j["scenes"][0]["nodes"].push_back(n);
  }
  return j.dump();
}

TEST(ResourceLimits, GltfAccessorWithoutBufferViewCannotDeclareMoreThan65536Elements) {
  const std::string message =
      error_of([] { cw::parse_gltf(zero_accessor_gltf(3, 1, size_t{1} << 17), "big.gltf", ""); });
  EXPECT_EQ(message, "big.gltf: mesh 0 primitive 0 TEXCOORD_0 (accessor 1) has no bufferView and an implausible "
                     "count 131072 (at most 65536)");
  // A plausible zero-filled accessor still loads.
  EXPECT_EQ(cw::parse_gltf(zero_accessor_gltf(6, 1), "small.gltf", "").V.rows(), 6);
}

TEST(ResourceLimits, GltfNodesCannotInstanceDatalessVerticesBeyond65536) {
  // Found by fuzz_gltf (a mutation of this seed): 16 nodes x 2^20 zero vertices from 700 bytes took
  // minutes in the sanitizer build; instances of an accessor without data count together.
  const std::string message =
      error_of([] { cw::parse_gltf(zero_accessor_gltf(size_t{1} << 12, 17), "instances.gltf", ""); });
  EXPECT_EQ(message, "instances.gltf: the nodes declare more than 65536 vertices without data (POSITION accessors "
                     "with no bufferView)");
  EXPECT_EQ(cw::parse_gltf(zero_accessor_gltf(3, 16), "few.gltf", "").V.rows(), 48);
}

TEST(ResourceLimits, GltfNodesInstancingAMeshCannotDeclareMoreThan2To24VerticesInAll) {
  // 1024 vertices with data, instanced by 16,385 nodes: refused before any vertex is read.
  cw_test::GltfBuilder b;
  const int pos = b.add_floats(std::vector<float>(3 * 1024, 0.0f), 3, "VEC3", false);
  b.j["meshes"].push_back({{"primitives", {{{"attributes", {{"POSITION", pos}}}, {"mode", 0}}}}});
  for (int n = 0; n < 16385; ++n) {
    b.j["nodes"].push_back({{"mesh", 0}});
    b.j["scenes"][0]["nodes"].push_back(n);
  }
  EXPECT_EQ(error_of([&] { cw::parse_gltf(b.gltf_text(), "forest.gltf", ""); }),
            "forest.gltf: the nodes declare more than 16777216 vertices in all (each node instancing a mesh gets its "
            "own copy)");
}

TEST(ResourceLimits, StackChildrenNestedTooDeeplyAreRefused) {
  const auto nested = [](int levels) {
    std::string text = R"({"deformers": [)";
    for (int l = 0; l < levels; ++l) text += R"({"type": "lattice", "dims": [2, 2, 2], "children": [)";
    text += R"({"type": "lattice", "dims": [2, 2, 2]})";
    for (int l = 0; l < levels; ++l) text += "]}";
    return text + "]}";
  };
  EXPECT_NO_THROW(cw::DeformerStack::parse(nested(16), "ok.json"));
  const std::string message = error_of([&] { cw::DeformerStack::parse(nested(17), "deep.json"); });
  EXPECT_NE(message.find("deep.json: deformer 1 ('lattice'): child 1 ('lattice'): "), std::string::npos) << message;
  EXPECT_NE(message.find("children nested more than 16 levels deep"), std::string::npos) << message;
  // Thousands of levels (a few hundred KB of JSON) are refused by the JSON depth limit before any recursion.
  EXPECT_EQ(error_of([&] { cw::DeformerStack::parse(nested(5000), "deeper.json"); }),
            "deeper.json: JSON nested more than 100 levels deep");
}

TEST(ResourceLimits, HarmonicGridAboveTheLimitIsRefusedBeforeBinding) {
  const std::string stack = R"({"deformers": [{"type": "cage", "cage": "CAGE", "coords": "hc", "grid": 100000}]})";
  const auto dir = cw_test::fresh_test_dir("hc_grid_limit");
  cw::write_obj((dir / "cage.obj").string(),
                cw::parse_obj("v -1 -1 -1\nv 2 -1 -1\nv 2 2 -1\nv -1 2 -1\nv -1 -1 2\nv 2 -1 2\nv 2 2 2\nv -1 2 2\n"
                              "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n",
                              "cage.obj"));
  std::string text = stack;
  text.replace(text.find("CAGE"), 4, (dir / "cage.obj").string());
  const cw::DeformerStack s = cw::DeformerStack::parse(text, "hc.json");
  const std::string message = error_of([&] { s.apply(unit_box()); });
  EXPECT_NE(message.find("harmonic grid must have between 4 and 4096 cells along the longest cage axis (got 100000)"),
            std::string::npos)
      << message;
}

TEST(ResourceLimits, ScriptIntegersAndWaitsAreBounded) {
  EXPECT_EQ(error_of([] { cw::app::parse_script_text("wait 1000000\n", "s.txt"); }),
            "s.txt:1: '1000000' frames: at most 100000 (usage: wait FRAMES)");
  EXPECT_EQ(error_of([] { cw::app::parse_script_text("select 1 1e300\n", "s.txt"); }),
            "s.txt:1: '1e300' is too large (at most 1000000000) (usage: select I [I ...])");
  EXPECT_EQ(error_of([] { cw::app::parse_script_text("box-cage 3000000000\n", "s.txt"); }),
            "s.txt:1: '3000000000' is too large (at most 1000000000) (usage: box-cage N)");
  EXPECT_EQ(cw::app::parse_script_text("wait 100000\nselect 1000000000\n", "s.txt").size(), 2u);
}

TEST(FuzzRegressions, InlineCageFaceIndexBeyondIntIsRefusedNotWrapped) {
  // 4294967298 = 2^32 + 2 used to be read as vertex 2 (the int conversion wraps), a valid face.
  const auto dir = cw_test::fresh_test_dir("inline_cage_index");
  cw::write_obj((dir / "mesh.obj").string(), unit_box());
  const std::string scene =
      R"({"mesh": "mesh.obj", "cage": {"vertices": [[-1,-1,-1],[3,-1,-1],[-1,3,-1],[-1,-1,3]],
          "faces": [[0,2,1],[0,1,3],[0,3,4294967298],[1,2,3]]}})";
  std::ofstream((dir / "scene.json").string()) << scene;
  const std::string message = error_of([&] { cw::load_scene((dir / "scene.json").string()); });
  EXPECT_NE(message.find("cage.faces[2] must hold vertex indices (integers from 0)"), std::string::npos) << message;
}

TEST(FuzzRegressions, SceneCameraBeyondFloatRangeIsRefused) {
  // The editor and `cagewarp render` convert the camera to float; 1e300 has no float value (UB).
  const auto dir = cw_test::fresh_test_dir("camera_range");
  cw::write_obj((dir / "mesh.obj").string(), unit_box());
  for (const char* camera : {R"({"yaw": 1e300})", R"({"distance": 1e31})", R"({"target": [0, -1e39, 0]})"}) {
    std::ofstream((dir / "scene.json").string()) << R"({"mesh": "mesh.obj", "camera": )" << camera << "}";
    EXPECT_NE(error_of([&] { cw::load_scene((dir / "scene.json").string()); })
                  .find("camera values must be at most 1e30 in magnitude"),
              std::string::npos)
        << camera;
  }
  std::ofstream((dir / "scene.json").string()) << R"({"mesh": "mesh.obj", "camera": {"yaw": -720, "distance": 1e6}})";
  EXPECT_EQ(cw::load_scene((dir / "scene.json").string()).camera.distance, 1e6);
}

TEST(FuzzRegressions, SceneNumberBeyondDoubleRangeIsAnInputError) {
  // nlohmann reports 1e999 as out_of_range, not parse_error: it escaped as "internal error", exit 2.
  const auto dir = cw_test::fresh_test_dir("scene_1e999");
  cw::write_obj((dir / "mesh.obj").string(), unit_box());
  const std::string path = (dir / "scene.json").string();
  std::ofstream(path) << R"({"mesh": "mesh.obj", "camera": {"yaw": 1e999}})";
  EXPECT_NE(error_of([&] { cw::load_scene(path); }).find("scene.json: invalid JSON: "), std::string::npos);
  // The animation section is read again by load_scene_animation: the same there.
  std::ofstream(path) << R"({"mesh": "mesh.obj"})";
  const cw::Scene scene = cw::load_scene(path);
  std::ofstream(path) << R"({"mesh": "mesh.obj", "animation": {"fps": 1e999}})";
  EXPECT_NE(error_of([&] { cw::load_scene_animation(path, scene); }).find("scene.json: invalid JSON: "),
            std::string::npos);
}

TEST(FuzzRegressions, DeeplyNestedJsonIsRefusedInsteadOfOverflowingTheStack) {
  // 200,000 nested arrays in a scene's "animation" crashed export-anim (recursive copy/dump).
  const auto dir = cw_test::fresh_test_dir("deep_json");
  cw::write_obj((dir / "mesh.obj").string(), unit_box());
  const std::string deep = std::string(200000, '[') + std::string(200000, ']');
  const std::string path = (dir / "scene.json").string();
  std::ofstream(path) << R"({"mesh": "mesh.obj", "animation": {"fps": 2, "x": )" << deep << "}}";
  EXPECT_NE(error_of([&] { cw::load_scene(path); }).find("scene.json: JSON nested more than 100 levels deep"),
            std::string::npos);
  EXPECT_NE(error_of([&] { cw::DeformerStack::parse(R"({"deformers": [)" + deep + "]}", "stack.json"); })
                .find("stack.json: JSON nested more than 100 levels deep"),
            std::string::npos);
  // 100 levels are fine (and then refused for what they contain).
  const std::string ok = std::string(97, '[') + std::string(97, ']');
  EXPECT_EQ(error_of([&] { cw::DeformerStack::parse(R"({"deformers": [)" + ok + "]}", "stack.json"); }),
            "stack.json: deformer 1 ('?'): must be a JSON object");
}

// The command line as main() passes it to a command (argv after the command name).
template <class Parse>
std::string cli_error(Parse parse, std::vector<std::string> args) {
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return error_of([&] { parse(static_cast<int>(argv.size()), argv.data()); });
}

TEST(FuzzRegressions, RenderCameraOptionsBeyondFloatRangeAreRefused) {
  // `render --yaw 1e300` converted a double with no float value (UBSan: float-cast-overflow).
  for (const char* option : {"--yaw", "--pitch", "--zoom", "--fps"})
    EXPECT_EQ(cli_error(cw::app::parse_render_args, {"scene.json", option, "1e300", "-o", "a.png"}),
              std::string(option) + ": expects a number of at most 3.4e38 in magnitude, got '1e300'");
  EXPECT_EQ(cli_error(cw::app::parse_render_args, {"scene.json", "--yaw", "-1e38", "-o", "a.png"}), "(no error)");
}

}  // namespace

// Found by fuzz_obj: `mtllib` followed by NUL bytes named the OBJ's own folder, which opened, reported
// an exabyte size and threw std::length_error. A folder or a NUL in a name is now one clear error, kept
// as a warning by the OBJ reader (the faces get the default material).
TEST(FuzzRegressions, MtllibNamingAFolderOrANulNameIsAWarningNotACrash) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "cw_fuzz_mtllib";
  std::filesystem::create_directories(dir / "sub");
  EXPECT_NE(error_of([&] { cw::read_file_bytes((dir / "sub").string()); }).find("it is a folder"), std::string::npos);
  EXPECT_NE(error_of([&] { cw::read_file_bytes(std::string("a\0b", 3)); }).find("NUL byte"), std::string::npos);
  const std::string text = std::string("mtllib \0\0\0sing.mtl\nmtllib sub\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", 73);
  {
    std::ofstream(dir / "m.obj", std::ios::binary) << text;
  }
  const cw::Mesh mesh = cw::load_mesh((dir / "m.obj").string());
  EXPECT_EQ(mesh.F.size(), 1u);
  std::filesystem::remove_all(dir);
}

// Found by fuzz_glb: an image whose bufferView reaches past its buffer; tinygltf 2.7 passed the bytes on
// unchecked (a heap overflow under ASan). gltf_io copies such images itself, after checking the view.
TEST(FuzzRegressions, ImageBufferViewPastItsBufferIsAnErrorOrIgnored) {
  const std::string path = std::string(CAGEWARP_SOURCE_DIR) + "/tests/fuzz/corpus/glb/regression-image-bufferview-past-buffer";
  try {
    cw::load_mesh(path);
  } catch (const cw::Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
}
