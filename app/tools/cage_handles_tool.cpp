// Cage handles: the gizmo's axis tips start a constrained grab; a double click inside a cage face
// selects its handles; hover highlights the handle under the cursor; a press picks it (shift toggles it in
// the selection); dragging a selected handle moves the selection in the view plane (X / Y / Z held:
// along that world axis), merged into one undo step.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>

#include <algorithm>

#include "app/editor.h"
#include "app/tools/tools.h"
#include "app/tools/view_plane_drag.h"

namespace cw::app {

class CageHandlesTool : public ViewportTool {
 public:
  explicit CageHandlesTool(Editor& editor) : e_(editor) {}

  void hover(const ToolInput& in) override { e_.hovered_ = e_.pick_handle(in.mouse.x, in.mouse.y); }

  Press press(const ToolInput& in) override {
    const int axis = e_.gizmo_axis_at(in.mouse);
    if (axis >= 0) {  // the gizmo's axis tip: a grab along that axis until the release
      e_.attempt([&] { e_.begin_gizmo_drag(axis); });
      return Press::Handled;
    }
    const int hit = e_.pick_handle(in.mouse.x, in.mouse.y);
    if (hit < 0 && ImGui::IsMouseDoubleClicked(ImGuiMouseButton_Left)) {  // inside a cage face: select it
      e_.select_face_at(in.mouse.x, in.mouse.y, in.shift);
      return Press::Handled;
    }
    if (hit < 0) return Press::Ignored;
    e_.click(in.mouse.x, in.mouse.y, in.shift);
    const auto& sel = e_.scene_.selection;
    if (std::find(sel.begin(), sel.end(), hit) == sel.end()) return Press::Handled;  // shift-click deselected it
    const Eigen::Vector3d anchor = e_.selection_centroid();
    drag_.start(anchor, e_.view_plane_point(e_.to_view(in.mouse.x, in.mouse.y), anchor));
    return Press::Dragging;
  }

  void drag(const ToolInput& in) override {
    if (!in.moved || e_.scene_.selection.empty()) return;
    auto p = e_.view_plane_point(e_.to_view(in.mouse.x, in.mouse.y), drag_.anchor());
    if (!p) return;
    Eigen::Vector3d total = drag_.total(*p);
    for (int axis = 0; axis < 3; ++axis)  // X / Y / Z held: that world axis only
      if (ImGui::IsKeyDown(GLFW_KEY_X + axis)) {
        const double along = total[axis];
        total.setZero();
        total[axis] = along;
      }
    const Eigen::Vector3d step = drag_.advance(total);
    if (step.norm() > 0 && !e_.unlocked(e_.scene_.selection).empty())
      e_.attempt([&] { e_.execute(make_move_handles(e_.scene_, e_.unlocked(e_.scene_.selection), step), true); });
  }

  void panel() override { e_.draw_transform_panel(); }

  void release(const ToolInput& in) override {
    e_.history_.close_merge();
    if (in.moved) e_.show_info(e_.history_.undo_name());
  }

 private:
  Editor& e_;
  ViewPlaneDrag drag_;  // anchored at the selection's centroid
};

std::unique_ptr<ViewportTool> make_cage_handles_tool(Editor& editor) { return std::make_unique<CageHandlesTool>(editor); }

}  // namespace cw::app
