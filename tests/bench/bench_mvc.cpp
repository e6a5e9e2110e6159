// Benchmarks: MVC bind (fast path, all threads and one thread; reference single-thread on a subset),
// winding numbers, and deformation W * C (dense float path, dense double, top-K sparse).
// Run:  bench_mvc --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// Counters: ns_per_pair = wall nanoseconds per (mesh vertex, cage triangle) pair. Real-data-like
// scenes (quad box cages, 2% outside): MVC and GC binds with fallback shares and deviation from the
// double reference.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <memory>
#include <thread>
#include <utility>

#include "core/coordinates/cage_binding.h"
#include "core/coordinates/green_coordinates.h"
#include "core/coordinates/mean_value_coordinates.h"
#include "core/coordinates/streamed_cage_deformation.h"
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
  cw::MeanValueFallbacks fb;
  for (auto _ : state)
    benchmark::DoNotOptimize(cw::mean_value_coordinates(s.cage.V, s.cage_triangles, P, threads, {}, nullptr, &fb));
  set_pair_counter(state, P.rows(), s.cage_triangles.rows());
  state.counters["edge_on_pair_share"] = static_cast<double>(fb.edge_on_pairs) / static_cast<double>(fb.pairs);
  state.counters["cancelling_row_share"] = static_cast<double>(fb.cancelling_rows) / static_cast<double>(fb.points);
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

// Real-data-like scenes (bench_scene.h): 0 = boxy surface in a quad box cage of 98 vertices, 1 = the
// creature in the 8-vertex box; 60k points, 2% outside. Counters: ns per pair, vertices outside, the share of pairs
// and rows each double-precision fallback took, and the deviation of the deformed positions from the
// double reference (on every 20th point): max |(W_fast - W_ref) C| / bbox diagonal of W_ref C.
const cw_bench::RealLikeScene& real_like(int subdivisions) {
  static std::map<int, cw_bench::RealLikeScene> scenes;
  auto it = scenes.find(subdivisions);
  if (it == scenes.end()) it = scenes.emplace(subdivisions, cw_bench::real_like_scene(subdivisions)).first;
  return it->second;
}

Eigen::MatrixXd every_20th(const Eigen::MatrixXd& P) {
  Eigen::MatrixXd S(P.rows() / 20, 3);
  for (Eigen::Index i = 0; i < S.rows(); ++i) S.row(i) = P.row(20 * i);
  return S;
}

double deviation(const Eigen::MatrixXd& fast, const Eigen::MatrixXd& ref, const Eigen::MatrixXd& C) {
  const Eigen::MatrixXd R = ref * C;
  return ((fast - ref) * C).rowwise().norm().maxCoeff() / (R.colwise().maxCoeff() - R.colwise().minCoeff()).norm();
}

void BM_MvcBindRealLike(benchmark::State& state) {
  if (!scene().ok) return state.SkipWithError("default scene not found");
  const cw_bench::RealLikeScene& s = real_like(static_cast<int>(state.range(0)));
  Eigen::VectorXd wn;
  cw::MeanValueFallbacks fb;
  for (auto _ : state)
    benchmark::DoNotOptimize(cw::mean_value_coordinates(s.cage.V, s.cage_triangles, s.P, 0, {}, &wn, &fb));
  set_pair_counter(state, s.P.rows(), s.cage_triangles.rows());
  state.counters["cage_vertices"] = static_cast<double>(s.cage.V.rows());
  state.counters["outside"] = static_cast<double>((wn.array() < 0.5).count());
  state.counters["edge_on_pair_share"] = static_cast<double>(fb.edge_on_pairs) / static_cast<double>(fb.pairs);
  state.counters["cancelling_row_share"] = static_cast<double>(fb.cancelling_rows) / static_cast<double>(fb.points);
  const Eigen::MatrixXd S = every_20th(s.P);
  state.counters["dev_vs_ref"] = deviation(cw::mean_value_coordinates(s.cage.V, s.cage_triangles, S),
                                           cw::mean_value_coordinates_reference(s.cage.V, s.cage_triangles, S), s.posed.V);
}

void BM_GcBindRealLike(benchmark::State& state) {
  if (!scene().ok) return state.SkipWithError("default scene not found");
  const cw_bench::RealLikeScene& s = real_like(static_cast<int>(state.range(0)));
  int outside = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(cw::green_coordinates_3d(s.P, s.cage.V, s.cage_triangles, &outside));
  set_pair_counter(state, s.P.rows(), s.cage_triangles.rows());
  state.counters["outside"] = outside;
  const Eigen::MatrixXd S = every_20th(s.P);
  Eigen::MatrixXd C(s.cage.V.rows() + s.cage_triangles.rows(), 3);
  C << s.posed.V, cw::green_face_controls_3d(s.cage.V, s.cage_triangles, s.posed.V);
  state.counters["dev_vs_ref"] = deviation(cw::green_coordinates_3d(S, s.cage.V, s.cage_triangles),
                                           cw::green_coordinates_3d_reference(S, s.cage.V, s.cage_triangles), C);
}

// One-shot deformation of the ~91k-vertex subdivided creature: W bound, applied once and dropped
// (bind_cage + apply_exact, what cagewarp deform did) against deform_cage_streamed (blocks of rows,
// W never stored). MB = the weights held at once.
void BM_OneShotDeform(benchmark::State& state, bool streamed) {
  const BenchScene& s = scene();
  if (!s.ok) return state.SkipWithError("default scene not found");
  double held = 0;
  for (auto _ : state) {
    if (streamed) {
      benchmark::DoNotOptimize(
          cw::deform_cage_streamed(s.V100k, s.cage, s.posed.V, cw::CoordMethod::MeanValue).V.data());
      held = static_cast<double>(std::thread::hardware_concurrency()) * cw::kStreamBlockRows * s.cage.V.rows() * 12;
    } else {
      const cw::CageBinding b = cw::bind_cage(s.V100k, s.cage, cw::CoordMethod::MeanValue);
      benchmark::DoNotOptimize(b.W.apply_exact(b.controls(s.posed.V)).data());
      held = static_cast<double>(b.W.memory_bytes());
    }
  }
  set_pair_counter(state, s.V100k.rows(), s.cage_triangles.rows());
  state.counters["MB"] = held / 1e6;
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
BENCHMARK(BM_MvcBindRealLike)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK(BM_GcBindRealLike)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK_CAPTURE(BM_OneShotDeform, stored_W, false)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK_CAPTURE(BM_OneShotDeform, streamed, true)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK(BM_MvcBindWithWinding)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MvcReference)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_WindingNumber)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DeformDense)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_DeformDenseExactDouble)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_DeformTopK)->Arg(8)->Arg(16)->Arg(32)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK_MAIN();
