// What it costs never to leave a half-written file (write_file_atomic: temp file, fsync, rename, fsync
// of the folder), against a plain write + rename without fsync, and what an autosave of the default scene
// costs on the UI thread (scene_to_json of the document with its posed cage inline, then the atomic write).
//   BM_WriteFileAtomic/N: N bytes through write_file_atomic.
//   BM_WriteRenameNoFsync/N: the same bytes, std::ofstream + rename (the cost without durability).
//   BM_AutosaveDefaultScene: scene_to_json + write_file_atomic of assets/default_scene.json's document.
// Run: bench_atomic_write --benchmark_repetitions=5 (report medians). The folder is the temp directory.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>

#include "core/base/resources.h"
#include "core/scene/scene.h"

namespace fs = std::filesystem;

namespace {

std::string bench_path(const char* name) { return (fs::temp_directory_path() / name).string(); }

void BM_WriteFileAtomic(benchmark::State& state) {
  const std::string bytes(size_t(state.range(0)), 'x');
  const std::string path = bench_path("cagewarp_bench_atomic.bin");
  for (auto _ : state) cw::write_file_atomic(path, bytes);
  state.SetBytesProcessed(int64_t(state.iterations()) * state.range(0));
  fs::remove(path);
}
BENCHMARK(BM_WriteFileAtomic)->Arg(1 << 10)->Arg(1 << 20)->Arg(16 << 20)->Unit(benchmark::kMillisecond);

void BM_WriteRenameNoFsync(benchmark::State& state) {
  const std::string bytes(size_t(state.range(0)), 'x');
  const std::string path = bench_path("cagewarp_bench_plain.bin"), tmp = path + ".tmp";
  for (auto _ : state) {
    {
      std::ofstream out(tmp, std::ios::binary);
      out.write(bytes.data(), std::streamsize(bytes.size()));
    }
    fs::rename(tmp, path);
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * state.range(0));
  fs::remove(path);
}
BENCHMARK(BM_WriteRenameNoFsync)->Arg(1 << 10)->Arg(1 << 20)->Arg(16 << 20)->Unit(benchmark::kMillisecond);

void BM_AutosaveDefaultScene(benchmark::State& state) {
  const cw::Scene scene = cw::load_scene(cw::resource_path("assets/default_scene.json"));
  const std::string path = bench_path("cagewarp_bench_session.json");
  size_t size = 0;
  for (auto _ : state) {
    const std::string text = cw::scene_to_json(scene, path);
    cw::write_file_atomic(path, text);
    size = text.size();
  }
  state.counters["bytes"] = double(size);
  fs::remove(path);
}
BENCHMARK(BM_AutosaveDefaultScene)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
