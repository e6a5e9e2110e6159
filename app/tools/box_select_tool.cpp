// Box select (Ctrl or B held at the press, whatever the active tool): the cage handles inside the
// dragged rectangle replace the selection (shift: are added to it) on release.
#include <imgui.h>

#include "app/editor.h"
#include "app/tools/tools.h"

namespace cw::app {

class BoxSelectTool : public ViewportTool {
 public:
  explicit BoxSelectTool(Editor& editor) : e_(editor) {}

  Press press(const ToolInput& in) override {
    start_ = in.mouse;
    add_ = in.shift;
    return Press::Dragging;
  }

  void drag(const ToolInput& in) override {
    ImDrawList* dl = ImGui::GetForegroundDrawList();
    dl->AddRectFilled(ImVec2(start_.x, start_.y), ImVec2(in.mouse.x, in.mouse.y), IM_COL32(255, 150, 40, 40));
    dl->AddRect(ImVec2(start_.x, start_.y), ImVec2(in.mouse.x, in.mouse.y), IM_COL32(255, 150, 40, 220));
  }

  void release(const ToolInput& in) override {
    e_.attempt([&] { e_.select_box(start_.x, start_.y, in.mouse.x, in.mouse.y, add_); });
  }

 private:
  Editor& e_;
  glm::vec2 start_{0};
  bool add_ = false;
};

std::unique_ptr<ViewportTool> make_box_select_tool(Editor& editor) { return std::make_unique<BoxSelectTool>(editor); }

}  // namespace cw::app
