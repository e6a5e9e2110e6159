// Cage validation: closedness, edge-manifoldness, consistent orientation, outward orientation (flip
// with a warning), degenerate faces, and the count of mesh vertices outside the cage.
#include <gtest/gtest.h>

#include "tests/test_util.h"

#include <functional>

#include "core/geometry/cage_validation.h"
#include "core/base/error.h"
#include "core/io/obj_io.h"

using namespace cw;

namespace {

using cw_test::error_of;

// Axis-aligned box [0,2]x[0,3]x[0,4] as 6 outward quads (vertices 1-based in the text).
const char* kBoxVertices =
    "v 0 0 0\nv 2 0 0\nv 2 3 0\nv 0 3 0\nv 0 0 4\nv 2 0 4\nv 2 3 4\nv 0 3 4\n";
const char* kBoxFaces[6] = {"f 1 4 3 2\n", "f 5 6 7 8\n", "f 1 2 6 5\n", "f 2 3 7 6\n", "f 3 4 8 7\n", "f 4 1 5 8\n"};

std::string box(const std::string& extra_vertices = "", int skip_face = -1, int flip_face = -1,
                const std::string& extra_faces = "") {
  std::string s = kBoxVertices + extra_vertices;
  for (int f = 0; f < 6; ++f) {
    if (f == skip_face) continue;
    std::string face = kBoxFaces[f];
    if (f == flip_face) {  // reverse "f a b c d"
      std::vector<std::string> idx;
      size_t p = 2;
      while (p < face.size() - 1) {
        const size_t q = face.find_first_of(" \n", p);
        idx.push_back(face.substr(p, q - p));
        p = q + 1;
      }
      face = "f";
      for (auto it = idx.rbegin(); it != idx.rend(); ++it) face += " " + *it;
      face += "\n";
    }
    s += face;
  }
  return s + extra_faces;
}

}  // namespace

TEST(CageValidation, ClosedOutwardBoxPassesWithItsVolume) {
  Mesh cage = parse_obj(box(), "box.obj");
  const CageReport report = validate_cage(cage);
  EXPECT_FALSE(report.flipped);
  EXPECT_NEAR(report.volume, 2.0 * 3.0 * 4.0, 1e-12);
  EXPECT_TRUE(report.warnings.empty());
}

TEST(CageValidation, InwardCageIsFlippedWithAWarning) {
  Mesh cage = parse_obj(box(), "inward.obj");
  for (auto& f : cage.F) std::reverse(f.begin(), f.end());
  const Polygons inward = cage.F;
  const CageReport report = validate_cage(cage);
  EXPECT_TRUE(report.flipped);
  EXPECT_NEAR(report.volume, 24.0, 1e-12);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("inward.obj: cage faces point inward"), std::string::npos) << report.warnings[0];
  for (size_t f = 0; f < cage.F.size(); ++f) {
    std::vector<int> reversed(inward[f].rbegin(), inward[f].rend());
    EXPECT_EQ(cage.F[f], reversed);
  }
  // Flipped once, it now validates cleanly.
  EXPECT_FALSE(validate_cage(cage).flipped);
}

TEST(CageValidation, OpenCageIsRejected) {
  Mesh cage = parse_obj(box("", /*skip top*/ 1), "cage.obj");
  EXPECT_EQ(error_of([&] { validate_cage(cage); }), "cage.obj: cage is not closed: edge (5,6) is used by 1 face (face 2)");
}

TEST(CageValidation, NonManifoldEdgeIsRejected) {
  // A fin on the bottom edge (1,2): that edge is then used by three faces.
  Mesh cage = parse_obj(box("v 1 -1 -1\n", -1, -1, "f 2 1 9\n"), "fin.obj");
  EXPECT_EQ(error_of([&] { validate_cage(cage); }),
            "fin.obj: cage is not edge-manifold: edge (1,2) is used by 3 faces");
}

TEST(CageValidation, InconsistentOrientationIsRejected) {
  Mesh cage = parse_obj(box("", -1, /*flip*/ 3), "twisted.obj");
  const std::string e = error_of([&] { validate_cage(cage); });
  EXPECT_EQ(e.rfind("twisted.obj: cage is not consistently oriented: faces ", 0), 0u) << e;
  EXPECT_NE(e.find("in the same direction"), std::string::npos) << e;
}

TEST(CageValidation, DegenerateFacesAreRejected) {
  {
    Mesh cage = parse_obj(box("", 0, -1, "f 1 4 4 3 2\n"), "repeat.obj");
    EXPECT_EQ(error_of([&] { validate_cage(cage); }), "repeat.obj: degenerate cage face 6: vertex 4 appears twice");
  }
  {
    // Bottom quad replaced by two triangles, one of them with collinear corners (vertex 9 on edge 1-2).
    Mesh cage = parse_obj(box("v 1 0 0\n", 0, -1, "f 1 4 3 2\n"), "flat.obj");
    cage.F.back() = {0, 3, 2, 1};
    cage.F.push_back({0, 8, 1});  // zero-area triangle (1, 9, 2)
    const std::string e = error_of([&] { validate_cage(cage); });
    EXPECT_EQ(e, "flat.obj: degenerate cage face 7: zero area") << e;
  }
}

TEST(CageValidation, EmptyOrFacelessCagesAreRejected) {
  Mesh points = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\n", "points.obj");
  EXPECT_EQ(error_of([&] { validate_cage(points); }), "points.obj: cage has no faces");
  Mesh flat = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 3 2\n", "flat.obj");
  EXPECT_EQ(error_of([&] { validate_cage(flat); }), "flat.obj: cage encloses no volume (flat or self-cancelling)");
}

TEST(CageValidation, UnusedVerticesGiveAWarning) {
  Mesh cage = parse_obj(box("v 9 9 9\n"), "extra.obj");
  const CageReport report = validate_cage(cage);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("1 cage vertices are not used"), std::string::npos);
}

TEST(CageValidation, CountsPointsOutsideTheCage) {
  Mesh cage = parse_obj(box(), "box.obj");
  validate_cage(cage);
  Eigen::MatrixXd P(5, 3);
  P << 1, 1.5, 2,   // inside
      0.1, 0.1, 0.1,  // inside, near a corner
      3, 1, 1,        // outside (+x)
      1, -0.5, 2,     // outside (-y)
      1, 1, 4.5;      // outside (+z)
  EXPECT_EQ(count_points_outside_cage(P, cage), 3);
}

TEST(CageValidation, WeldingMakesASeamSplitCageClosed) {
  // The box with every face owning its own 4 vertices (as a glTF export with per-face UVs has it).
  Mesh box_mesh = parse_obj(box(), "box.obj");
  Mesh split;
  split.path = "split.glb";
  split.V.resize(24, 3);
  int next = 0;
  for (const auto& face : box_mesh.F) {
    std::vector<int> f;
    for (int i : face) {
      split.V.row(next) = box_mesh.V.row(i);
      f.push_back(next++);
    }
    split.F.push_back(f);
  }
  Mesh open = split;
  EXPECT_NE(error_of([&] { validate_cage(open); }).find("cage is not closed"), std::string::npos);
  const std::vector<int> kept = weld_coincident_vertices(split);
  ASSERT_EQ(split.V.rows(), 8);
  ASSERT_EQ(kept.size(), 8u);
  for (size_t k = 0; k < kept.size(); ++k) EXPECT_EQ(split.V.row(static_cast<Eigen::Index>(k)), open.V.row(kept[k]));
  EXPECT_NEAR(validate_cage(split).volume, 24.0, 1e-12);
}
