// The generator's pieces (implicit primitives, marching tetrahedra, smoothing, cage simplification,
// checks) against formulas and properties; then the bundled scenes (assets/) are what assets/README.md and the generator (assets/generator) promise:
// a >= 20k-vertex closed, manifold, outward creature; a 50-300 vertex closed, outward, self-
// intersection-free cage strictly enclosing it and following its shape; a posed copy of that cage; a
// capped bar with a box cage; scene files that name them; and make_assets reproduces them.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <sys/wait.h>

#include "assets/generator/bar_model.h"
#include "assets/generator/cage_pose.h"
#include "assets/generator/cage_simplification.h"
#include "assets/generator/creature_model.h"
#include "assets/generator/implicit_field.h"
#include "core/geometry/marching_tetrahedra.h"
#include "core/geometry/mesh_checks.h"
#include "assets/generator/smooth_onto_surface.h"
#include "core/geometry/cage_validation.h"
#include "core/base/error.h"
#include "core/geometry/mesh.h"
#include "core/io/obj_io.h"
#include "core/geometry/winding_number.h"

namespace fs = std::filesystem;
using namespace cw;

namespace {

std::string asset(const std::string& name) { return std::string(CAGEWARP_SOURCE_DIR) + "/assets/" + name; }

Eigen::MatrixXi triangles_only(const Mesh& m) {
  for (const auto& f : m.F) EXPECT_EQ(f.size(), 3u) << m.path;
  return triangulate(m.F);
}

// Closed + edge-manifold + consistently oriented: every directed edge once, and its reverse once.
void expect_closed_oriented_manifold(const Eigen::MatrixXd& V, const Eigen::MatrixXi& T, const std::string& what) {
  std::map<std::pair<int, int>, int> directed;
  for (Eigen::Index t = 0; t < T.rows(); ++t)
    for (int k = 0; k < 3; ++k) ++directed[{T(t, k), T(t, (k + 1) % 3)}];
  int repeated = 0, unmatched = 0;
  for (const auto& [edge, count] : directed) {
    repeated += count != 1;
    unmatched += !directed.count({edge.second, edge.first});
  }
  EXPECT_EQ(repeated, 0) << what << ": directed edges used more than once";
  EXPECT_EQ(unmatched, 0) << what << ": boundary or inconsistently oriented edges";
  // genus 0: V - E + F = 2 with E = (number of directed edges) / 2
  EXPECT_EQ(int(V.rows()) - int(directed.size() / 2) + int(T.rows()), 2) << what << ": Euler characteristic";
}

double volume_of(const Eigen::MatrixXd& V, const Eigen::MatrixXi& T) {
  double vol = 0;
  for (Eigen::Index t = 0; t < T.rows(); ++t)
    vol += Eigen::Vector3d(V.row(T(t, 0))).dot(Eigen::Vector3d(V.row(T(t, 1))).cross(Eigen::Vector3d(V.row(T(t, 2)))));
  return vol / 6;
}

double min_angle_degrees(const Eigen::MatrixXd& V, const Eigen::MatrixXi& T) {
  double best = 180;
  for (Eigen::Index t = 0; t < T.rows(); ++t)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = V.row(T(t, k)), u = Eigen::Vector3d(V.row(T(t, (k + 1) % 3))) - p,
                            w = Eigen::Vector3d(V.row(T(t, (k + 2) % 3))) - p;
      best = std::min(best, std::atan2(u.cross(w).norm(), u.dot(w)) * 180 / M_PI);
    }
  return best;
}

// Closest distance from p to triangle abc: the plane when the projection falls inside, else the edges.
double distance_to_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               const Eigen::Vector3d& c) {
  const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
  const Eigen::Vector3d q = p - n * n.dot(p - a);
  const bool inside = n.dot((b - a).cross(q - a)) >= 0 && n.dot((c - b).cross(q - b)) >= 0 &&
                      n.dot((a - c).cross(q - c)) >= 0;
  if (inside) return std::abs(n.dot(p - a));
  auto segment = [&](const Eigen::Vector3d& s, const Eigen::Vector3d& e) {
    const double t = std::clamp((p - s).dot(e - s) / (e - s).squaredNorm(), 0.0, 1.0);
    return (p - (s + t * (e - s))).norm();
  };
  return std::min({segment(a, b), segment(b, c), segment(c, a)});
}

// Pairs of triangles that cross (other than at shared corners): edges of one through the other.
int crossing_pairs(const Eigen::MatrixXd& V, const Eigen::MatrixXi& T) {
  auto edge_hits = [&](int i0, int i1, Eigen::Index t) {
    const Eigen::Vector3d p = V.row(i0), q = V.row(i1), a = V.row(T(t, 0)), b = V.row(T(t, 1)), c = V.row(T(t, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a);
    const double dp = n.dot(p - a), dq = n.dot(q - a);
    const bool shared_p = i0 == T(t, 0) || i0 == T(t, 1) || i0 == T(t, 2);
    const bool shared_q = i1 == T(t, 0) || i1 == T(t, 1) || i1 == T(t, 2);
    if (shared_p || shared_q) return false;  // touches only at the shared corner (or lies in the plane)
    if ((dp > 0) == (dq > 0) || dp == dq) return false;
    const Eigen::Vector3d x = p + (q - p) * (dp / (dp - dq));
    return n.dot((b - a).cross(x - a)) >= 0 && n.dot((c - b).cross(x - b)) >= 0 && n.dot((a - c).cross(x - c)) >= 0;
  };
  int count = 0;
  for (Eigen::Index s = 0; s < T.rows(); ++s)
    for (Eigen::Index t = s + 1; t < T.rows(); ++t) {
      bool hit = false;
      for (int k = 0; k < 3 && !hit; ++k)
        hit = edge_hits(T(s, k), T(s, (k + 1) % 3), t) || edge_hits(T(t, k), T(t, (k + 1) % 3), s);
      count += hit;
    }
  return count;
}

class Assets : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    creature = new Mesh(read_obj(asset("creature.obj")));
    cage = new Mesh(read_obj(asset("creature_cage.obj")));
    posed = new Mesh(read_obj(asset("creature_cage_posed.obj")));
  }
  static void TearDownTestSuite() {
    delete creature;
    delete cage;
    delete posed;
  }
  static Mesh* creature;
  static Mesh* cage;
  static Mesh* posed;
};
Mesh* Assets::creature = nullptr;
Mesh* Assets::cage = nullptr;
Mesh* Assets::posed = nullptr;

}  // namespace

TEST_F(Assets, CreatureIsALargeClosedOutwardTriangleMesh) {
  EXPECT_GE(creature->num_vertices(), 20000);
  EXPECT_LE(creature->num_vertices(), 40000);
  EXPECT_LT(fs::file_size(asset("creature.obj")), 3u * 1024 * 1024);
  const Eigen::MatrixXi T = triangles_only(*creature);
  expect_closed_oriented_manifold(creature->V, T, "creature");
  const double volume = volume_of(creature->V, T);
  EXPECT_GT(volume, 0.5);  // outward, and a body, not a sliver (the model is about 3.1 units long)
  // feet on the ground, y up, facing +z
  EXPECT_NEAR(creature->V.col(1).minCoeff(), 0.0, 0.03);
  EXPECT_GT(creature->V.col(2).maxCoeff(), 1.3);
  EXPECT_LT(creature->V.col(2).minCoeff(), -1.3);
  // the stored normals are unit, per vertex, and agree with the geometry's area-weighted normals
  ASSERT_EQ(creature->N.rows(), creature->V.rows());
  ASSERT_EQ(creature->FN.size(), creature->F.size());
  const Eigen::MatrixXd geometric = vertex_normals(creature->V, T);
  int disagree = 0;
  for (size_t f = 0; f < creature->F.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(creature->FN[f][k], creature->F[f][k]);
      const int v = creature->F[f][k];
      EXPECT_NEAR(creature->N.row(v).norm(), 1.0, 3e-3);
      disagree += creature->N.row(v).dot(geometric.row(v)) < 0.99;
    }
  EXPECT_EQ(disagree, 0);
  EXPECT_GT(min_angle_degrees(creature->V, T), 5.0);
}

TEST_F(Assets, CageIsACoarseClosedOutwardCleanMesh) {
  EXPECT_GE(cage->num_vertices(), 50);
  EXPECT_LE(cage->num_vertices(), 300);
  const Eigen::MatrixXi T = triangles_only(*cage);
  expect_closed_oriented_manifold(cage->V, T, "cage");
  EXPECT_GT(volume_of(cage->V, T), 0);
  EXPECT_GT(min_angle_degrees(cage->V, T), 5.0);  // no degenerate or needle triangles
  EXPECT_EQ(crossing_pairs(cage->V, T), 0);
  Mesh copy = *cage;
  const CageReport report = validate_cage(copy);
  EXPECT_FALSE(report.flipped);
  EXPECT_TRUE(report.warnings.empty());
}

TEST_F(Assets, CageStrictlyEnclosesEveryCreatureVertex) {
  const Eigen::MatrixXi T = triangulate(cage->F);
  const Eigen::VectorXd w = winding_number(cage->V, T, creature->V);
  EXPECT_GT(w.minCoeff(), 0.999);
  EXPECT_LT(w.maxCoeff(), 1.001);
  EXPECT_EQ(count_points_outside_cage(creature->V, *cage), 0);
  double closest = 1e9;
  for (Eigen::Index i = 0; i < creature->V.rows(); i += 3)
    for (Eigen::Index t = 0; t < T.rows(); ++t)
      closest = std::min(closest, distance_to_triangle(creature->V.row(i).transpose(), cage->V.row(T(t, 0)).transpose(),
                                                          cage->V.row(T(t, 1)).transpose(), cage->V.row(T(t, 2)).transpose()));
  EXPECT_GT(closest, 0.01);  // a margin, not a touch
}

TEST_F(Assets, CageFollowsTheShape) {
  const double creature_volume = volume_of(creature->V, triangulate(creature->F));
  const double cage_volume = volume_of(cage->V, triangulate(cage->F));
  const Eigen::Vector3d extent = bbox_max(creature->V) - bbox_min(creature->V);
  // far tighter than the bounding box (which is ~8x the creature's volume)
  EXPECT_LT(cage_volume, 2.5 * creature_volume);
  EXPECT_GT(extent.prod(), 5 * creature_volume);
  // every leg, the head and the tail get their own cage vertices
  auto count_near = [&](const Eigen::Vector3d& c, double r) {
    int n = 0;
    for (Eigen::Index i = 0; i < cage->V.rows(); ++i) n += (cage->V.row(i).transpose() - c).norm() < r;
    return n;
  };
  for (double x : {0.28, -0.28})
    for (double z : {0.48, -0.5}) EXPECT_GE(count_near({x, 0.2, z}, 0.3), 4) << "leg at x=" << x << " z=" << z;
  EXPECT_GE(count_near({0.0, 1.62, 1.1}, 0.45), 6) << "head";
  EXPECT_GE(count_near({0.0, 1.3, -1.45}, 0.35), 4) << "tail";
}

TEST_F(Assets, PosedCageIsTheSameCageMoved) {
  ASSERT_EQ(posed->num_vertices(), cage->num_vertices());
  ASSERT_EQ(posed->F, cage->F);
  const Eigen::VectorXd moved = (posed->V - cage->V).rowwise().norm();
  EXPECT_GT(moved.maxCoeff(), 0.2);  // a visible pose
  int still = 0;
  for (Eigen::Index i = 0; i < moved.size(); ++i) still += moved[i] < 1e-9;
  EXPECT_GT(still, cage->num_vertices() / 4);  // ...of some parts, the body stays put
  const Eigen::MatrixXi T = triangulate(posed->F);
  expect_closed_oriented_manifold(posed->V, T, "posed cage");
  EXPECT_EQ(crossing_pairs(posed->V, T), 0);
  const double rest_volume = volume_of(cage->V, T), posed_volume = volume_of(posed->V, T);
  EXPECT_NEAR(posed_volume / rest_volume, 1.0, 0.15);  // rotations of parts: volume roughly kept
}

TEST(BarAssets, BarIsACappedCylinderInsideItsBoxCage) {
  const Mesh bar = read_obj(asset("bar.obj"));
  EXPECT_GE(bar.num_vertices(), 5000);
  EXPECT_LE(bar.num_vertices(), 10000);
  const Eigen::MatrixXi T = triangles_only(bar);
  expect_closed_oriented_manifold(bar.V, T, "bar");
  // radius 0.25, z in [-1, 1]: the volume of the inscribed 64-gon prism, pi r^2 L sin(2 pi/64) / (2 pi/64)
  const double r = 0.25, L = 2.0, polygon = std::sin(2 * M_PI / 64) / (2 * M_PI / 64);
  EXPECT_NEAR(volume_of(bar.V, T), M_PI * r * r * L * polygon, 1e-3);
  EXPECT_NEAR(bar.V.col(2).minCoeff(), -1.0, 1e-6);
  EXPECT_NEAR(bar.V.col(2).maxCoeff(), 1.0, 1e-6);
  for (Eigen::Index i = 0; i < bar.V.rows(); ++i) EXPECT_LE(bar.V.row(i).head<2>().norm(), r + 1e-5);
  ASSERT_EQ(bar.FN.size(), bar.F.size());  // split normals: smooth side, flat caps

  const Mesh box = read_obj(asset("bar_cage.obj"));
  EXPECT_EQ(box.num_vertices(), 3 * 3 * 9 - 1 * 1 * 7);  // 2 x 2 x 8 cells, surface lattice points
  EXPECT_EQ(box.num_faces(), 2 * (2 * 2 + 2 * 8 + 2 * 8));
  for (const auto& f : box.F) EXPECT_EQ(f.size(), 4u);
  const Eigen::MatrixXi BT = triangulate(box.F);
  expect_closed_oriented_manifold(box.V, BT, "bar cage");
  EXPECT_NEAR(volume_of(box.V, BT), 0.7 * 0.7 * 2.2, 1e-9);
  EXPECT_EQ(count_points_outside_cage(bar.V, box), 0);
}

TEST(SceneAssets, ScenesNameTheirFiles) {
  for (const std::string scene : {"default_scene.json", "bar_scene.json"}) {
    std::ifstream in(asset(scene));
    ASSERT_TRUE(in) << scene;
    const nlohmann::json j = nlohmann::json::parse(in);
    for (const char* key : {"mesh", "cage"}) {
      ASSERT_TRUE(j.contains(key) && j[key].is_string()) << scene << " " << key;
      EXPECT_TRUE(fs::exists(asset(j[key].get<std::string>()))) << scene << " " << key;
    }
    EXPECT_EQ(j.value("coords", ""), "mvc");
  }
  std::ifstream in(asset("default_scene.json"));
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j.value("mesh", ""), "creature.obj");
  EXPECT_EQ(j.value("cage", ""), "creature_cage.obj");
  EXPECT_EQ(j.value("pose", ""), "creature_cage_posed.obj");
}

// The committed files are the generator's output (up to the last printed digit).
TEST(GeneratedAssets, MakeAssetsReproducesTheCommittedFiles) {
#ifndef CAGEWARP_MAKE_ASSETS
  GTEST_SKIP() << "make_assets is not part of this build";
#else
  const std::string tool = CAGEWARP_MAKE_ASSETS;
  const fs::path out = fs::path(CAGEWARP_BUILD_DIR) / "test_assets_output";
  fs::remove_all(out);
  const std::string command = "\"" + tool + "\" \"" + out.string() + "\" > \"" + out.string() + ".log\" 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << "see " << out.string() << ".log";
  for (const std::string name : {"creature.obj", "creature_cage.obj", "creature_cage_posed.obj", "bar.obj", "bar_cage.obj"}) {
    const Mesh committed = read_obj(asset(name)), generated = read_obj((out / name).string());
    ASSERT_EQ(committed.num_vertices(), generated.num_vertices()) << name;
    EXPECT_EQ(committed.F, generated.F) << name;
    EXPECT_LT((committed.V - generated.V).cwiseAbs().maxCoeff(), 2e-4) << name;
  }
  for (const std::string name : {"default_scene.json", "bar_scene.json"})
    EXPECT_EQ(read_file_bytes(asset(name)), read_file_bytes((out / name).string())) << name;
  fs::remove_all(out);
  fs::remove(out.string() + ".log");
#endif
}

// ---------------------------------------------------------------------------------------------
// Generator pieces
namespace ga = cw::assets;

TEST(ImplicitField, SmoothMinIsMinAwayFromTheBlendAndDipsByKOver4OnIt) {
  EXPECT_DOUBLE_EQ(ga::smooth_min(0.3, 0.7, 0.0), 0.3);
  EXPECT_DOUBLE_EQ(ga::smooth_min(0.3, 0.7, 0.2), 0.3);        // |a - b| >= k: exact min
  EXPECT_DOUBLE_EQ(ga::smooth_min(0.5, 0.5, 0.2), 0.5 - 0.05);  // h = 1: min - k/4
  // h = (k - |a-b|)/k = 0.5: min - h^2 k / 4
  EXPECT_NEAR(ga::smooth_min(0.4, 0.5, 0.2), 0.4 - 0.25 * 0.2 / 4, 1e-15);
  EXPECT_LE(ga::smooth_min(0.41, 0.4, 0.3), 0.4);
}

TEST(ImplicitField, PrimitiveDistancesMatchTheirSurfaces) {
  const ga::Ellipsoid e{{1, 2, 3}, {0.5, 0.3, 0.2}};
  // the estimate is exact along the axes and zero on the surface
  EXPECT_NEAR(e.distance({1 + 0.8, 2, 3}), 0.3, 1e-12);
  EXPECT_NEAR(e.distance({1, 2 - 0.3, 3}), 0.0, 1e-12);
  EXPECT_NEAR(e.distance({1, 2, 3 + 0.1}), -0.1, 1e-12);
  const Eigen::Vector3d on(0.5 * std::cos(0.7), 0.3 * std::sin(0.7), 0.0);
  EXPECT_NEAR(e.distance(Eigen::Vector3d(1, 2, 3) + on), 0.0, 1e-12);
  EXPECT_LT(e.distance({1, 2, 3}), 0);

  const ga::TaperedCapsule c{{0, 0, 0}, {0, 0, 2}, 0.4, 0.2};
  EXPECT_NEAR(c.distance({1.0, 0, 1.0}), 1.0 - 0.3, 1e-12);   // radius halfway: 0.3
  EXPECT_NEAR(c.distance({0, 0, -1.0}), 1.0 - 0.4, 1e-12);    // beyond the end: sphere cap
  EXPECT_NEAR(c.distance({0, 0.1, 2.0}), 0.1 - 0.2, 1e-12);

  ga::ImplicitField f;
  f.add(e, 0.0);
  f.set_offset(0.1);  // inflating moves the zero set outwards by the offset
  EXPECT_NEAR(f.value({1 + 0.6, 2, 3}), 0.0, 1e-12);
  const Eigen::Vector3d p = f.project({1.9, 2.05, 3.02});
  EXPECT_NEAR(f.value(p), 0.0, 1e-7);
}

namespace {
ga::ImplicitField unit_sphere() {
  ga::ImplicitField f;
  f.add(ga::Ellipsoid{{0, 0, 0}, {1, 1, 1}}, 0.0);
  return f;
}
void sphere_mesh(double h, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  const ga::ImplicitField f = unit_sphere();
  const int n = int(std::ceil(2.6 / h)) + 1;
  cw::marching_tetrahedra([&](const Eigen::Vector3d& p) { return f.value(p); }, Eigen::Vector3d::Constant(-1.3), h,
                          Eigen::Vector3i::Constant(n), V, F);
}
}  // namespace

TEST(MarchingTetrahedra, SphereIsClosedOutwardAndConvergesToTheVolume) {
  double previous_error = 1e9;
  for (double h : {0.2, 0.1}) {
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    sphere_mesh(h, V, F);
    EXPECT_EQ(cw::closed_manifold_problem(V, F), "");
    EXPECT_EQ(cw::euler_characteristic(V, F), 2);
    std::vector<int> component;
    EXPECT_EQ(cw::face_components(F, component), 1);
    // vertices lie on grid edges where the interpolated |p| - 1 vanishes: within O(h^2) of the sphere
    const Eigen::VectorXd r = V.rowwise().norm();
    EXPECT_LT((r.array() - 1).abs().maxCoeff(), h * h);
    // a polyhedron inscribed in the sphere: a little less than 4/3 pi, converging with h
    const double error = 4.0 / 3.0 * M_PI - cw::signed_volume(V, F);
    EXPECT_GT(error, 0);
    EXPECT_LT(error, previous_error / 2);
    previous_error = error;
  }
  EXPECT_LT(previous_error, 0.02 * 4.0 / 3.0 * M_PI);
}

TEST(MarchingTetrahedra, RejectsABadGrid) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  auto f = [](const Eigen::Vector3d& p) { return p.norm() - 1; };
  EXPECT_THROW(cw::marching_tetrahedra(f, Eigen::Vector3d::Zero(), 0.1, Eigen::Vector3i(1, 5, 5), V, F), Error);
  EXPECT_THROW(cw::marching_tetrahedra(f, Eigen::Vector3d::Zero(), 0.0, Eigen::Vector3i(5, 5, 5), V, F), Error);
  auto nan_field = [](const Eigen::Vector3d&) { return std::nan(""); };
  EXPECT_THROW(cw::marching_tetrahedra(nan_field, Eigen::Vector3d::Zero(), 0.1, Eigen::Vector3i(3, 3, 3), V, F), Error);
}

TEST(SmoothOntoSurface, KeepsVerticesOnTheSurfaceAndImprovesTriangles) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  sphere_mesh(0.15, V, F);
  const double before = cw::min_triangle_angle(V, F);
  ga::smooth_onto_surface(V, F, unit_sphere(), 5);
  EXPECT_LT((V.rowwise().norm().array() - 1).abs().maxCoeff(), 1e-6);
  EXPECT_GT(cw::min_triangle_angle(V, F), before);
  EXPECT_EQ(cw::closed_manifold_problem(V, F), "");
  EXPECT_GT(cw::signed_volume(V, F), 0);
}

TEST(MeshChecks, DetectOpenFlippedAndCrossingMeshes) {
  Eigen::MatrixXd V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  Eigen::MatrixXi F(4, 3);
  F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;  // outward tetrahedron
  EXPECT_EQ(cw::closed_manifold_problem(V, F), "");
  EXPECT_NEAR(cw::signed_volume(V, F), 1.0 / 6.0, 1e-15);
  EXPECT_EQ(cw::euler_characteristic(V, F), 2);
  EXPECT_EQ(cw::self_intersections(V, F), 0);
  Eigen::MatrixXi open = F.topRows(3);
  EXPECT_NE(cw::closed_manifold_problem(V, open).find("boundary"), std::string::npos);
  Eigen::MatrixXi flipped = F;
  flipped.row(3) << 1, 3, 2;
  EXPECT_NE(cw::closed_manifold_problem(V, flipped), "");
  // two triangles piercing each other
  Eigen::MatrixXd X(6, 3);
  X << -1, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0.5, -1, 0, 0.5, 1, 0, -1, 0;
  Eigen::MatrixXi XF(2, 3);
  XF << 0, 1, 2, 3, 4, 5;
  EXPECT_EQ(cw::self_intersections(X, XF), 1);
  EXPECT_NEAR(distance_to_triangle({0.2, 0.2, 2.0}, V.row(0), V.row(1), V.row(2)), 2.0, 1e-15);
  EXPECT_NEAR(distance_to_triangle({-1, 0, 0}, V.row(0), V.row(1), V.row(2)), 1.0, 1e-15);
}

TEST(CageSimplification, CoarsensAnOffsetSphereWhileEnclosingTheShape) {
  Eigen::MatrixXd S;
  Eigen::MatrixXi SF;
  sphere_mesh(0.15, S, SF);  // the shape
  ga::ImplicitField shape = unit_sphere(), inflated = unit_sphere();
  inflated.set_offset(0.25);
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  const int n = 23;
  cw::marching_tetrahedra([&](const Eigen::Vector3d& p) { return inflated.value(p); }, Eigen::Vector3d::Constant(-1.65),
                          0.15, Eigen::Vector3i::Constant(n), V, F);
  const int dense = int(V.rows());
  ga::CageSimplificationOptions opt;
  opt.target_vertices = 40;
  opt.clearance = 0.1;
  ga::simplify_cage(V, F, shape, S, opt);
  EXPECT_LT(V.rows(), dense / 4);
  EXPECT_GE(V.rows(), 20);
  EXPECT_LE(V.rows(), 40);
  EXPECT_EQ(cw::closed_manifold_problem(V, F), "");
  EXPECT_EQ(cw::euler_characteristic(V, F), 2);
  EXPECT_EQ(cw::self_intersections(V, F), 0);
  EXPECT_GT(cw::min_triangle_angle(V, F), opt.min_angle_degrees * M_PI / 180 - 1e-9);
  const Eigen::VectorXd w = winding_number(V, F, S);
  EXPECT_GT(w.minCoeff(), 0.999);
  // every face stays outside the shape by the clearance: all cage vertices and face centres
  for (Eigen::Index t = 0; t < F.rows(); ++t) {
    const Eigen::Vector3d centre = (V.row(F(t, 0)) + V.row(F(t, 1)) + V.row(F(t, 2))).transpose() / 3;
    EXPECT_GE(centre.norm() - 1, 0.9 * opt.clearance);
  }
}

TEST(CagePose, MovesHeadTailAndOneLegButNotTheBody) {
  const ga::CreatureJoints& j = ga::creature_joints();
  Eigen::MatrixXd P(5, 3);
  P.row(0) << 0, 0.95, 0;                                   // body centre
  P.row(1) << 0, 1.62, 1.3;                                 // head
  P.row(2) << 0, 1.4, -1.5;                                 // tail
  P.row(3) = (j.ankle[0] + Eigen::Vector3d(0, -0.05, 0)).transpose();  // front-left foot
  P.row(4) = (j.ankle[1] + Eigen::Vector3d(0, -0.05, 0)).transpose();  // front-right foot
  const Eigen::MatrixXd Q = ga::pose_creature_cage(P);
  EXPECT_EQ((Q.row(0) - P.row(0)).norm(), 0.0);
  EXPECT_EQ((Q.row(4) - P.row(4)).norm(), 0.0);
  EXPECT_GT((Q.row(1) - P.row(1)).norm(), 0.15);
  EXPECT_GT(Q(1, 1), P(1, 1));  // head raised
  EXPECT_GT(Q(2, 1), P(2, 1));  // tail lifted
  EXPECT_GT(Q(3, 2), P(3, 2) + 0.2);  // foot forward
  // rigid about the joint where the weight is 1: distances to the pivot are kept
  EXPECT_NEAR((Q.row(3).transpose() - j.hip[0]).norm(), (P.row(3).transpose() - j.hip[0]).norm(), 1e-12);
}

TEST(BarModel, CountsAndBoxCageLattice) {
  const Mesh bar = ga::make_bar(0.5, 3.0, 12, 5, 3);
  EXPECT_EQ(bar.num_vertices(), 12 * 5 + 2 * (12 * 2 + 1));
  const Eigen::MatrixXi T = triangulate(bar.F);
  EXPECT_EQ(cw::closed_manifold_problem(bar.V, T), "");
  const double polygon_area = 0.5 * 12 * 0.25 * std::sin(2 * M_PI / 12);
  EXPECT_NEAR(cw::signed_volume(bar.V, T), polygon_area * 3.0, 1e-12);
  EXPECT_THROW(ga::make_bar(0.5, 3.0, 2, 5, 3), Error);

  const Mesh box = ga::make_box_cage_with_cells({0, 0, 0}, {1, 2, 3}, {1, 2, 3});
  EXPECT_EQ(box.num_vertices(), 2 * 3 * 4 - 0);  // no interior lattice points with a single x cell
  EXPECT_EQ(box.num_faces(), 2 * (1 * 2 + 2 * 3 + 1 * 3));
  const Eigen::MatrixXi BT = triangulate(box.F);
  EXPECT_EQ(cw::closed_manifold_problem(box.V, BT), "");
  EXPECT_NEAR(cw::signed_volume(box.V, BT), 6.0, 1e-12);
  EXPECT_THROW(ga::make_box_cage_with_cells({0, 0, 0}, {1, 1, 1}, {0, 1, 1}), Error);
}

#ifdef CAGEWARP_MAKE_ASSETS
TEST(GeneratedAssets, MakeAssetsReportsBadArguments) {
  const std::string tool = CAGEWARP_MAKE_ASSETS;
  EXPECT_EQ(WEXITSTATUS(std::system(("\"" + tool + "\" > /dev/null 2>&1").c_str())), 2);
  const fs::path file = fs::path(CAGEWARP_BUILD_DIR) / "test_assets_not_a_folder";
  { std::ofstream(file) << "x"; }
  const fs::path log = fs::path(CAGEWARP_BUILD_DIR) / "test_assets_bad_out.log";
  EXPECT_EQ(WEXITSTATUS(std::system(("\"" + tool + "\" \"" + file.string() + "\" 2> \"" + log.string() + "\"").c_str())), 1);
  const std::string message = read_file_bytes(log.string());
  EXPECT_NE(message.find(file.string()), std::string::npos) << message;
  fs::remove(file);
  fs::remove(log);
}
#endif
