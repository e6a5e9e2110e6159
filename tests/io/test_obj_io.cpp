// OBJ reading/writing: index forms, relative indices, polygons, tolerance of other statements,
// exact round trips, and one clear error (file:line) per kind of bad input.
#include <gtest/gtest.h>

#include "tests/test_util.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/base/error.h"
#include "core/io/mesh_io.h"
#include "core/io/obj_io.h"

namespace fs = std::filesystem;
using namespace cw;

namespace {

using cw_test::error_of;

fs::path temp_dir() {
  fs::path dir = fs::temp_directory_path() / ("cagewarp_test_obj_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

const char* kAllForms =
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
    "vn 0 0 1\nvn 0 0 -1\n"
    "f 1 2 3\n"
    "f 1/1 3/3 4/4\n"
    "f 1//1 2//1 3//2\n"
    "f 1/4/2 2/3/1 3/2/1 4/1/2\n";

}  // namespace

TEST(ObjIo, ParsesEveryIndexForm) {
  Mesh m = parse_obj(kAllForms, "forms.obj");
  ASSERT_EQ(m.num_vertices(), 4);
  ASSERT_EQ(m.num_faces(), 4);
  EXPECT_EQ(m.F[0], (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(m.F[1], (std::vector<int>{0, 2, 3}));
  EXPECT_EQ(m.F[3], (std::vector<int>{0, 1, 2, 3}));
  // Faces 0 and 2 have no `vt`: they point at the one extra (0,0) coordinate appended after the file's 4.
  ASSERT_EQ(m.UV.rows(), 5);
  ASSERT_EQ(m.FUV.size(), 4u);
  EXPECT_EQ(m.FUV[1], (std::vector<int>{0, 2, 3}));
  EXPECT_EQ(m.FUV[3], (std::vector<int>{3, 2, 1, 0}));
  EXPECT_EQ(m.FUV[0], (std::vector<int>{4, 4, 4}));
  EXPECT_DOUBLE_EQ(m.UV(4, 0), 0.0);
  // Not every face has `vn`: normals are dropped rather than invented.
  EXPECT_EQ(m.N.rows(), 0);
  EXPECT_TRUE(m.FN.empty());
}

TEST(ObjIo, KeepsNormalsWhenEveryFaceHasThem) {
  Mesh m = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0 1 0\nf 1//1 2//2 3//1\nf 3/1/2 2/1/2 1/1/1\nvt 0.5 0.25\n",
                     "n.obj");
  ASSERT_EQ(m.N.rows(), 2);
  EXPECT_EQ(m.FN[0], (std::vector<int>{0, 1, 0}));
  EXPECT_EQ(m.FN[1], (std::vector<int>{1, 1, 0}));
  // vt defined after its use is fine (range checked at the end).
  ASSERT_EQ(m.UV.rows(), 2);
  EXPECT_DOUBLE_EQ(m.UV(0, 1), 0.25);
}

TEST(ObjIo, NegativeIndicesAreRelativeToTheLineTheyAppearOn) {
  Mesh m = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 0 0 1\nvt 0 0\nf -4/-1 -1/-1 -2/-1\n"
                     "vt 1 1\nf -1/-1 -2/-2 -3/-1\n",
                     "neg.obj");
  ASSERT_EQ(m.num_faces(), 3);
  EXPECT_EQ(m.F[0], (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(m.F[1], (std::vector<int>{0, 3, 2}));
  EXPECT_EQ(m.F[2], (std::vector<int>{3, 2, 1}));
  EXPECT_EQ(m.FUV[2], (std::vector<int>{1, 0, 1}));
}

TEST(ObjIo, NegativeTextureIndexBeforeAnyVtIsAnError) {
  const std::string e = error_of([] { parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3/-1 -2/-1 -1/-1\n", "neg.obj"); });
  EXPECT_NE(e.find("neg.obj:4"), std::string::npos) << e;
  EXPECT_NE(e.find("out of range"), std::string::npos) << e;
}

TEST(ObjIo, ToleratesCommentsGroupsMaterialsCrlfAndWhitespace) {
  const std::string text =
      "# a comment\r\nmtllib scene.mtl\r\no thing\r\ng group\r\ns 1\r\nusemtl red\r\n"
      "  v  0 0 0   \r\nv\t1 0 0\t\r\nv 0 1 0 1.0\r\nv +1e0 1 0 \r\n\r\n"
      "l 1 2\r\nf 1 2 4 3   \r\n# end";
  Mesh m = parse_obj(text, "crlf.obj");
  ASSERT_EQ(m.num_vertices(), 4);
  ASSERT_EQ(m.num_faces(), 1);
  EXPECT_EQ(m.F[0], (std::vector<int>{0, 1, 3, 2}));
  EXPECT_DOUBLE_EQ(m.V(3, 0), 1.0);
  EXPECT_DOUBLE_EQ(m.V(2, 1), 1.0);
}

TEST(ObjIo, RoundTripKeepsVerticesPolygonsUvsNormalsExactly) {
  Mesh m = parse_obj(kAllForms, "forms.obj");
  m.V(2, 0) = 0.1 + 0.2;  // needs all 17 digits to round-trip
  m.V(3, 2) = -1.0 / 3.0;
  m.V.conservativeResize(5, 3);
  m.V.row(4) << 1e-300, 123456789.125, -0.0;  // unreferenced vertex must survive, in order
  m.N = Eigen::MatrixXd(2, 3);
  m.N << 0, 0, 1, 0, 0, -1;
  m.FN = {{0, 0, 0}, {1, 1, 1}, {0, 1, 0}, {1, 0, 1, 0}};
  const Mesh r = parse_obj(format_obj(m), "rt.obj");
  ASSERT_EQ(r.num_vertices(), 5);
  EXPECT_EQ((r.V - m.V).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(r.F, m.F);
  EXPECT_EQ(r.FUV, m.FUV);
  EXPECT_EQ(r.FN, m.FN);
  EXPECT_EQ((r.UV - m.UV).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((r.N - m.N).cwiseAbs().maxCoeff(), 0.0);
}

TEST(ObjIo, RecomputedNormalsMatchTheDeformedGeometry) {
  Mesh m = parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 1 0 0\nf 1//1 2//1 3//1 4//1\n", "q.obj");
  m.V.col(2) = m.V.col(0);  // tilt the quad into the plane z = x: normal (-1,0,1)/sqrt2
  ObjWriteOptions options;
  options.recompute_normals = true;
  const Mesh r = parse_obj(format_obj(m, options), "q.obj");
  ASSERT_EQ(r.N.rows(), 4);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(r.N(i, 0), -std::sqrt(0.5), 1e-12);
    EXPECT_NEAR(r.N(i, 1), 0.0, 1e-12);
    EXPECT_NEAR(r.N(i, 2), std::sqrt(0.5), 1e-12);
  }
  EXPECT_EQ(r.FN, r.F);
}

TEST(ObjIo, ErrorsNameTheFileAndLine) {
  struct Case {
    const char* text;
    const char* expected;
  };
  const Case cases[] = {
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", "bad.obj:4: malformed face index 'x'"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/a 2 3\n", "bad.obj:4: malformed face index '1/a'"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1/1 2 3\n", "bad.obj:4: malformed face index '1/1/1/1'"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 7\n", "bad.obj:5: vertex index 7 is out of range (the file has 3)"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", "bad.obj:4: vertex index -4"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "bad.obj:4: face index 0"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/2 2/1 3/1\n", "bad.obj:5: texture coordinate index 2 is out of range"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//3 2//1 3//1\nvn 0 0 1\n", "bad.obj:4: normal index 3 is out of range"},
      {"v 0 0 0\nv 1 nan 0\n", "bad.obj:2: vertex coordinate 'nan' is NaN or infinite"},
      {"v 0 0 0\nv 1 0 -inf\n", "bad.obj:2: vertex coordinate '-inf' is NaN or infinite"},
      {"v 0 0 0\nv 1 0 1e999\n", "bad.obj:2: coordinate '1e999' is out of range"},
      {"v 0 0 zero\n", "bad.obj:1: malformed number 'zero'"},
      {"v 0 0\n", "bad.obj:1: missing vertex coordinate"},
      {"v 0 0 0\nv 1 0 0\nf 1 2\n", "bad.obj:3: face has 2 vertices"},
      {"# nothing here\nmtllib a.mtl\n", "bad.obj: mesh is empty"},
      {"", "bad.obj: mesh is empty"},
  };
  for (const Case& c : cases) {
    const std::string e = error_of([&] { parse_obj(c.text, "bad.obj"); });
    EXPECT_EQ(e.rfind(c.expected, 0), 0u) << "input:\n" << c.text << "\nerror: " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
}

TEST(ObjIo, FilesThroughLoadAndSaveMesh) {
  const fs::path dir = temp_dir();
  const fs::path in = dir / "in.obj", out = dir / "out.obj";
  write_text(in, kAllForms);
  Mesh m = load_mesh(in.string());
  EXPECT_EQ(m.path, in.string());
  m.V *= 2.0;
  SaveOptions keep;
  keep.recompute_normals = false;
  save_mesh(out.string(), m, keep);
  const Mesh r = load_mesh(out.string());
  EXPECT_EQ((r.V - m.V).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(r.F, m.F);
  // No temp files left behind by the atomic write.
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) files += entry.is_regular_file();
  EXPECT_EQ(files, 2);

  const std::string missing = error_of([&] { load_mesh((dir / "nope.obj").string()); });
  EXPECT_NE(missing.find("nope.obj: cannot open file"), std::string::npos) << missing;
  const std::string ext = error_of([&] { load_mesh((dir / "mesh.ply").string()); });
  EXPECT_NE(ext.find("unknown mesh format '.ply'"), std::string::npos) << ext;
  const std::string save_ext = error_of([&] { save_mesh((dir / "mesh.stl").string(), m); });
  EXPECT_NE(save_ext.find("mesh.stl"), std::string::npos) << save_ext;
  const std::string folder = error_of([&] { save_mesh((dir / "no_such_folder" / "x.obj").string(), m); });
  EXPECT_NE(folder.find("output folder does not exist"), std::string::npos) << folder;
  fs::remove_all(dir);
}

TEST(ObjIo, ParsesALargeGeneratedFile) {
  // 100 x 100 grid of quads: checks counts and a few values at a size where per-token slowness would show.
  std::string text;
  const int n = 100;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) text += "v " + std::to_string(i * 0.01) + " " + std::to_string(j * 0.01) + " 0\n";
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i + 1;
      text += "f " + std::to_string(a) + " " + std::to_string(a + 1) + " " + std::to_string(a + n + 2) + " " +
              std::to_string(a + n + 1) + "\n";
    }
  const Mesh m = parse_obj(text, "grid.obj");
  EXPECT_EQ(m.num_vertices(), (n + 1) * (n + 1));
  EXPECT_EQ(m.num_faces(), n * n);
  EXPECT_NEAR(m.V(m.num_vertices() - 1, 0), 1.0, 1e-12);
  EXPECT_EQ(m.F.back(), (std::vector<int>{(n + 1) * (n + 1) - n - 3, (n + 1) * (n + 1) - n - 2,
                                          (n + 1) * (n + 1) - 1, (n + 1) * (n + 1) - 2}));
}

TEST(ObjIo, LargeMeshRoundTripsThroughAFileInOrder) {
  // More rows than one formatting piece (8,192) in every section: the pieces, formatted in parallel,
  // must be written in file order with no row lost or repeated at their seams; the file is read back
  // through the mapped reader.
  const int n = 20001;
  Mesh m;
  m.V.resize(n, 3);
  m.UV.resize(n, 2);
  m.N.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    m.V.row(i) << i * 0.001 + 1.0 / 3.0, std::sin(i * 0.37), -i * 1e-7;
    m.UV.row(i) << (i % 97) / 97.0, (i % 89) / 89.0;
    m.N.row(i) << 0.0, (i % 2) ? 1.0 : -1.0, 0.0;
  }
  for (int f = 0; f + 2 < n; ++f) {
    m.F.push_back({f, f + 1, f + 2});
    m.FUV.push_back({f + 2, f, f + 1});
    m.FN.push_back({f + 1, f + 2, f});
  }
  const fs::path file = temp_dir() / "large_round_trip.obj";
  write_obj(file.string(), m);
  std::ifstream in(file, std::ios::binary);
  const std::string written((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(written, format_obj(m));
  const Mesh r = read_obj(file.string());
  fs::remove(file);
  ASSERT_EQ(r.num_vertices(), n);
  EXPECT_EQ((r.V - m.V).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((r.UV - m.UV).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((r.N - m.N).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(r.F, m.F);
  EXPECT_EQ(r.FUV, m.FUV);
  EXPECT_EQ(r.FN, m.FN);
}
