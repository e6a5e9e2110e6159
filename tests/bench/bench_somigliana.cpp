// Benchmarks: Somigliana coordinates against Green coordinates (target: somig bind <= 3x GC bind) on
// the default scene (creature, 150-vertex / 296-triangle cage) and on the bar scene (a cage of 72
// quads, triangulated to 144 triangles); plus the per-pose cost that Somigliana adds: the corotated
// controls (one polar decomposition per face and vertex) and W * C with its 9 nv + 6 nt columns; and the
// fast kernel's deviation from the reference.
// Run: bench_somigliana --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <memory>

#include "core/base/resources.h"
#include "core/coordinates/cage_binding.h"
#include "core/coordinates/somigliana_coordinates.h"
#include "core/io/obj_io.h"
#include "tests/bench/bench_scene.h"

namespace {

struct Scene {
  cw::Mesh mesh, cage;
  Eigen::MatrixXd posed;
};

const Scene& bar_scene() {
  static const Scene s = [] {
    Scene sc;
    sc.mesh = cw::read_obj(cw::resource_path("assets/bar.obj"));
    sc.cage = cw::read_obj(cw::resource_path("assets/bar_cage.obj"));
    sc.posed = sc.cage.V;
    for (Eigen::Index i = 0; i < sc.posed.rows(); ++i)  // bend the top half
      if (sc.posed(i, 2) > 0) sc.posed(i, 0) += 0.4 * sc.posed(i, 2) * sc.posed(i, 2);
    return sc;
  }();
  return s;
}

// The benchmark's scene: the default one (argument 0) or the bar (1); null, and the benchmark skipped, when
// the default scene's assets are missing.
struct SceneRef {
  const Eigen::MatrixXd& V;
  const cw::Mesh& cage;
  const Eigen::MatrixXd& posed;
};
std::unique_ptr<SceneRef> scene_of(benchmark::State& state) {
  if (state.range(0) != 0) return std::make_unique<SceneRef>(SceneRef{bar_scene().mesh.V, bar_scene().cage, bar_scene().posed});
  const cw_bench::BenchScene& d = cw_bench::bench_scene();
  if (!d.ok) {
    state.SkipWithError("default scene missing");
    return nullptr;
  }
  return std::make_unique<SceneRef>(SceneRef{d.mesh.V, d.cage, d.posed.V});
}

void bind(benchmark::State& state, cw::CoordMethod method) {
  const auto scene = scene_of(state);
  if (!scene) return;
  const Eigen::MatrixXd& V = scene->V;
  const cw::Mesh& cage = scene->cage;
  for (auto _ : state) benchmark::DoNotOptimize(cw::bind_cage(V, cage, method).W.cols());
  state.counters["vertices"] = static_cast<double>(V.rows());
}

void BM_Bind_GC(benchmark::State& st) { bind(st, cw::CoordMethod::Green); }
void BM_Bind_Somig(benchmark::State& st) { bind(st, cw::CoordMethod::Somigliana); }

// Per pose: the controls (rows of C) and the deformation W * C, on the bar scene.
void BM_Somig_Controls(benchmark::State& state) {
  const Scene& s = bar_scene();
  const Eigen::MatrixXi T = cw::triangulate(s.cage.F);
  for (auto _ : state) benchmark::DoNotOptimize(cw::somigliana_controls_3d(s.cage.V, T, s.posed, 0.3).data());
}
void BM_Somig_Deform(benchmark::State& state) {
  const Scene& s = bar_scene();
  static const cw::CageBinding binding = cw::bind_cage(s.mesh.V, s.cage, cw::CoordMethod::Somigliana);
  const Eigen::MatrixXd C = binding.controls(s.posed);
  for (auto _ : state) benchmark::DoNotOptimize(binding.W.apply(C).data());
}

// Accuracy of the fast kernel (not a timing): every 64th (default scene) or 16th (bar) mesh vertex bound
// by the fast path and by the plain reference, deformed by the posed cage at nu = 0.3 and 0.45;
// counters: the largest distance between the two deformations and the largest |W_fast - W_ref| entry
// relative to the largest |W_ref|, the distance in units of the cage's bounding-box diagonal.
void BM_Somig_FastVsReference(benchmark::State& state) {
  const auto scene = scene_of(state);
  if (!scene) return;
  const Eigen::MatrixXd& V = scene->V;
  const cw::Mesh& cage = scene->cage;
  const Eigen::MatrixXd& posed = scene->posed;
  const Eigen::Index step = state.range(0) != 0 ? 16 : 64;
  Eigen::MatrixXd P((V.rows() + step - 1) / step, 3);
  for (Eigen::Index i = 0; i < P.rows(); ++i) P.row(i) = V.row(i * step);
  const Eigen::MatrixXi T = cw::triangulate(cage.F);
  Eigen::MatrixXd fast, reference;
  for (auto _ : state) {
    fast = cw::somigliana_coordinates_3d(P, cage.V, T);
    reference = cw::somigliana_coordinates_3d_reference(P, cage.V, T);
  }
  double deviation = 0;
  for (double nu : {0.3, cw::kMaxPoissonRatio}) {
    const Eigen::MatrixXd C = cw::somigliana_controls_3d(cage.V, T, posed, nu);
    deviation = std::max(deviation, (fast * C - reference * C).rowwise().norm().maxCoeff());
  }
  state.counters["points"] = static_cast<double>(P.rows());
  state.counters["max_deviation_per_diagonal"] = deviation / cw::bbox_diagonal(cage.V);
  state.counters["max_W_difference_relative"] = (fast - reference).cwiseAbs().maxCoeff() / reference.cwiseAbs().maxCoeff();
}

// Argument: 0 = default scene, 1 = bar (quad cage). One bind per repetition; wall and process CPU time.
BENCHMARK(BM_Bind_GC)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime()->Iterations(1);
BENCHMARK(BM_Bind_Somig)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime()->Iterations(1);
BENCHMARK(BM_Somig_FastVsReference)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_Somig_Controls)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Somig_Deform)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
