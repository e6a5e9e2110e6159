#include "app/cli_arguments.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <vector>

#include "app/cage_generator_job.h"
#include "app/cli_options.h"
#include "core/animation/timeline.h"
#include "core/base/error.h"
#include "core/base/resources.h"
#include "core/coordinates/cage_binding.h"
#include "render/camera.h"

namespace cw::app {

namespace {

// The arguments of one command, an option at a time: "--name=value" is split, and value() is the inline
// value or else the next argument.
class Options {
 public:
  Options(int argc, char** argv, std::string command) : argc_(argc), argv_(argv), command_(std::move(command)) {}
  // Moves to the next argument; false after the last.
  bool next() {
    if (++i_ >= argc_) return false;
    arg_ = argv_[i_];
    has_inline_ = false;
    const size_t eq = arg_.rfind("--", 0) == 0 ? arg_.find('=') : std::string::npos;
    if (eq != std::string::npos) {
      inline_value_ = arg_.substr(eq + 1);
      arg_.resize(eq);
      has_inline_ = true;
    }
    return true;
  }
  const std::string& arg() const { return arg_; }
  std::string value() {
    if (has_inline_) return inline_value_;
    if (i_ + 1 >= argc_) throw Error(arg_, "option needs a value (see cagewarp " + command_ + " --help)");
    return argv_[++i_];
  }

 private:
  int argc_;
  char** argv_;
  std::string command_;
  int i_ = -1;
  std::string arg_, inline_value_;
  bool has_inline_ = false;
};

// Camera values are float: a double beyond float's range has no conversion (undefined behaviour).
float parse_float(const std::string& option, const std::string& text) {
  const double v = parse_double(option, text);
  if (std::abs(v) > std::numeric_limits<float>::max())
    throw Error(option, "expects a number of at most 3.4e38 in magnitude, got '" + text + "'");
  return static_cast<float>(v);
}

void parse_size(const std::string& text, int& w, int& h) {
  const auto x = text.find_first_of("xX");
  if (x == std::string::npos) throw Error("--size", "expects WxH (e.g. 1280x960), got '" + text + "'");
  w = parse_int("--size", text.substr(0, x), 1);
  h = parse_int("--size", text.substr(x + 1), 1);
  if (w > 16384 || h > 16384) throw Error("--size", "at most 16384 pixels per side, got '" + text + "'");
}

}  // namespace

DeformArgs parse_deform_args(int argc, char** argv) {
  DeformArgs a;
  Options options(argc, argv, "deform");
  while (options.next()) {
    const std::string& arg = options.arg();
    if (arg == "-h" || arg == "--help") a.help = true;
    else if (arg == "--cage") a.cage = options.value();
    else if (arg == "--pose") a.pose = options.value();
    else if (arg == "--stack") a.stack = options.value();
    else if (arg == "-o" || arg == "--output") a.output = options.value();
    else if (arg == "--coords") { a.coords = options.value(); a.coords_given = true; }
    else if (arg == "--topk") { a.topk = parse_int(arg, options.value(), 1); a.topk_given = true; }
    else if (arg == "--threads") a.threads = parse_int(arg, options.value(), 0);
    else if (arg == "--grid") { a.grid = parse_int(arg, options.value(), 2); a.grid_given = true; }
    else if (arg == "--cache") { a.cache = options.value(); a.cache_given = true; }
    else if (arg == "--keep-normals") a.keep_normals = true;
    else if (arg == "--move-joints") a.move_joints = true;
    else if (arg == "--quiet" || arg == "-q") a.quiet = true;
    else if (arg.size() > 1 && arg[0] == '-') throw Error(arg, "unknown option (see cagewarp deform --help)");
    else if (a.mesh.empty()) a.mesh = arg;
    else throw Error(arg, "unexpected argument: only one MESH is deformed per command");
  }
  if (a.help) return a;
  if (a.mesh.empty()) throw Error("missing MESH argument (see cagewarp deform --help)");
  if (a.output.empty()) throw Error("missing -o OUT: the output file (.obj, .gltf or .glb)");
  if (!a.stack.empty()) {
    if (!a.cage.empty() || !a.pose.empty()) throw Error("--stack cannot be combined with --cage/--pose");
    if (a.coords_given || a.topk_given || a.grid_given || a.cache_given)
      throw Error("--coords, --topk, --grid and --cache apply to cage deformation, not to --stack");
    if (a.move_joints) throw Error("--move-joints applies to cage deformation (--cage/--pose), not to --stack");
  } else {
    if (a.cage.empty()) throw Error("missing --cage CAGE (or --stack STACK.json)");
    if (a.pose.empty()) throw Error("missing --pose POSED_CAGE");
  }
  return a;
}

RenderArgs parse_render_args(int argc, char** argv) {
  RenderArgs a;
  Options options(argc, argv, "render");
  while (options.next()) {
    const std::string& arg = options.arg();
    if (arg == "-h" || arg == "--help") a.help = true;
    else if (arg == "-o" || arg == "--output") a.output = options.value();
    else if (arg == "--size") parse_size(options.value(), a.width, a.height);
    else if (arg == "--view") { a.view = options.value(); parse_standard_view(a.view.c_str()); }
    else if (arg == "--yaw") { a.yaw = parse_float(arg, options.value()); a.yaw_given = true; }
    else if (arg == "--pitch") {
      a.pitch = parse_float(arg, options.value());
      if (a.pitch < -89.0f || a.pitch > 89.0f) throw Error(arg, "expects degrees in [-89, 89]");
      a.pitch_given = true;
    }
    else if (arg == "--zoom") {
      a.zoom = parse_float(arg, options.value());
      if (a.zoom <= 0.0f) throw Error(arg, "expects a positive factor");
    }
    else if (arg == "--cage") a.cage = options.value();
    else if (arg == "--pose") a.pose = options.value();
    else if (arg == "--coords") { a.coords = options.value(); parse_coord_method(a.coords); }
    else if (arg == "--stack") a.stack = options.value();
    else if (arg == "--frames") { a.frames = options.value(); parse_frame_range(a.frames, "--frames"); }
    else if (arg == "--fps") {
      const std::string text = options.value();
      a.fps = parse_float(arg, text);
      if (!(a.fps > 0)) throw Error(arg, "expects a positive number of frames per second, got '" + text + "'");
    }
    else if (arg == "--no-cage") a.no_cage = true;
    else if (arg == "--no-grid") a.no_grid = true;
    else if (arg == "--wireframe") a.wireframe = true;
    else if (arg == "--clay") a.clay = true;
    else if (arg == "--heatmap") a.heatmap = parse_int(arg, options.value(), 0);
    else if (!arg.empty() && arg[0] == '-') throw Error(arg, "unknown option (see cagewarp render --help)");
    else if (a.input.empty()) a.input = arg;
    else throw Error(arg, "unexpected argument: one SCENE.json or MESH only");
  }
  if (a.help) return a;
  if (a.output.empty()) throw Error("-o", "missing output file (cagewarp render ... -o shot.png)");
  if (lower_extension(a.output) != "png") throw Error(a.output, "output must be a .png file");
  const bool animated = !a.frames.empty();
  if (animated) check_frame_pattern(a.output);
  else if (a.fps > 0) throw Error("--fps", "goes with --frames A:B (rendering animation frames)");
  if (animated && !a.stack.empty())
    throw Error("--stack", "does not apply to animation frames (like export-anim, frames use the scene's own "
                           "\"stack\" and its \"stack_keys\")");
  return a;
}

CageArgs parse_cage_args(int argc, char** argv) {
  CageArgs a;
  Options options(argc, argv, "cage");
  while (options.next()) {
    const std::string& arg = options.arg();
    if (arg == "-h" || arg == "--help") a.help = true;
    else if (arg == "-o" || arg == "--output") a.output = options.value();
    else if (arg == "--faces") a.options.max_triangles = parse_int(arg, options.value(), 4);
    else if (arg == "--offset") {
      const std::string text = options.value();
      a.options.offset = parse_double(arg, text);
      if (!(a.options.offset > 0 && a.options.offset <= 1))
        throw Error(arg, "expects a fraction of the diagonal in (0, 1], got '" + text + "'");
    } else if (arg == "--symmetry") {
      try {
        a.options.symmetry = parse_cage_symmetry(options.value());
      } catch (const Error& e) {
        throw Error(arg, e.what());
      }
    }
    else if (arg == "--quiet" || arg == "-q") a.quiet = true;
    else if (arg.size() > 1 && arg[0] == '-') throw Error(arg, "unknown option (see cagewarp cage --help)");
    else if (a.mesh.empty()) a.mesh = arg;
    else throw Error(arg, "unexpected argument: one MESH per command");
  }
  if (a.help) return a;
  if (a.mesh.empty()) throw Error("missing MESH argument (see cagewarp cage --help)");
  if (a.output.empty()) throw Error("missing -o CAGE.obj: the output file");
  return a;
}

ExportAnimArgs parse_export_anim_args(int argc, char** argv) {
  ExportAnimArgs a;
  for (int i = 0; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&](const char* option) {
      if (i + 1 >= argc) throw Error(option, "expects a value");
      return std::string(argv[++i]);
    };
    if (arg == "-h" || arg == "--help") a.help = true;
    else if (arg == "-o" || arg == "--output") a.output = value("-o");
    else if (arg == "--frames") a.frames = value("--frames");
    else if (arg == "--step") a.step = true;
    else if (arg == "--quiet") a.quiet = true;
    else if (arg == "--fps") {
      const std::string text = value("--fps");
      char* end = nullptr;
      a.fps = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0' || !std::isfinite(a.fps) || a.fps <= 0)
        throw Error("--fps", "expects a positive number, got '" + text + "'");
    } else if (!arg.empty() && arg[0] == '-') throw Error(arg, "unknown option (see cagewarp export-anim --help)");
    else if (a.scene.empty()) a.scene = arg;
    else throw Error(arg, "unexpected argument (one SCENE.json is expected)");
  }
  return a;
}

void check_frame_pattern(const std::string& pattern) {
  int conversions = 0;
  for (size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') continue;
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      ++i;
      continue;
    }
    size_t j = i + 1;
    if (j < pattern.size() && pattern[j] == '0') {
      ++j;
      if (j < pattern.size() && pattern[j] >= '1' && pattern[j] <= '9') ++j;
    } else if (j < pattern.size() && pattern[j] >= '1' && pattern[j] <= '9') {
      ++j;
    }
    if (j >= pattern.size() || pattern[j] != 'd')
      throw Error(pattern, "bad frame pattern: use %d or %0Nd for the frame number (e.g. frame_%04d.png), %% for '%'");
    ++conversions;
    i = j;
  }
  if (conversions != 1)
    throw Error(pattern, "--frames needs an output pattern with exactly one frame number, e.g. frame_%04d.png (found " +
                             std::to_string(conversions) + ")");
}

std::string frame_file(const std::string& pattern, int frame) {
  std::vector<char> buffer(pattern.size() + 32);
  std::snprintf(buffer.data(), buffer.size(), pattern.c_str(), frame);
  return buffer.data();
}

}  // namespace cw::app
