// `cagewarp cage`: an automatic cage for a mesh (core/geometry/cage_generation), written as OBJ.
// Bad input ends the command with one line on stderr naming the file; the cage is checked against
// its guarantees before it is written, atomically, so an existing file is never clobbered.
#include <unistd.h>

#include <cstdio>
#include <string>

#include "app/cli_arguments.h"
#include "app/cli_options.h"
#include "app/commands.h"
#include "core/base/error.h"
#include "core/base/resources.h"
#include "core/geometry/cage_generation.h"
#include "core/io/mesh_io.h"
#include "core/io/obj_io.h"

namespace cw::app {
namespace {

const char* const kUsage =
    "usage: cagewarp cage MESH -o CAGE.obj [--faces N] [--offset D] [--symmetry auto|x|y|z|none] [--quiet]\n"
    "\n"
    "Builds a closed, intersection-free triangle cage around MESH (.obj, .gltf or .glb; every part of a\n"
    "glTF scene, in world space) and writes it to CAGE.obj. The cage encloses every mesh vertex with at\n"
    "least the clearance, has at most N triangles and is mirror-symmetric when the mesh is.\n"
    "\n"
    "  --faces N        maximum number of triangles (default 300, at least 4)\n"
    "  --offset D       minimum clearance between mesh and cage, a fraction of the bounding-box diagonal\n"
    "                   (default 0.01)\n"
    "  --symmetry S     auto (default: detect a mirror plane through the bounding-box centre), x, y, z\n"
    "                   (enclose the mesh and its mirror image) or none\n"
    "  -o, --output F   output OBJ; an existing file is replaced only on success\n"
    "  --quiet          no progress or summary on stderr (errors are still printed)\n"
    "  -h, --help       show this help\n"
    "\n"
    "Exit status: 0 on success, 1 on bad input or when no valid cage of at most N triangles exists\n"
    "(the message gives the smallest N that works).\n";

int make_cage(CageArgs& a) {
  check_output_path(a.output);
  if (lower_extension(a.output) != "obj") throw Error(a.output, "the cage is written as OBJ: use a .obj file name");
  check_mesh_extension(a.mesh);
  const Mesh mesh = load_mesh(a.mesh);
  const bool tty = isatty(2) != 0;
  std::string last_stage;
  if (!a.quiet)
    a.options.progress = [&](const std::string& stage, double f) {
      if (tty) std::fprintf(stderr, "\rcage: %-16s %3d%%", stage.c_str(), int(f * 100));
      else if (stage != last_stage) std::fprintf(stderr, "cage: %s\n", stage.c_str());
      last_stage = stage;
      return true;
    };
  CageGenerationReport report;
  Mesh cage;
  try {
    cage = generate_cage(mesh, a.options, &report);
  } catch (...) {
    if (!a.quiet && tty) std::fputc('\n', stderr);
    throw;
  }
  if (!a.quiet && tty) std::fputc('\n', stderr);
  write_obj(a.output, cage);
  if (!a.quiet) {
    const char* axes[] = {"x", "y", "z"};
    std::fprintf(stderr,
                 "cagewarp: cage %s -> %s: %d triangles, %d vertices, volume ratio %.3f (cage / %s), clearance "
                 "%.4f of the diagonal (asked %.4f), symmetry %s, %.2f s (offset surface %d triangles %.2f s, "
                 "simplification %.2f s, checks %.2f s)\n",
                 a.mesh.c_str(), a.output.c_str(), report.triangles, report.vertices, report.volume_ratio,
                 report.reference_is_hull ? "mesh hull" : "mesh", report.clearance / report.diagonal,
                 report.requested_clearance / report.diagonal,
                 report.symmetry_axis >= 0 ? axes[report.symmetry_axis] : "none", report.seconds,
                 report.initial_triangles, report.seconds_surface, report.seconds_simplify, report.seconds_check);
    for (const auto& w : report.warnings) std::fprintf(stderr, "cagewarp: warning: %s\n", w.c_str());
  }
  return 0;
}

}  // namespace

int run_cage(int argc, char** argv) {
  return run_reporting_errors([&] {
    CageArgs args = parse_cage_args(argc, argv);
    if (args.help) {
      std::fputs(kUsage, stdout);
      return 0;
    }
    return make_cage(args);
  });
}

}  // namespace cw::app
