// Lattice / polyline points of the stack entry being edited: drawn with the lattice's grid lines; a
// press picks the front-most point, the drag moves it in the view plane, one undo step per drag.
#include <imgui.h>

#include <array>

#include "app/editor.h"
#include "app/tools/tools.h"
#include "app/tools/view_plane_drag.h"

namespace cw::app {

class PointsTool : public ViewportTool {
 public:
  explicit PointsTool(Editor& editor) : e_(editor) {}

  Press press(const ToolInput& in) override {
    const int point = e_.pick_lattice_point(in.mouse.x, in.mouse.y);
    if (point < 0) return Press::Ignored;
    Eigen::MatrixXd P;
    std::array<int, 3> dims{};
    if (!e_.lattice_points(e_.lattice_entry_, P, dims)) return Press::Ignored;
    e_.lattice_point_ = point;
    const Eigen::Vector3d anchor = P.row(point).transpose();
    drag_.start(anchor, e_.view_plane_point(e_.to_view(in.mouse.x, in.mouse.y), anchor));
    return Press::Dragging;
  }

  void drag(const ToolInput& in) override {
    if (!in.moved) return;
    auto p = e_.view_plane_point(e_.to_view(in.mouse.x, in.mouse.y), drag_.anchor());
    if (!p) return;
    const Eigen::Vector3d step = drag_.advance(drag_.total(*p));
    if (step.norm() > 0) e_.attempt([&] { e_.move_lattice_point(e_.lattice_entry_, e_.lattice_point_, step, true); });
  }

  void release(const ToolInput& in) override {
    e_.history_.close_merge();
    if (in.moved) e_.show_info(e_.history_.undo_name());
  }

  void panel() override { e_.draw_transform_panel(); }

  void overlay() override {
    if (e_.tool_ != Editor::Tool::Lattice) return;
    Eigen::MatrixXd P;
    std::array<int, 3> d{};
    if (!e_.lattice_points(e_.lattice_entry_, P, d)) return;
    const float s = e_.ui_scale_;
    ImDrawList* dl = ImGui::GetBackgroundDrawList();
    dl->PushClipRect(ImVec2(e_.view_x_, e_.view_y_), ImVec2(e_.view_x_ + e_.view_w_, e_.view_y_ + e_.view_h_), true);
    std::vector<ImVec2> screen(size_t(P.rows()));
    std::vector<bool> front(size_t(P.rows()));
    for (Eigen::Index i = 0; i < P.rows(); ++i) {
      bool f = false;
      const Eigen::Vector3d q = P.row(i).transpose();
      const glm::vec3 p = e_.camera_.project({float(q.x()), float(q.y()), float(q.z())}, e_.view_w_, e_.view_h_, &f);
      screen[size_t(i)] = ImVec2(p.x + e_.view_x_, p.y + e_.view_y_);
      front[size_t(i)] = f;
    }
    const ImU32 edge = IM_COL32(120, 220, 160, 150);
    auto index = [&](int i, int j, int k) { return size_t((i * d[1] + j) * d[2] + k); };
    for (int i = 0; i < d[0]; ++i)
      for (int j = 0; j < d[1]; ++j)
        for (int k = 0; k < d[2]; ++k) {
          const size_t a = index(i, j, k);
          const size_t next[3] = {i + 1 < d[0] ? index(i + 1, j, k) : a, j + 1 < d[1] ? index(i, j + 1, k) : a,
                                  k + 1 < d[2] ? index(i, j, k + 1) : a};
          for (size_t b : next)
            if (b != a && front[a] && front[b]) dl->AddLine(screen[a], screen[b], edge, 1.2f * s);
        }
    for (size_t i = 0; i < screen.size(); ++i) {
      if (!front[i]) continue;
      const bool selected = int(i) == e_.lattice_point_;
      dl->AddCircleFilled(screen[i], (selected ? 5.5f : 4.0f) * s,
                          selected ? IM_COL32(255, 140, 25, 255) : IM_COL32(150, 245, 190, 255));
      dl->AddCircle(screen[i], (selected ? 5.5f : 4.0f) * s, IM_COL32(20, 30, 25, 200));
    }
    dl->PopClipRect();
  }

 private:
  Editor& e_;
  ViewPlaneDrag drag_;
};

std::unique_ptr<ViewportTool> make_points_tool(Editor& editor) { return std::make_unique<PointsTool>(editor); }

}  // namespace cw::app
