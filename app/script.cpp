#include "app/script.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "app/cage_generator_job.h"
#include "core/base/error.h"

namespace cw::app {

namespace {

enum class Args { None, Ints, Numbers, Text, TextOptional };

struct Signature {
  Args kind;
  int min_count;  // numbers (Ints/Numbers); ignored otherwise
  int max_count;  // -1 = unbounded
  const char* usage;
};

const std::map<std::string, Signature>& signatures() {
  static const std::map<std::string, Signature> table = {
      {"select", {Args::Ints, 1, -1, "select I [I ...]"}},
      {"select-add", {Args::Ints, 1, -1, "select-add I [I ...]"}},
      {"select-none", {Args::None, 0, 0, "select-none"}},
      {"select-box", {Args::Numbers, 4, 4, "select-box X0 Y0 X1 Y1"}},
      {"click", {Args::Numbers, 2, 2, "click X Y [shift]"}},
      {"click-handle", {Args::Ints, 1, 1, "click-handle I"}},
      {"drag", {Args::Numbers, 3, 3, "drag DX DY DZ"}},
      {"drag-screen", {Args::Numbers, 2, 2, "drag-screen DX DY"}},
      {"set-position", {Args::Numbers, 4, 4, "set-position I X Y Z"}},
      {"reset-pose", {Args::None, 0, 0, "reset-pose"}},
      {"undo", {Args::None, 0, 0, "undo"}},
      {"redo", {Args::None, 0, 0, "redo"}},
      {"method", {Args::Text, 0, 0, "method NAME"}},
      {"poisson-ratio", {Args::Numbers, 1, 1, "poisson-ratio NU"}},
      {"box-cage", {Args::Ints, 1, 1, "box-cage N"}},
      {"generate-cage", {Args::Numbers, 1, 2, "generate-cage MAX_TRIANGLES [OFFSET] [auto|x|y|z|none]"}},
      {"open", {Args::Text, 0, 0, "open PATH"}},
      {"load-cage", {Args::Text, 0, 0, "load-cage PATH"}},
      {"load-pose", {Args::Text, 0, 0, "load-pose PATH"}},
      {"camera", {Args::Numbers, 2, 3, "camera YAW PITCH [DISTANCE]"}},
      {"frame-all", {Args::None, 0, 0, "frame-all"}},
      {"frame-selection", {Args::None, 0, 0, "frame-selection"}},
      {"heatmap", {Args::Text, 0, 0, "heatmap on|off"}},
      {"materials", {Args::Text, 0, 0, "materials on|off"}},
      {"export", {Args::Text, 0, 0, "export PATH"}},
      {"export-animation", {Args::Text, 0, 0, "export-animation PATH"}},
      {"export-animation-skin", {Args::Text, 0, 0, "export-animation-skin 4|8 PATH"}},
      {"screenshot", {Args::Text, 0, 0, "screenshot PATH"}},
      {"save-scene", {Args::Text, 0, 0, "save-scene PATH"}},
      {"wait", {Args::Ints, 1, 1, "wait FRAMES"}},
      {"print-frame-ms", {Args::None, 0, 0, "print-frame-ms"}},
      {"expect-selected", {Args::Ints, 1, 1, "expect-selected N"}},
      {"gpu-weights", {Args::Text, 0, 0, "gpu-weights auto|exact|fast"}},
      {"expect-gpu-weights", {Args::Text, 0, 0, "expect-gpu-weights full|top-16"}},
      {"check-gpu", {Args::None, 0, 0, "check-gpu"}},
      {"add-deformer", {Args::Text, 0, 0, "add-deformer twist|taper|bend|lattice|polyline [KEY=VALUE ...]"}},
      {"set-param", {Args::Text, 0, 0, "set-param INDEX KEY VALUE"}},
      {"toggle-deformer", {Args::Ints, 1, 1, "toggle-deformer INDEX"}},
      {"move-deformer", {Args::Ints, 2, 2, "move-deformer FROM TO"}},
      {"remove-deformer", {Args::Ints, 1, 1, "remove-deformer INDEX"}},
      {"expect-deformers", {Args::Ints, 1, 1, "expect-deformers N"}},
      {"tool", {Args::Text, 0, 0, "tool cage|skin|pull|lattice"}},
      {"pick", {Args::Ints, 1, 1, "pick VERTEX"}},
      {"pick-at", {Args::Numbers, 2, 2, "pick-at X Y"}},
      {"pull", {Args::Numbers, 3, 3, "pull DX DY DZ"}},
      {"set-falloff", {Args::Numbers, 2, 2, "set-falloff N K"}},
      {"falloff-euclidean", {Args::Numbers, 1, 1, "falloff-euclidean RADIUS (0 = rings)"}},
      {"move-lattice-point", {Args::Numbers, 4, 5, "move-lattice-point [ENTRY] POINT DX DY DZ"}},
      {"key-pose", {Args::Numbers, 0, 1, "key-pose [TIME]"}},
      {"key-param", {Args::Text, 0, 0, "key-param ENTRY FIELD [TIME]"}},
      {"delete-key", {Args::Numbers, 0, 1, "delete-key [TIME]"}},
      {"time", {Args::Numbers, 1, 1, "time SECONDS"}},
      {"expect-time", {Args::Numbers, 1, 1, "expect-time SECONDS"}},
      {"play", {Args::None, 0, 0, "play"}},
      {"pause", {Args::None, 0, 0, "pause"}},
      {"fps", {Args::Numbers, 1, 1, "fps N"}},
      {"loop", {Args::Text, 0, 0, "loop on|off"}},
      {"compare", {Args::Text, 0, 0, "compare off | compare [original] METHOD [METHOD ...]"}},
      {"view-2d", {Args::Text, 0, 0, "view-2d on|off"}},
      {"bone-chain", {Args::Text, 0, 0, "bone-chain N [power=P] [smoothing=S] [start=x,y,z] [end=x,y,z]"}},
      {"remove-skeleton", {Args::None, 0, 0, "remove-skeleton"}},
      {"select-joint", {Args::Ints, 1, 1, "select-joint J"}},
      {"click-joint", {Args::Ints, 1, 1, "click-joint J"}},
      {"expect-joint", {Args::Ints, 1, 1, "expect-joint J"}},
      {"pose-joint", {Args::Numbers, 5, 5, "pose-joint J AXIS_X AXIS_Y AXIS_Z DEGREES"}},
      {"pose-joint-euler", {Args::Numbers, 4, 4, "pose-joint-euler J X_DEGREES Y_DEGREES Z_DEGREES"}},
      {"drag-joint", {Args::Numbers, 3, 3, "drag-joint J DX DY"}},
      {"autosave", {Args::Numbers, 1, 1, "autosave SECONDS (0 = off)"}},
      {"wait-autosave", {Args::None, 0, 0, "wait-autosave"}},
      {"simulate-crash", {Args::None, 0, 0, "simulate-crash"}},
      {"restore-session", {Args::None, 0, 0, "restore-session"}},
      {"discard-session", {Args::None, 0, 0, "discard-session"}},
      {"expect-recovery", {Args::Text, 0, 0, "expect-recovery offered|none"}},
      {"close-window", {Args::None, 0, 0, "close-window"}},
      {"request", {Args::Text, 0, 0, "request quit|new|open PATH"}},
      {"answer", {Args::Text, 0, 0, "answer save|discard|cancel"}},
      {"expect-prompt", {Args::Text, 0, 0, "expect-prompt yes|no"}},
      {"expect-modified", {Args::Text, 0, 0, "expect-modified yes|no"}},
      {"mouse-gesture", {Args::Numbers, 4, 4, "mouse-gesture X0 Y0 X1 Y1 [shift|ctrl]"}},
      {"drag-handle-gesture", {Args::Numbers, 3, 3, "drag-handle-gesture I DX DY"}},
      {"drag-handle-frames", {Args::Numbers, 4, 4, "drag-handle-frames I DX DY FRAMES"}},
      {"rotate", {Args::Numbers, 4, 4, "rotate AX AY AZ DEGREES"}},
      {"scale", {Args::Numbers, 1, 3, "scale S | scale SX SY SZ"}},
      {"soft-select", {Args::Text, 0, 0, "soft-select N K | soft-select off"}},
      {"soft-select-euclidean", {Args::Numbers, 2, 2, "soft-select-euclidean RADIUS K"}},
      {"mirror", {Args::Text, 0, 0, "mirror x|y|z|off"}},
      {"expect-mirror-partners", {Args::Ints, 1, 1, "expect-mirror-partners N"}},
      {"pivot", {Args::Text, 0, 0, "pivot centroid|active"}},
      {"select-linked", {Args::None, 0, 0, "select-linked"}},
      {"grow", {Args::None, 0, 0, "grow"}},
      {"shrink", {Args::None, 0, 0, "shrink"}},
      {"select-invert", {Args::None, 0, 0, "select-invert"}},
      {"lock", {Args::None, 0, 0, "lock"}},
      {"unlock", {Args::None, 0, 0, "unlock"}},
      {"hide", {Args::None, 0, 0, "hide"}},
      {"unhide", {Args::None, 0, 0, "unhide"}},
      {"transform", {Args::Text, 0, 0, "transform grab|rotate|scale"}},
      {"transform-axis", {Args::Text, 0, 0, "transform-axis x|y|z"}},
      {"transform-type", {Args::Text, 0, 0, "transform-type NUMBER"}},
      {"transform-mouse", {Args::Numbers, 2, 2, "transform-mouse DX DY"}},
      {"transform-wheel", {Args::Numbers, 1, 1, "transform-wheel STEPS"}},
      {"transform-confirm", {Args::None, 0, 0, "transform-confirm"}},
      {"transform-cancel", {Args::None, 0, 0, "transform-cancel"}},
      {"quit", {Args::None, 0, 0, "quit"}},
  };
  return table;
}

constexpr int kMaxScriptInteger = 1000000000;
constexpr int kMaxWaitFrames = 100000;  // about half an hour of frames at 60 Hz

bool parse_number(const std::string& word, double& value) {
  char* end = nullptr;
  value = std::strtod(word.c_str(), &end);
  return end && *end == '\0' && end != word.c_str() && std::isfinite(value);
}

}  // namespace

std::vector<ScriptCommand> parse_script_text(const std::string& text, const std::string& path) {
  std::vector<ScriptCommand> commands;
  std::istringstream in(text);
  std::string raw;
  int line_number = 0;
  while (std::getline(in, raw)) {
    ++line_number;
    if (!raw.empty() && raw.back() == '\r') raw.pop_back();
    const auto first = raw.find_first_not_of(" \t");
    if (first == std::string::npos || raw[first] == '#') continue;
    const std::string where = path + ":" + std::to_string(line_number);

    std::istringstream words(raw);
    ScriptCommand cmd;
    cmd.line = line_number;
    words >> cmd.verb;
    auto it = signatures().find(cmd.verb);
    if (it == signatures().end()) throw Error(where, "unknown command '" + cmd.verb + "'");
    const Signature& sig = it->second;
    std::vector<std::string> args;
    for (std::string w; words >> w;) args.push_back(w);
    auto usage = [&](const std::string& problem) { return Error(where, problem + " (usage: " + sig.usage + ")"); };

    switch (sig.kind) {
      case Args::None:
        if (!args.empty()) throw usage("'" + cmd.verb + "' takes no arguments");
        break;
      case Args::Text:
      case Args::TextOptional: {
        // The rest of the line after the verb, so paths may contain spaces.
        std::string rest = raw.substr(raw.find(cmd.verb, first) + cmd.verb.size());
        const auto b = rest.find_first_not_of(" \t");
        const auto e = rest.find_last_not_of(" \t");
        cmd.text = b == std::string::npos ? "" : rest.substr(b, e - b + 1);
        if (cmd.text.empty() && sig.kind == Args::Text) throw usage("missing argument");
        if ((cmd.verb == "heatmap" || cmd.verb == "materials" || cmd.verb == "loop" || cmd.verb == "view-2d") && cmd.text != "on" &&
            cmd.text != "off")
          throw usage("expected 'on' or 'off'");
        if (cmd.verb == "gpu-weights" && cmd.text != "auto" && cmd.text != "exact" && cmd.text != "fast")
          throw usage("expected 'auto', 'exact' or 'fast'");
        if ((cmd.verb == "expect-prompt" || cmd.verb == "expect-modified") && cmd.text != "yes" && cmd.text != "no")
          throw usage("expected 'yes' or 'no'");
        if (cmd.verb == "expect-recovery" && cmd.text != "offered" && cmd.text != "none")
          throw usage("expected 'offered' or 'none'");
        if (cmd.verb == "answer" && cmd.text != "save" && cmd.text != "discard" && cmd.text != "cancel")
          throw usage("expected 'save', 'discard' or 'cancel'");
        if (cmd.verb == "request" && cmd.text != "quit" && cmd.text != "new" &&
            (cmd.text.rfind("open ", 0) != 0 || cmd.text.size() < 6))
          throw usage("expected 'quit', 'new' or 'open PATH'");
        if (cmd.verb == "mirror" && cmd.text != "x" && cmd.text != "y" && cmd.text != "z" && cmd.text != "off")
          throw usage("expected x, y, z or off");
        if (cmd.verb == "pivot" && cmd.text != "centroid" && cmd.text != "active")
          throw usage("expected 'centroid' or 'active'");
        if (cmd.verb == "transform" && cmd.text != "grab" && cmd.text != "rotate" && cmd.text != "scale")
          throw usage("expected grab, rotate or scale");
        if (cmd.verb == "transform-axis" && cmd.text != "x" && cmd.text != "y" && cmd.text != "z")
          throw usage("expected x, y or z");
        if (cmd.verb == "transform-type" && cmd.text.find_first_not_of("0123456789.-") != std::string::npos)
          throw usage("expected digits, '.' and '-'");
        if (cmd.verb == "soft-select" && cmd.text != "off") {  // "N K": n rings (integer >= 0), finite k
          std::istringstream nk(cmd.text);
          std::string a, b, extra;
          double n = 0, k = 0;
          nk >> a >> b >> extra;
          if (b.empty() || !extra.empty() || !parse_number(a, n) || !parse_number(b, k))
            throw usage("expected N K (rings and exponent) or 'off'");
          if (n != std::floor(n) || n < 0 || n > 1000) throw usage("N must be an integer from 0 to 1000");
          cmd.numbers = {n, k};
        }
        break;
      }
      case Args::Ints:
      case Args::Numbers: {
        if (cmd.verb == "click" && args.size() == 3) {  // optional trailing modifier
          if (args[2] != "shift") throw usage("the only modifier is 'shift'");
          cmd.text = "shift";
          args.pop_back();
        }
        if (cmd.verb == "mouse-gesture" && args.size() == 5) {
          if (args[4] != "shift" && args[4] != "ctrl") throw usage("the modifiers are 'shift' and 'ctrl'");
          cmd.text = args[4];
          args.pop_back();
        }
        double ignored = 0;
        if (cmd.verb == "generate-cage" && args.size() >= 2 && !parse_number(args.back(), ignored)) {
          // optional trailing symmetry word
          const std::string& w = args.back();
          try {
            parse_cage_symmetry(w);
          } catch (const Error&) {
            throw usage("'" + w + "' is neither an offset nor a symmetry (auto, x, y, z or none)");
          }
          cmd.text = w;
          args.pop_back();
        }
        const int n = static_cast<int>(args.size());
        if (n < sig.min_count || (sig.max_count >= 0 && n > sig.max_count) || (cmd.verb == "scale" && n == 2))
          throw usage("wrong number of arguments");
        for (size_t k = 0; k < args.size(); ++k) {
          double v = 0;
          if (!parse_number(args[k], v)) throw usage("'" + args[k] + "' is not a number");
          const bool integer_slot = sig.kind == Args::Ints ||
                                    ((cmd.verb == "set-position" || cmd.verb == "generate-cage") && k == 0) ||
                                    ((cmd.verb == "pose-joint" || cmd.verb == "pose-joint-euler" || cmd.verb == "drag-joint") && k == 0) ||
                                    (cmd.verb == "set-falloff" && k == 0) ||
                                    (cmd.verb == "expect-mirror-partners") ||
                                    ((cmd.verb == "drag-handle-gesture" || cmd.verb == "drag-handle-frames") && k == 0) ||
                                    (cmd.verb == "drag-handle-frames" && k == 3) ||
                                    (cmd.verb == "move-lattice-point" && k + 3 < args.size());
          if (integer_slot && (v != std::floor(v) || v < 0))
            throw usage("'" + args[k] + "' must be a non-negative integer");
          // Indices and counts become ints in the editor; a script cannot ask for more than it can hold.
          if (integer_slot && v > kMaxScriptInteger)
            throw usage("'" + args[k] + "' is too large (at most " + std::to_string(kMaxScriptInteger) + ")");
          if ((cmd.verb == "wait" || (cmd.verb == "drag-handle-frames" && k == 3)) && v > kMaxWaitFrames)
            throw usage("'" + args[k] + "' frames: at most " + std::to_string(kMaxWaitFrames));
          if (cmd.verb == "generate-cage" && k == 1 && !(v >= 0 && v <= 1))
            throw usage("the offset is a fraction of the diagonal between 0 (automatic) and 1");
          cmd.numbers.push_back(v);
        }
        break;
      }
    }
    commands.push_back(std::move(cmd));
  }
  return commands;
}

std::vector<ScriptCommand> parse_script(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "cannot open script");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parse_script_text(buffer.str(), path);
}

}  // namespace cw::app
