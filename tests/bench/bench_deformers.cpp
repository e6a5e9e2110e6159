// Space deformer timings on a procedurally generated ~100k-vertex mesh (a 317 x 317 grid wrapped on
// a sphere-like height field). Report medians: --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// The multithreaded lattice benchmarks report wall time and the CPU time of all threads of the process
// (MeasureProcessCPUTime): on a shared, loaded machine the CPU column is the steadier of the two.
#include <benchmark/benchmark.h>

#include <cmath>

#include "core/deformers/ffd_lattice.h"
#include "core/deformers/global_deformations.h"
#include "core/deformers/pick_and_pull.h"

using namespace cw;

namespace {

struct GridMesh {
  Eigen::MatrixXd V;
  Polygons F;
};

const GridMesh& mesh100k() {
  static const GridMesh m = [] {
    GridMesh g;
    const int n = 317;  // 100,489 vertices
    g.V.resize(n * n, 3);
    for (int r = 0; r < n; ++r)
      for (int c = 0; c < n; ++c) {
        const double u = double(c) / (n - 1) * M_PI, v = double(r) / (n - 1) * 2 * M_PI;
        g.V.row(r * n + c) << std::sin(u) * std::cos(v), std::sin(u) * std::sin(v), std::cos(u);
      }
    for (int r = 0; r + 1 < n; ++r)
      for (int c = 0; c + 1 < n; ++c) g.F.push_back({r * n + c, r * n + c + 1, (r + 1) * n + c + 1, (r + 1) * n + c});
    return g;
  }();
  return m;
}

// One interactive pick-and-pull update: bind a new pick (BFS over n = 10 rings) and apply a drag.
void BM_PickAndPullUpdate_n10(benchmark::State& state) {
  const GridMesh& m = mesh100k();
  PickAndPull pp(m.V, m.F);
  Pick p;
  p.n = 10;
  p.k = 1;
  int vertex = 1000;
  for (auto _ : state) {
    p.vertex = vertex;
    vertex = (vertex + 7919) % static_cast<int>(m.V.rows());
    const int i = pp.add_pick(p);
    pp.set_delta(i, Eigen::Vector3d(0, 0, 0.01));
    benchmark::DoNotOptimize(pp.deformed().data());
    pp.remove_last_pick();
  }
  state.counters["vertices"] = static_cast<double>(m.V.rows());
}
BENCHMARK(BM_PickAndPullUpdate_n10)->Unit(benchmark::kMicrosecond);

// Dragging an existing pick (delta change only).
void BM_PickAndPullDrag_n10(benchmark::State& state) {
  const GridMesh& m = mesh100k();
  PickAndPull pp(m.V, m.F);
  Pick p;
  p.vertex = 50000;
  p.n = 10;
  pp.add_pick(p);
  double t = 0;
  for (auto _ : state) {
    t += 1e-3;
    pp.set_delta(0, Eigen::Vector3d(0, 0, t));
    benchmark::DoNotOptimize(pp.deformed().data());
  }
}
BENCHMARK(BM_PickAndPullDrag_n10)->Unit(benchmark::kMicrosecond);

void BM_BernsteinLattice555_Bind(benchmark::State& state) {
  const GridMesh& m = mesh100k();
  const Lattice L = fit_lattice(m.V, {5, 5, 5}, LatticeInterpolation::Bernstein);
  LatticeBindOptions o;
  o.build_weight_matrix = state.range(0) != 0;
  for (auto _ : state) {
    LatticeBinding b = bind_lattice(m.V, L, o);
    benchmark::DoNotOptimize(b.first.data());
  }
  state.SetLabel(o.build_weight_matrix ? "with dense W" : "factored only");
}
BENCHMARK(BM_BernsteinLattice555_Bind)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();

// The step every dense cage bind (MVC, GC, HC) ends with: WeightMatrix::from_dense of a 100k x 129 W
// (float copy and row sums for apply; freeing it is timed too, as in the binds above).
void BM_WeightMatrixFromDense100k(benchmark::State& state) {
  static const Eigen::MatrixXd W = Eigen::MatrixXd::Random(mesh100k().V.rows(), 129);
  for (auto _ : state) {
    state.PauseTiming();
    Eigen::MatrixXd copy = W;
    state.ResumeTiming();
    const WeightMatrix m = WeightMatrix::from_dense(std::move(copy));
    benchmark::DoNotOptimize(m.rows());
  }
}
BENCHMARK(BM_WeightMatrixFromDense100k)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();

void BM_BernsteinLattice555_DeformFactored(benchmark::State& state) {
  const GridMesh& m = mesh100k();
  const Lattice L = fit_lattice(m.V, {5, 5, 5}, LatticeInterpolation::Bernstein);
  LatticeBindOptions o;
  o.build_weight_matrix = false;
  const LatticeBinding b = bind_lattice(m.V, L, o);
  Eigen::MatrixXd P = L.rest_points();
  P.row(L.index(4, 4, 4)) += Eigen::RowVector3d(0.2, 0.1, 0.3);
  Eigen::MatrixXd out;
  for (auto _ : state) {
    b.deform(P, out);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_BernsteinLattice555_DeformFactored)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();

void BM_BernsteinLattice555_DeformWeightMatrix(benchmark::State& state) {
  const GridMesh& m = mesh100k();
  const Lattice L = fit_lattice(m.V, {5, 5, 5}, LatticeInterpolation::Bernstein);
  const LatticeBinding b = bind_lattice(m.V, L);
  Eigen::MatrixXd P = L.rest_points();
  P.row(L.index(4, 4, 4)) += Eigen::RowVector3d(0.2, 0.1, 0.3);
  const Eigen::MatrixXd C = b.controls(P);
  Eigen::MatrixXd out;
  for (auto _ : state) {
    b.W.apply(C, out);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_BernsteinLattice555_DeformWeightMatrix)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();

void BM_TrilinearLattice555_Bind(benchmark::State& state) {
  const GridMesh& m = mesh100k();
  const Lattice L = fit_lattice(m.V, {5, 5, 5}, LatticeInterpolation::Trilinear);
  for (auto _ : state) {
    LatticeBinding b = bind_lattice(m.V, L);
    benchmark::DoNotOptimize(b.first.data());
  }
}
BENCHMARK(BM_TrilinearLattice555_Bind)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();

void BM_Twist100k(benchmark::State& state) {
  const GridMesh& m = mesh100k();
  TwistParams p;
  p.k = 1.2;
  for (auto _ : state) {
    Eigen::MatrixXd out = twist(m.V, p);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_Twist100k)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
