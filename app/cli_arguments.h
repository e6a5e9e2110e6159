#pragma once
// The batch commands' option parsers, apart from the commands so they run without doing any work
// (tests/fuzz/fuzz_cli.cpp calls them as the commands do). Each takes the arguments after the command
// name and returns the parsed options, or throws cw::Error naming the option and the problem. Checks
// that need the file system (output folder, input files) stay in the commands.
#include <string>

#include "core/geometry/cage_generation.h"

namespace cw::app {

struct DeformArgs {
  std::string mesh, cage, pose, stack, output, coords = "mvc", cache;
  int topk = 0, threads = 0, grid = 64;
  bool coords_given = false, topk_given = false, grid_given = false, cache_given = false;
  bool keep_normals = false, quiet = false, help = false, move_joints = false;
};


struct RenderArgs {
  std::string input, cage, pose, coords, output, stack, frames;
  double fps = 0;
  int width = 1280, height = 960;
  std::string view;
  bool yaw_given = false, pitch_given = false;
  float yaw = 0.0f, pitch = 0.0f, zoom = 1.0f;
  bool no_cage = false, no_grid = false, wireframe = false, clay = false, help = false;
  int heatmap = -1;
};


struct CageArgs {
  std::string mesh, output;
  CageGenerationOptions options;
  bool quiet = false, help = false;
};


struct ExportAnimArgs {
  std::string scene, output, frames;
  double fps = 0;
  bool step = false, quiet = false, help = false;
};

DeformArgs parse_deform_args(int argc, char** argv);          // cagewarp deform
RenderArgs parse_render_args(int argc, char** argv);          // cagewarp render
CageArgs parse_cage_args(int argc, char** argv);              // cagewarp cage
ExportAnimArgs parse_export_anim_args(int argc, char** argv);  // cagewarp export-anim

// render --frames: an output pattern with exactly one %d or %0Nd (N <= 9), any other '%' as %%;
// throws cw::Error naming the pattern otherwise.
void check_frame_pattern(const std::string& pattern);
// The file name of `frame` in a pattern that check_frame_pattern accepted.
std::string frame_file(const std::string& pattern, int frame);

}  // namespace cw::app
