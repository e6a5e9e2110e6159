// Pick & pull (lecture, first slide): a press ray-picks the front-most mesh vertex, the drag pulls it
// in the view plane with the falloff S(i) over n rings (the wheel changes n during the drag), one
// `pick` stack entry and one undo step per drag. The panel sets n, k and the Euclidean mode and plots S.
#include <imgui.h>

#include <algorithm>

#include "app/editor.h"
#include "app/tools/tools.h"
#include "app/tools/view_plane_drag.h"
#include "core/deformers/pick_and_pull.h"

namespace cw::app {

class PickPullTool : public ViewportTool {
 public:
  explicit PickPullTool(Editor& editor) : e_(editor) {}

  Press press(const ToolInput& in) override {
    bool picked = false;
    e_.attempt([&] {
      const int v = e_.pick_mesh_vertex(in.mouse.x, in.mouse.y);
      if (v < 0) return;
      e_.pick_vertex(v);
      const Eigen::Vector3d anchor = e_.current_positions().row(v).transpose();
      drag_.start(anchor, e_.view_plane_point(e_.to_view(in.mouse.x, in.mouse.y), anchor));
      picked = true;
    });
    return picked ? Press::Dragging : Press::Ignored;
  }

  void drag(const ToolInput& in) override {
    if (in.wheel != 0.0f)  // more / fewer rings during the drag
      e_.attempt([&] { e_.set_falloff(std::max(0, e_.pick_rings_ + (in.wheel > 0 ? 1 : -1)), e_.pick_exponent_); });
    if (!in.moved) return;
    auto p = e_.view_plane_point(e_.to_view(in.mouse.x, in.mouse.y), drag_.anchor());
    if (!p) return;
    const Eigen::Vector3d step = drag_.advance(drag_.total(*p));
    if (step.norm() > 0) e_.attempt([&] { e_.pull(step, e_.pull_entry_ >= 0); });
  }

  void release(const ToolInput& in) override {
    e_.history_.close_merge();
    if (in.moved) e_.show_info(e_.history_.undo_name());
    e_.pull_entry_ = -1;
  }

  void cancel() override { e_.pull_entry_ = -1; }

  void panel() override {
    const float ui = e_.ui_scale_;
    ImGui::TextDisabled(e_.pick_vertex_ < 0 ? "Click the mesh and drag; wheel = rings" : "Vertex %d — drag to pull",
                        e_.pick_vertex_);
    int n = e_.pick_rings_;
    float k = e_.pick_exponent_;
    ImGui::SetNextItemWidth(-1);
    const bool n_changed = ImGui::SliderInt("##rings", &n, 0, 32, "n = %d rings");
    ImGui::SetNextItemWidth(-1);
    const bool k_changed = ImGui::SliderFloat("##exponent", &k, -4.0f, 8.0f, "k = %.2f");
    if (n_changed || k_changed) e_.attempt([&] { e_.set_falloff(n, k); });
    ImGui::Checkbox("Euclidean falloff", &e_.pick_euclidean_);
    if (e_.pick_euclidean_) {
      const double diag = bbox_diagonal(e_.scene_.mesh->V);
      if (e_.pick_radius_ <= 0) e_.pick_radius_ = float(0.1 * diag);
      ImGui::SetNextItemWidth(-1);
      ImGui::DragFloat("##radius", &e_.pick_radius_, float(0.002 * diag), 1e-4f, 1e4f, "radius %.3f");
    }
    // S(i) over the rings, as on the lecture's slide.
    float profile[34];
    const int count = std::min(e_.pick_rings_ + 2, 34);
    for (int i = 0; i < count; ++i) profile[i] = float(pick_falloff(i, e_.pick_rings_, e_.pick_exponent_));
    ImGui::PushStyleColor(ImGuiCol_PlotLines, ImVec4(1.0f, 0.62f, 0.2f, 1.0f));
    ImGui::PushStyleColor(ImGuiCol_FrameBg, ImVec4(0.12f, 0.13f, 0.15f, 1.0f));
    ImGui::PlotLines("##profile", profile, count, 0, "falloff S(i) over rings", -0.05f, 1.05f,
                     ImVec2(ImGui::GetContentRegionAvail().x, 48 * ui));
    ImGui::PopStyleColor(2);
  }

 private:
  Editor& e_;
  ViewPlaneDrag drag_;
};

std::unique_ptr<ViewportTool> make_pick_pull_tool(Editor& editor) { return std::make_unique<PickPullTool>(editor); }

}  // namespace cw::app
