// Every glTF/GLB cagewarp writes must pass the Khronos glTF-Validator with 0 errors.
// The validator (npm gltf-validator) lives in build/node, installed by .ci/install-deps.sh; when
// node or the validator is missing these tests FAIL (they never skip) and say how to install it.
#include <gtest/gtest.h>

#include "tests/test_util.h"
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/io/mesh_io.h"
#include "core/io/obj_io.h"
#include "tests/gltf_fixtures.h"

namespace fs = std::filesystem;
using namespace cw;

namespace {

const fs::path kSource = CAGEWARP_SOURCE_DIR;

using cw_test::CommandResult;
CommandResult run(const std::string& command) { return cw_test::run_command(command); }

std::string quoted(const std::string& s) { return "'" + s + "'"; }

// Fails the current test (with install instructions) when node or the validator is unavailable.
bool validator_available() {
  const CommandResult node = run("node --version");
  if (node.status != 0) {
    ADD_FAILURE() << "node is not installed (run .ci/install-deps.sh): " << node.output;
    return false;
  }
  const fs::path package = kSource / "build" / "node" / "node_modules" / "gltf-validator" / "package.json";
  if (!fs::exists(package)) {
    ADD_FAILURE() << "the Khronos glTF validator is missing at " << package
                  << " (run .ci/install-deps.sh to install it)";
    return false;
  }
  return true;
}

// Number of validator errors in `file`, or -1 when the validator could not run.
int validator_errors(const std::string& file, std::string* report) {
  const CommandResult r = run("CAGEWARP_NODE_DIR=" + quoted((kSource / "build" / "node").string()) + " node " +
                    quoted((kSource / "tests" / "validate_gltf.js").string()) + " " + quoted(file));
  *report = r.output;
  int errors = -1;
  if (std::sscanf(r.output.c_str(), "errors: %d", &errors) != 1) return -1;
  if ((errors == 0) != (r.status == 0)) return -1;
  return errors;
}

struct TempDir {
  fs::path dir = fs::temp_directory_path() / ("cagewarp_test_validator_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(dir); }
  ~TempDir() { fs::remove_all(dir); }
  std::string path(const std::string& name) const { return (dir / name).string(); }
};

// Unit cube with per-face UVs (24 distinct corners) as quads.
const char* kCubeObj =
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
    "f 1/1 4/2 3/3 2/4\nf 5/1 6/2 7/3 8/4\nf 1/1 2/2 6/3 5/4\nf 2/1 3/2 7/3 6/4\nf 3/1 4/2 8/3 7/4\nf 4/1 1/2 5/3 8/4\n";

void expect_valid(const std::string& file) {
  std::string report;
  const int errors = validator_errors(file, &report);
  EXPECT_EQ(errors, 0) << file << "\n" << report;
}

}  // namespace

TEST(GltfValidator, DetectsAnInvalidFile) {
  // Guards against a validator setup that reports 0 errors for everything.
  if (!validator_available()) return;
  TempDir tmp;
  cw_test::TexturedScene scene;
  scene.b.j["accessors"][0]["max"] = {100.0, 100.0, 100.0};  // wrong bounds are an error
  const std::string bad = tmp.path("bad.gltf");
  std::ofstream(bad) << scene.b.gltf_text();
  std::string report;
  EXPECT_GT(validator_errors(bad, &report), 0) << report;
  const std::string good = tmp.path("fixture.glb");
  std::ofstream(good, std::ios::binary) << cw_test::TexturedScene().b.glb_bytes();
  expect_valid(good);
}

TEST(GltfValidator, ObjExportsAreValid) {
  if (!validator_available()) return;
  TempDir tmp;
  Mesh cube = parse_obj(kCubeObj, "cube.obj");
  cube.V.col(0) *= 1.5;  // "deformed"
  for (const char* name : {"cube.glb", "cube.gltf"}) {
    save_mesh(tmp.path(name), cube);
    expect_valid(tmp.path(name));
  }
  SaveOptions keep;
  keep.recompute_normals = false;
  Mesh with_normals = parse_obj(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 -1\nvn 0 -1 0\nvn -1 0 0\nvn 1 1 1\n"
      "f 1//1 3//1 2//1\nf 1//2 2//2 4//2\nf 1//3 4//3 3//3\nf 2//4 3//4 4//4\n",
      "tet.obj");
  save_mesh(tmp.path("tet_normals.glb"), with_normals, keep);
  expect_valid(tmp.path("tet_normals.glb"));
  Mesh points = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\n", "points.obj");
  save_mesh(tmp.path("points.glb"), points);
  expect_valid(tmp.path("points.glb"));
}

TEST(GltfValidator, DeformedGltfExportsWithUvsAndMaterialAreValid) {
  if (!validator_available()) return;
  TempDir tmp;
  cw_test::TexturedScene scene;
  const std::string in = tmp.path("scene.gltf");
  std::ofstream(in) << scene.b.gltf_text();
  Mesh m = load_mesh(in);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) m.V(i, 2) += 0.2 * m.V(i, 0) * m.V(i, 0);
  for (const char* name : {"scene_deformed.glb", "scene_deformed.gltf"}) {
    save_mesh(tmp.path(name), m);
    expect_valid(tmp.path(name));
  }
  // A glb re-exported again (glb -> glb) stays valid.
  Mesh again = load_mesh(tmp.path("scene_deformed.glb"));
  again.V.array() += 1.0;
  save_mesh(tmp.path("again.glb"), again);
  expect_valid(tmp.path("again.glb"));
}

TEST(GltfValidator, CliDeformOutputIsValid) {
  if (!validator_available()) return;
  TempDir tmp;
  std::ofstream(tmp.path("cube.obj")) << kCubeObj;
  // Cage: the cube scaled by 2 about its centre; pose: the cage stretched along x.
  Mesh cage = parse_obj(kCubeObj, "cage.obj");
  cage.V = (cage.V.array() - 0.5) * 2.0 + 0.5;
  write_obj(tmp.path("cage.obj"), cage);
  Mesh pose = cage;
  pose.V.col(0) *= 1.7;
  write_obj(tmp.path("pose.obj"), pose);
  const std::string out = tmp.path("deformed.glb");
  const CommandResult r = run(std::string(quoted(CAGEWARP_BINARY)) + " deform " + quoted(tmp.path("cube.obj")) + " --cage " +
                    quoted(tmp.path("cage.obj")) + " --pose " + quoted(tmp.path("pose.obj")) + " --coords mvc -o " +
                    quoted(out) + " --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  expect_valid(out);
}
