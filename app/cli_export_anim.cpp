// `cagewarp export-anim SCENE.json -o out.glb [--fps N] [--frames A:B] [--step]`: samples the scene's
// "animation" section (schema: README's 'Animation') into an animated glTF / GLB.
//   morph export: per frame, rest mesh -> [skeleton LBS] -> [cage pose W*C(t) | lattice W*C(t)]
//                 -> [object path T(t)] -> [global deformers with keyed parameters] -> [moving lattice tool],
//                 written as one morph target per frame driven by a weights animation;
//   skin export:  a skeleton-only animation is written as a glTF skin with joint rotation channels;
//                 a cage-pose animation with "export": "skin" as one translation-only joint per cage
//                 vertex with fitted weights (core/animation/cage_skin), its deviation from W*C(t) reported.
// Every problem is one cw::Error naming the scene file and the JSON location; the output is written
// atomically after everything has been computed.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <tuple>
#include <vector>

#include "app/cli_arguments.h"
#include "app/commands.h"
#include "core/base/error.h"
#include "core/animation/cage_skin.h"
#include "core/animation/gltf_animation_export.h"
#include "core/base/resources.h"
#include "core/scene/scene.h"
#include "core/scene/scene_animation.h"
#include "core/animation/timeline.h"

namespace cw::app {
namespace {

const char* const kUsage =
    "usage: cagewarp export-anim SCENE.json -o OUT.glb [--fps N] [--frames A:B] [--step] [--quiet]\n"
    "\n"
    "Samples the \"animation\" section of SCENE.json (cage pose keys, keyed deformer parameters, a\n"
    "moving lattice tool, an object path, skeleton pose keys; see README's 'Animation') and writes\n"
    "an animated glTF: morph targets per frame with a weights animation, or, for a skeleton-only\n"
    "animation, a skin with joint rotation channels, or, for a cage-pose animation with\n"
    "\"export\": \"skin\", one translation-only joint per cage vertex with 4 or 8 fitted weights per\n"
    "vertex (\"influences\"); the summary then gives the deviation from the exact deformation.\n"
    "OUT is .glb (binary) or .gltf (embedded buffer).\n"
    "\n"
    "  -o, --output OUT  output file; an existing file is replaced only on success\n"
    "  --fps N           frames per second (overrides animation.fps; default 24)\n"
    "  --frames A:B      export frames A..B only (inclusive, 0-based)\n"
    "  --step            STEP interpolation between frames instead of LINEAR\n"
    "  --quiet           no summary on stderr\n"
    "  -h, --help        show this help\n";


// A cage-pose animation as a skin: one joint per cage vertex, fitted weights, deviation reported.
void export_cage_skin(const ExportAnimArgs& args, Scene& scene, SceneAnimation& anim, const std::vector<double>& times,
                      int first, int last) {
  const Eigen::Index joints = scene.cage->V.rows();
  if (joints > kMaxCageSkinJoints)
    throw Error(args.scene, "animation.export \"skin\": the cage has " + std::to_string(joints) +
                                " vertices, more than the 65,535 joints a glTF skin can index");
  anim.bind(scene);  // binds once; controls per frame
  std::vector<Eigen::MatrixXd> cages, frames;
  for (double t : times) {
    cages.push_back(anim.cage_at(t));
    frames.push_back(anim.positions_at(t));
  }
  CageSkin skin = make_cage_skin(scene.mesh->V, *scene.binding, times, cages, frames,
                                 anim.influences > 0 ? anim.influences : 4, args.output);
  skin.animation.step = args.step;
  const std::string bytes =
      format_cage_skin_animation(*scene.mesh, skin.animation, lower_extension(args.output) == "glb", args.output);
  write_file_atomic(args.output, bytes);
  if (!args.quiet)
    std::fprintf(stderr, "export-anim: %zu frames (%d:%d at %g fps), %d vertices, %s -> %s\n", times.size(), first,
                 last, anim.timeline.fps(), scene.mesh->num_vertices(),
                 describe_cage_skin(skin.report, bytes.size()).c_str(), args.output.c_str());
}

}  // namespace

int run_export_anim(int argc, char** argv) {
  const ExportAnimArgs args = parse_export_anim_args(argc, argv);
  if (args.help) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (args.scene.empty()) throw Error("export-anim", "missing SCENE.json (see cagewarp export-anim --help)");
  if (args.output.empty()) throw Error("export-anim", "missing -o OUT.glb");
  {
    const std::string ext = lower_extension(args.output);
    if (ext != "glb" && ext != "gltf") throw Error(args.output, "export-anim writes .glb or .gltf");
  }
  Scene scene = load_scene(args.scene);
  SceneAnimation anim = load_scene_animation(args.scene, scene);
  if (args.fps > 0) anim.timeline.set_fps(args.fps);
  int first = 0, last = anim.timeline.frame_count() - 1;
  if (!args.frames.empty()) std::tie(first, last) = parse_frame_range(args.frames, "--frames");
  const std::vector<double> times = anim.timeline.frame_times(first, last);
  const bool loop = anim.timeline.loop();
  const Mesh& mesh = *scene.mesh;

  const bool skeleton_only = anim.skeleton_only();
  const bool cage_skin = anim.export_mode == "skin" && anim.cage_pose_only();
  if (anim.export_mode == "skin" && !skeleton_only && !cage_skin)
    throw Error(args.scene, "animation.export \"skin\" needs a skeleton-only or a cage-pose-only animation "
                            "(other tracks are present)");
  if (anim.influences > 0 && !cage_skin)
    throw Error(args.scene, "animation.influences applies only to a cage-pose animation exported as \"skin\"");
  if (cage_skin) {
    export_cage_skin(args, scene, anim, times, first, last);
    return 0;
  }
  if (skeleton_only && anim.export_mode != "morph") {
    SkinnedAnimation skinned;
    skinned.skeleton = anim.skeleton->skeleton;
    skinned.weights = anim.skeleton->weights;
    skinned.times = times;
    for (double t : times) skinned.poses.push_back(anim.skeleton->at(t, loop));
    skinned.step = args.step;
    write_skinned_animation(args.output, mesh, skinned);
    if (!args.quiet)
      std::fprintf(stderr, "export-anim: %zu frames (%d:%d at %g fps), skin with %d joints -> %s\n", times.size(),
                   first, last, anim.timeline.fps(), skinned.skeleton.size(), args.output.c_str());
    return 0;
  }

  anim.bind(scene);  // binds once; controls per frame
  std::vector<Eigen::MatrixXd> frames;
  frames.reserve(times.size());
  for (double t : times) frames.push_back(anim.positions_at(t));
  MorphExportOptions options;
  options.step = args.step;
  write_morph_animation(args.output, mesh, times, frames, options);
  if (!args.quiet)
    std::fprintf(stderr, "export-anim: %zu frames (%d:%d at %g fps), %d vertices, morph targets -> %s\n",
                 times.size(), first, last, anim.timeline.fps(), mesh.num_vertices(), args.output.c_str());
  return 0;
}

}  // namespace cw::app
