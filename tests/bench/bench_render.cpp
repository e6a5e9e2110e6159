// Frame time while dragging a cage handle: upload C + GPU deformation (transform feedback) + GPU
// normals + draw (1280x720, 4x, 2x or no MSAA, mesh + cage + handles + grid) + glFinish, on
// headless EGL (llvmpipe on CPU machines). Scenes: the bundled default scene (dense MVC weights and top-16), and a ~100k-vertex
// sphere with a ~300-vertex cage (top-K sparse weights built from inverse distances: the renderer's
// cost depends only on sizes and K), plus the identity (K = 1) path used for CPU-deformed positions,
// a 1M-vertex sphere for the GPU target, and the 100k sphere textured (materials vs clay). Counters:
// p10_ms (10th-percentile frame: steadier than the median on a shared machine), finish_ms (of the
// frame, the wait in glFinish after submission).
// Run: bench_render --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <GL/gl.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numeric>
#include <vector>

#include "core/base/resources.h"
#include "core/io/mesh_materials.h"
#include "core/scene/scene.h"
#include "render/context.h"
#include "render/renderer.h"
#include "tests/test_meshes.h"

namespace {

constexpr int kWidth = 1280, kHeight = 720;

using cw_test::uv_sphere;

// K nearest cage vertices with normalised inverse-distance weights.
cw::WeightMatrix nearest_weights(const Eigen::MatrixXd& V, const Eigen::MatrixXd& cage, int K) {
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(static_cast<size_t>(V.rows()) * K);
  std::vector<int> order(static_cast<size_t>(cage.rows()));
  std::vector<double> d2(static_cast<size_t>(cage.rows()));
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    for (Eigen::Index j = 0; j < cage.rows(); ++j) d2[j] = (cage.row(j) - V.row(i)).squaredNorm();
    std::iota(order.begin(), order.end(), 0);
    std::partial_sort(order.begin(), order.begin() + K, order.end(), [&](int a, int b) { return d2[a] < d2[b]; });
    double sum = 0;
    for (int k = 0; k < K; ++k) sum += 1.0 / (1e-9 + d2[order[k]]);
    for (int k = 0; k < K; ++k) triplets.emplace_back(i, order[k], 1.0 / (1e-9 + d2[order[k]]) / sum);
  }
  cw::SparseRowMatrix S(V.rows(), cage.rows());
  S.setFromTriplets(triplets.begin(), triplets.end());
  return cw::WeightMatrix::from_sparse(std::move(S));
}

double process_cpu_ms() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return 1e3 * (u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-3 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Fixture {
  cw::OffscreenContext context;
  cw::Renderer renderer;
  cw::Camera camera;
};

Fixture& gl() {
  static Fixture f;
  f.context.make_current();
  return f;
}

// One drag: the first cage vertex moves a little every frame (with a sparse W the renderer then
// re-deforms only the vertices that use it); with `all`, every control moves (a full pass).
void drag_loop(benchmark::State& state, Fixture& f, const Eigen::MatrixXd& controls, bool identity, bool all = false) {
  Eigen::MatrixXd C = controls;
  const Eigen::RowVector3d start = C.row(0);
  const Eigen::MatrixXd rest = C;
  f.renderer.render_offscreen(f.camera, kWidth, kHeight);  // warm up: shader JIT, buffers
  glFinish();
  int frame = 0;
  const double cpu_start = process_cpu_ms();
  std::vector<double> frame_ms;
  double finish_ms = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const Eigen::RowVector3d move = 0.05 * std::sin(0.1 * frame++) * Eigen::RowVector3d(1, 0.5, 0);
    if (all) C = rest.rowwise() + move;
    else C.row(0) = start + move;
    if (identity) f.renderer.set_deformed_positions(C);
    else f.renderer.set_controls(C);
    f.renderer.render_offscreen(f.camera, kWidth, kHeight);
    const auto t1 = std::chrono::steady_clock::now();
    glFinish();
    finish_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
    frame_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(frame_ms.begin(), frame_ms.end());
  state.counters["finish_ms"] = finish_ms / std::max<size_t>(1, frame_ms.size());
  if (!frame_ms.empty()) state.counters["p10_ms"] = frame_ms[frame_ms.size() / 10];
  // CPU time of all threads (main + llvmpipe rasteriser threads) per frame: on a shared, overloaded
  // machine this is steadier than wall time, and bounds the unloaded wall time from above.
  state.counters["process_cpu_ms"] =
      benchmark::Counter((process_cpu_ms() - cpu_start) / std::max<double>(1.0, static_cast<double>(state.iterations())));
  state.counters["vertices"] = f.renderer.num_vertices();
  state.counters["gpu_weight_MB"] = f.renderer.weight_gpu_bytes() / 1e6;
}

void setup_view(Fixture& f, const Eigen::MatrixXd& V) {
  f.camera = cw::Camera{};
  f.camera.set_view(cw::StandardView::ThreeQuarter);
  f.camera.frame(V, static_cast<float>(kWidth) / kHeight);
}

void BM_DragDefaultScene(benchmark::State& state) {
  static std::unique_ptr<cw::Scene> scene;
  if (!scene) {
    scene = std::make_unique<cw::Scene>(cw::load_scene(cw::resource_path("assets/default_scene.json")));
    cw::bind_scene(*scene);
  }
  Fixture& f = gl();
  f.renderer.set_offscreen_samples(static_cast<int>(state.range(1)));
  f.renderer.set_mesh(*scene->mesh);
  const int K = static_cast<int>(state.range(0));
  const cw::WeightMatrix W = K > 0 ? scene->binding->W.top_k(K) : scene->binding->W;
  f.renderer.set_weights(W);
  f.renderer.set_cage(scene->posed_cage, scene->cage->F);
  f.renderer.set_selected_handles({0});
  setup_view(f, scene->mesh->V);
  drag_loop(state, f, scene->binding->controls(scene->posed_cage), false);
  state.SetLabel((K > 0 ? "top-" + std::to_string(K) : std::string("dense")) + ", msaa " +
                 std::to_string(state.range(1)));
}
// Args: {K (0 = dense W), MSAA samples}
BENCHMARK(BM_DragDefaultScene)->Args({0, 4})->Args({16, 4})->Args({16, 0})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Drag100kVertices(benchmark::State& state) {
  static cw::Mesh mesh = uv_sphere(251, 400, 1.0);   // 100,002 vertices
  static cw::Mesh cage = uv_sphere(16, 20, 1.25);    // 302 vertices
  Fixture& f = gl();
  const int K = static_cast<int>(state.range(0));
  f.renderer.set_offscreen_samples(static_cast<int>(state.range(1)));
  const bool multisample = state.range(2) != 0;  // off = the editor's drag frames on a 4x target
  f.renderer.set_multisample(multisample);
  f.renderer.set_mesh(mesh);
  f.renderer.set_cage(cage.V, cage.F);
  setup_view(f, cage.V);
  const std::string msaa = ", msaa " + std::to_string(state.range(1)) + (multisample ? "" : " (multisample off)");
  if (K == 1) {  // identity path: CPU-deformed positions uploaded as C
    f.renderer.set_deformed_positions(mesh.V);
    drag_loop(state, f, mesh.V, true);
    state.SetLabel("identity (K=1, C = positions)" + msaa);
  } else {
    f.renderer.set_weights(nearest_weights(mesh.V, cage.V, K));
    const bool all = state.range(3) != 0;
    drag_loop(state, f, cage.V, false, all);
    state.SetLabel("top-" + std::to_string(K) + msaa + (all ? ", every control moves" : ""));
  }
  f.renderer.set_multisample(true);
}
// Args: {K (1 = identity path), MSAA samples, multisample rasterisation on, every control moves}
BENCHMARK(BM_Drag100kVertices)
    ->Args({1, 4, 1, 0})
    ->Args({16, 4, 1, 0})
    ->Args({16, 4, 0, 0})
    ->Args({16, 2, 1, 0})
    ->Args({16, 0, 1, 0})
    ->Args({16, 0, 1, 1})
    ->Args({8, 0, 1, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The mesh's own materials (render/material_pass) against clay on the 100k sphere: a 512x512 checker
// texture through longitude/latitude UVs (split at the seam), top-16 weights, 4x MSAA, one handle dragged.
// Args: {0 = clay, 1 = material draw}
void BM_Drag100kMaterials(benchmark::State& state) {
  static cw::Mesh mesh = [] {
    cw::Mesh m = uv_sphere(251, 400, 1.0);
    const int rings = 251, segments = 400;
    m.FUV = m.F;
    m.UV.setZero(static_cast<Eigen::Index>(m.V.rows()) + rings + 1, 2);
    auto uv_of = [&](int vertex, double u) {  // longitude from the vertex, seam column (u = 1) separate
      const int ring = vertex == 0 ? 0 : vertex == m.V.rows() - 1 ? rings : 1 + (vertex - 1) / segments;
      const int row = u > 0.999 ? static_cast<int>(m.V.rows()) + ring : vertex;
      m.UV.row(row) << u, 1.0 - static_cast<double>(ring) / rings;
      return row;
    };
    for (size_t f = 0; f < m.F.size(); ++f) {
      double u_max = 0;
      for (int v : m.F[f]) u_max = std::max(u_max, v == 0 || v == m.V.rows() - 1 ? 0.0 : ((v - 1) % segments) / double(segments));
      for (size_t k = 0; k < m.F[f].size(); ++k) {
        const int v = m.F[f][k];
        double u = v == 0 || v == m.V.rows() - 1 ? 0.0 : ((v - 1) % segments) / double(segments);
        if (u_max > 0.99 && u < 0.01 && v != 0 && v != m.V.rows() - 1) u = 1.0;  // the face across the seam
        m.FUV[f][k] = uv_of(v, u);
      }
    }
    return m;
  }();
  static cw::Mesh cage = uv_sphere(16, 20, 1.25);
  Fixture& f = gl();
  f.renderer.set_offscreen_samples(4);
  f.renderer.set_mesh(mesh);
  f.renderer.set_cage(cage.V, cage.F);
  f.renderer.set_weights(nearest_weights(mesh.V, cage.V, 16));
  const bool materials = state.range(0) != 0;
  if (materials) {
    cw::MeshMaterials m;
    cw::BaseColorMaterial checker;
    auto texture = std::make_shared<cw::TextureImage>();
    texture->width = texture->height = 512;
    texture->rgba.resize(512 * 512 * 4);
    for (int y = 0; y < 512; ++y)
      for (int x = 0; x < 512; ++x)
        for (int c = 0; c < 4; ++c) texture->rgba[(static_cast<size_t>(y) * 512 + x) * 4 + c] = ((x / 32 + y / 32) % 2) ? 220 : 40;
    checker.texture = texture;
    m.materials.push_back(checker);
    m.face_material.assign(mesh.F.size(), 0);
    const auto t0 = std::chrono::steady_clock::now();
    f.renderer.set_materials(mesh, m);
    glFinish();
    state.counters["set_materials_ms"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  setup_view(f, cage.V);
  drag_loop(state, f, cage.V, false);
  state.SetLabel(materials ? "materials (512x512 texture)" : "clay");
}
BENCHMARK(BM_Drag100kMaterials)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// What the editor holds for a big dense binding (100k x 302 = 30M weights): W itself (GPU weights
// "exact"), or W's top-16 plus per-vertex offsets (GPU weights "top-16 while dragging", the auto
// choice above 8M weights): a drag frame then costs the top-16 path plus one fetch per vertex.
// Args: {0 = dense W, 1 = top-16 + offsets}
void BM_Drag100kEditorWeights(benchmark::State& state) {
  static cw::Mesh mesh = uv_sphere(251, 400, 1.0);
  static cw::Mesh cage = uv_sphere(16, 20, 1.25);
  static cw::WeightMatrix dense = cw::WeightMatrix::from_dense(nearest_weights(mesh.V, cage.V, 302).to_dense());
  Fixture& f = gl();
  f.renderer.set_offscreen_samples(0);
  f.renderer.set_mesh(mesh);
  f.renderer.set_cage(cage.V, cage.F);
  setup_view(f, cage.V);
  if (state.range(0) == 0) {
    f.renderer.set_weights(dense);
    state.SetLabel("dense W");
  } else {
    const cw::WeightMatrix top16 = dense.top_k(16);
    f.renderer.set_weights(top16);
    f.renderer.set_vertex_offsets(dense.apply(cage.V) - top16.apply(cage.V));
    state.SetLabel("top-16 + offsets");
  }
  drag_loop(state, f, cage.V, false);
}
BENCHMARK(BM_Drag100kEditorWeights)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// The GPU target (EGL device platform): 1M vertices, 302-vertex cage, top-16 (about 2M triangles).
// On llvmpipe it runs too, slowly; the weights take a few seconds to build once.
void BM_Drag1MVertices(benchmark::State& state) {
  static cw::Mesh mesh = uv_sphere(1001, 1000, 1.0);  // 1,000,002 vertices
  static cw::Mesh cage = uv_sphere(16, 20, 1.25);
  static cw::WeightMatrix W = nearest_weights(mesh.V, cage.V, 16);
  Fixture& f = gl();
  f.renderer.set_offscreen_samples(static_cast<int>(state.range(0)));
  f.renderer.set_mesh(mesh);
  f.renderer.set_cage(cage.V, cage.F);
  setup_view(f, cage.V);
  f.renderer.set_weights(W);
  drag_loop(state, f, cage.V, false);
  state.SetLabel("top-16, msaa " + std::to_string(state.range(0)));
}
// Args: {MSAA samples}
BENCHMARK(BM_Drag1MVertices)->Arg(0)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();

// Where the frame goes: the same drag with every pass bracketed by glFinish (slower than the real
// frame, which overlaps nothing anyway on llvmpipe) and timed; counters are mean ms per frame.
// A tiny viewport takes the rasteriser out (per-pixel cost ~0), leaving vertex work and setup.
// Args: {K, MSAA samples, viewport width (height = width * 9 / 16)}
void BM_PassBreakdown100k(benchmark::State& state) {
  static cw::Mesh mesh = uv_sphere(251, 400, 1.0);
  static cw::Mesh cage = uv_sphere(16, 20, 1.25);
  Fixture& f = gl();
  const int K = static_cast<int>(state.range(0));
  const int width = static_cast<int>(state.range(2)), height = std::max(1, width * 9 / 16);
  f.renderer.set_offscreen_samples(static_cast<int>(state.range(1)));
  f.renderer.set_mesh(mesh);
  f.renderer.set_cage(cage.V, cage.F);
  setup_view(f, cage.V);
  f.renderer.set_weights(nearest_weights(mesh.V, cage.V, K));
  Eigen::MatrixXd C = cage.V;
  const Eigen::RowVector3d start = C.row(0);
  f.renderer.set_controls(C);
  f.renderer.render_offscreen(f.camera, width, height);
  f.renderer.set_pass_timing(true);
  cw::PassTimes sum;
  int frame = 0;
  for (auto _ : state) {
    C.row(0) = start + 0.05 * std::sin(0.1 * frame++) * Eigen::RowVector3d(1, 0.5, 0);
    f.renderer.set_controls(C);
    f.renderer.render_offscreen(f.camera, width, height);
    glFinish();
    const cw::PassTimes& t = f.renderer.last_pass_times();
    sum.deform_ms += t.deform_ms;
    sum.normals_ms += t.normals_ms;
    sum.clear_ms += t.clear_ms;
    sum.mesh_ms += t.mesh_ms;
    sum.overlays_ms += t.overlays_ms;
  }
  f.renderer.set_pass_timing(false);
  const double n = std::max<double>(1.0, static_cast<double>(state.iterations()));
  state.counters["deform_ms"] = sum.deform_ms / n;
  state.counters["normals_ms"] = sum.normals_ms / n;
  state.counters["clear_ms"] = sum.clear_ms / n;
  state.counters["mesh_ms"] = sum.mesh_ms / n;
  state.counters["overlays_ms"] = sum.overlays_ms / n;
  state.SetLabel("top-" + std::to_string(K) + ", msaa " + std::to_string(state.range(1)) + ", " +
                 std::to_string(width) + "x" + std::to_string(height));
}
BENCHMARK(BM_PassBreakdown100k)
    ->Args({16, 0, 1280})
    ->Args({16, 0, 16})
    ->Args({16, 2, 1280})
    ->Args({16, 4, 1280})
    ->Args({8, 0, 1280})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
