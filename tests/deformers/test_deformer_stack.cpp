// Deformer stacks: JSON parsing and errors, sequential order, hierarchical (parent carries child),
// cage entries with relative paths, save/load round trip.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "core/deformers/deformer_stack.h"
#include "core/base/error.h"
#include "core/deformers/ffd_lattice.h"
#include "core/deformers/global_deformations.h"
#include "core/deformers/pick_and_pull.h"

using namespace cw;
namespace fs = std::filesystem;

namespace {

// A small bar along +z: (nx x ny x nz) grid of points in [-0.5,0.5]^2 x [0,4], with quad faces on
// the z = const layers (enough for ring picks).
Mesh bar() {
  Mesh m;
  const int nx = 4, ny = 4, nz = 21;
  m.V.resize(nx * ny * nz, 3);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        m.V.row((k * ny + j) * nx + i) << -0.5 + double(i) / (nx - 1), -0.5 + double(j) / (ny - 1), 4.0 * k / (nz - 1);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i) {
        const int a = (k * ny + j) * nx + i;
        m.F.push_back({a, a + 1, a + nx + 1, a + nx});
      }
  for (int k = 0; k + 1 < nz; ++k)
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = k * ny * nx + i;
      m.F.push_back({a, a + 1, a + 1 + ny * nx, a + ny * nx});
    }
  m.path = "bar";
  return m;
}

class TempDir {
 public:
  TempDir() : path_(fs::temp_directory_path() / ("cagewarp_stack_test_" + std::to_string(getpid()))) {
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string write(const std::string& name, const std::string& text) const {
    fs::create_directories((path_ / name).parent_path());
    std::ofstream(path_ / name) << text;
    return (path_ / name).string();
  }
  fs::path path() const { return path_; }

 private:
  fs::path path_;
};

std::string error_of(const std::string& json) {
  try {
    DeformerStack s = DeformerStack::parse(json, "stack.json");
    s.apply(bar());
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// Box cage [-1,1]^2 x [-1,5] as an OBJ, optionally translated.
std::string box_cage_obj(const Eigen::Vector3d& t) {
  std::string s;
  for (int c = 0; c < 8; ++c) {
    const double x = (c & 1 ? 1 : -1) + t.x(), y = (c & 2 ? 1 : -1) + t.y(), z = (c & 4 ? 5 : -1) + t.z();
    s += "v " + std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(z) + "\n";
  }
  // Outward-facing quads of the cube (vertex c = x + 2y + 4z bits, 1-based).
  s += "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
  return s;
}

}  // namespace

TEST(DeformerStack, TwistEntryMatchesTwist) {
  const Mesh m = bar();
  const DeformerStack s = DeformerStack::parse(R"({"deformers": [{"type": "twist", "axis": "z", "origin": [0,0,0], "k": 1.2, "enabled": true}]})", "s.json");
  TwistParams p;
  p.k = 1.2;
  EXPECT_LT((s.apply(m) - twist(m.V, p)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(s.size(), 1);
  EXPECT_EQ(s.type(0), "twist");
}

TEST(DeformerStack, OrderMattersAndIsHonoured) {
  const Mesh m = bar();
  const std::string tw = R"({"type": "twist", "k": 0.8})";
  const std::string be = R"({"type": "bend", "z_min": 1.0, "z_max": 3.0, "y0": -2.0, "rate": 0.5})";
  DeformerStack tb = DeformerStack::parse(R"({"deformers": [)" + tw + "," + be + "]}", "s.json");
  DeformerStack bt = DeformerStack::parse(R"({"deformers": [)" + be + "," + tw + "]}", "s.json");
  TwistParams t;
  t.k = 0.8;
  BendParams b;
  b.z_min = 1;
  b.z_max = 3;
  b.y0 = -2;
  b.rate = 0.5;
  const Eigen::MatrixXd twist_then_bend = bend(twist(m.V, t), b), bend_then_twist = twist(bend(m.V, b), t);
  EXPECT_GT((twist_then_bend - bend_then_twist).cwiseAbs().maxCoeff(), 0.1);
  EXPECT_LT((tb.apply(m) - twist_then_bend).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((bt.apply(m) - bend_then_twist).cwiseAbs().maxCoeff(), 1e-12);
  // Reordering and disabling (copies are independent).
  DeformerStack moved = tb;
  moved.move(0, 1);
  EXPECT_EQ(moved.type(0), "bend");
  EXPECT_EQ(tb.type(0), "twist");
  EXPECT_LT((moved.apply(m) - bend_then_twist).cwiseAbs().maxCoeff(), 1e-12);
  moved.set_enabled(0, false);
  EXPECT_FALSE(moved.enabled(0));
  EXPECT_LT((moved.apply(m) - twist(m.V, t)).cwiseAbs().maxCoeff(), 1e-12);
  moved.remove(1);
  EXPECT_EQ(moved.size(), 1);
}

TEST(DeformerStack, LatticeEntryWithPosedPoints) {
  const Mesh m = bar();
  // A 2x2x3 trilinear lattice fitted to the mesh; posed = rest sheared in x by 0.25 z.
  const Lattice L = fit_lattice(m.V, {2, 2, 3}, LatticeInterpolation::Trilinear, 0.01);
  Eigen::MatrixXd P = L.rest_points();
  P.col(0) += 0.25 * P.col(2);
  std::string pts;
  for (int i = 0; i < P.rows(); ++i)
    pts += std::string(i ? "," : "") + "[" + std::to_string(P(i, 0)) + "," + std::to_string(P(i, 1)) + "," + std::to_string(P(i, 2)) + "]";
  const DeformerStack s = DeformerStack::parse(
      R"({"deformers": [{"type": "lattice", "dims": [2,2,3], "interpolation": "trilinear", "fit": "mesh", "points": [)" + pts + "]}]}",
      "s.json");
  Eigen::MatrixXd expected = m.V;
  expected.col(0) += 0.25 * m.V.col(2);
  EXPECT_LT((s.apply(m) - expected).cwiseAbs().maxCoeff(), 1e-5);  // points were printed with 6 decimals
}

TEST(DeformerStack, HierarchicalParentCarriesChildAndMesh) {
  const Mesh m = bar();
  // Parent: 3x3x3 Bernstein box lattice around everything; child: 2x2x4 trilinear lattice fitted to the mesh.
  const std::string child = R"({"type": "lattice", "dims": [2,2,4], "interpolation": "trilinear"})";
  auto stack_with_parent_points = [&](const Eigen::MatrixXd& P) {
    std::string pts;
    for (int i = 0; i < P.rows(); ++i)
      pts += std::string(i ? "," : "") + "[" + std::to_string(P(i, 0)) + "," + std::to_string(P(i, 1)) + "," + std::to_string(P(i, 2)) + "]";
    return DeformerStack::parse(R"({"deformers": [{"type": "lattice", "dims": [3,3,3], "interpolation": "bernstein",
        "fit": "box", "origin": [-2,-2,-1], "size": [4,4,6], "points": [)" + pts + "], \"children\": [" + child + "]}]}",
                                "s.json");
  };
  Lattice parent;
  parent.dims = {3, 3, 3};
  parent.interpolation = LatticeInterpolation::Bernstein;
  parent.origin = Eigen::Vector3d(-2, -2, -1);
  parent.size = Eigen::Vector3d(4, 4, 6);
  const Eigen::MatrixXd rest = parent.rest_points();
  // At rest the hierarchy is the identity.
  EXPECT_LT((stack_with_parent_points(rest).apply(m) - m.V).cwiseAbs().maxCoeff(), 1e-9);
  // Translating the whole parent carries child and mesh along.
  Eigen::MatrixXd moved = rest;
  moved.rowwise() += Eigen::RowVector3d(0.5, -0.25, 1.0);
  const Eigen::MatrixXd translated = m.V.rowwise() + Eigen::RowVector3d(0.5, -0.25, 1.0);
  EXPECT_LT((stack_with_parent_points(moved).apply(m) - translated).cwiseAbs().maxCoeff(), 1e-6);
  // A non-affine parent move: the child's points are the parent's image of the child rest points,
  // and the mesh is the child's deformation with those points.
  Eigen::MatrixXd bent = rest;
  bent.row(parent.index(2, 2, 2)) += Eigen::RowVector3d(1.0, 0.5, 0.5);
  const Lattice child_lattice = fit_lattice(m.V, {2, 2, 4}, LatticeInterpolation::Trilinear, 0.01);
  LatticeBindOptions opt;
  opt.build_weight_matrix = false;
  const Eigen::MatrixXd child_points = bind_lattice(child_lattice.rest_points(), parent, opt).deform(bent);
  EXPECT_GT((child_points - child_lattice.rest_points()).cwiseAbs().maxCoeff(), 0.01);  // the child's controls moved
  const Eigen::MatrixXd expected = bind_lattice(m.V, child_lattice, opt).deform(child_points);
  const Eigen::MatrixXd got = stack_with_parent_points(bent).apply(m);
  EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_GT((got - m.V).cwiseAbs().maxCoeff(), 0.01);  // and the mesh moved with them
}

TEST(DeformerStack, CageEntriesResolveRelativePathsAndCanBeChildren) {
  TempDir dir;
  dir.write("cages/box.obj", box_cage_obj(Eigen::Vector3d::Zero()));
  dir.write("cages/box_moved.obj", box_cage_obj(Eigen::Vector3d(0.3, 0, 0)));
  const std::string path = dir.write("stack.json", R"({"deformers": [
      {"type": "cage", "cage": "cages/box.obj", "pose": "cages/box_moved.obj", "coords": "mvc"}]})");
  const Mesh m = bar();
  const DeformerStack s = DeformerStack::load(path);
  Eigen::MatrixXd expected = m.V;
  expected.col(0).array() += 0.3;
  EXPECT_LT((s.apply(m) - expected).cwiseAbs().maxCoeff(), 1e-6);
  // Cage as the child of a lattice: translating the parent lattice carries the cage and the mesh.
  const std::string child_path = dir.write("nested.json", R"({"deformers": [
      {"type": "lattice", "dims": [2,2,2], "fit": "box", "origin": [-3,-3,-3], "size": [6,6,10],
       "points": [[-2,-3,-3],[-2,-3,7],[-2,3,-3],[-2,3,7],[4,-3,-3],[4,-3,7],[4,3,-3],[4,3,7]],
       "children": [{"type": "cage", "cage": "cages/box.obj"}]}]})");
  Eigen::MatrixXd shifted = m.V;
  shifted.col(0).array() += 1.0;
  EXPECT_LT((DeformerStack::load(child_path).apply(m) - shifted).cwiseAbs().maxCoeff(), 1e-6);
  // Save next to another folder and load again: paths stay valid, result unchanged.
  fs::create_directories(dir.path() / "elsewhere");
  const std::string saved = (dir.path() / "elsewhere" / "copy.json").string();
  s.save(saved);
  EXPECT_NE(std::ifstream(saved).peek(), EOF);
  EXPECT_LT((DeformerStack::load(saved).apply(m) - s.apply(m)).cwiseAbs().maxCoeff(), 1e-12);
  // A missing cage file names the file.
  const std::string missing = dir.write("missing.json", R"({"deformers": [{"type": "cage", "cage": "nope.obj"}]})");
  try {
    DeformerStack::load(missing);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("nope.obj"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("deformer 1 ('cage')"), std::string::npos) << e.what();
  }
}

TEST(DeformerStack, PickAndPolylineEntries) {
  const Mesh m = bar();
  const DeformerStack s = DeformerStack::parse(
      R"({"deformers": [{"type": "pick", "vertex": 5, "n": 2, "k": 1, "delta": [0, 0.1, 0]}]})", "s.json");
  const Eigen::MatrixXd D = s.apply(m);
  const PickBinding b = bind_pick(vertex_adjacency(m.num_vertices(), m.F), m.V, Pick{5, 2, 1.0, PickMode::Rings, 0, Eigen::Vector3d(0, 0.1, 0)});
  Eigen::MatrixXd expected = m.V;
  for (size_t j = 0; j < b.vertices.size(); ++j) expected(b.vertices[j], 1) += 0.1 * b.weights[j];
  EXPECT_LT((D - expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(D(5, 1) - m.V(5, 1), 0.1, 1e-12);
  // Polyline moved rigidly -> mesh moved rigidly.
  const DeformerStack p = DeformerStack::parse(
      R"({"deformers": [{"type": "polyline", "rest": [[0,0,0],[0,0,2],[0,0,4]], "posed": [[1,0,0],[1,0,2],[1,0,4]]}]})", "s.json");
  Eigen::MatrixXd shifted = m.V;
  shifted.col(0).array() += 1;
  EXPECT_LT((p.apply(m) - shifted).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(DeformerStack, BadStacksGiveClearErrors) {
  const std::string ok = R"({"type": "twist", "k": 1})";
  EXPECT_EQ(error_of(R"({"deformers": [)" + ok + "," + ok + R"(, {"type": "twsit", "k": 1}]})"),
            "stack.json: deformer 3 ('twsit'): unknown type");
  EXPECT_NE(error_of(R"({"deformers": [{"type": "twist"}]})").find("deformer 1 ('twist'): missing field 'k'"), std::string::npos);
  EXPECT_NE(error_of(R"({"deformers": [{"type": "twist", "k": "fast"}]})").find("must be a number"), std::string::npos);
  EXPECT_NE(error_of(R"({"deformers": [{"type": "twist", "k": 1e999}]})").find("stack.json"), std::string::npos);
  EXPECT_NE(error_of(R"({"deformers": [{"type": "twist", "k": 1, "kk": 2}]})").find("unknown field 'kk'"), std::string::npos);
  EXPECT_NE(error_of(R"({"deformers": [{"type": "twist", "k": 1, "axis": "w"}]})").find("unknown axis"), std::string::npos);
  EXPECT_NE(error_of(R"({"deformers": [{"type": "bend", "z_min": 2, "z_max": 1}]})").find("z_min"), std::string::npos);
  EXPECT_NE(error_of(R"({"deformers": [{"type": "taper", "z_min": 2, "z_max": 2}]})").find("z_min"), std::string::npos);
  EXPECT_NE(error_of(R"({"deformers": [{"type": "lattice", "dims": [1,3,3]}]})").find("at least 2"), std::string::npos);
  EXPECT_NE(error_of(R"({"deformers": [{"type": "lattice", "dims": [2,2,2], "points": [[0,0,0]]}]})").find("dims need 8"), std::string::npos);
  EXPECT_NE(error_of(R"({"deformers": [{"type": "lattice", "dims": [2,2,2], "interpolation": "cubic"}]})").find("interpolation"), std::string::npos);
  EXPECT_NE(error_of(R"({"deformers": [{"type": "pick", "vertex": 100000, "delta": [0,0,1]}]})").find("out of range"), std::string::npos);
  EXPECT_NE(error_of(R"({"deformers": [{"type": "polyline", "rest": [[0,0,0],[0,0,1]], "posed": [[0,0,0]]}]})").find("'posed'"), std::string::npos);
  EXPECT_NE(error_of(R"({"deformers": [{"type": "twist", "k": 1, "children": []}]})").find("children"), std::string::npos);
  EXPECT_NE(error_of(R"({"deformers": [{"type": "lattice", "dims": [2,2,2], "children": [{"type": "twist", "k": 1}]}]})")
                .find("child 1 ('twist')"), std::string::npos);
  EXPECT_NE(error_of("{\"deformers\": [").find("malformed JSON"), std::string::npos);
  EXPECT_NE(error_of(R"({"stack": []})").find("\"deformers\" array"), std::string::npos);
  EXPECT_NE(error_of(R"({"deformers": [42]})").find("deformer 1 ('?'): must be a JSON object"), std::string::npos);
  EXPECT_THROW(DeformerStack::load("/nonexistent/stack.json"), Error);
}

// Bindings are reused between applications of re-parsed stacks (the editor's edit loop); a reused
// binding must give what a fresh bind gives, and any change the binding depends on must re-bind:
// the input positions, the entry's rest fields, the cage file's contents, the mesh faces.
TEST(DeformerStack, ReusedBindingsFollowEveryChangeTheyDependOn) {
  TempDir dir;
  const std::string cage = dir.write("box.obj", box_cage_obj(Eigen::Vector3d::Zero()));
  dir.write("moved.obj", box_cage_obj(Eigen::Vector3d(0.3, 0, 0)));
  const std::string stack_text = R"({"deformers": [{"type": "cage", "cage": "box.obj", "pose": "moved.obj"}]})";
  const std::string stack_path = (dir.path() / "s.json").string();
  const Mesh m = bar();
  Eigen::MatrixXd shifted = m.V;
  shifted.col(0).array() += 0.3;
  EXPECT_LT((DeformerStack::parse(stack_text, stack_path).apply(m) - shifted).cwiseAbs().maxCoeff(), 1e-6);
  // Other input positions (same count): the mesh scaled in x maps to itself scaled, then shifted.
  Eigen::MatrixXd scaled = m.V;
  scaled.col(0) *= 0.5;
  Eigen::MatrixXd expected = scaled;
  expected.col(0).array() += 0.3;
  EXPECT_LT((DeformerStack::parse(stack_text, stack_path).apply(scaled, m.F) - expected).cwiseAbs().maxCoeff(), 1e-6);
  // The rest cage file rewritten under the same name (now centred at x = -0.3, posed still at +0.3):
  // the mesh moves by 0.6.
  dir.write("box.obj", box_cage_obj(Eigen::Vector3d(-0.3, 0, 0)));
  Eigen::MatrixXd twice = m.V;
  twice.col(0).array() += 0.6;
  EXPECT_LT((DeformerStack::parse(stack_text, stack_path).apply(m) - twice).cwiseAbs().maxCoeff(), 1e-6);
  (void)cage;

  // Pick entries: the delta is the pose (reused), n is a rest field (re-bound), and so are the faces.
  auto pick = [&](int n, double dy) {
    return DeformerStack::parse(R"({"deformers": [{"type": "pick", "vertex": 5, "n": )" + std::to_string(n) +
                                    R"(, "k": 1, "delta": [0, )" + std::to_string(dy) + ", 0]}]}",
                                "s.json");
  };
  auto fresh_pick = [&](const Polygons& F, int n, double dy) {
    const PickBinding b = bind_pick(vertex_adjacency(m.num_vertices(), F), m.V, Pick{5, n, 1.0, PickMode::Rings, 0, Eigen::Vector3d(0, dy, 0)});
    Eigen::MatrixXd Y = m.V;
    for (size_t j = 0; j < b.vertices.size(); ++j) Y(b.vertices[j], 1) += dy * b.weights[j];
    return Y;
  };
  for (int n : {1, 3, 1})
    for (double dy : {0.1, 0.25})
      EXPECT_LT((pick(n, dy).apply(m) - fresh_pick(m.F, n, dy)).cwiseAbs().maxCoeff(), 1e-12) << n << " " << dy;
  const Polygons fewer(m.F.begin(), m.F.begin() + static_cast<long>(m.F.size() / 2));
  EXPECT_LT((pick(3, 0.25).apply(m.V, fewer) - fresh_pick(fewer, 3, 0.25)).cwiseAbs().maxCoeff(), 1e-12);

  // Lattice: moving the box (a rest field) re-binds; moving points re-evaluates.
  auto lattice = [&](double x0, double px) {
    return DeformerStack::parse(R"({"deformers": [{"type": "lattice", "dims": [2,2,2], "fit": "box", "origin": [)" +
                                    std::to_string(x0) + R"(,-3,-3], "size": [6,6,10], "points": [[)" +
                                    std::to_string(px) + R"(,-3,-3],[-3,-3,7],[-3,3,-3],[-3,3,7],[3,-3,-3],[3,-3,7],[3,3,-3],[3,3,7]]}]})",
                                "s.json");
  };
  for (double x0 : {-3.0, -4.0})
    for (double px : {-3.0, -2.0}) {
      Lattice L;
      L.dims = {2, 2, 2};
      L.origin = Eigen::Vector3d(x0, -3, -3);
      L.size = Eigen::Vector3d(6, 6, 10);
      Eigen::MatrixXd P = L.rest_points();
      P.row(0) << px, -3, -3;
      P.rightCols(1) = L.rest_points().rightCols(1);
      for (int r = 1; r < 8; ++r) P.row(r) << (r & 4 ? 3 : -3), (r & 2 ? 3 : -3), (r & 1 ? 7 : -3);
      EXPECT_LT((lattice(x0, px).apply(m) - bind_lattice(m.V, L).deform(P)).cwiseAbs().maxCoeff(), 1e-12) << x0 << " " << px;
    }
}

// A stack ending in a lattice is "CPU part, then W * controls": the tail's W times its controls
// equals apply(), for Bernstein (dense W) and trilinear (sparse W), and only a lattice tail qualifies.
TEST(DeformerStack, LatticeTailIsTheWeightMatrixPathOfApply) {
  const Mesh m = bar();
  for (const char* interpolation : {"bernstein", "trilinear"}) {
    const std::string lattice = std::string(R"({"type": "lattice", "dims": [3,2,4], "interpolation": ")") + interpolation +
                                R"(", "fit": "box", "origin": [-1,-1,-0.5], "size": [2,2,5]})";
    DeformerStack s = DeformerStack::parse(R"({"deformers": [{"type": "twist", "k": 0.3}, )" + lattice + "]}", "s.json");
    // Pose the lattice: move every point by a smooth field (re-parse with points, as the editor does).
    const std::optional<DeformerStack::LinearTail> rest_tail = s.linear_tail(m.V, m.F);
    ASSERT_TRUE(rest_tail.has_value()) << interpolation;
    Eigen::MatrixXd P = rest_tail->binding->lattice.rest_points();
    for (Eigen::Index i = 0; i < P.rows(); ++i) P(i, 0) += 0.2 * std::sin(P(i, 2)) + 0.05 * P(i, 1);
    std::string pts;
    for (Eigen::Index i = 0; i < P.rows(); ++i)
      pts += std::string(i ? "," : "") + "[" + std::to_string(P(i, 0)) + "," + std::to_string(P(i, 1)) + "," +
             std::to_string(P(i, 2)) + "]";
    const std::string posed = lattice.substr(0, lattice.size() - 1) + R"(, "points": [)" + pts + "]}";
    s = DeformerStack::parse(R"({"deformers": [{"type": "twist", "k": 0.3}, )" + posed + "]}", "s.json");
    const auto tail = s.linear_tail(m.V, m.F);
    ASSERT_TRUE(tail.has_value());
    EXPECT_EQ(tail->binding->W.is_sparse(), std::string(interpolation) == "trilinear");
    EXPECT_EQ(tail->binding->W.cols(), tail->controls.rows());
    const Eigen::MatrixXd applied = s.apply(m);
    EXPECT_LT((tail->binding->W.apply_exact(tail->controls) - applied).cwiseAbs().maxCoeff(), 1e-12) << interpolation;
    // The tail's input is the twist's output, and the posed lattice moves the mesh away from it.
    TwistParams t;
    t.k = 0.3;
    EXPECT_LT((tail->input - twist(m.V, t)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_GT((applied - tail->input).cwiseAbs().maxCoeff(), 0.05);
  }
  // A lattice that is not last, or a disabled last lattice, is not a tail.
  DeformerStack s = DeformerStack::parse(
      R"({"deformers": [{"type": "lattice", "dims": [2,2,2]}, {"type": "twist", "k": 0.3}]})", "s.json");
  EXPECT_FALSE(s.linear_tail(m.V, m.F).has_value());
  s.move(1, 0);
  EXPECT_TRUE(s.linear_tail(m.V, m.F).has_value());
  s.set_enabled(1, false);
  EXPECT_FALSE(s.linear_tail(m.V, m.F).has_value());
}
