// Skin joints: hover highlights the joint under the cursor; dragging a joint turns it about the view
// axis so its bone tip follows the mouse (app/editor_skin_ui.cpp), one undo step per drag.
#include "app/editor.h"
#include "app/tools/tools.h"

namespace cw::app {

class SkinJointsTool : public ViewportTool {
 public:
  explicit SkinJointsTool(Editor& editor) : e_(editor) {}

  void hover(const ToolInput& in) override { e_.hovered_joint_ = e_.pick_joint(in.mouse.x, in.mouse.y); }

  Press press(const ToolInput& in) override {
    bool started = false;
    e_.attempt([&] { started = e_.begin_joint_drag(in.mouse); });
    return started ? Press::Dragging : Press::Ignored;
  }

  void drag(const ToolInput& in) override { e_.attempt([&] { e_.update_joint_drag(in.mouse); }); }

  void release(const ToolInput& in) override {
    e_.history_.close_merge();
    if (in.moved) e_.show_info(e_.history_.undo_name());
  }

 private:
  Editor& e_;
};

std::unique_ptr<ViewportTool> make_skin_joints_tool(Editor& editor) { return std::make_unique<SkinJointsTool>(editor); }

}  // namespace cw::app
