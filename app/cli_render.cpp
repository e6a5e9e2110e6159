// `cagewarp render`: headless screenshot of a scene (or mesh + cage + pose, or mesh + deformer stack)
// through EGL — no display needed. One image is deformed on the CPU by W bound and applied block by
// block (deform_cage_streamed: W is never stored); a heatmap and animation frames keep W on the GPU (the
// same path as the editor). A deformer stack runs on the CPU (cw::DeformerStack); CPU positions go
// through the renderer's set_deformed_positions. With --frames, frames of the scene's animation
// (core/scene/scene_animation.h, the same evaluation as export-anim) are rendered with one fixed camera;
// an animation that only moves the cage keeps W on the GPU and uploads C(t) per frame.
// PNGs are written atomically. Output is deterministic (fixed MSAA, no time state).
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/cli_arguments.h"
#include "app/cli_options.h"
#include "app/commands.h"
#include "core/coordinates/cage_binding.h"
#include "core/coordinates/streamed_cage_deformation.h"
#include "core/base/error.h"
#include "core/deformers/deformer_stack.h"
#include "core/io/mesh_io.h"
#include "core/io/mesh_materials.h"
#include "core/base/resources.h"
#include "core/scene/scene.h"
#include "core/scene/scene_animation.h"
#include "core/animation/timeline.h"
#include "render/camera.h"
#include "render/context.h"
#include "render/renderer.h"

namespace cw::app {

namespace {

const char* const kUsage =
    "usage: cagewarp render [SCENE.json] -o shot.png [options]\n"
    "       cagewarp render MESH [--cage CAGE --pose POSED_CAGE --coords METHOD] -o shot.png [options]\n"
    "       cagewarp render MESH --stack STACK.json -o shot.png [options]\n"
    "       cagewarp render SCENE.json --frames A:B -o frame_%04d.png [--fps N] [options]\n"
    "\n"
    "Renders a scene headlessly (EGL, no display needed) to a PNG. Without SCENE or MESH the bundled\n"
    "default scene is rendered. The camera frames the mesh unless the scene stores a camera.\n"
    "A deformer stack (--stack, or the scene's \"stack\" field; README's 'Deformer stack files') deforms the mesh\n"
    "after the cage. --frames renders frames A..B of the scene's \"animation\" section\n"
    "(README's 'Animation') with one camera framing every frame; -o is then a printf-style pattern\n"
    "with one frame number (%d or %0Nd, e.g. frame_%04d.png; %% for a literal %).\n"
    "\n"
    "  -o, --output FILE   output .png (replaced only on success)\n"
    "  --size WxH          image size in pixels (default 1280x960)\n"
    "  --view NAME         front, back, side, top or three-quarter (default: scene camera or three-quarter)\n"
    "  --yaw DEG           camera yaw about +y (overrides --view)\n"
    "  --pitch DEG         camera pitch above the ground plane (overrides --view)\n"
    "  --zoom F            magnification: 2 = twice as close (default 1)\n"
    "  --cage CAGE         rest cage for MESH; --pose POSED_CAGE its posed vertices; --coords METHOD\n"
    "                      mvc (default), hc, gc, bary, mvc2d\n"
    "  --stack STACK.json  deformer stack applied after the cage (replaces a scene's \"stack\")\n"
    "  --frames A:B        render animation frames A..B (inclusive, 0-based; A alone = one frame);\n"
    "                      like export-anim: the scene's animation, then its deformer stack with its keys\n"
    "  --fps N             frames per second of the animation (overrides animation.fps; > 0)\n"
    "  --no-cage           do not draw the cage wireframe and handles\n"
    "  --no-grid           do not draw the ground grid\n"
    "  --wireframe         draw the mesh edges\n"
    "  --heatmap J         colour the mesh by the weights of control J (viridis; replaces the materials)\n"
    "  --clay              clay shading instead of the mesh's own materials (glTF base colour factor and\n"
    "                      texture, or the OBJ's MTL Kd / map_Kd); meshes without materials are always clay\n"
    "  -h, --help          show this help\n"
    "\n"
    "Exit status: 0 on success, 1 on bad input or when no OpenGL 4.1 context can be created.\n";

Scene make_scene(const RenderArgs& a) {
  const bool is_scene = a.input.empty() || lower_extension(a.input) == "json";
  if (is_scene) {
    if (!a.cage.empty() || !a.pose.empty() || !a.coords.empty())
      throw Error(a.input.empty() ? "--cage" : a.input, "--cage/--pose/--coords go with a MESH, not a scene file");
    return load_scene(a.input.empty() ? resource_path("assets/default_scene.json") : a.input);
  }
  if (!a.pose.empty() && a.cage.empty()) throw Error("--pose", "needs --cage (the rest cage)");
  Scene scene = scene_from_files(a.input, a.cage);
  if (!a.coords.empty()) scene.method = parse_coord_method(a.coords);
  if (!a.pose.empty()) scene.posed_cage = load_pose(a.pose, *scene.cage);
  return scene;
}

std::string scene_file(const RenderArgs& a) {
  return a.input.empty() ? resource_path("assets/default_scene.json") : a.input;
}

}  // namespace

int run_render(int argc, char** argv) {
  const RenderArgs args = parse_render_args(argc, argv);
  if (args.help) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  const bool animated = !args.frames.empty();
  {
    // Fail before binding/rendering when the result could not be written anyway.
    std::error_code ec;
    const std::filesystem::path folder = std::filesystem::path(args.output).parent_path();
    if (!folder.empty() && !std::filesystem::is_directory(folder, ec))
      throw Error(args.output, "output folder does not exist");
  }

  Scene scene = make_scene(args);
  if (!args.stack.empty()) {
    scene.stack_file = args.stack;
    scene.stack = std::make_shared<const DeformerStack>(DeformerStack::load(args.stack));
  }

  // Animation frames: parsed and range-checked before any GL work, so bad input fails fast.
  std::optional<SceneAnimation> animation;
  std::vector<int> frame_numbers;
  std::vector<double> times;
  if (animated) {
    if (!args.input.empty() && lower_extension(args.input) != "json")
      throw Error("--frames", "renders the \"animation\" section of a SCENE.json, not a mesh file");
    animation = load_scene_animation(scene_file(args), scene);
    if (args.fps > 0) animation->timeline.set_fps(args.fps);
    const auto [first, last] = parse_frame_range(args.frames, "--frames");
    times = animation->timeline.frame_times(first, last);
    for (int f = first; f <= last; ++f) frame_numbers.push_back(f);
    animation->bind(scene);
    if (args.heatmap >= 0 && scene.has_cage() && !scene.binding_usable()) bind_scene(scene);
  } else if (scene.has_cage() && !scene.binding_usable() && args.heatmap >= 0) {
    bind_scene(scene);
  }
  // One image without a heatmap needs W only once: bound and applied block by block, never stored
  // (the GPU then draws CPU positions).
  const bool streamed = !animated && args.heatmap < 0 && scene.has_cage() && !scene.binding_usable();

  // Deformed positions per image (CPU; for framing and for non-linear deformers) and posed cages.
  std::vector<Eigen::MatrixXd> positions, cages;
  if (animated) {
    for (double t : times) {
      positions.push_back(animation->positions_at(t));
      cages.push_back(animation->cage_at(t));
    }
  } else {
    Eigen::MatrixXd deformed = scene.mesh->V;
    if (streamed)
      deformed = deform_cage_streamed(scene.mesh->V, *scene.cage, scene.posed_cage, scene.method, scene.bind_options).V;
    else if (scene.binding_usable())
      deformed = scene.binding->deform(scene.posed_cage);
    // Non-linear deformers run on the CPU after the cage; the GPU draws their result (identity W).
    if (scene.stack) deformed = scene.stack->apply(deformed, scene.mesh->F);
    positions.push_back(std::move(deformed));
    cages.push_back(scene.has_cage() ? scene.posed_cage : Eigen::MatrixXd());
  }
  // W stays on the GPU and only C changes when the image is W * C(posed cage).
  const bool gpu_weights = scene.binding_usable() && (animated ? animation->cage_pose_only() : !scene.stack);

  if (args.heatmap >= 0) {
    if (!scene.binding_usable() || args.heatmap >= scene.binding->W.cols())
      throw Error("--heatmap", "control " + std::to_string(args.heatmap) + " does not exist (" +
                                   std::to_string(scene.binding_usable() ? scene.binding->W.cols() : 0) +
                                   " controls)");
  }

  // Headless context first: a missing GPU/driver is reported before any drawing work.
  OffscreenContext context;
  Renderer renderer;
  const Mesh& mesh = *scene.mesh;
  renderer.set_mesh(mesh);
  if (!args.clay) {
    const MeshMaterials materials = read_mesh_materials(mesh);
    for (const std::string& w : materials.warnings) std::fprintf(stderr, "cagewarp: warning: %s\n", w.c_str());
    renderer.set_materials(mesh, materials);
  }
  if (gpu_weights) renderer.set_weights(scene.binding->W);
  const bool draw_cage = scene.has_cage() && !args.no_cage;
  if (draw_cage) {
    renderer.set_cage(cages.front(), scene.cage->F);
    renderer.set_selected_handles(scene.selection);
  } else {
    renderer.style().show_cage = false;
    renderer.style().show_handles = false;
  }
  renderer.style().show_grid = !args.no_grid;
  renderer.style().show_wireframe = args.wireframe;
  // Line widths and handle sizes follow the image size (1 at 720 pixels), so thumbnails stay readable.
  renderer.style().pixel_scale = std::clamp(static_cast<float>(std::min(args.width, args.height)) / 720.0f, 0.5f, 4.0f);

  // One camera for every image, framing all deformed positions (and posed cages), so motion shows.
  // Long animations of big meshes frame a strided subset (at most ~2 million points).
  Eigen::Index total = 0;
  for (size_t k = 0; k < positions.size(); ++k) total += positions[k].rows() + (draw_cage ? cages[k].rows() : 0);
  const Eigen::Index stride = std::max<Eigen::Index>(1, total / 2000000 + 1);
  std::vector<Eigen::Vector3d> points;
  points.reserve(static_cast<size_t>(total / stride + positions.size() + 1));
  auto add_points = [&](const Eigen::MatrixXd& P, Eigen::Index step) {
    for (Eigen::Index i = 0; i < P.rows(); i += step) points.push_back(P.row(i).transpose());
  };
  for (size_t k = 0; k < positions.size(); ++k) {
    add_points(positions[k], stride);
    if (draw_cage) add_points(cages[k], 1);
  }
  Eigen::MatrixXd framed(static_cast<Eigen::Index>(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i) framed.row(static_cast<Eigen::Index>(i)) = points[i].transpose();
  Camera camera;
  const float aspect = static_cast<float>(args.width) / static_cast<float>(args.height);
  if (scene.camera_from_file && args.view.empty() && !args.yaw_given && !args.pitch_given) {
    const Eigen::Vector3d lo = bbox_min(framed), hi = bbox_max(framed);
    camera.frame(glm::vec3(lo.x(), lo.y(), lo.z()), glm::vec3(hi.x(), hi.y(), hi.z()), aspect);  // scene size
    camera.target = glm::vec3(scene.camera.target.x(), scene.camera.target.y(), scene.camera.target.z());
    camera.yaw = static_cast<float>(scene.camera.yaw);
    camera.pitch = static_cast<float>(scene.camera.pitch);
    camera.distance = static_cast<float>(scene.camera.distance);
    camera.fov_y = static_cast<float>(scene.camera.fov);
  } else {
    camera.set_view(args.view.empty() ? StandardView::ThreeQuarter : parse_standard_view(args.view.c_str()));
    if (args.yaw_given) camera.yaw = args.yaw;
    if (args.pitch_given) camera.pitch = args.pitch;
    camera.frame(framed, aspect);
  }
  camera.zoom(1.0f / args.zoom);

  for (size_t k = 0; k < positions.size(); ++k) {
    if (gpu_weights) renderer.set_controls(scene.binding->controls(cages[k]));
    else renderer.set_deformed_positions(positions[k]);
    if (k == 0 && args.heatmap >= 0) {
      if (gpu_weights) {
        renderer.set_heatmap_column(args.heatmap);
      } else {
        // The GPU holds identity weights for CPU positions, so the column of W comes from the CPU.
        Eigen::MatrixXd unit = Eigen::MatrixXd::Zero(scene.binding->W.cols(), 3);
        unit(args.heatmap, 0) = 1.0;
        const Eigen::VectorXd column = scene.binding->W.apply(unit).col(0);
        double lo = std::min(0.0, column.minCoeff()), hi = std::max(0.0, column.maxCoeff());
        if (hi - lo < 1e-12) hi = lo + 1.0;
        renderer.set_heatmap_values(column, lo, hi);
      }
    }
    if (draw_cage && k > 0) renderer.set_cage_positions(cages[k]);
    const Image image = renderer.render_image(camera, args.width, args.height);
    write_png(animated ? frame_file(args.output, frame_numbers[k]) : args.output, image);
  }
  if (animated)
    std::fprintf(stderr, "render: %zu frames (%s at %g fps) -> %s\n", positions.size(), args.frames.c_str(),
                 animation->timeline.fps(), args.output.c_str());
  return 0;
}

}  // namespace cw::app
