// libFuzzer target: the batch commands' option parsing (app/cli_arguments.h), as main() dispatches it.
// The input is the command line, one argument per line: the first line names the command (deform,
// render, cage, export-anim), the rest are its arguments. After parsing, the checks each command makes
// before touching files run too (frame ranges, frame file patterns, extensions, coordinate methods).
#include <vector>

#include "app/cli_arguments.h"
#include "core/animation/timeline.h"
#include "core/coordinates/cage_binding.h"
#include "core/io/mesh_io.h"
#include "tests/fuzz/fuzz_harness.h"

namespace {

std::vector<std::string> split_lines(const uint8_t* data, size_t size) {
  std::vector<std::string> lines(1);
  for (size_t i = 0; i < size; ++i) {
    const char c = static_cast<char>(data[i]);
    if (c == '\n') lines.emplace_back();
    else if (c != '\0') lines.back() += c;  // argv strings cannot hold NUL
  }
  return lines;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<std::string> args = split_lines(data, size);
  const std::string command = args.front();
  std::vector<char*> argv;
  for (size_t i = 1; i < args.size(); ++i) argv.push_back(args[i].data());
  argv.push_back(nullptr);
  const int argc = static_cast<int>(argv.size()) - 1;
  using namespace cw::app;
  return cw::fuzz::expect_result_or_error([&] {
    if (command == "deform") {
      const DeformArgs a = parse_deform_args(argc, argv.data());
      if (a.help) return;
      cw::check_mesh_extension(a.output);
      if (a.stack.empty()) cw::parse_coord_method(a.coords);
    } else if (command == "render") {
      const RenderArgs a = parse_render_args(argc, argv.data());
      if (a.help || a.frames.empty()) return;
      const auto [first, last] = cw::parse_frame_range(a.frames, "--frames");
      frame_file(a.output, first);
      frame_file(a.output, last);
    } else if (command == "cage") {
      parse_cage_args(argc, argv.data());
    } else if (command == "export-anim") {
      const ExportAnimArgs a = parse_export_anim_args(argc, argv.data());
      if (!a.frames.empty()) cw::parse_frame_range(a.frames, "--frames");
    }
  });
}
