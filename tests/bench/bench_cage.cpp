// Automatic cage generation (cw::generate_cage), the whole call as `cagewarp cage` makes it, at the
// issue's 300 triangles: the bundled creature (target <= 1 s), the creature midpoint-subdivided to
// ~91k vertices and a ~100k-vertex sphere (target <= 5 s), and every test shape of the generator.
// Counters: triangles, vertices, volume ratio (cage / mesh or its hull), clearance / diagonal.
#include <benchmark/benchmark.h>

#include <map>
#include <unordered_map>

#include "assets/generator/cage_test_shapes.h"
#include "core/geometry/cage_generation.h"
#include "tests/bench/bench_scene.h"

namespace {

// Each triangle into four through its edge midpoints (shared midpoints), faces kept.
cw::Mesh subdivided(const cw::Mesh& mesh) {
  const Eigen::MatrixXi T = cw::triangulate(mesh.F);
  std::vector<Eigen::Vector3d> V;
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) V.push_back(mesh.V.row(i).transpose());
  std::unordered_map<long long, int> mid;
  auto midpoint = [&](int a, int b) {
    const long long key = (long long)std::min(a, b) * 4000000000LL + std::max(a, b);
    auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    V.push_back(0.5 * (V[size_t(a)] + V[size_t(b)]));
    return mid[key] = int(V.size()) - 1;
  };
  cw::Mesh out;
  for (Eigen::Index t = 0; t < T.rows(); ++t) {
    const int a = T(t, 0), b = T(t, 1), c = T(t, 2);
    const int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    out.F.push_back({a, ab, ca});
    out.F.push_back({ab, b, bc});
    out.F.push_back({ca, bc, c});
    out.F.push_back({ab, bc, ca});
  }
  out.V.resize(Eigen::Index(V.size()), 3);
  for (size_t i = 0; i < V.size(); ++i) out.V.row(Eigen::Index(i)) = V[i].transpose();
  return out;
}

void run(benchmark::State& state, const cw::Mesh& mesh) {
  cw::CageGenerationReport report;
  for (auto _ : state) benchmark::DoNotOptimize(cw::generate_cage(mesh, {}, &report));
  state.counters["mesh_vertices"] = double(mesh.V.rows());
  state.counters["triangles"] = report.triangles;
  state.counters["volume_ratio"] = report.volume_ratio;
  state.counters["clearance_diag"] = report.clearance / report.diagonal;
  state.counters["surface_s"] = report.seconds_surface;
  state.counters["simplify_s"] = report.seconds_simplify;
  state.counters["check_s"] = report.seconds_check;
}

void BM_CageCreature(benchmark::State& state) {
  const auto& scene = cw_bench::bench_scene();
  if (!scene.ok) return state.SkipWithError("assets missing");
  run(state, scene.mesh);
}
BENCHMARK(BM_CageCreature)->Unit(benchmark::kMillisecond);

void BM_CageCreature91k(benchmark::State& state) {
  const auto& scene = cw_bench::bench_scene();
  if (!scene.ok) return state.SkipWithError("assets missing");
  static const cw::Mesh mesh = subdivided(scene.mesh);
  run(state, mesh);
}
BENCHMARK(BM_CageCreature91k)->Unit(benchmark::kMillisecond);

void BM_CageSphere100k(benchmark::State& state) {
  static const cw::Mesh mesh = cw::assets::subdivided_sphere(100000);
  run(state, mesh);
}
BENCHMARK(BM_CageSphere100k)->Unit(benchmark::kMillisecond);

void BM_CageTestShape(benchmark::State& state) {
  static const auto shapes = cw::assets::cage_test_shapes();
  const auto& [name, mesh] = shapes[size_t(state.range(0))];
  state.SetLabel(name);
  run(state, mesh);
}
BENCHMARK(BM_CageTestShape)->DenseRange(0, 9)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
