// Benchmarks: bind time of every cage-coordinate method through bind_cage on the default scene
// (assets/creature.obj in assets/creature_cage.obj) and on its midpoint-subdivided (~100k vertex)
// version; MVC is the reference for the GC target (GC bind <= 2x MVC bind), HC uses a 64^3 grid
// (target <= 2 s for a 150-vertex cage on 2 cores). 2D methods on a planar disc of points.
// The 3D binds report wall time ("Time") and the CPU time of all threads of the process ("CPU"): on a
// shared machine the second shows the work done when the first is inflated by other processes.
// Run: bench_coords --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <utility>

#include "core/coordinates/cage_binding.h"
#include "core/geometry/mesh.h"
#include "core/io/obj_io.h"
#include "core/base/resources.h"
#include "tests/bench/bench_scene.h"

namespace {

using cw_bench::BenchScene;
const BenchScene& scene() { return cw_bench::bench_scene(); }

void bind_3d(benchmark::State& state, cw::CoordMethod method, bool big) {
  const BenchScene& s = scene();
  if (!s.ok) {
    state.SkipWithError("default scene missing");
    return;
  }
  const Eigen::MatrixXd& V = big ? s.V100k : s.mesh.V;
  cw::BindOptions options;
  options.grid = static_cast<int>(state.range(0));
  int outside = 0;
  for (auto _ : state) {
    const cw::CageBinding b = cw::bind_cage(V, s.cage, method, options);
    outside = b.outside_count;
    benchmark::DoNotOptimize(b.W.rows());
  }
  state.counters["vertices"] = static_cast<double>(V.rows());
  state.counters["outside"] = outside;
}

void BM_Bind_MVC(benchmark::State& st) { bind_3d(st, cw::CoordMethod::MeanValue, st.range(1) != 0); }
void BM_Bind_GC(benchmark::State& st) { bind_3d(st, cw::CoordMethod::Green, st.range(1) != 0); }
void BM_Bind_HC(benchmark::State& st) { bind_3d(st, cw::CoordMethod::Harmonic, st.range(1) != 0); }

// Arguments: (grid, 0 = creature / 1 = subdivided ~100k). One bind per repetition; wall and
// process CPU time.
void bind_args(benchmark::internal::Benchmark* b, std::initializer_list<std::vector<int64_t>> args) {
  for (const auto& a : args) b->Args(a);
  b->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime()->Iterations(1);
}
BENCHMARK(BM_Bind_MVC)->Apply([](benchmark::internal::Benchmark* b) { bind_args(b, {{0, 0}, {0, 1}}); });
BENCHMARK(BM_Bind_GC)->Apply([](benchmark::internal::Benchmark* b) { bind_args(b, {{0, 0}, {0, 1}}); });
BENCHMARK(BM_Bind_HC)->Apply([](benchmark::internal::Benchmark* b) { bind_args(b, {{32, 0}, {64, 0}, {64, 1}}); });

// 2D: a 64-gon star cage and 100k points in a disc.
void bind_2d(benchmark::State& state, cw::CoordMethod method) {
  const int n = 64;
  cw::Mesh cage;
  cage.V.resize(n, 3);
  cage.F.emplace_back();
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n, r = i % 2 ? 1.0 : 0.8;
    cage.V.row(i) << r * std::cos(a), r * std::sin(a), 0;
    cage.F[0].push_back(i);
  }
  const Eigen::Index np = 100000;
  Eigen::MatrixXd P(np, 3);
  for (Eigen::Index i = 0; i < np; ++i) {
    const double a = 2.399963 * i, r = 0.75 * std::sqrt((i + 0.5) / np);  // Vogel spiral
    P.row(i) << r * std::cos(a), r * std::sin(a), 0;
  }
  cw::BindOptions options;
  options.grid = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(cw::bind_cage(P, cage, method, options).W.rows());
}
void BM_Bind2D_Bary(benchmark::State& st) { bind_2d(st, cw::CoordMethod::Barycentric); }
void BM_Bind2D_MVC(benchmark::State& st) { bind_2d(st, cw::CoordMethod::MeanValue2D); }
void BM_Bind2D_GC(benchmark::State& st) { bind_2d(st, cw::CoordMethod::Green); }
void BM_Bind2D_HC(benchmark::State& st) { bind_2d(st, cw::CoordMethod::Harmonic); }
BENCHMARK(BM_Bind2D_Bary)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK(BM_Bind2D_MVC)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK(BM_Bind2D_GC)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK(BM_Bind2D_HC)->Arg(256)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
