// `cagewarp deform` end to end: runs the real executable. Success cases check the output against the
// formulas (identity pose reproduces the mesh; a translated cage translates the mesh: MVC reproduce
// linear functions); every bad input must exit non-zero with ONE stderr line naming the file, and
// leave a pre-existing output file untouched.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/io/mesh_io.h"
#include "core/io/obj_io.h"
#include "tests/gltf_fixtures.h"

namespace fs = std::filesystem;
using namespace cw;

namespace {

struct CliResult {
  int status = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

class CliDeform : public ::testing::Test {
 protected:
  fs::path dir = fs::temp_directory_path() /
                 ("cagewarp_test_cli_" + std::to_string(::getpid()) + "_" +
                  ::testing::UnitTest::GetInstance()->current_test_info()->name());

  void SetUp() override {
    fs::create_directories(dir);
    // Mesh: a subdivided cube (3x3 quads per side) inside a box cage twice its size.
    std::string mesh;
    const int n = 3;
    std::map<std::array<int, 3>, int> index;
    auto vertex = [&](int i, int j, int k) {
      auto [it, inserted] = index.emplace(std::array<int, 3>{i, j, k}, static_cast<int>(index.size()) + 1);
      if (inserted)
        mesh += "v " + std::to_string(0.2 + 0.6 * i / n) + " " + std::to_string(0.2 + 0.6 * j / n) + " " +
                std::to_string(0.2 + 0.6 * k / n) + "\n";
      return it->second;
    };
    std::string faces;
    for (int axis = 0; axis < 3; ++axis)
      for (int side = 0; side < 2; ++side)
        for (int a = 0; a < n; ++a)
          for (int b = 0; b < n; ++b) {
            std::array<int, 4> q;
            const int corners[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
            for (int c = 0; c < 4; ++c) {
              int ijk[3];
              ijk[axis] = side * n;
              ijk[(axis + 1) % 3] = a + corners[c][side ? 0 : 1];
              ijk[(axis + 2) % 3] = b + corners[c][side ? 1 : 0];
              q[static_cast<size_t>(c)] = vertex(ijk[0], ijk[1], ijk[2]);
            }
            faces += "f " + std::to_string(q[0]) + " " + std::to_string(q[1]) + " " + std::to_string(q[2]) + " " +
                     std::to_string(q[3]) + "\n";
          }
    write("mesh.obj", mesh + faces);
    write("cage.obj", kCage);
    write("pose_identity.obj", kCage);
    // Translated pose, vertices only (faces come from the rest cage).
    std::string pose;
    Mesh cage = parse_obj(kCage, "cage.obj");
    for (Eigen::Index i = 0; i < cage.V.rows(); ++i)
      pose += "v " + std::to_string(cage.V(i, 0) + 1.5) + " " + std::to_string(cage.V(i, 1) - 0.25) + " " +
              std::to_string(cage.V(i, 2) + 2.0) + "\n";
    write("pose_moved.obj", pose);
    write("existing.obj", kSentinel);
  }
  void TearDown() override { fs::remove_all(dir); }

  std::string path(const std::string& name) const { return (dir / name).string(); }
  void write(const std::string& name, const std::string& text) const {
    std::ofstream(dir / name, std::ios::binary) << text;
  }

  CliResult run(const std::string& args) const {
    CliResult r;
    const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
    const std::string cmd = "cd " + quoted(dir.string()) + " && " + quoted(CAGEWARP_BINARY) + " deform " + args + " >" +
                            quoted(out.string()) + " 2>" + quoted(err.string()) + " </dev/null";
    const int raw = std::system(cmd.c_str());
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    fs::remove(out);
    fs::remove(err);
    return r;
  }

  // Runs a command that must fail: non-zero exit, one stderr line containing `needle`, the
  // pre-existing output unchanged and no stray files left.
  void expect_failure(const std::string& args, const std::string& needle, const std::string& output = "existing.obj") {
    SCOPED_TRACE(args);
    const auto before = std::distance(fs::directory_iterator(dir), fs::directory_iterator());
    const CliResult r = run(args + " -o " + output);
    EXPECT_NE(r.status, 0);
    EXPECT_NE(r.status, -1);
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.back(), '\n');
    EXPECT_NE(r.err.find(needle), std::string::npos) << "stderr: " << r.err;
    if (fs::exists(dir / output)) {
      EXPECT_EQ(output, "existing.obj");
      EXPECT_EQ(slurp(dir / output), kSentinel);
    }
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), before);
  }

  static constexpr const char* kSentinel = "# previous result, must survive failed runs\nv 0 0 0\n";
  static constexpr const char* kCage =
      "v -0.5 -0.5 -0.5\nv 1.5 -0.5 -0.5\nv 1.5 1.5 -0.5\nv -0.5 1.5 -0.5\n"
      "v -0.5 -0.5 1.5\nv 1.5 -0.5 1.5\nv 1.5 1.5 1.5\nv -0.5 1.5 1.5\n"
      "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
};

}  // namespace

TEST_F(CliDeform, HelpDocumentsEveryOption) {
  const CliResult r = run("--help");
  EXPECT_EQ(r.status, 0);
  for (const char* option : {"--cage", "--pose", "--coords", "--stack", "-o", "--topk", "--threads", "--grid", "--quiet",
                             "--cache", "--keep-normals", "mvc", "hc", "gc"})
    EXPECT_NE(r.out.find(option), std::string::npos) << option;
}

TEST_F(CliDeform, IdentityPoseReproducesTheMeshInEveryFormat) {
  const Mesh mesh = load_mesh(path("mesh.obj"));
  const double tolerance = 1e-6 * bbox_diagonal(mesh.V);
  for (const char* out : {"identity.obj", "identity.glb", "identity.gltf"}) {
    SCOPED_TRACE(out);
    const CliResult r = run("mesh.obj --cage cage.obj --pose pose_identity.obj --coords mvc -o " + std::string(out));
    ASSERT_EQ(r.status, 0) << r.err;
    // Summary on stderr: vertex and cage counts, outside count, timings.
    EXPECT_NE(r.err.find(std::to_string(mesh.num_vertices()) + " mesh vertices"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("cage 8 vertices / 6 faces"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("0 vertices outside"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("bind"), std::string::npos) << r.err;
    const Mesh result = load_mesh(path(out));
    if (std::string(out) == "identity.obj") {
      ASSERT_EQ(result.num_vertices(), mesh.num_vertices());
      EXPECT_EQ(result.F, mesh.F);
      EXPECT_LT((result.V - mesh.V).cwiseAbs().maxCoeff(), tolerance);
    } else {
      // glTF splits nothing here (no UVs): every face corner lands on the original position.
      ASSERT_EQ(result.num_faces(), 2 * mesh.num_faces());
      for (int f = 0; f < mesh.num_faces(); ++f)
        for (int k = 0; k < 3; ++k)
          EXPECT_LT((result.V.row(result.F[2 * f][k]) - mesh.V.row(mesh.F[f][k == 0 ? 0 : k])).norm(), 1e-5);
    }
  }
}

TEST_F(CliDeform, TranslatedCageTranslatesTheMesh) {
  // MVC reproduce linear functions, so a rigidly translated cage translates every vertex exactly.
  const CliResult r = run("mesh.obj --cage cage.obj --pose pose_moved.obj -o moved.obj --quiet --threads 1 --topk 8");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;  // --quiet
  const Mesh mesh = load_mesh(path("mesh.obj"));
  const Mesh moved = load_mesh(path("moved.obj"));
  ASSERT_EQ(moved.num_vertices(), mesh.num_vertices());
  Eigen::RowVector3d shift(1.5, -0.25, 2.0);
  EXPECT_LT(((moved.V.rowwise() - shift) - mesh.V).cwiseAbs().maxCoeff(), 1e-6);
  // Output normals were recomputed (the input has none).
  EXPECT_EQ(moved.N.rows(), mesh.num_vertices());
}

TEST_F(CliDeform, GltfMeshKeepsItsModel) {
  cw_test::TexturedScene scene;
  // Scale the scene into the cage: the quad instances sit at z=5 and x=10, so make a cage around them.
  write("scene.glb", scene.b.glb_bytes());
  write("big_cage.obj",
        "v -5 -5 -5\nv 15 -5 -5\nv 15 15 -5\nv -5 15 -5\nv -5 -5 20\nv 15 -5 20\nv 15 15 20\nv -5 15 20\n"
        "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n");
  const CliResult r = run("scene.glb --cage big_cage.obj --pose big_cage.obj -o scene_out.glb");
  ASSERT_EQ(r.status, 0) << r.err;
  const Mesh in = load_mesh(path("scene.glb"));
  const Mesh out = load_mesh(path("scene_out.glb"));
  ASSERT_EQ(out.num_vertices(), in.num_vertices());
  EXPECT_LT((out.V - in.V).cwiseAbs().maxCoeff(), 1e-5 * bbox_diagonal(in.V) + 1e-6);
  EXPECT_LT((out.UV - in.UV).cwiseAbs().maxCoeff(), 1e-7);
}

TEST_F(CliDeform, InwardCageIsFlippedWithAWarning) {
  Mesh cage = parse_obj(kCage, "c.obj");
  for (auto& f : cage.F) std::reverse(f.begin(), f.end());
  write_obj(path("inward.obj"), cage);
  const CliResult r = run("mesh.obj --cage inward.obj --pose pose_moved.obj -o flipped.obj");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("inward.obj: cage faces point inward"), std::string::npos) << r.err;
  const Mesh moved = load_mesh(path("flipped.obj"));
  const Mesh mesh = load_mesh(path("mesh.obj"));
  EXPECT_LT(((moved.V.rowwise() - Eigen::RowVector3d(1.5, -0.25, 2.0)) - mesh.V).cwiseAbs().maxCoeff(), 1e-6);
}

TEST_F(CliDeform, BadInputsFailWithOneLineNamingTheFile) {
  const std::string ok_pose = " --pose pose_identity.obj";
  // Missing files.
  expect_failure("nope.obj --cage cage.obj" + ok_pose, "nope.obj: cannot open file");
  expect_failure("mesh.obj --cage nocage.obj" + ok_pose, "nocage.obj: cannot open file");
  expect_failure("mesh.obj --cage cage.obj --pose nopose.obj", "nopose.obj: cannot open file");
  // Malformed OBJ line, index out of range, NaN/Inf, empty mesh.
  write("malformed.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n");
  expect_failure("malformed.obj --cage cage.obj" + ok_pose, "malformed.obj:4: malformed face index 'x'");
  write("range.obj", std::string(kCage) + "f 1 2 99\n");
  expect_failure("mesh.obj --cage range.obj" + ok_pose, "range.obj:15: vertex index 99 is out of range");
  write("nan_pose.obj", "v nan 0 0\n");
  expect_failure("mesh.obj --cage cage.obj --pose nan_pose.obj", "nan_pose.obj:1: vertex coordinate 'nan' is NaN");
  write("inf_mesh.obj", "v 0 0 0\nv 1 inf 0\n");
  expect_failure("inf_mesh.obj --cage cage.obj" + ok_pose, "inf_mesh.obj:2:");
  write("empty.obj", "# nothing\n");
  expect_failure("empty.obj --cage cage.obj" + ok_pose, "empty.obj: mesh is empty");
  // Open, non-manifold and degenerate cages.
  std::string open_cage(kCage);
  open_cage = open_cage.substr(0, open_cage.rfind("f 4 1 5 8"));
  write("open.obj", open_cage);
  expect_failure("mesh.obj --cage open.obj" + ok_pose, "open.obj: cage is not closed: edge (");
  // A single planar polygon is a 2D cage only for a flat mesh; around this 3D mesh it is an open cage.
  write("flat.obj", "v -1 -1 0.5\nv 2 -1 0.5\nv 2 2 0.5\nv -1 2 0.5\nf 1 2 3 4\n");
  expect_failure("mesh.obj --cage flat.obj --pose flat.obj", "flat.obj: cage is not closed");
  write("fin.obj", std::string(kCage) + "v 0 -2 -2\nf 2 1 9\n");
  expect_failure("mesh.obj --cage fin.obj --pose fin.obj", "fin.obj: cage is not edge-manifold");
  write("degenerate.obj", std::string(kCage) + "f 1 2 2\n");
  expect_failure("mesh.obj --cage degenerate.obj" + ok_pose, "degenerate.obj: degenerate cage face 7");
  // Pose / cage vertex-count mismatch.
  write("short_pose.obj", "v 0 0 0\nv 1 0 0\n");
  expect_failure("mesh.obj --cage cage.obj --pose short_pose.obj",
                 "short_pose.obj: posed cage has 2 vertices but the cage cage.obj has 8");
  // Truncated / inconsistent glTF and GLB.
  cw_test::TexturedScene scene;
  const std::string glb = scene.b.glb_bytes();
  write("truncated.glb", glb.substr(0, glb.size() / 2));
  expect_failure("truncated.glb --cage cage.obj" + ok_pose, "truncated.glb: invalid GLB file");
  cw_test::TexturedScene broken;
  broken.b.j["accessors"][0]["count"] = 1000;
  write("inconsistent.gltf", broken.b.gltf_text());
  expect_failure("inconsistent.gltf --cage cage.obj" + ok_pose, "inconsistent.gltf: ");
  // Unknown extensions: output (checked before any work, nothing created) and input.
  expect_failure("mesh.obj --cage cage.obj" + ok_pose, "result.xyz: unknown mesh format '.xyz'", "result.xyz");
  write("mesh.ply", "ply\n");
  expect_failure("mesh.ply --cage cage.obj" + ok_pose, "mesh.ply: unknown mesh format '.ply'");
  expect_failure("mesh.obj --cage cage.obj" + ok_pose, "no_folder/out.obj: output folder does not exist",
                 "no_folder/out.obj");
  // Missing or bad options.
  expect_failure("mesh.obj --cage cage.obj", "missing --pose");
  expect_failure("mesh.obj" + ok_pose, "missing --cage");
  expect_failure("--cage cage.obj" + ok_pose, "missing MESH");
  expect_failure("mesh.obj --cage cage.obj" + ok_pose + " --coords wobbly", "unknown coordinate method 'wobbly'");
  expect_failure("mesh.obj --cage cage.obj" + ok_pose + " --topk zero", "--topk: expects an integer");
  expect_failure("mesh.obj --cage cage.obj" + ok_pose + " --frobnicate", "--frobnicate: unknown option");
  expect_failure("mesh.obj --stack stack.json --cage cage.obj", "--stack cannot be combined");
  expect_failure("mesh.obj --stack missing_stack.json", "missing_stack.json");
  // -o without a value.
  const CliResult r = run("mesh.obj --cage cage.obj --pose pose_identity.obj -o");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("-o: option needs a value"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir / "existing.obj"), kSentinel);
}

TEST_F(CliDeform, PlanarCageSkipsTheClosedCageCheck) {
  // One planar polygon is a 2D cage (not a closed 3D one); MVC 2D reproduce the linear stretch
  // x' = -1 + (x + 1) * 5/4 of the square [-1,3]^2 -> [-1,4]x[-1,3].
  write("square.obj", "v -1 -1 0\nv 3 -1 0\nv 3 3 0\nv -1 3 0\nf 1 2 3 4\n");
  write("square_posed.obj", "v -1 -1 0\nv 4 -1 0\nv 4 3 0\nv -1 3 0\n");
  write("flat.obj", "v 0 0 0\nv 1 0 0\nv 0.5 2 0\nf 1 2 3\n");
  const CliResult r = run("flat.obj --cage square.obj --pose square_posed.obj --coords mvc2d -o flat_out.obj");
  ASSERT_EQ(r.status, 0) << r.err;
  const Mesh in = load_mesh(path("flat.obj"));
  const Mesh out = load_mesh(path("flat_out.obj"));
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(out.V(i, 0), -1 + (in.V(i, 0) + 1) * 1.25, 1e-9);
    EXPECT_NEAR(out.V(i, 1), in.V(i, 1), 1e-9);
  }
}

TEST_F(CliDeform, GltfCageSplitAtSeamsIsWeldedAndPosedByIndex) {
  // Cage and pose as GLB with per-face UVs: corners with different UVs are separate vertices in the file.
  Mesh cage = parse_obj(kCage, "cage.obj");
  cage.UV.resize(4, 2);
  cage.UV << 0, 0, 1, 0, 1, 1, 0, 1;
  cage.FUV.assign(cage.F.size(), {0, 1, 2, 3});
  save_mesh(path("cage.glb"), cage);
  Mesh pose = cage;
  pose.V.rowwise() += Eigen::RowVector3d(1.5, -0.25, 2.0);
  save_mesh(path("pose.glb"), pose);
  ASSERT_GT(load_mesh(path("cage.glb")).num_vertices(), 8);  // split at UV seams
  const CliResult r = run("mesh.obj --cage cage.glb --pose pose.glb -o moved.glb");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("cage 8 vertices"), std::string::npos) << r.err;
  const Mesh mesh = load_mesh(path("mesh.obj"));
  const Mesh moved = load_mesh(path("moved.glb"));
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k)
      EXPECT_LT((moved.V.row(moved.F[2 * f][k]) - mesh.V.row(mesh.F[f][k]) - Eigen::RowVector3d(1.5, -0.25, 2.0)).norm(),
                1e-5);
}

TEST_F(CliDeform, StackFileDeformsTheMesh) {
  // A stack with one cage entry (translated pose) and one twist with k = 0 (identity): the result is
  // the translation; a stack error names the stack file.
  write("stack.json",
        R"({"version": 1, "deformers": [
             {"type": "cage", "cage": "cage.obj", "pose": "pose_moved.obj", "coords": "mvc"},
             {"type": "twist", "k": 0.0}]})");
  const CliResult r = run("mesh.obj --stack stack.json -o stacked.glb");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("stack.json"), std::string::npos) << r.err;
  const Mesh mesh = load_mesh(path("mesh.obj"));
  const Mesh out = load_mesh(path("stacked.glb"));
  for (int f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k)
      EXPECT_LT((out.V.row(out.F[2 * f][k]) - mesh.V.row(mesh.F[f][k]) - Eigen::RowVector3d(1.5, -0.25, 2.0)).norm(),
                1e-5);
  write("bad_stack.json", R"({"deformers": [{"type": "twsit"}]})");
  expect_failure("mesh.obj --stack bad_stack.json", "bad_stack.json: deformer 1");
}

TEST_F(CliDeform, SomiglianaTakesThePoissonRatioAndFollowsATranslation) {
  EXPECT_NE(run("--help").out.find("--poisson-ratio"), std::string::npos);
  const Mesh mesh = load_mesh(path("mesh.obj"));
  // A translated cage translates every vertex (Somigliana coordinates are exact for similarities).
  CliResult r = run("mesh.obj --cage cage.obj --pose pose_moved.obj --coords somig --poisson-ratio 0.45 -o somig.obj");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("somig bind"), std::string::npos) << r.err;
  const Mesh moved = load_mesh(path("somig.obj"));
  ASSERT_EQ(moved.num_vertices(), mesh.num_vertices());
  EXPECT_LT(((moved.V.rowwise() - Eigen::RowVector3d(1.5, -0.25, 2.0)) - mesh.V).cwiseAbs().maxCoeff(), 1e-6);
  // A stretch is where the Poisson ratio shows: two ratios, two results.
  std::string stretched;
  const Mesh cage = parse_obj(kCage, "cage.obj");
  for (Eigen::Index i = 0; i < cage.V.rows(); ++i)
    stretched += "v " + std::to_string(1.6 * cage.V(i, 0)) + " " + std::to_string(cage.V(i, 1)) + " " +
                 std::to_string(cage.V(i, 2)) + "\n";
  write("pose_stretched.obj", stretched);
  for (const char* nu : {"0", "0.45"}) {
    r = run("mesh.obj --cage cage.obj --pose pose_stretched.obj --coords somig --quiet --poisson-ratio " +
            std::string(nu) + " -o stretched_" + nu + ".obj");
    ASSERT_EQ(r.status, 0) << r.err;
  }
  const Mesh a = load_mesh(path("stretched_0.obj")), b = load_mesh(path("stretched_0.45.obj"));
  EXPECT_GT((a.V - b.V).cwiseAbs().maxCoeff(), 1e-3);
  // Bad values and combinations: one line, nothing written.
  const std::string somig = "mesh.obj --cage cage.obj --pose pose_identity.obj --coords somig";
  expect_failure(somig + " --poisson-ratio 0.5", "--poisson-ratio: somig: Poisson ratio 0.5 is outside [-0.9, 0.45]");
  expect_failure(somig + " --poisson-ratio nan", "--poisson-ratio");
  expect_failure(somig + " --topk 4", "--topk: does not apply to somig");
  expect_failure("mesh.obj --cage cage.obj --pose pose_identity.obj --coords gc --poisson-ratio 0.2",
                 "--poisson-ratio: applies to --coords somig, not gc");
}
