// Animated export of the default scene: assets/creature.obj bound to assets/creature_cage.obj (mean
// value coordinates), a smooth cage pose track rest -> assets/creature_cage_posed.obj -> rest, sampled
// at 120 frames and written as a morph-target GLB. Target: <= 5 s per export.
//   BM_ExportCreature120Frames: sample W * C(t) for 120 frames + write the GLB (binding done once).
//   BM_BindSampleExportCreature: the whole command's work, binding included.
//   BM_SampleCreature120Frames: only the 120 W * C(t) evaluations.
// Run: bench_anim --benchmark_repetitions=5 (report medians).
#include <benchmark/benchmark.h>

#include <filesystem>

#include "core/coordinates/cage_binding.h"
#include "core/animation/gltf_animation_export.h"
#include "core/animation/keyframe_track.h"
#include "core/io/mesh_io.h"
#include "core/base/resources.h"
#include "core/animation/timeline.h"

namespace {

struct CreatureScene {
  cw::Mesh mesh, cage;
  cw::KeyframeTrack pose{"cage"};
  cw::Timeline timeline;
  std::string output;

  CreatureScene() {
    mesh = cw::load_mesh(cw::resource_path("assets/creature.obj"));
    cage = cw::load_mesh(cw::resource_path("assets/creature_cage.obj"));
    const cw::Mesh posed = cw::load_mesh(cw::resource_path("assets/creature_cage_posed.obj"));
    pose.add_key(0, cage.V, cw::Interpolation::Smooth);
    pose.add_key(2.5, posed.V, cw::Interpolation::Smooth);
    pose.add_key(119.0 / 24.0, cage.V);
    timeline.set_fps(24);
    timeline.set_range(0, 119.0 / 24.0);
    output = (std::filesystem::temp_directory_path() / "cagewarp_bench_anim.glb").string();
  }
  std::vector<Eigen::MatrixXd> sample(const cw::CageBinding& binding, const std::vector<double>& times) const {
    std::vector<Eigen::MatrixXd> frames;
    frames.reserve(times.size());
    for (double t : times) frames.push_back(binding.deform(pose.evaluate(t)));
    return frames;
  }
};

const CreatureScene& scene() {
  static const CreatureScene s;
  return s;
}

const cw::CageBinding& binding() {
  static const cw::CageBinding b = cw::bind_cage(scene().mesh.V, scene().cage, cw::CoordMethod::MeanValue);
  return b;
}

void BM_ExportCreature120Frames(benchmark::State& state) {
  const CreatureScene& s = scene();
  const cw::CageBinding& b = binding();
  const std::vector<double> times = s.timeline.frame_times();
  for (auto _ : state) {
    const std::vector<Eigen::MatrixXd> frames = s.sample(b, times);
    cw::write_morph_animation(s.output, s.mesh, times, frames);
  }
  state.counters["frames"] = static_cast<double>(times.size());
  state.counters["vertices"] = s.mesh.num_vertices();
  state.counters["MB"] = static_cast<double>(std::filesystem::file_size(s.output)) / 1e6;
}
BENCHMARK(BM_ExportCreature120Frames)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_BindSampleExportCreature(benchmark::State& state) {
  const CreatureScene& s = scene();
  const std::vector<double> times = s.timeline.frame_times();
  for (auto _ : state) {
    const cw::CageBinding b = cw::bind_cage(s.mesh.V, s.cage, cw::CoordMethod::MeanValue);
    cw::write_morph_animation(s.output, s.mesh, times, s.sample(b, times));
  }
}
BENCHMARK(BM_BindSampleExportCreature)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_SampleCreature120Frames(benchmark::State& state) {
  const CreatureScene& s = scene();
  const cw::CageBinding& b = binding();
  const std::vector<double> times = s.timeline.frame_times();
  for (auto _ : state) benchmark::DoNotOptimize(s.sample(b, times));
}
BENCHMARK(BM_SampleCreature120Frames)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
