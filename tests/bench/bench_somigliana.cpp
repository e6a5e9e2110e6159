// Benchmarks: Somigliana coordinates against Green coordinates (target: somig bind <= 3x GC bind) on
// the default scene (creature, 150-vertex / 296-triangle cage) and on the bar scene (a cage of 72
// quads, triangulated to 144 triangles); plus the per-pose cost that Somigliana adds: the corotated
// controls (one polar decomposition per face and vertex) and W * C with its 9 nv + 6 nt columns.
// Run: bench_somigliana --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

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

void bind(benchmark::State& state, cw::CoordMethod method, bool bar) {
  const cw_bench::BenchScene& d = cw_bench::bench_scene();
  if (!bar && !d.ok) {
    state.SkipWithError("default scene missing");
    return;
  }
  const Eigen::MatrixXd& V = bar ? bar_scene().mesh.V : d.mesh.V;
  const cw::Mesh& cage = bar ? bar_scene().cage : d.cage;
  for (auto _ : state) benchmark::DoNotOptimize(cw::bind_cage(V, cage, method).W.cols());
  state.counters["vertices"] = static_cast<double>(V.rows());
}

void BM_Bind_GC(benchmark::State& st) { bind(st, cw::CoordMethod::Green, st.range(0) != 0); }
void BM_Bind_Somig(benchmark::State& st) { bind(st, cw::CoordMethod::Somigliana, st.range(0) != 0); }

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

// Argument: 0 = default scene, 1 = bar (quad cage). One bind per repetition; wall and process CPU time.
BENCHMARK(BM_Bind_GC)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime()->Iterations(1);
BENCHMARK(BM_Bind_Somig)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime()->Iterations(1);
BENCHMARK(BM_Somig_Controls)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Somig_Deform)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
