// Benchmarks: MVC bind (fast path, all threads and one thread; reference single-thread on a subset),
// winding numbers, and deformation W * C (dense float path, dense double, top-K sparse).
// Run:  bench_mvc --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// Counters: ns_per_pair = wall nanoseconds per (mesh vertex, cage triangle) pair.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <memory>
#include <utility>

#include "core/mean_value_coordinates.h"
#include "core/mesh.h"
#include "core/obj_io.h"
#include "core/resources.h"
#include "tests/test_meshes.h"
#include "core/weight_matrix.h"
#include "core/winding_number.h"

namespace {

struct Scene {
  Eigen::MatrixXd V, V100k, CV, CV_posed;
  Eigen::MatrixXi CT;
  bool ok = false;
};

using cw_test::midpoint_subdivided_vertices;

const Scene& scene() {
  static const Scene s = [] {
    Scene sc;
    try {
      const cw::Mesh mesh = cw::read_obj(cw::resource_path("assets/creature.obj"));
      const cw::Mesh cage = cw::read_obj(cw::resource_path("assets/creature_cage.obj"));
      const cw::Mesh posed = cw::read_obj(cw::resource_path("assets/creature_cage_posed.obj"));
      sc.V = mesh.V;
      sc.V100k = midpoint_subdivided_vertices(mesh.V, cw::triangulate(mesh.F));
      sc.CV = cage.V;
      sc.CT = cw::triangulate(cage.F);
      sc.CV_posed = posed.V;
      sc.ok = true;
      std::fprintf(stderr, "scene: %d vertices (%d subdivided), cage %d vertices / %d triangles\n",
                   static_cast<int>(sc.V.rows()), static_cast<int>(sc.V100k.rows()), static_cast<int>(sc.CV.rows()),
                   static_cast<int>(sc.CT.rows()));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "default scene unavailable: %s\n", e.what());
    }
    return sc;
  }();
  return s;
}

void set_pair_counter(benchmark::State& state, Eigen::Index points, Eigen::Index triangles) {
  state.counters["ns_per_pair"] = benchmark::Counter(static_cast<double>(points) * static_cast<double>(triangles) * 1e-9,
                                                     benchmark::Counter::kIsIterationInvariantRate |
                                                         benchmark::Counter::kInvert);
}

void BM_MvcBind(benchmark::State& state, bool subdivided, int threads) {
  const Scene& s = scene();
  if (!s.ok) return state.SkipWithError("default scene not found");
  const Eigen::MatrixXd& P = subdivided ? s.V100k : s.V;
  for (auto _ : state) benchmark::DoNotOptimize(cw::mean_value_coordinates(s.CV, s.CT, P, threads));
  set_pair_counter(state, P.rows(), s.CT.rows());
}

void BM_MvcBindWithWinding(benchmark::State& state) {
  const Scene& s = scene();
  if (!s.ok) return state.SkipWithError("default scene not found");
  Eigen::VectorXd wn;
  for (auto _ : state) benchmark::DoNotOptimize(cw::mean_value_coordinates(s.CV, s.CT, s.V, 0, {}, &wn));
  set_pair_counter(state, s.V.rows(), s.CT.rows());
}

// Reference (plain double transcription), one thread, on every 40th vertex. Also reports the fast
// path's deviation from it: max |W_fast C - W_ref C| over the subset / bbox diagonal of the posed cage.
void BM_MvcReference(benchmark::State& state) {
  const Scene& s = scene();
  if (!s.ok) return state.SkipWithError("default scene not found");
  Eigen::MatrixXd P(s.V.rows() / 40, 3);
  for (Eigen::Index i = 0; i < P.rows(); ++i) P.row(i) = s.V.row(40 * i);
  Eigen::MatrixXd R;
  for (auto _ : state) benchmark::DoNotOptimize(R = cw::mean_value_coordinates_reference(s.CV, s.CT, P));
  set_pair_counter(state, P.rows(), s.CT.rows());
  const Eigen::MatrixXd F = cw::mean_value_coordinates(s.CV, s.CT, P);
  state.counters["fast_vs_ref_max_rel"] =
      ((F - R) * s.CV_posed).rowwise().norm().maxCoeff() / cw::bbox_diagonal(s.CV_posed);
}

void BM_WindingNumber(benchmark::State& state) {
  const Scene& s = scene();
  if (!s.ok) return state.SkipWithError("default scene not found");
  for (auto _ : state) benchmark::DoNotOptimize(cw::winding_number(s.CV, s.CT, s.V));
  set_pair_counter(state, s.V.rows(), s.CT.rows());
}

const cw::WeightMatrix& creature_weights() {
  static const cw::WeightMatrix W = cw::WeightMatrix::from_dense(cw::mean_value_coordinates(scene().CV, scene().CT, scene().V));
  return W;
}

void BM_DeformDense(benchmark::State& state) {
  if (!scene().ok) return state.SkipWithError("default scene not found");
  const cw::WeightMatrix& W = creature_weights();
  Eigen::MatrixXd out;
  for (auto _ : state) {
    W.apply(scene().CV_posed, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["MB"] = static_cast<double>(W.memory_bytes()) / 1e6;
}

void BM_DeformDenseExactDouble(benchmark::State& state) {
  if (!scene().ok) return state.SkipWithError("default scene not found");
  const cw::WeightMatrix& W = creature_weights();
  for (auto _ : state) benchmark::DoNotOptimize(W.apply_exact(scene().CV_posed));
}

void BM_DeformTopK(benchmark::State& state) {
  if (!scene().ok) return state.SkipWithError("default scene not found");
  const cw::WeightMatrix T = creature_weights().top_k(static_cast<int>(state.range(0)));
  Eigen::MatrixXd out;
  for (auto _ : state) {
    T.apply(scene().CV_posed, out);
    benchmark::DoNotOptimize(out.data());
  }
  const cw::TopKError e = cw::topk_error(creature_weights(), T, scene().CV_posed);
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
