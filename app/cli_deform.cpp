// `cagewarp deform`: batch deformation of a mesh by a posed cage (or a deformer stack), written to
// OBJ / glTF / GLB. Every input problem ends the command with one line on stderr naming the file; the
// output is written atomically after all validation and computation, so an existing file is never
// clobbered or left half-written.
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "app/cli_arguments.h"
#include "app/cli_options.h"
#include "app/commands.h"
#include "core/geometry/cage_2d.h"
#include "core/coordinates/cage_binding.h"
#include "core/coordinates/streamed_cage_deformation.h"
#include "core/geometry/cage_validation.h"
#include "core/deformers/deformer_stack.h"
#include "core/base/error.h"
#include "core/io/gltf_io.h"
#include "core/io/mesh_io.h"
#include "core/base/resources.h"

namespace cw::app {

namespace {

const char* const kUsage =
    "usage: cagewarp deform MESH --cage CAGE --pose POSED_CAGE [--coords METHOD] -o OUT [options]\n"
    "       cagewarp deform MESH --stack STACK.json -o OUT [options]\n"
    "\n"
    "Deforms MESH by the motion of a cage from CAGE (rest) to POSED_CAGE, or by a deformer stack,\n"
    "and writes the result to OUT. MESH, CAGE and POSED_CAGE are .obj, .gltf or .glb files; the format\n"
    "of OUT follows its extension (.obj, .gltf with embedded buffers, or .glb). A glTF MESH written to\n"
    "glTF keeps its materials, textures and node hierarchy; a skinned glTF MESH is deformed in its bind pose\n"
    "and keeps its skin and animations. An OBJ MESH's MTL materials (mtllib/usemtl) go into glTF output.\n"
    "\n"
    "  --cage CAGE        closed, consistently oriented rest cage (an inward cage is flipped, with a warning)\n"
    "  --pose POSED_CAGE  posed cage: vertex positions by index, same vertex count as CAGE; its faces are\n"
    "                     ignored (topology comes from CAGE)\n"
    "  --coords METHOD    cage coordinates: mvc (mean value, default), hc (harmonic), gc (Green),\n"
    "                     bary (barycentric, tetrahedral cages), mvc2d (2D mean value, planar meshes)\n"
    "  --stack STACK.json apply a deformer stack instead of a cage (not combinable with --cage/--pose)\n"
    "  -o, --output OUT   output file (.obj, .gltf or .glb); an existing file is replaced only on success\n"
    "  --topk K           keep the K largest weights per mesh vertex (sparse weights, rows renormalised)\n"
    "  --threads N        worker threads for binding (0 = all hardware threads, default)\n"
    "  --grid N           harmonic coordinates: grid cells along the longest cage axis (default 64)\n"
    "  --cache DIR        harmonic coordinates: cache solved grids in DIR\n"
    "  --keep-normals     keep the input normals instead of recomputing them from the deformed mesh\n"
    "  --move-joints      skinned glTF MESH, cage deformation, glTF OUT: move each joint's bind position with\n"
    "                     the cage too (inverse bind matrices and joint rest transforms recomputed)\n"
    "  --quiet            no progress, warnings or summary on stderr (errors are still printed)\n"
    "  -h, --help         show this help\n"
    "\n"
    "Exit status: 0 on success, 1 on bad input (one line on stderr naming the file and the problem).\n";

// Progress on stderr for binds longer than about a second: one updating line on a terminal,
// a line per quarter otherwise (logs).
class BindProgress {
 public:
  BindProgress(bool quiet, std::string label) : quiet_(quiet), label_(std::move(label)), tty_(isatty(2) != 0) {}
  bool operator()(double fraction) {
    if (quiet_) return true;
    const double elapsed = seconds_since(start_);
    if (elapsed < 1.0) return true;
    const int percent = static_cast<int>(std::min(1.0, std::max(0.0, fraction)) * 100.0);
    if (tty_) {
      if (percent != last_percent_) std::fprintf(stderr, "\r%s: %3d%%", label_.c_str(), percent);
      shown_ = true;
    } else if (percent / 25 > last_percent_ / 25 || last_percent_ < 0) {
      std::fprintf(stderr, "%s: %d%%\n", label_.c_str(), percent);
    }
    last_percent_ = percent;
    return true;
  }
  void finish() {
    if (shown_) std::fprintf(stderr, "\r%s: 100%%\n", label_.c_str());
  }
  static double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  }

 private:
  bool quiet_;
  std::string label_;
  bool tty_;
  bool shown_ = false;
  int last_percent_ = -1;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

void check_finite(const Eigen::MatrixXd& V, const std::string& what) {
  if (!V.allFinite())
    throw Error(what + " produced NaN or infinite positions (mesh vertices exactly on the cage surface?)");
}

// --topk K: the K largest weights per row, renormalised (Green coordinates: of the vertex columns).
void keep_top_k(const DeformArgs& a, CoordMethod method, const Mesh& cage, CageBinding& binding) {
  if (a.topk > 0)
    binding.W = binding.W.top_k(a.topk, true, method == CoordMethod::Green ? cage.V.rows() : Eigen::Index(-1));
}

// --move-joints: the skin's bind-pose joint positions bound to the same cage with the same method and
// options (and top-k) as the mesh, deformed by the same pose, written back into the skin.
void move_joints(const DeformArgs& a, const Mesh& cage, const Mesh& pose, CoordMethod method, const BindOptions& options,
                 Mesh& out) {
  CageBinding joints = bind_cage(skin_joint_positions(out), cage, method, options);
  keep_top_k(a, method, cage, joints);
  const Eigen::MatrixXd moved = joints.W.apply_exact(joints.controls(pose.V));
  check_finite(moved, coord_method_name(method) + " deformation of the joints");
  if (!a.quiet && joints.outside_count > 0)
    std::fprintf(stderr, "cagewarp: warning: %s: %d joints lie outside the cage %s\n", a.mesh.c_str(),
                 joints.outside_count, a.cage.c_str());
  move_skin_joints(out, moved);
}

int deform(const DeformArgs& a) {
  using clock = std::chrono::steady_clock;
  check_output_path(a.output);  // unknown extension or missing folder: fail before any work
  check_mesh_extension(a.mesh);
  CoordMethod method = CoordMethod::MeanValue;
  if (a.stack.empty()) {
    check_mesh_extension(a.cage);
    check_mesh_extension(a.pose);
    method = parse_coord_method(a.coords);
  }

  if (a.move_joints && lower_extension(a.output) == "obj")
    throw Error(a.output, "--move-joints needs a .gltf or .glb output (OBJ has no skin)");
  Mesh mesh = load_mesh(a.mesh);
  if (a.move_joints && skin_joint_positions(mesh).rows() == 0)
    throw Error(a.mesh, "--move-joints: the mesh has no skinned primitive (no joints to move)");
  if (!a.quiet && mesh.gltf)
    for (const auto& w : mesh.gltf->warnings) std::fprintf(stderr, "cagewarp: warning: %s\n", w.c_str());
  // The output is the input with new positions: moved, not copied (faces and UVs of a big mesh are
  // hundreds of MB). Until then `out` is the input mesh.
  Mesh out = std::move(mesh);
  std::string summary;
  if (!a.stack.empty()) {
    const DeformerStack stack = DeformerStack::load(a.stack);
    const auto t0 = clock::now();
    const Eigen::Index stack_input_rows = out.V.rows();
    out.V = stack.apply(out);
    const double deform_s = BindProgress::seconds_since(t0);
    if (out.V.rows() != stack_input_rows || out.V.cols() != 3)
      throw Error(a.stack, "deformer stack returned the wrong number of positions");
    check_finite(out.V, a.stack);
    char line[512];
    std::snprintf(line, sizeof line, "%d mesh vertices deformed by stack %s; deform %.3f s", out.num_vertices(),
                  a.stack.c_str(), deform_s);
    summary = line;
  } else {
    Mesh cage = load_mesh(a.cage);
    // A single planar polygon with the mesh in its plane (or a triangle for bary) is a 2D cage:
    // bind_cage validates those itself (simple polygon, non-zero area). Everything else, a planar
    // polygon around a 3D mesh included, must be a closed, oriented 3D cage.
    const bool cage_2d = cage.F.size() == 1 && (is_planar_setup(out.V, cage) ||
                                                (method == CoordMethod::Barycentric && cage.F[0].size() == 3));
    const Eigen::Index cage_vertices = cage.V.rows();
    // glTF splits vertices at seams; weld them so the cage is closed (the pose is mapped the same way).
    const bool cage_from_gltf = cage.gltf && !cage.gltf->blocks.empty();  // not an OBJ's materials
    const std::vector<int> kept = cage_from_gltf ? weld_coincident_vertices(cage) : std::vector<int>{};
    const CageReport report = cage_2d ? CageReport{} : validate_cage(cage);
    Mesh pose = load_mesh(a.pose);
    if (pose.V.rows() != cage_vertices)
      throw Error(a.pose, "posed cage has " + std::to_string(pose.V.rows()) + " vertices but the cage " + a.cage +
                              " has " + std::to_string(cage_vertices));
    if (!kept.empty()) {
      Eigen::MatrixXd welded(static_cast<Eigen::Index>(kept.size()), 3);
      for (size_t k = 0; k < kept.size(); ++k) welded.row(static_cast<Eigen::Index>(k)) = pose.V.row(kept[k]);
      pose.V = std::move(welded);
    }
    if (!a.quiet)
      for (const auto& w : report.warnings) std::fprintf(stderr, "cagewarp: warning: %s\n", w.c_str());

    BindOptions options;
    options.grid = a.grid;
    options.threads = a.threads;
    options.cache_dir = a.cache;
    BindProgress progress(a.quiet, "binding (" + coord_method_name(method) + ")");
    const auto t0 = clock::now();
    // Batch output in full double precision, W bound and applied block by block (never stored whole).
    StreamedDeformation deformed = deform_cage_streamed(out.V, cage, pose.V, method, options, a.topk,
                                                        [&](double f) { return progress(f); });
    progress.finish();
    const double bind_s = BindProgress::seconds_since(t0);
    if (deformed.V.rows() != out.V.rows()) throw Error("binding returned the wrong number of positions");
    check_finite(deformed.V, coord_method_name(method) + " deformation");
    out.V = std::move(deformed.V);
    if (!a.quiet)
      for (const auto& w : deformed.warnings) std::fprintf(stderr, "cagewarp: warning: %s: %s\n", a.cage.c_str(), w.c_str());
    if (!a.quiet && deformed.outside_count > 0)
      std::fprintf(stderr, "cagewarp: warning: %s: %d mesh vertices lie outside the cage %s\n", a.mesh.c_str(),
                   deformed.outside_count, a.cage.c_str());
    if (a.move_joints) move_joints(a, cage, pose, method, options, out);
    char line[512];
    std::snprintf(line, sizeof line,
                  "%d mesh vertices, cage %d vertices / %d faces, %d vertices outside the cage; %s%s bind and deform "
                  "%.3f s",
                  out.num_vertices(), cage.num_vertices(), cage.num_faces(), deformed.outside_count,
                  coord_method_name(method).c_str(), a.topk > 0 ? (" top-" + std::to_string(a.topk)).c_str() : "",
                  bind_s);
    summary = line;
  }

  SaveOptions save;
  save.recompute_normals = !a.keep_normals;
  save_mesh(a.output, out, save);
  if (!a.quiet) std::fprintf(stderr, "cagewarp: %s -> %s\n", summary.c_str(), a.output.c_str());
  return 0;
}

}  // namespace

int run_deform(int argc, char** argv) {
  return run_reporting_errors([&] {
    const DeformArgs args = parse_deform_args(argc, argv);
    if (args.help) {
      std::fputs(kUsage, stdout);
      return 0;
    }
    return deform(args);
  });
}

}  // namespace cw::app
