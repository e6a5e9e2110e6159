// libFuzzer target: scene files with their "animation" section, as `cagewarp export-anim` reads them: load
// the scene and its animation, list the frame times, bind, and evaluate the first and last frame. The
// scratch folder holds mesh.obj, cage.obj and cage_posed.obj for the scene to name.
#include "core/animation/timeline.h"
#include "core/scene/scene.h"
#include "core/scene/scene_animation.h"
#include "tests/fuzz/fuzz_harness.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return cw::fuzz::expect_result_or_error([&] {
    const std::string path = cw::fuzz::write_input("scene.json", data, size);
    cw::Scene scene = cw::load_scene(path);
    cw::SceneAnimation anim = cw::load_scene_animation(path, scene);
    const std::vector<double> times = anim.timeline.frame_times(0, anim.timeline.frame_count() - 1);
    anim.bind(scene);
    if (!times.empty()) {
      anim.positions_at(times.front());
      anim.positions_at(times.back());
    }
  });
}
