// Mesh file I/O speed on a 100k-vertex mesh (a 316 x 316 grid of quads with UVs and normals):
// OBJ parse / format, glTF (GLB) export and import. In-memory, so disk speed does not enter.
#include <benchmark/benchmark.h>

#include "core/io/gltf_io.h"
#include "core/io/obj_io.h"

namespace {

cw::Mesh grid_mesh(int n) {
  cw::Mesh m;
  const int side = n + 1;
  m.V.resize(side * side, 3);
  m.UV.resize(side * side, 2);
  for (int j = 0; j < side; ++j)
    for (int i = 0; i < side; ++i) {
      const double x = i / double(n), y = j / double(n);
      m.V.row(j * side + i) << x, y, 0.1 * std::sin(7 * x) * std::cos(5 * y);
      m.UV.row(j * side + i) << x, y;
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * side + i;
      m.F.push_back({a, a + 1, a + side + 1, a + side});
    }
  m.FUV = m.F;
  m.N = cw::vertex_normals(m.V, cw::triangulate(m.F));
  m.FN = m.F;
  return m;
}

const cw::Mesh& mesh100k() {
  static const cw::Mesh m = grid_mesh(316);  // 317^2 = 100,489 vertices
  return m;
}

void BM_ObjParse100k(benchmark::State& state) {
  const std::string text = cw::format_obj(mesh100k());
  for (auto _ : state) benchmark::DoNotOptimize(cw::parse_obj(text, "bench.obj"));
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * text.size()));
}
BENCHMARK(BM_ObjParse100k)->Unit(benchmark::kMillisecond);

void BM_ObjFormat100k(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(cw::format_obj(mesh100k()));
}
BENCHMARK(BM_ObjFormat100k)->Unit(benchmark::kMillisecond);

void BM_GlbExportFromObj100k(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(cw::format_gltf(mesh100k(), true));
}
BENCHMARK(BM_GlbExportFromObj100k)->Unit(benchmark::kMillisecond);

void BM_GlbImport100k(benchmark::State& state) {
  const std::string glb = cw::format_gltf(mesh100k(), true);
  for (auto _ : state) benchmark::DoNotOptimize(cw::parse_gltf(glb, "bench.glb", "."));
}
BENCHMARK(BM_GlbImport100k)->Unit(benchmark::kMillisecond);

void BM_GlbReexportDeformed100k(benchmark::State& state) {
  cw::Mesh m = cw::parse_gltf(cw::format_gltf(mesh100k(), true), "bench.glb", ".");
  m.V.col(2) *= 2.0;
  for (auto _ : state) benchmark::DoNotOptimize(cw::format_gltf(m, true));
}
BENCHMARK(BM_GlbReexportDeformed100k)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
