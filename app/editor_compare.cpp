// Side-by-side comparison of up to four coordinate methods, any of all_coord_methods(), and optionally
// the original (the lecture's "original / mean value / Green" figure) with one synchronised camera, and the 2D view mode for planar meshes with 2D cages.
// Each method panel shows W_method * C(posed cage) followed by the deformer stack, exactly as the
// main view would with that method; bindings for the panels are computed once per mesh + cage on
// worker threads.
#include <imgui.h>

#include <algorithm>
#include <chrono>

#include "app/editor.h"
#include "core/base/error.h"

namespace cw::app {

std::vector<Editor::ComparePanel> Editor::compare_panels() const {
  std::vector<ComparePanel> panels;
  if (compare_original_) panels.push_back({"Original", true, CoordMethod::MeanValue});
  for (CoordMethod m : compare_methods_) panels.push_back({coord_method_name(m), false, m});
  return panels;
}

void Editor::set_comparison(bool original, const std::vector<CoordMethod>& methods) {
  if (methods.size() > 4) throw Error("compare: at most four methods (and the original)");
  for (size_t i = 0; i < methods.size(); ++i)
    if (std::find(methods.begin(), methods.begin() + long(i), methods[i]) != methods.begin() + long(i))
      throw Error("compare: " + coord_method_name(methods[i]) + " is listed twice");
  if (!methods.empty() && !scene_.has_cage()) throw Error("compare: the scene has no cage to compare methods on");
  if ((original || !methods.empty()) && skin_.present())
    throw Error("compare: the panels compare cage coordinates; the skeleton drives the mesh (remove it first)");
  const bool was = comparing();
  compare_original_ = original;
  compare_methods_ = methods;
  if (was != comparing() || comparing()) frame_pending_ = true;  // frame for the new panel shape
}

void Editor::set_view_2d(bool on) {
  view_2d_ = on;
  if (on) {
    camera_.yaw = 0.0f;  // looking down -z
    camera_.pitch = 0.0f;
    camera_.fov_y = 1.0f;
  } else {
    camera_.fov_y = float(scene_.camera.fov);
    camera_.yaw = 30.0f;
    camera_.pitch = 20.0f;
  }
  frame_all();
}

void Editor::draw_comparison_labels() {
  if (!comparing()) return;
  const auto panels = compare_panels();
  const float w = view_w_ / float(panels.size());
  ImDrawList* dl = ImGui::GetBackgroundDrawList();
  for (size_t i = 0; i < panels.size(); ++i) {
    const float x = view_x_ + w * float(i);
    std::string label = panels[i].label;
    if (!panels[i].original) {
      auto it = compare_bindings_.find(int(panels[i].method));
      if (it == compare_bindings_.end() ||
          it->second.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
        label += "  (binding...)";
    }
    dl->AddText(ImGui::GetFont(), ImGui::GetFontSize() * 1.1f, ImVec2(x + 12 * ui_scale_, view_y_ + 10 * ui_scale_),
                IM_COL32(235, 238, 245, 255), label.c_str());
    if (i > 0) dl->AddLine(ImVec2(x, view_y_), ImVec2(x, view_y_ + view_h_), IM_COL32(15, 16, 20, 255), 2.0f);
  }
}

void Editor::draw_comparison(float sx, float sy) {
  const auto panels = compare_panels();
  // Bindings belong to one mesh + cage: start them when either changes.
  if (compare_mesh_ != scene_.mesh || compare_cage_ != scene_.cage) {
    compare_bindings_.clear();
    compare_mesh_ = scene_.mesh;
    compare_cage_ = scene_.cage;
  }
  for (const ComparePanel& p : panels) {
    if (p.original || compare_bindings_.count(int(p.method)) || !scene_.cage) continue;
    // The scene's current binding is reused when it has this method.
    if (scene_.binding_usable() && scene_.binding->method == p.method) {
      std::promise<std::shared_ptr<const CageBinding>> ready;
      ready.set_value(scene_.binding);
      compare_bindings_[int(p.method)] = ready.get_future().share();
      continue;
    }
    auto mesh = scene_.mesh;
    auto cage = scene_.cage;
    const BindOptions options = scene_.bind_options;
    const CoordMethod method = p.method;
    compare_bindings_[int(p.method)] = std::async(std::launch::async, [mesh, cage, method, options] {
                                         return std::make_shared<const CageBinding>(
                                             bind_cage(mesh->V, *cage, method, options));
                                       }).share();
  }

  const int w = std::max(1, int(view_w_ * sx / float(panels.size())));
  const int h = std::max(1, int(view_h_ * sy));
  const bool has_stack = scene_.stack && scene_.stack->size() > 0 && apply_stack_;
  for (size_t i = 0; i < panels.size(); ++i) {
    const ComparePanel& p = panels[i];
    Eigen::MatrixXd V = scene_.mesh->V;
    if (!p.original) {
      auto& future = compare_bindings_[int(p.method)];
      if (future.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
        try {
          V = future.get()->deform(scene_.posed_cage, scene_.bind_options.poisson_ratio);
        } catch (const std::exception& e) {
          show_error(coord_method_name(p.method) + ": " + e.what());
        }
      }
      if (has_stack) {
        try {
          V = scene_.stack->apply(V, scene_.mesh->F);
        } catch (const std::exception&) {
        }
      }
    }
    renderer_.set_deformed_positions(V);
    if (scene_.cage) renderer_.set_cage_positions(p.original ? scene_.cage->V : scene_.posed_cage);
    renderer_.draw(camera_, int(i) * w, 0, w, h);
  }
  if (scene_.cage) renderer_.set_cage_positions(scene_.posed_cage);
  compare_shown_ = true;
}

}  // namespace cw::app
