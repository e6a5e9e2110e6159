// Benchmarks: MVC bind (fast path, all threads and one thread; reference single-thread on a subset),
// winding numbers, and deformation W * C (dense float path, dense double, top-K sparse).
// Run:  bench_mvc --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// Counters: ns_per_pair = wall nanoseconds per (mesh vertex, cage triangle) pair.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <memory>
#include <utility>

#include "core/coordinates/mean_value_coordinates.h"
#include "core/geometry/mesh.h"
#include "core/io/obj_io.h"
#include "core/base/resources.h"
#include "tests/bench/bench_scene.h"
#include "core/weights/weight_matrix.h"
#include "core/geometry/winding_number.h"

namespace {

using cw_bench::BenchScene;
const BenchScene& scene() { return cw_bench::bench_scene(); }

void set_pair_counter(benchmark::State& state, Eigen::Index points, Eigen::Index triangles) {
  state.counters["ns_per_pair"] = benchmark::Counter(static_cast<double>(points) * static_cast<double>(triangles) * 1e-9,
                                                     benchmark::Counter::kIsIterationInvariantRate |
                                                         benchmark::Counter::kInvert);
}

void BM_MvcBind(benchmark::State& state, bool subdivided, int threads) {
  const BenchScene& s = scene();
  if (!s.ok) return state.SkipWithError("default scene not found");
  const Eigen::MatrixXd& P = subdivided ? s.V100k : s.mesh.V;
  for (auto _ : state) benchmark::DoNotOptimize(cw::mean_value_coordinates(s.cage.V, s.cage_triangles, P, threads));
  set_pair_counter(state, P.rows(), s.cage_triangles.rows());
}

void BM_MvcBindWithWinding(benchmark::State& state) {
  const BenchScene& s = scene();
  if (!s.ok) return state.SkipWithError("default scene not found");
  Eigen::VectorXd wn;
  for (auto _ : state) benchmark::DoNotOptimize(cw::mean_value_coordinates(s.cage.V, s.cage_triangles, s.mesh.V, 0, {}, &wn));
  set_pair_counter(state, s.mesh.V.rows(), s.cage_triangles.rows());
}

// Reference (plain double transcription), one thread, on every 40th vertex. Also reports the fast
// path's deviation from it: max |W_fast C - W_ref C| over the subset / bbox diagonal of the posed cage.
void BM_MvcReference(benchmark::State& state) {
  const BenchScene& s = scene();
  if (!s.ok) return state.SkipWithError("default scene not found");
  Eigen::MatrixXd P(s.mesh.V.rows() / 40, 3);
  for (Eigen::Index i = 0; i < P.rows(); ++i) P.row(i) = s.mesh.V.row(40 * i);
  Eigen::MatrixXd R;
  for (auto _ : state) benchmark::DoNotOptimize(R = cw::mean_value_coordinates_reference(s.cage.V, s.cage_triangles, P));
  set_pair_counter(state, P.rows(), s.cage_triangles.rows());
  const Eigen::MatrixXd F = cw::mean_value_coordinates(s.cage.V, s.cage_triangles, P);
  state.counters["fast_vs_ref_max_rel"] =
      ((F - R) * s.posed.V).rowwise().norm().maxCoeff() / cw::bbox_diagonal(s.posed.V);
}

void BM_WindingNumber(benchmark::State& state) {
  const BenchScene& s = scene();
  if (!s.ok) return state.SkipWithError("default scene not found");
  for (auto _ : state) benchmark::DoNotOptimize(cw::winding_number(s.cage.V, s.cage_triangles, s.mesh.V));
  set_pair_counter(state, s.mesh.V.rows(), s.cage_triangles.rows());
}

const cw::WeightMatrix& creature_weights() {
  static const cw::WeightMatrix W = cw::WeightMatrix::from_dense(cw::mean_value_coordinates(scene().cage.V, scene().cage_triangles, scene().mesh.V));
  return W;
}

void BM_DeformDense(benchmark::State& state) {
  if (!scene().ok) return state.SkipWithError("default scene not found");
  const cw::WeightMatrix& W = creature_weights();
  Eigen::MatrixXd out;
  for (auto _ : state) {
    W.apply(scene().posed.V, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["MB"] = static_cast<double>(W.memory_bytes()) / 1e6;
}

void BM_DeformDenseExactDouble(benchmark::State& state) {
  if (!scene().ok) return state.SkipWithError("default scene not found");
  const cw::WeightMatrix& W = creature_weights();
  for (auto _ : state) benchmark::DoNotOptimize(W.apply_exact(scene().posed.V));
}

void BM_DeformTopK(benchmark::State& state) {
  if (!scene().ok) return state.SkipWithError("default scene not found");
  const cw::WeightMatrix T = creature_weights().top_k(static_cast<int>(state.range(0)));
  Eigen::MatrixXd out;
  for (auto _ : state) {
    T.apply(scene().posed.V, out);
    benchmark::DoNotOptimize(out.data());
  }
  const cw::TopKError e = cw::topk_error(creature_weights(), T, scene().posed.V);
  state.counters["MB"] = static_cast<double>(T.memory_bytes()) / 1e6;
  state.counters["err_max_rel"] = e.max_relative;
  state.counters["err_rms_rel"] = e.rms_relative;
}

}  // namespace

BENCHMARK_CAPTURE(BM_MvcBind, creature_all_threads, false, 0)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_MvcBind, creature_1_thread, false, 1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_MvcBind, subdivided_all_threads, true, 0)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MvcBindWithWinding)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MvcReference)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_WindingNumber)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DeformDense)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_DeformDenseExactDouble)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_DeformTopK)->Arg(8)->Arg(16)->Arg(32)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK_MAIN();
