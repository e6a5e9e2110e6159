// Interactive edits of a deformer stack, timed the way the editor performs them: every edit writes
// the stack as JSON, parses it into a new DeformerStack and applies it to the mesh. Measures what a
// drag step costs when earlier bindings can be reused (the stack's binding cache).
// Default scene mesh: assets/creature.obj (22,884 vertices) with its 150-vertex cage.
// Report medians: --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <nlohmann/json.hpp>

#include "core/deformers/deformer_stack.h"
#include "core/io/obj_io.h"
#include "core/base/resources.h"

using namespace cw;
using json = nlohmann::json;

namespace {

const Mesh& creature() {
  static const Mesh m = read_obj(resource_path("assets/creature.obj"));
  return m;
}

// Distinct across repetitions too, so a forced re-bind never finds an earlier repetition's binding.
int unique_step() {
  static int step = 0;
  return ++step;
}

json lattice_entry(const Mesh& m, const char* interpolation) {
  const Eigen::Vector3d lo = m.V.colwise().minCoeff().transpose(), hi = m.V.colwise().maxCoeff().transpose();
  const Eigen::Vector3d size = (hi - lo) * 1.02, origin = lo - (hi - lo) * 0.01;
  json points = json::array();
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 5; ++i)
        points.push_back({origin.x() + size.x() * i / 4, origin.y() + size.y() * j / 4, origin.z() + size.z() * k / 4});
  return {{"type", "lattice"},         {"dims", {5, 5, 5}},
          {"interpolation", interpolation}, {"fit", "box"},
          {"origin", {origin.x(), origin.y(), origin.z()}}, {"size", {size.x(), size.y(), size.z()}},
          {"points", points}};
}

// Drag one lattice point: each step moves it a little further (new stack, apply). range(0): 0 =
// trilinear, 1 = Bernstein; range(1) = 1 also nudges the lattice box each step (a rest-state edit, so
// the binding cannot be reused: the cost of binding on every step).
void BM_StackLatticePointDrag(benchmark::State& state) {
  const Mesh& m = creature();
  json doc = {{"version", 1}, {"deformers", {lattice_entry(m, state.range(0) ? "bernstein" : "trilinear")}}};
  double step = 0;
  for (auto _ : state) {
    doc["deformers"][0]["points"][62][0] = doc["deformers"][0]["points"][62][0].get<double>() + 1e-3 * (++step);
    if (state.range(1)) doc["deformers"][0]["origin"][0] = doc["deformers"][0]["origin"][0].get<double>() - 1e-9 * unique_step();
    const DeformerStack stack = DeformerStack::parse(doc.dump(), resource_path("assets") + "/stack.json");
    benchmark::DoNotOptimize(stack.apply(m).data());
  }
}
BENCHMARK(BM_StackLatticePointDrag)->Args({0, 0})->Args({0, 1})->Args({1, 0})->Args({1, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

// A cage (mean value coordinates, posed) followed by a twist whose rate is being dragged. range(0) = 1
// also changes the cage entry's rest state each step (its 'grid' field), forcing a re-bind.
void BM_StackCageThenTwistSlider(benchmark::State& state) {
  const Mesh& m = creature();
  json doc = {{"version", 1},
              {"deformers",
               {{{"type", "cage"}, {"cage", resource_path("assets/creature_cage.obj")},
                 {"pose", resource_path("assets/creature_cage_posed.obj")}, {"coords", "mvc"}},
                {{"type", "twist"}, {"axis", "y"}, {"k", 0.0}}}}};
  double k = 0;
  for (auto _ : state) {
    doc["deformers"][1]["k"] = (k += 0.01);
    if (state.range(0)) doc["deformers"][0]["grid"] = 16 + unique_step();
    const DeformerStack stack = DeformerStack::parse(doc.dump(), resource_path("assets") + "/stack.json");
    benchmark::DoNotOptimize(stack.apply(m).data());
  }
}
BENCHMARK(BM_StackCageThenTwistSlider)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
