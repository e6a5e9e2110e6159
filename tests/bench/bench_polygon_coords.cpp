// Benchmarks: bind time of the polygon-face coordinate methods (qmvc, smvc, mec) beside MVC through
// bind_cage, on the default scene (assets/creature.obj in its triangle cage) and on a quad-cage scene
// (the creature in a 3 x 3 x 3-subdivided box cage: 54 quads, split into 108 triangles for MVC).
// Targets (issue 15): qmvc <= 3x MVC, smvc <= 2x, mec <= 10x (with its Newton iteration counts).
// Run: bench_polygon_coords --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>

#include "core/coordinates/cage_binding.h"
#include "core/geometry/box_cage.h"
#include "tests/bench/bench_scene.h"

namespace {

const cw::Mesh& quad_cage() {
  static const cw::Mesh cage = [] {
    const Eigen::MatrixXd& V = cw_bench::bench_scene().mesh.V;
    return cw::make_box_cage(Eigen::AlignedBox3d(cw::bbox_min(V), cw::bbox_max(V)), 3);
  }();
  return cage;
}

// Argument: 0 = default scene (triangle cage), 1 = quad cage.
void bind(benchmark::State& state, cw::CoordMethod method) {
  const cw_bench::BenchScene& s = cw_bench::bench_scene();
  if (!s.ok) {
    state.SkipWithError("default scene missing");
    return;
  }
  const cw::Mesh& cage = state.range(0) == 0 ? s.cage : quad_cage();
  cw::MecReport mec;
  for (auto _ : state) {
    const cw::CageBinding b = cw::bind_cage(s.mesh.V, cage, method);
    benchmark::DoNotOptimize(b.W.rows());
    mec = b.mec;
  }
  if (method == cw::CoordMethod::MaximumEntropy) {
    state.counters["newton_mean"] = mec.mean_iterations();
    state.counters["newton_max"] = mec.max_iterations;
    state.counters["not_converged"] = static_cast<double>(mec.failed);
  }
  state.counters["vertices"] = static_cast<double>(s.mesh.V.rows());
  state.counters["cage_faces"] = static_cast<double>(cage.F.size());
}

void BM_Bind_MVC(benchmark::State& st) { bind(st, cw::CoordMethod::MeanValue); }
void BM_Bind_QMVC(benchmark::State& st) { bind(st, cw::CoordMethod::QuadMeanValue); }
void BM_Bind_SMVC(benchmark::State& st) { bind(st, cw::CoordMethod::SphericalMeanValue); }
void BM_Bind_MEC(benchmark::State& st) { bind(st, cw::CoordMethod::MaximumEntropy); }

void args(benchmark::internal::Benchmark* b) {
  b->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime()->Iterations(1);
}
BENCHMARK(BM_Bind_MVC)->Apply(args);
BENCHMARK(BM_Bind_QMVC)->Apply(args);
BENCHMARK(BM_Bind_SMVC)->Apply(args);
BENCHMARK(BM_Bind_MEC)->Apply(args);

}  // namespace

BENCHMARK_MAIN();
