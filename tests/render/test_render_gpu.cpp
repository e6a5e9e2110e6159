// GPU tests of the renderer through headless EGL: transform-feedback read-back of the skinned
// positions against core's CPU W*C (dense, sparse top-K, identity K=1, many controls), GPU normals
// against cw::vertex_normals, heatmap range, input validation and the too-old-context / no-display /
// broken-shader error paths.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <unistd.h>

#include "core/base/error.h"
#include "core/geometry/mesh.h"
#include "core/base/resources.h"
#include "core/weights/weight_matrix.h"
#include "render/camera.h"
#include "render/context.h"
#include "render/renderer.h"
#include "tests/test_meshes.h"
#include "tests/test_util.h"
#include "render/shader_program.h"

namespace fs = std::filesystem;

namespace {

using cw_test::uv_sphere;

// Rows sum to one, some weights negative (like MVC outside the kernel / Green coordinates).
Eigen::MatrixXd random_weights(int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.2, 1.0);
  Eigen::MatrixXd W(rows, cols);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) W(i, j) = u(rng);
    W.row(i) /= W.row(i).sum();
  }
  return W;
}

Eigen::MatrixXd random_controls(int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  Eigen::MatrixXd C(count, 3);
  for (int i = 0; i < count; ++i) C.row(i) << u(rng), u(rng), u(rng) + 5.0;  // off-origin, like real scenes
  return C;
}

// max |gpu - cpu| relative to the largest coordinate magnitude.
double relative_error(const Eigen::MatrixXf& gpu, const Eigen::MatrixXd& cpu) {
  EXPECT_EQ(gpu.rows(), cpu.rows());
  EXPECT_EQ(gpu.cols(), cpu.cols());
  const double scale = std::max(cpu.cwiseAbs().maxCoeff(), 1e-12);
  return (gpu.cast<double>() - cpu).cwiseAbs().maxCoeff() / scale;
}

class RenderGpu : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { context_ = std::make_unique<cw::OffscreenContext>(); }
  static void TearDownTestSuite() { context_.reset(); }
  void SetUp() override { context_->make_current(); }
  static std::unique_ptr<cw::OffscreenContext> context_;
};
std::unique_ptr<cw::OffscreenContext> RenderGpu::context_;

TEST_F(RenderGpu, ContextIsAtLeast41Core) {
  EXPECT_FALSE(context_->platform_name().empty());
  EXPECT_NE(context_->description().find("OpenGL"), std::string::npos);
  EXPECT_NO_THROW(cw::check_current_gl_version(cw::GLVersion{4, 1}, "test"));
}

TEST_F(RenderGpu, RestMeshReadsBackExactly) {
  const cw::Mesh m = uv_sphere(8, 12, 1.5);
  cw::Renderer r;
  r.set_mesh(m);
  EXPECT_LT(relative_error(r.read_back_deformed_positions(), m.V), 1e-7);
}

TEST_F(RenderGpu, DenseWeightsMatchCpu) {
  const cw::Mesh m = uv_sphere(10, 16, 1.0);
  const int controls = 37;
  const cw::WeightMatrix W = cw::WeightMatrix::from_dense(random_weights(m.num_vertices(), controls, 1));
  const Eigen::MatrixXd C = random_controls(controls, 2);
  cw::Renderer r;
  r.set_mesh(m);
  r.set_weights(W);
  r.set_controls(C);
  EXPECT_LT(relative_error(r.read_back_deformed_positions(), W.apply(C)), 1e-5);
  EXPECT_EQ(r.weight_gpu_bytes(), static_cast<size_t>(m.num_vertices()) * controls * sizeof(float));

  // A second frame: only C changes.
  const Eigen::MatrixXd C2 = random_controls(controls, 3);
  r.set_controls(C2);
  EXPECT_LT(relative_error(r.read_back_deformed_positions(), W.apply(C2)), 1e-5);
}

// The big sphere's W (22k rows of up to 12 texels) is more than one upload slice (65,536 texels):
// the slices must land at their offsets.
TEST_F(RenderGpu, SparseTopKWeightsMatchCpu) {
  for (const cw::Mesh& m : {uv_sphere(10, 16, 1.0), uv_sphere(150, 150, 1.0)}) {
    const int controls = 50;
    const cw::WeightMatrix dense = cw::WeightMatrix::from_dense(random_weights(m.num_vertices(), controls, 4));
    const Eigen::MatrixXd C = random_controls(controls, 5);
    cw::Renderer r;
    r.set_mesh(m);
    for (int K : {1, 4, 15, 24}) {
      const cw::WeightMatrix W = dense.top_k(K);
      ASSERT_TRUE(W.is_sparse());
      r.set_weights(W);
      r.set_controls(C);
      EXPECT_LT(relative_error(r.read_back_deformed_positions(), W.apply(C)), 1e-5)
          << "K = " << K << ", " << m.num_vertices() << " vertices";
    }
  }
}

// Rows of 0 to 5 weights (odd counts are padded on the GPU with (0, 0) pairs), and the heatmap
// column 0, which is the padding's index: the padding must add nothing to positions or heat.
TEST_F(RenderGpu, SparseRowsOfAnyLengthAndTheirHeatColumn) {
  const cw::Mesh m = uv_sphere(9, 14, 1.0);
  const int controls = 12;
  std::mt19937 rng(21);
  std::uniform_int_distribution<int> count(0, 5), column(0, controls - 1);
  std::uniform_real_distribution<double> weight(-0.3, 1.0);
  std::vector<Eigen::Triplet<double>> triplets;
  for (int i = 0; i < m.num_vertices(); ++i) {
    std::vector<int> cols;
    for (int n = count(rng); static_cast<int>(cols.size()) < n;) {
      const int j = column(rng);
      if (std::find(cols.begin(), cols.end(), j) == cols.end()) cols.push_back(j);
    }
    for (int j : cols) triplets.emplace_back(i, j, weight(rng));
  }
  cw::SparseRowMatrix S(m.num_vertices(), controls);
  S.setFromTriplets(triplets.begin(), triplets.end());
  const cw::WeightMatrix W = cw::WeightMatrix::from_sparse(S);
  const Eigen::MatrixXd C = random_controls(controls, 22);
  cw::Renderer r;
  r.set_mesh(m);
  r.set_weights(W);
  r.set_controls(C);
  EXPECT_LT(relative_error(r.read_back_deformed_positions(), W.apply(C)), 1e-5);
  const Eigen::MatrixXd dense = W.to_dense();
  for (int c : {0, 5, controls - 1}) {
    r.set_heatmap_column(c);
    const Eigen::VectorXf heat = r.read_back_heat_column();
    ASSERT_EQ(heat.size(), m.num_vertices());
    EXPECT_LT((heat.cast<double>() - dense.col(c)).cwiseAbs().maxCoeff(), 1e-6) << "column " << c;
    EXPECT_LT(relative_error(r.read_back_deformed_positions(), W.apply(C)), 1e-5) << "column " << c;
  }
}

// deformed = W_K C + O with O = W C0 - W_K C0: exact at C0, and off only by the truncated part of
// C - C0 elsewhere. Offsets are cleared by new weights, CPU positions or an empty O.
TEST_F(RenderGpu, VertexOffsetsAreAddedToTheWeightedControls) {
  const cw::Mesh m = uv_sphere(10, 16, 1.0);
  const int controls = 40;
  const cw::WeightMatrix W = cw::WeightMatrix::from_dense(random_weights(m.num_vertices(), controls, 31));
  const cw::WeightMatrix WK = W.top_k(4);
  const Eigen::MatrixXd C0 = random_controls(controls, 32);
  const Eigen::MatrixXd O = W.apply(C0) - WK.apply(C0);
  cw::Renderer r;
  r.set_mesh(m);
  r.set_weights(WK);
  r.set_controls(C0);
  ASSERT_GT(relative_error(r.read_back_deformed_positions(), W.apply(C0)), 1e-3);  // truncation shows
  r.set_vertex_offsets(O);
  EXPECT_LT(relative_error(r.read_back_deformed_positions(), W.apply(C0)), 1e-5);
  const Eigen::MatrixXd C1 = C0 + 0.1 * random_controls(controls, 33);
  r.set_controls(C1);
  EXPECT_LT(relative_error(r.read_back_deformed_positions(), WK.apply(C1) + O), 1e-5);
  r.set_vertex_offsets(Eigen::MatrixXd());
  EXPECT_LT(relative_error(r.read_back_deformed_positions(), WK.apply(C1)), 1e-5);
  r.set_vertex_offsets(O);
  r.set_weights(WK);
  r.set_controls(C1);
  EXPECT_LT(relative_error(r.read_back_deformed_positions(), WK.apply(C1)), 1e-5);
  r.set_vertex_offsets(O);
  r.set_deformed_positions(m.V);
  EXPECT_LT(relative_error(r.read_back_deformed_positions(), m.V), 1e-6);

  EXPECT_NE(cw_test::error_of([&] { r.set_vertex_offsets(Eigen::MatrixXd::Zero(3, 3)); }).find("expected"),
            std::string::npos);
  Eigen::MatrixXd bad = O;
  bad(2, 1) = std::nan("");
  EXPECT_NE(cw_test::error_of([&] { r.set_vertex_offsets(bad); }).find("finite"), std::string::npos);
}

// A drag moves a few controls: the renderer re-deforms only the vertices whose sparse W rows use
// them and redoes the normals of those and their neighbours. After any sequence of such uploads
// (and full ones: many controls, offsets, heat column, CPU positions) the buffers must equal a
// full evaluation.
TEST_F(RenderGpu, PartialUpdatesEqualAFullEvaluation) {
  const cw::Mesh m = uv_sphere(30, 40, 1.0);
  const Eigen::MatrixXi T = cw::triangulate(m.F);
  const int controls = 60;
  const cw::WeightMatrix W = cw::WeightMatrix::from_dense(random_weights(m.num_vertices(), controls, 41)).top_k(6);
  Eigen::MatrixXd C = random_controls(controls, 42);
  Eigen::MatrixXd O = Eigen::MatrixXd::Zero(m.num_vertices(), 3);
  cw::Renderer r;
  r.set_mesh(m);
  r.set_weights(W);
  r.set_controls(C);
  std::mt19937 rng(43);
  std::uniform_int_distribution<int> pick(0, controls - 1), what(0, 9);
  std::normal_distribution<double> step(0.0, 0.3);
  auto check = [&](const std::string& when) {
    const Eigen::MatrixXd P = W.apply(C) + O;
    EXPECT_LT(relative_error(r.read_back_deformed_positions(), P), 1e-5) << when;
    const Eigen::MatrixXd N = cw::vertex_normals(P, T);
    const Eigen::MatrixXf gpu = r.read_back_deformed_normals();
    double worst = 1.0;
    for (int i = 0; i < N.rows(); ++i) worst = std::min(worst, gpu.row(i).cast<double>().dot(N.row(i)));
    EXPECT_GT(worst, 1.0 - 1e-4) << when;
  };
  for (int frame = 0; frame < 40; ++frame) {
    const int kind = what(rng);
    const std::string when = "frame " + std::to_string(frame) + ", kind " + std::to_string(kind);
    if (kind == 0) {  // everything moves: the full pass
      C += 0.1 * random_controls(controls, 100 + frame);
      r.set_controls(C);
    } else if (kind == 1) {  // new offsets
      O = 0.05 * random_controls(m.num_vertices(), 200 + frame);
      r.set_vertex_offsets(O);
    } else if (kind == 2) {  // another heat column: every vertex's heat
      r.set_heatmap_column(pick(rng));
    } else {  // one to three handles, sometimes uploaded twice before a draw
      for (int n = 1 + frame % 3; n > 0; --n) C.row(pick(rng)) += Eigen::RowVector3d(step(rng), step(rng), step(rng));
      r.set_controls(C);
      if (kind == 9) {
        C.row(pick(rng)) += Eigen::RowVector3d(step(rng), 0, 0);
        r.set_controls(C);
      }
    }
    check(when);
  }
  // CPU positions through the identity: moving a few vertices updates those and their normals.
  Eigen::MatrixXd V = m.V;
  r.set_deformed_positions(V);
  for (int frame = 0; frame < 5; ++frame) {
    V.row((frame * 97) % V.rows()) += Eigen::RowVector3d(0.2, -0.1, 0.05);
    r.set_deformed_positions(V);
    EXPECT_LT(relative_error(r.read_back_deformed_positions(), V), 1e-6);
    const Eigen::MatrixXd N = cw::vertex_normals(V, T);
    const Eigen::MatrixXf gpu = r.read_back_deformed_normals();
    for (int i = 0; i < N.rows(); ++i) ASSERT_GT(gpu.row(i).cast<double>().dot(N.row(i)), 1.0 - 1e-4) << "vertex " << i;
  }
}

// Drag frames on a software rasteriser (multisampling off, one control moving frame after frame) draw
// the triangles it cannot reach once, into the static layer, and then only the others over it. Each
// such frame must look like the full draw of the same state (another renderer, multisampling on, which
// never takes the layer; the target has one sample, so the rasterisation is the same): at most a few
// pixels differ (equal-depth ties), while the pose itself changes thousands of them.
TEST_F(RenderGpu, StaticLayerFramesEqualFullDraws) {
  const cw::Mesh m = uv_sphere(60, 80, 1.0);
  const int controls = 40;
  const cw::WeightMatrix W = cw::WeightMatrix::from_dense(random_weights(m.num_vertices(), controls, 61)).top_k(4);
  Eigen::MatrixXd C = random_controls(controls, 62);
  C.col(2).array() -= 5.0;
  cw::Renderer layered, full;
  for (cw::Renderer* r : {&layered, &full}) {
    r->set_mesh(m);
    r->set_weights(W);
    r->set_controls(C);
    r->set_offscreen_samples(0);
  }
  if (!layered.software_rasterizer()) GTEST_SKIP() << "the static layer is for software rasterisers";
  layered.set_multisample(false);
  full.set_multisample(true);
  cw::Camera camera;
  camera.frame(W.apply(C), 1.0f);
  constexpr int kSize = 160;
  const auto differing = [](const cw::Image& a, const cw::Image& b) {
    int n = 0;
    for (size_t i = 0; i < a.rgba.size(); i += 4)
      n += !std::equal(a.rgba.begin() + long(i), a.rgba.begin() + long(i) + 3, b.rgba.begin() + long(i));
    return n;
  };
  cw::Image previous = full.render_image(camera, kSize, kSize);
  EXPECT_EQ(differing(layered.render_image(camera, kSize, kSize), previous), 0);
  int layer_frames = 0;
  for (int frame = 0; frame < 6; ++frame) {
    const int handle = frame < 4 ? 7 : 11;  // a second control: a new layer
    C.row(handle) += Eigen::RowVector3d(0.25, -0.2, 0.15);
    layered.set_controls(C);
    full.set_controls(C);
    const cw::Image a = layered.render_image(camera, kSize, kSize);
    layer_frames += layered.last_pass_times().static_layer;
    const cw::Image b = full.render_image(camera, kSize, kSize);
    EXPECT_FALSE(full.last_pass_times().static_layer);
    EXPECT_LE(differing(a, b), 4) << "frame " << frame;
    EXPECT_GT(differing(b, previous), 100) << "frame " << frame << ": the pose should change the picture";
    previous = b;
  }
  EXPECT_EQ(layer_frames, 6);
  // A changed view builds a new layer in the same frame.
  camera.yaw += 20.0f;
  C.row(7) += Eigen::RowVector3d(0.1, 0.1, 0.1);
  layered.set_controls(C);
  full.set_controls(C);
  EXPECT_LE(differing(layered.render_image(camera, kSize, kSize), full.render_image(camera, kSize, kSize)), 4);
}

TEST_F(RenderGpu, ManyControlsFitTheTextureBufferPath) {
  // More controls than any uniform array could hold (e.g. a dense lattice).
  const cw::Mesh m = uv_sphere(6, 8, 1.0);
  const int controls = 6000;
  const cw::WeightMatrix W = cw::WeightMatrix::from_dense(random_weights(m.num_vertices(), controls, 6));
  const Eigen::MatrixXd C = random_controls(controls, 7);
  cw::Renderer r;
  r.set_mesh(m);
  r.set_weights(W);
  r.set_controls(C);
  EXPECT_LT(relative_error(r.read_back_deformed_positions(), W.apply(C)), 1e-5);
  r.set_weights(W.top_k(8));
  r.set_controls(C);
  EXPECT_LT(relative_error(r.read_back_deformed_positions(), W.top_k(8).apply(C)), 1e-5);
}

TEST_F(RenderGpu, DeformedPositionsUseIdentityPath) {
  const cw::Mesh m = uv_sphere(8, 12, 1.0);
  cw::Renderer r;
  r.set_mesh(m);
  r.set_weights(cw::WeightMatrix::from_dense(random_weights(m.num_vertices(), 9, 8)));
  Eigen::MatrixXd V = m.V;
  for (int i = 0; i < V.rows(); ++i) {  // a twist about y: non-linear in the rest positions
    const double a = 0.8 * V(i, 1), x = V(i, 0), z = V(i, 2);
    V(i, 0) = std::cos(a) * x - std::sin(a) * z;
    V(i, 2) = std::sin(a) * x + std::cos(a) * z;
  }
  r.set_deformed_positions(V);
  EXPECT_LT(relative_error(r.read_back_deformed_positions(), V), 1e-6);
  // Identity W is K = 1: one texel (the pair and its (0, 0) padding) plus a span per vertex.
  EXPECT_EQ(r.weight_gpu_bytes(), static_cast<size_t>(m.num_vertices()) * (4 * sizeof(float) + 2 * sizeof(std::int32_t)));
  V.col(1) *= 2.0;
  r.set_deformed_positions(V);
  EXPECT_LT(relative_error(r.read_back_deformed_positions(), V), 1e-6);
}

TEST_F(RenderGpu, GpuNormalsMatchCpuVertexNormalsOfDeformedMesh) {
  const cw::Mesh m = uv_sphere(10, 16, 1.0);
  // Dense identity W with C = a stretched, twisted copy of the rest shape.
  const cw::WeightMatrix W =
      cw::WeightMatrix::from_dense(Eigen::MatrixXd::Identity(m.num_vertices(), m.num_vertices()));
  Eigen::MatrixXd C = m.V;
  for (int i = 0; i < C.rows(); ++i) {
    const double a = 0.6 * C(i, 1), x = 1.7 * C(i, 0), z = C(i, 2);
    C(i, 0) = std::cos(a) * x - std::sin(a) * z;
    C(i, 2) = std::sin(a) * x + std::cos(a) * z;
  }
  cw::Renderer r;
  r.set_mesh(m);
  r.set_weights(W);
  r.set_controls(C);
  const Eigen::MatrixXd P = W.apply(C);
  const Eigen::MatrixXd N = cw::vertex_normals(P, cw::triangulate(m.F));
  const Eigen::MatrixXf gpu = r.read_back_deformed_normals();
  ASSERT_EQ(gpu.rows(), N.rows());
  for (int i = 0; i < N.rows(); ++i) {
    EXPECT_NEAR(gpu.row(i).norm(), 1.0, 1e-5);
    EXPECT_GT(gpu.row(i).cast<double>().dot(N.row(i)), 1.0 - 1e-4) << "vertex " << i;
  }
}

// The normals pass walks each vertex's incident triangles as fans of neighbours; open boundaries,
// non-manifold edges and vertices, isolated vertices and degenerate triangles must still give the
// CPU's area-weighted normals (zero where the CPU's is zero).
TEST_F(RenderGpu, GpuNormalsMatchCpuOnOpenAndNonManifoldMeshes) {
  cw::Mesh m = uv_sphere(6, 8, 1.0);
  cw::Polygons kept;  // open cap: drop faces reaching below y = -0.2 (those vertices become isolated)
  for (const auto& f : m.F) {
    bool low = false;
    for (int i : f) low = low || m.V(i, 1) < -0.2;
    if (!low) kept.push_back(f);
  }
  m.F = kept;
  const int base = static_cast<int>(m.V.rows());
  Eigen::MatrixXd extra(8, 3);
  extra << 2, 0, 0,  2, 1, 0,  3, 0.5, 0.3,  1.5, 0.5, 0.8,  2.5, 0.4, -0.9,  // edge (A, B) shared by 3 triangles
      4, 0, 0,  4.5, 1, 0,  3.5, 1, 0.2;                                       // bow-tie centre X and a wing
  m.V.conservativeResize(base + extra.rows(), 3);
  m.V.bottomRows(extra.rows()) = extra;
  const int A = base, B = base + 1, C1 = base + 2, C2 = base + 3, C3 = base + 4, X = base + 5;
  m.F.push_back({A, B, C1});
  m.F.push_back({B, A, C2});
  m.F.push_back({A, B, C3});
  m.F.push_back({X, base + 6, base + 7});
  m.F.push_back({X, C1, C3});       // X shared by two fans that meet only at X
  m.F.push_back({0, 0, 1});         // degenerate (repeated corner)

  Eigen::MatrixXd P = m.V;  // a twisted copy, so normals are not the rest ones
  for (int i = 0; i < P.rows(); ++i) {
    const double a = 0.5 * P(i, 1), x = P(i, 0), z = P(i, 2);
    P(i, 0) = std::cos(a) * x - std::sin(a) * z;
    P(i, 2) = std::sin(a) * x + std::cos(a) * z;
  }
  cw::Renderer r;
  r.set_mesh(m);
  r.set_deformed_positions(P);
  const Eigen::MatrixXd N = cw::vertex_normals(P, cw::triangulate(m.F));
  const Eigen::MatrixXf gpu = r.read_back_deformed_normals();
  ASSERT_EQ(gpu.rows(), N.rows());
  int isolated = 0;
  for (int i = 0; i < N.rows(); ++i) {
    if (N.row(i).norm() == 0.0) {
      ++isolated;
      EXPECT_LT(gpu.row(i).norm(), 1e-6) << "vertex " << i;
    } else {
      EXPECT_GT(gpu.row(i).cast<double>().dot(N.row(i)), 1.0 - 1e-4) << "vertex " << i;
    }
  }
  EXPECT_GT(isolated, 0);  // the dropped bottom really left vertices without triangles
}

TEST_F(RenderGpu, HeatmapRangeIsTheWeightColumnRange) {
  const cw::Mesh m = uv_sphere(8, 12, 1.0);
  const Eigen::MatrixXd Wd = random_weights(m.num_vertices(), 10, 10);
  cw::Renderer r;
  r.set_mesh(m);
  r.set_weights(cw::WeightMatrix::from_dense(Wd));
  r.set_heatmap_column(3);
  EXPECT_TRUE(r.style().show_heatmap);
  double lo = 0, hi = 0;
  r.heatmap_range(lo, hi);
  EXPECT_NEAR(lo, std::min(0.0, Wd.col(3).minCoeff()), 1e-6);
  EXPECT_NEAR(hi, Wd.col(3).maxCoeff(), 1e-6);
  // Sparse: only kept weights count.
  const cw::WeightMatrix W4 = cw::WeightMatrix::from_dense(Wd).top_k(4);
  r.set_weights(W4);
  r.set_heatmap_column(3);
  r.heatmap_range(lo, hi);
  EXPECT_NEAR(hi, W4.to_dense().col(3).maxCoeff(), 1e-6);
  r.set_heatmap_column(-1);
  EXPECT_FALSE(r.style().show_heatmap);
}

TEST_F(RenderGpu, ShapeMismatchesAreClearErrors) {
  const cw::Mesh m = uv_sphere(6, 8, 1.0);
  cw::Renderer r;
  r.set_mesh(m);
  EXPECT_THROW(r.set_weights(cw::WeightMatrix::from_dense(Eigen::MatrixXd::Ones(m.num_vertices() + 1, 4))),
               cw::Error);
  r.set_weights(cw::WeightMatrix::from_dense(random_weights(m.num_vertices(), 4, 11)));
  try {
    r.set_controls(Eigen::MatrixXd::Zero(5, 3));
    FAIL() << "expected cw::Error";
  } catch (const cw::Error& e) {
    EXPECT_NE(std::string(e.what()).find("expected 4x3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(r.set_deformed_positions(Eigen::MatrixXd::Zero(3, 3)), cw::Error);
  EXPECT_THROW(r.set_cage(Eigen::MatrixXd::Zero(3, 3), cw::Polygons{{0, 1, 7}}), cw::Error);
  EXPECT_THROW(r.render_image(cw::Camera{}, 0, 10), cw::Error);
  cw::Mesh broken = m;
  broken.F.push_back({0, 1, 100000});
  EXPECT_THROW(r.set_mesh(broken), cw::Error);
}

TEST_F(RenderGpu, BrokenShaderNamesTheFileAndLog) {
  const fs::path dir = fs::temp_directory_path() / ("cagewarp_shaders_" + std::to_string(::getpid()));
  fs::create_directories(dir / "shaders");
  for (const auto& entry : fs::directory_iterator(fs::path(cw::resource_path("shaders/mesh.frag")).parent_path()))
    fs::copy_file(entry.path(), dir / "shaders" / entry.path().filename(), fs::copy_options::overwrite_existing);
  {
    std::ofstream out(dir / "shaders" / "mesh.frag", std::ios::trunc);
    out << "#version 410 core\nout vec4 c;\nvoid main() { c = vec4(undefined_symbol); }\n";
  }
  ::setenv("CAGEWARP_DATA", dir.c_str(), 1);
  std::string message;
  try {
    cw::Renderer r;
  } catch (const cw::Error& e) {
    message = e.what();
  }
  ::unsetenv("CAGEWARP_DATA");
  fs::remove_all(dir);
  EXPECT_NE(message.find("mesh.frag"), std::string::npos) << message;
  EXPECT_NE(message.find("compilation failed"), std::string::npos) << message;
  EXPECT_NE(message.find("undefined_symbol"), std::string::npos) << message;
}

TEST(RenderContext, TooNewVersionRequestIsAClearError) {
  // Stands in for an old driver: no platform can give a 9.9 context.
  cw::OffscreenContext::Options options;
  options.version = {9, 9};
  try {
    cw::OffscreenContext context(options);
    FAIL() << "expected cw::Error";
  } catch (const cw::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("EGL"), std::string::npos) << m;
    EXPECT_NE(m.find("9.9"), std::string::npos) << m;
  }
}

TEST(RenderContext, EachEglPlatformIsReachableOrAClearError) {
  // Mesa offers both (llvmpipe as a software device); NVIDIA offers the device platform.
  int created = 0;
  for (const std::string platform : {"surfaceless", "device"}) {
    ::setenv("CAGEWARP_EGL_PLATFORM", platform.c_str(), 1);
    try {
      cw::OffscreenContext context;
      EXPECT_EQ(context.platform_name().rfind(platform, 0), 0u) << context.platform_name();
      cw::Renderer r;  // the whole pipeline compiles on this platform
      r.set_mesh(uv_sphere(4, 6, 1.0));
      EXPECT_EQ(r.read_back_deformed_positions().rows(), r.num_vertices());
      ++created;
    } catch (const cw::Error& e) {
      EXPECT_NE(std::string(e.what()).find("EGL"), std::string::npos) << e.what();
    }
  }
  ::unsetenv("CAGEWARP_EGL_PLATFORM");
  EXPECT_GE(created, 1);
}

TEST(RenderContext, UnknownPlatformOverrideIsAClearError) {
  ::setenv("CAGEWARP_EGL_PLATFORM", "bogus", 1);
  EXPECT_THROW(cw::OffscreenContext context, cw::Error);
  ::unsetenv("CAGEWARP_EGL_PLATFORM");
}

TEST(RenderContext, WindowWithoutDisplayIsAClearError) {
  const char* display = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  const std::string saved_display = display ? display : "", saved_wayland = wayland ? wayland : "";
  ::unsetenv("DISPLAY");
  ::unsetenv("WAYLAND_DISPLAY");
  std::string message;
  try {
    cw::WindowContext window;
  } catch (const cw::Error& e) {
    message = e.what();
  }
  if (!saved_display.empty()) ::setenv("DISPLAY", saved_display.c_str(), 1);
  if (!saved_wayland.empty()) ::setenv("WAYLAND_DISPLAY", saved_wayland.c_str(), 1);
  EXPECT_NE(message.find("GLFW"), std::string::npos) << message;
  EXPECT_NE(message.find("display"), std::string::npos) << message;
}

TEST(RenderShaders, IncludesAreExpanded) {
  const std::string source = cw::load_shader_source("mesh.frag");
  EXPECT_NE(source.find("vec3 to_linear(vec3 c)"), std::string::npos);  // from common.glsl
  EXPECT_EQ(source.find("#include"), std::string::npos);
}

}  // namespace
