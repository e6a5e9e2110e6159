#pragma once
// One viewport tool: what a left press, drag and release in the 3D view do, plus the tool's panel
// (in the inspector's Tools section) and its overlay (drawn over the view). The Editor keeps the
// document, the history, the camera and the renderer; it routes the mouse to the active tool (or to
// box select, with Ctrl / B held) and orbits or pans when no tool takes the press.
// Adding a tool: one file in app/tools/ and one line in Editor::Editor (app/tools/tools.h).
#include <glm/vec2.hpp>

namespace cw::app {

struct ToolInput {
  glm::vec2 mouse{0};   // window pixels
  bool shift = false, ctrl = false, alt = false;
  bool moved = false;   // the mouse went more than 3 pixels from the press
  float wheel = 0.0f;   // mouse wheel this frame
};

class ViewportTool {
 public:
  enum class Press { Ignored, Handled, Dragging };  // Ignored: the Editor orbits instead
  virtual ~ViewportTool() = default;
  virtual void hover(const ToolInput&) {}
  virtual Press press(const ToolInput& in) = 0;
  virtual void drag(const ToolInput&) {}
  virtual void release(const ToolInput&) {}
  virtual void cancel() {}   // the drag ends without finishing (a new document)
  virtual void panel() {}    // while active
  virtual void overlay() {}  // every frame, active or not (a tool may draw fainter while inactive)
};

}  // namespace cw::app
