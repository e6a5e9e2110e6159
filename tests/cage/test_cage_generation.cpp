// Automatic cages (core/geometry/cage_generation): every guarantee on every awkward test shape and the
// bundled assets, checked here with separate code paths (winding numbers, the binder's own outside
// count, manifold and intersection checks); symmetry; the smallest-count message; bad input; the
// geometric pieces (triangle intersection, convex hull volume, offset surface); and the CLI.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "assets/generator/cage_test_shapes.h"
#include "core/base/error.h"
#include "core/coordinates/cage_binding.h"
#include "core/geometry/cage_generation.h"
#include "core/geometry/cage_validation.h"
#include "core/geometry/closest_point.h"
#include "core/geometry/convex_hull.h"
#include "core/geometry/mesh_checks.h"
#include "core/geometry/offset_surface.h"
#include "core/geometry/winding_number.h"
#include "core/io/obj_io.h"
#include "tests/test_util.h"

using namespace cw;
namespace fs = std::filesystem;

namespace {

std::string asset(const std::string& name) { return std::string(CAGEWARP_SOURCE_DIR) + "/assets/" + name; }

Eigen::MatrixXi triangles_of(const Mesh& cage) { return triangulate(cage.F); }

// Every guarantee of the issue, each through its own check.
void expect_valid_cage(const Mesh& mesh, const Mesh& cage, const CageGenerationReport& report, int max_triangles,
                       const std::string& name) {
  SCOPED_TRACE(name);
  const Eigen::MatrixXi T = triangles_of(cage);
  EXPECT_LE(T.rows(), max_triangles);
  EXPECT_EQ(report.triangles, T.rows());
  // 1. closed, oriented, outward, no degenerate faces
  EXPECT_EQ(closed_manifold_problem(cage.V, T), "");
  EXPECT_GT(signed_volume(cage.V, T), 0);
  const double diag = bbox_diagonal(cage.V);
  for (Eigen::Index t = 0; t < T.rows(); ++t) {
    const Eigen::Vector3d a = cage.V.row(T(t, 0)), b = cage.V.row(T(t, 1)), c = cage.V.row(T(t, 2));
    EXPECT_GT((b - a).cross(c - a).norm(), 1e-12 * diag * diag) << "face " << t;
  }
  // 2. no self-intersections
  EXPECT_EQ(self_intersections(cage.V, T), 0);
  // 3. encloses every vertex with the clearance; the binder agrees
  const Eigen::VectorXd w = winding_number(cage.V, T, mesh.V);
  EXPECT_GT(w.minCoeff(), 0.5);
  double nearest = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i)
    for (Eigen::Index t = 0; t < T.rows(); ++t)
      nearest = std::min(nearest, point_triangle_distance(mesh.V.row(i).transpose(), cage.V.row(T(t, 0)).transpose(),
                                                          cage.V.row(T(t, 1)).transpose(), cage.V.row(T(t, 2)).transpose()));
  EXPECT_GE(nearest, report.requested_clearance * (1 - 1e-9));
  EXPECT_NEAR(nearest, report.clearance, 1e-9 * diag);
  Mesh checked = cage;
  const CageReport validation = validate_cage(checked);
  EXPECT_FALSE(validation.flipped);
  EXPECT_NEAR(validation.volume, report.volume, 1e-9 * validation.volume);
  const CageBinding binding = bind_cage(mesh.V, cage, CoordMethod::MeanValue);
  EXPECT_EQ(binding.outside_count, 0);
  // 5. tight: smaller than the mesh's bounding box grown by the clearance and 1% of the diagonal
  const Eigen::Vector3d size = bbox_max(mesh.V) - bbox_min(mesh.V);
  const Eigen::Vector3d padded = size.array() + 2 * (report.requested_clearance + 0.01 * report.diagonal);
  EXPECT_LT(report.volume, padded.prod());
  std::printf("[cage] %-24s %5lld mesh vertices: %3d triangles, volume ratio %.3f (vs %s), clearance %.4f diag, "
              "symmetry %d, %.2f s\n",
              name.c_str(), (long long)mesh.V.rows(), report.triangles, report.volume_ratio,
              report.reference_is_hull ? "hull" : "mesh", report.clearance / report.diagonal, report.symmetry_axis,
              report.seconds);
}

}  // namespace

// One test per shape, so they run in parallel and each stays well inside the time limit under ASan.
class EveryTestShape : public ::testing::TestWithParam<int> {};

TEST_P(EveryTestShape, EveryGuaranteeHolds) {
  static const auto shapes = assets::cage_test_shapes();
  ASSERT_EQ(shapes.size(), 10u);
  const auto& [name, mesh] = shapes[size_t(GetParam())];
  CageGenerationReport report;
  Mesh cage;
  try {
    cage = generate_cage(mesh, {}, &report);
  } catch (const Error& e) {
    FAIL() << name << ": " << e.what();
  }
  expect_valid_cage(mesh, cage, report, 300, name);
}

INSTANTIATE_TEST_SUITE_P(CageGeneration, EveryTestShape, ::testing::Range(0, 10));

TEST(CageGeneration, BundledAssetsAreCagedTighterThanTheHandMadeCage) {
  for (const char* name : {"creature.obj", "bar.obj"}) {
    const Mesh mesh = read_obj(asset(name));
    CageGenerationReport report;
    const Mesh cage = generate_cage(mesh, {}, &report);
    expect_valid_cage(mesh, cage, report, 300, name);
  }
  // The target: at 300 triangles, no more volume than the bundled 296-triangle creature cage.
  const Mesh creature = read_obj(asset("creature.obj"));
  Mesh bundled = read_obj(asset("creature_cage.obj"));
  const double bundled_volume = validate_cage(bundled).volume;
  CageGenerationReport report;
  generate_cage(creature, {}, &report);
  EXPECT_LE(report.volume, bundled_volume);
  std::printf("[cage] creature: generated volume %.4f, bundled cage %.4f\n", report.volume, bundled_volume);
}

TEST(CageGeneration, SymmetricMeshGetsAnExactlyMirroredCage) {
  const Mesh mesh = assets::quads_and_ngons();  // symmetric about x, y and z
  EXPECT_EQ(detect_mirror_axis(mesh), 0);
  CageGenerationReport report;
  const Mesh cage = generate_cage(mesh, {}, &report);
  ASSERT_EQ(report.symmetry_axis, 0);
  const double center = 0.5 * (bbox_min(mesh.V).x() + bbox_max(mesh.V).x());
  const double tol = 1e-12 * bbox_diagonal(cage.V);
  int on_plane = 0;
  for (Eigen::Index v = 0; v < cage.V.rows(); ++v) {
    Eigen::Vector3d m = cage.V.row(v).transpose();
    m.x() = 2 * center - m.x();
    double best = std::numeric_limits<double>::infinity();
    for (Eigen::Index u = 0; u < cage.V.rows(); ++u) best = std::min(best, (Eigen::Vector3d(cage.V.row(u).transpose()) - m).norm());
    EXPECT_LE(best, tol) << "vertex " << v << " has no mirror partner";
    on_plane += cage.V(v, 0) == center;
  }
  EXPECT_GT(on_plane, 0);
  // an asymmetric mesh is not taken for a symmetric one
  EXPECT_EQ(detect_mirror_axis(assets::non_manifold_fins()), -1);
  Mesh turned = assets::quads_and_ngons();
  turned.V.col(0) += 0.3 * turned.V.col(2);  // sheared along x: only the y mirror is left
  EXPECT_EQ(detect_mirror_axis(turned), 1);
}

TEST(CageGeneration, ForcedSymmetryEnclosesTheMeshAndItsMirrorImage) {
  const Mesh mesh = assets::non_manifold_fins();
  CageGenerationOptions options;
  options.symmetry = CageSymmetry::z;
  CageGenerationReport report;
  const Mesh cage = generate_cage(mesh, options, &report);
  EXPECT_EQ(report.symmetry_axis, 2);
  Eigen::MatrixXd mirrored = mesh.V;
  const double center = 0.5 * (bbox_min(mesh.V).z() + bbox_max(mesh.V).z());
  mirrored.col(2) = (2 * center - mesh.V.col(2).array()).matrix();
  EXPECT_GT(winding_number(cage.V, triangles_of(cage), mirrored).minCoeff(), 0.5);
  EXPECT_EQ(check_cage_guarantees(mesh.V, cage, report.requested_clearance * (1 - 1e-9), 300, 2, center).problem, "");
}

TEST(CageGeneration, TooFewTrianglesNamesTheSmallestCountAndThatCountWorks) {
  Mesh mesh = assets::separate_parts();
  mesh.path = "separate_parts";
  CageGenerationOptions options;
  options.max_triangles = 12;  // three parts cannot share 12 triangles
  const std::string message = cw_test::error_of([&] { generate_cage(mesh, options); });
  std::smatch m;
  ASSERT_TRUE(std::regex_search(message, m, std::regex("the smallest has ([0-9]+)"))) << message;
  EXPECT_NE(message.find("separate_parts"), std::string::npos) << message;
  options.max_triangles = std::stoi(m[1]);
  EXPECT_GT(options.max_triangles, 12);
  CageGenerationReport report;
  const Mesh cage = generate_cage(mesh, options, &report);
  EXPECT_LE(report.triangles, options.max_triangles);
  expect_valid_cage(mesh, cage, report, options.max_triangles, "separate_parts at the smallest count");
}

TEST(CageGeneration, BadInputIsOneClearError) {
  Mesh empty;
  empty.path = "empty.obj";
  EXPECT_NE(cw_test::error_of([&] { generate_cage(empty, {}); }).find("empty.obj: the mesh is empty"), std::string::npos);
  Mesh point;
  point.path = "point.obj";
  point.V = Eigen::RowVector3d(1, 2, 3);
  EXPECT_NE(cw_test::error_of([&] { generate_cage(point, {}); }).find("point.obj: the mesh is degenerate"), std::string::npos);
  Mesh same = point;
  same.V = Eigen::MatrixXd::Ones(3, 3);
  same.F = {{0, 1, 2}};
  EXPECT_NE(cw_test::error_of([&] { generate_cage(same, {}); }).find("degenerate"), std::string::npos);
  Mesh nan = assets::tiny();
  nan.path = "nan.obj";
  nan.V(3, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(cw_test::error_of([&] { generate_cage(nan, {}); }).find("nan.obj"), std::string::npos);
  CageGenerationOptions few;
  few.max_triangles = 3;
  EXPECT_NE(cw_test::error_of([&] { generate_cage(assets::tiny(), few); }).find("at least 4 triangles"), std::string::npos);
  CageGenerationOptions far;
  far.offset = 2.0;
  EXPECT_NE(cw_test::error_of([&] { generate_cage(assets::tiny(), far); }).find("offset"), std::string::npos);
}

TEST(CageGeneration, ProgressReportsStagesAndCancelStops) {
  std::vector<std::string> stages;
  CageGenerationOptions options;
  options.progress = [&](const std::string& stage, double) {
    if (stages.empty() || stages.back() != stage) stages.push_back(stage);
    return true;
  };
  generate_cage(assets::quads_and_ngons(), options);
  EXPECT_EQ(stages, (std::vector<std::string>{"sampling", "offset surface", "tightening", "simplifying", "checking"}));
  options.progress = [](const std::string& stage, double) { return stage != "simplifying"; };
  EXPECT_NE(cw_test::error_of([&] { generate_cage(assets::quads_and_ngons(), options); }).find("cancelled"),
            std::string::npos);
}

TEST(MeshChecks, TrianglePairsIntersectOnlyWhereTheyReallyMeet) {
  using V3 = Eigen::Vector3d;
  const V3 A[3] = {V3(0, 0, 0), V3(1, 0, 0), V3(0, 1, 0)};
  const int ia[3] = {0, 1, 2};
  const V3 crossing[3] = {V3(0.2, 0.2, -1), V3(0.3, 0.2, 1), V3(0.2, 0.3, 1)};
  const V3 apart[3] = {V3(0, 0, 0.1), V3(1, 0, 0.1), V3(0, 1, 0.1)};
  const int ib[3] = {3, 4, 5};
  EXPECT_TRUE(triangles_intersect(A, ia, crossing, ib, 1e-12));
  EXPECT_FALSE(triangles_intersect(A, ia, apart, ib, 1e-12));
  EXPECT_TRUE(triangles_intersect(A, ia, apart, ib, 0.2));  // closer than eps counts as touching
  // sharing corner 0: a fan neighbour is fine, one running back inside the face in its plane is not
  const V3 fan[3] = {V3(0, 0, 0), V3(0, -1, 0), V3(1, -1, 0.3)};
  const int i_fan[3] = {0, 6, 7};
  EXPECT_FALSE(triangles_intersect(A, ia, fan, i_fan, 1e-12));
  const V3 overlap[3] = {V3(0, 0, 0), V3(0.5, 0.2, 0), V3(0.2, 0.5, 0)};
  EXPECT_TRUE(triangles_intersect(A, ia, overlap, i_fan, 1e-12));
  const V3 pierce[3] = {V3(0, 0, 0), V3(0.3, 0.3, -1), V3(0.3, 0.3, 1)};
  EXPECT_TRUE(triangles_intersect(A, ia, pierce, i_fan, 1e-12));
  // sharing an edge: a hinge is fine, folded flat onto the face is not
  const V3 hinge[3] = {V3(1, 0, 0), V3(0, 0, 0), V3(0.5, -0.5, 0.2)};
  const V3 folded[3] = {V3(1, 0, 0), V3(0, 0, 0), V3(0.3, 0.3, 0)};
  const int i_edge[3] = {1, 0, 8};
  EXPECT_FALSE(triangles_intersect(A, ia, hinge, i_edge, 1e-12));
  EXPECT_TRUE(triangles_intersect(A, ia, folded, i_edge, 1e-12));
  // whole meshes: a closed box is clean, two boxes pushed into each other are not
  Mesh box = assets::interpenetrating_parts();
  const Eigen::MatrixXi T = triangulate(box.F);
  EXPECT_GT(self_intersections(box.V, T), 0);
  Mesh one;
  one.V = box.V.topRows(8);
  one.F.assign(box.F.begin(), box.F.begin() + 6);
  EXPECT_EQ(self_intersections(one.V, triangulate(one.F)), 0);
}

TEST(ConvexHull, VolumeOfKnownShapes) {
  Eigen::MatrixXd cube(8 + 100, 3);
  for (int k = 0; k < 8; ++k) cube.row(k) << (k & 1), (k >> 1 & 1), (k >> 2 & 1);
  cube.bottomRows(100) = (Eigen::MatrixXd::Random(100, 3).array() * 0.5 + 0.5).matrix();  // inside
  EXPECT_NEAR(convex_hull_volume(cube), 1.0, 1e-12);
  const Mesh sphere = assets::subdivided_sphere(2000);
  EXPECT_NEAR(convex_hull_volume(sphere.V), 4.0 / 3.0 * M_PI, 0.05);
  EXPECT_LT(convex_hull_volume(sphere.V), 4.0 / 3.0 * M_PI);
  EXPECT_EQ(convex_hull_volume(assets::flat_sheet().V), 0.0);
}

TEST(OffsetSurface, ClosedSurfaceAtTheOffsetDistance) {
  Eigen::MatrixXd samples(1, 3);
  samples << 0.1, 0.2, 0.3;
  OffsetSurfaceOptions o;
  o.offset = 1.0;
  o.spacing = 0.1;
  const OffsetSurface s = offset_surface(samples, o);
  EXPECT_EQ(closed_manifold_problem(s.V, s.F), "");
  EXPECT_GT(signed_volume(s.V, s.F), 0);
  for (Eigen::Index v = 0; v < s.V.rows(); ++v)
    EXPECT_NEAR((s.V.row(v) - samples.row(0)).norm(), 1.0, 0.1) << v;
  o.mirror_axis = 1;
  o.mirror_center = 0.2;
  const OffsetSurface m = offset_surface(samples, o);
  EXPECT_EQ(closed_manifold_problem(m.V, m.F), "");
  ASSERT_EQ(m.mirror_partner.size(), size_t(m.V.rows()));
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) {
    const int p = m.mirror_partner[size_t(v)];
    EXPECT_DOUBLE_EQ(m.V(p, 1), 0.4 - m.V(v, 1));
    EXPECT_EQ(m.V(p, 0), m.V(v, 0));
  }
}

TEST(CageCommand, WritesAValidCageAndRejectsBadInputWithoutClobbering) {
  const fs::path dir = cw_test::fresh_test_dir("cage_cli");
  const std::string bin = CAGEWARP_BINARY;
  const std::string out = (dir / "cage.obj").string();
  std::string err;
  auto run = [&](const std::string& args) {
    const cw_test::CommandResult r = cw_test::run_command(bin + " cage " + args);
    err = r.output;
    return r.status;
  };
  ASSERT_EQ(run(asset("bar.obj") + " -o " + out + " --faces 120 --quiet"), 0) << err;
  EXPECT_EQ(err, "");
  ASSERT_EQ(run(asset("bar.obj") + " -o " + out + " --faces 120"), 0) << err;
  const std::string summary = err;
  EXPECT_NE(summary.find("triangles"), std::string::npos) << summary;
  const Mesh cage = read_obj(out);
  EXPECT_LE(triangles_of(cage).rows(), 120);
  EXPECT_EQ(count_points_outside_cage(read_obj(asset("bar.obj")).V, cage), 0);
  const std::string before = cw_test::read_text(out);
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {asset("bar.obj") + " -o " + out + " --faces 3", "--faces"},
      {asset("bar.obj") + " -o " + out + " --faces many", "--faces: expects an integer"},
      {asset("bar.obj") + " -o " + out + " --offset x", "--offset: expects a number"},
      {asset("bar.obj") + " -o " + out + " --offset 5", "--offset"},
      {asset("bar.obj") + " -o " + out + " --symmetry w", "--symmetry"},
      {(dir / "missing.obj").string() + " -o " + out, "missing.obj"},
      {asset("bar.obj") + " -o " + (dir / "no_such_folder" / "c.obj").string(), "output folder does not exist"},
      {asset("bar.obj") + " -o " + (dir / "c.png").string(), "c.png"},
      {asset("bar.obj"), "missing -o"},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(run(c.args), 1) << c.args;
    EXPECT_NE(err.find(c.message), std::string::npos) << c.args << " -> " << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  }
  // a mesh that cannot be caged in N triangles: exit 1, the old output untouched
  std::ofstream(dir / "empty.obj") << "# nothing\n";
  EXPECT_EQ(run((dir / "empty.obj").string() + " -o " + out), 1);
  EXPECT_EQ(cw_test::read_text(out), before);
  EXPECT_FALSE(fs::exists(dir / "c.png"));
}
