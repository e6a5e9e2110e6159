// `cagewarp render`: headless screenshot of a scene (or mesh + cage + pose) through EGL — no display
// needed. The mesh is deformed on the GPU by the binding's weight matrix (the same path as the
// editor), and the PNG is written atomically. Output is deterministic (fixed MSAA, no time state).
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "app/commands.h"
#include "core/cage_binding.h"
#include "core/error.h"
#include "core/mesh_io.h"
#include "core/resources.h"
#include "core/scene.h"
#include "render/camera.h"
#include "render/context.h"
#include "render/renderer.h"

namespace cw::app {

namespace {

const char* const kUsage =
    "usage: cagewarp render [SCENE.json] -o shot.png [options]\n"
    "       cagewarp render MESH [--cage CAGE --pose POSED_CAGE --coords METHOD] -o shot.png [options]\n"
    "\n"
    "Renders a scene headlessly (EGL, no display needed) to a PNG. Without SCENE or MESH the bundled\n"
    "default scene is rendered. The camera frames the mesh unless the scene stores a camera.\n"
    "\n"
    "  -o, --output FILE   output .png (replaced only on success)\n"
    "  --size WxH          image size in pixels (default 1280x960)\n"
    "  --view NAME         front, back, side, top or three-quarter (default: scene camera or three-quarter)\n"
    "  --yaw DEG           camera yaw about +y (overrides --view)\n"
    "  --pitch DEG         camera pitch above the ground plane (overrides --view)\n"
    "  --zoom F            magnification: 2 = twice as close (default 1)\n"
    "  --cage CAGE         rest cage for MESH; --pose POSED_CAGE its posed vertices; --coords METHOD\n"
    "                      mvc (default), hc, gc, bary, mvc2d\n"
    "  --no-cage           do not draw the cage wireframe and handles\n"
    "  --no-grid           do not draw the ground grid\n"
    "  --wireframe         draw the mesh edges\n"
    "  --heatmap J         colour the mesh by the weights of control J (viridis)\n"
    "  -h, --help          show this help\n"
    "\n"
    "Exit status: 0 on success, 1 on bad input or when no OpenGL 4.1 context can be created.\n";

struct RenderArgs {
  std::string input, cage, pose, coords, output;
  int width = 1280, height = 960;
  std::string view;
  bool yaw_given = false, pitch_given = false;
  float yaw = 0.0f, pitch = 0.0f, zoom = 1.0f;
  bool no_cage = false, no_grid = false, wireframe = false, help = false;
  int heatmap = -1;
};

float parse_float(const std::string& option, const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
    throw Error(option, "expects a number, got '" + text + "'");
  return static_cast<float>(v);
}

int parse_int(const std::string& option, const std::string& text, int min_value) {
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno == ERANGE || v < min_value || v > 1000000000)
    throw Error(option, "expects an integer >= " + std::to_string(min_value) + ", got '" + text + "'");
  return static_cast<int>(v);
}

void parse_size(const std::string& text, int& w, int& h) {
  const auto x = text.find_first_of("xX");
  if (x == std::string::npos) throw Error("--size", "expects WxH (e.g. 1280x960), got '" + text + "'");
  w = parse_int("--size", text.substr(0, x), 1);
  h = parse_int("--size", text.substr(x + 1), 1);
  if (w > 16384 || h > 16384) throw Error("--size", "at most 16384 pixels per side, got '" + text + "'");
}

RenderArgs parse_args(int argc, char** argv) {
  RenderArgs a;
  for (int i = 0; i < argc; ++i) {
    std::string arg = argv[i];
    std::string value;
    bool inline_value = false;
    if (arg.rfind("--", 0) == 0) {
      const auto eq = arg.find('=');
      if (eq != std::string::npos) {
        value = arg.substr(eq + 1);
        arg = arg.substr(0, eq);
        inline_value = true;
      }
    }
    auto next = [&]() -> std::string {
      if (inline_value) return value;
      if (i + 1 >= argc) throw Error(arg, "missing value");
      return argv[++i];
    };
    if (arg == "-h" || arg == "--help") a.help = true;
    else if (arg == "-o" || arg == "--output") a.output = next();
    else if (arg == "--size") parse_size(next(), a.width, a.height);
    else if (arg == "--view") { a.view = next(); parse_standard_view(a.view.c_str()); }
    else if (arg == "--yaw") { a.yaw = parse_float(arg, next()); a.yaw_given = true; }
    else if (arg == "--pitch") {
      a.pitch = parse_float(arg, next());
      if (a.pitch < -89.0f || a.pitch > 89.0f) throw Error(arg, "expects degrees in [-89, 89]");
      a.pitch_given = true;
    }
    else if (arg == "--zoom") {
      a.zoom = parse_float(arg, next());
      if (a.zoom <= 0.0f) throw Error(arg, "expects a positive factor");
    }
    else if (arg == "--cage") a.cage = next();
    else if (arg == "--pose") a.pose = next();
    else if (arg == "--coords") { a.coords = next(); parse_coord_method(a.coords); }
    else if (arg == "--no-cage") a.no_cage = true;
    else if (arg == "--no-grid") a.no_grid = true;
    else if (arg == "--wireframe") a.wireframe = true;
    else if (arg == "--heatmap") a.heatmap = parse_int(arg, next(), 0);
    else if (!arg.empty() && arg[0] == '-') throw Error(arg, "unknown option (see cagewarp render --help)");
    else if (a.input.empty()) a.input = arg;
    else throw Error(arg, "unexpected argument: one SCENE.json or MESH only");
  }
  return a;
}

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

}  // namespace

int run_render(int argc, char** argv) {
  const RenderArgs args = parse_args(argc, argv);
  if (args.help) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (args.output.empty()) throw Error("-o", "missing output file (cagewarp render ... -o shot.png)");
  if (lower_extension(args.output) != "png") throw Error(args.output, "output must be a .png file");
  {
    // Fail before binding/rendering when the result could not be written anyway.
    std::error_code ec;
    const std::filesystem::path folder = std::filesystem::path(args.output).parent_path();
    if (!folder.empty() && !std::filesystem::is_directory(folder, ec))
      throw Error(args.output, "output folder does not exist");
  }

  Scene scene = make_scene(args);
  if (scene.has_cage() && !scene.binding_usable()) bind_scene(scene);

  // Headless context first: a missing GPU/driver is reported before any drawing work.
  OffscreenContext context;
  Renderer renderer;
  const Mesh& mesh = *scene.mesh;
  renderer.set_mesh(mesh);
  Eigen::MatrixXd deformed = mesh.V;  // CPU copy only for framing / stacks
  if (scene.binding_usable()) {
    renderer.set_weights(scene.binding->W);
    renderer.set_controls(scene.binding->controls(scene.posed_cage));
    deformed = scene.binding->deform(scene.posed_cage);
  }
  if (scene.stack) {
    // Non-linear deformers run on the CPU after the cage; the GPU draws their result (identity W).
    Mesh cage_deformed = mesh;
    cage_deformed.V = deformed;
    deformed = scene.stack->apply(cage_deformed);
    renderer.set_deformed_positions(deformed);
  }
  if (scene.has_cage() && !args.no_cage) {
    renderer.set_cage(scene.posed_cage, scene.cage->F);
    renderer.set_selected_handles(scene.selection);
  } else {
    renderer.style().show_cage = false;
    renderer.style().show_handles = false;
  }
  renderer.style().show_grid = !args.no_grid;
  renderer.style().show_wireframe = args.wireframe;
  // Line widths and handle sizes follow the image size (1 at 720 pixels), so thumbnails stay readable.
  renderer.style().pixel_scale = std::clamp(static_cast<float>(std::min(args.width, args.height)) / 720.0f, 0.5f, 4.0f);
  if (args.heatmap >= 0) {
    if (!scene.binding_usable() || args.heatmap >= scene.binding->W.cols())
      throw Error("--heatmap", "control " + std::to_string(args.heatmap) + " does not exist (" +
                                   std::to_string(scene.binding_usable() ? scene.binding->W.cols() : 0) +
                                   " controls)");
    renderer.set_heatmap_column(args.heatmap);
  }

  Camera camera;
  const float aspect = static_cast<float>(args.width) / static_cast<float>(args.height);
  Eigen::MatrixXd framed = deformed;
  if (scene.has_cage() && !args.no_cage) {
    framed.conservativeResize(deformed.rows() + scene.posed_cage.rows(), 3);
    framed.bottomRows(scene.posed_cage.rows()) = scene.posed_cage;
  }
  const Eigen::Vector3d lo = bbox_min(framed), hi = bbox_max(framed);
  if (scene.camera_from_file && args.view.empty() && !args.yaw_given && !args.pitch_given) {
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

  const Image image = renderer.render_image(camera, args.width, args.height);
  write_png(args.output, image);
  return 0;
}

}  // namespace cw::app
