// Automatic cages in the editor: "Generate cage" in the Cage panel (options, progress + Cancel, the
// preview's report + Accept / Discard) and in the No-cage dialog (the same options), and the
// generate-cage script command. cw::generate_cage runs on CageGeneratorJob's worker; the preview is
// view state (drawn instead of the scene's cage) until Accept installs it with make_replace_cage,
// one undo step, as a box cage is installed.
#include <imgui.h>

#include <algorithm>
#include <cstdio>

#include "app/editor.h"
#include "core/base/error.h"

namespace cw::app {

void Editor::start_cage_generation(const CageGenerationOptions& options) {
  if (!scene_.mesh) throw Error("there is no mesh to put a cage around");
  cage_job_.start(scene_.mesh, options);
  cage_preview_.reset();
  cage_error_.clear();
  show_info("Generating a cage of at most " + std::to_string(options.max_triangles) + " triangles…");
}

void Editor::accept_generated_cage() {
  if (!cage_preview_) throw Error("there is no generated cage to accept");
  if (cage_preview_->mesh != scene_.mesh) throw Error("the mesh changed since the cage was generated");
  auto command = make_replace_cage(scene_, cage_preview_->cage, "",
                                   "Generate cage (" + std::to_string(cage_preview_->report.triangles) + " triangles)");
  cage_preview_.reset();
  execute(std::move(command));
}

void Editor::discard_generated_cage() {
  if (cage_preview_) show_info("Discarded the generated cage");
  cage_preview_.reset();
}

void Editor::sync_cage_generation() {
  if (auto r = cage_job_.poll()) {
    if (r->mesh != scene_.mesh) {
      cage_error_ = "the mesh changed while the cage was generated";
    } else if (r->cage) {
      show_info("Generated a cage of " + std::to_string(r->report.triangles) +
                " triangles: Accept or Discard it in the Cage panel");
      cage_preview_ = std::move(*r);
    } else {
      cage_error_ = r->error;
      if (r->cancelled) show_info("Cage generation cancelled");
      else show_error("Generate cage: " + r->error);
    }
  }
  if (cage_preview_ && cage_preview_->mesh != scene_.mesh) {  // e.g. another mesh loaded, or undone
    cage_preview_.reset();
    show_info("Discarded the generated cage: the mesh changed");
  }
}

bool Editor::draw_cage_generation_options(const char* button, float width) {
  CageGenerationOptions& o = cage_options_;
  const float spacing = ImGui::GetStyle().ItemSpacing.x;
  ImGui::SetNextItemWidth(width);
  ImGui::SliderInt("##cage_triangles", &o.max_triangles, 20, 2000, "at most %d triangles",
                   ImGuiSliderFlags_Logarithmic | ImGuiSliderFlags_AlwaysClamp);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("Target size: the cage has at most this many triangles (Ctrl+click to type)");
  ImGui::SetNextItemWidth(0.5f * (width - spacing));
  const std::string symmetry = std::string("symmetry ") + cage_symmetry_name(o.symmetry);
  if (ImGui::BeginCombo("##cage_symmetry", symmetry.c_str())) {
    for (int i = 0; i < 5; ++i)
      if (ImGui::Selectable(kCageSymmetryNames[i], int(o.symmetry) == i)) o.symmetry = CageSymmetry(i);
    ImGui::EndCombo();
  }
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("auto: a mirror plane through the bounding-box centre if the mesh has one\n"
                      "x / y / z: enclose the mesh and its mirror image (a symmetric cage)\nnone: no symmetry");
  ImGui::SameLine();
  ImGui::SetNextItemWidth(0.5f * (width - spacing));
  // Logarithmic from 0: the far left is 0 (automatic), then 0.001 .. 0.1 of the diagonal.
  float offset = float(o.offset);
  if (ImGui::SliderFloat("##cage_offset", &offset, 0.0f, 0.1f, offset < 0.001f ? "offset auto" : "offset %.3f",
                         ImGuiSliderFlags_Logarithmic | ImGuiSliderFlags_AlwaysClamp))
    o.offset = offset < 0.001f ? 0.0 : double(offset);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("Minimum clearance between mesh and cage, a fraction of the mesh's diagonal\n"
                      "(far left: automatic)");
  return ImGui::Button(button);
}

void Editor::draw_cage_generation() {
  ImGui::TextDisabled("Automatic cage (closed, triangles)");
  if (cage_job_.busy()) {
    const CageGeneratorJob::Progress p = cage_job_.progress();
    char label[96];
    std::snprintf(label, sizeof label, "%s %.0f%%  (%.1f s)", p.stage.empty() ? "starting" : p.stage.c_str(),
                  p.fraction * 100.0, p.seconds);
    ImGui::ProgressBar(float(p.fraction), ImVec2(-90 * ui_scale_, 0), label);
    ImGui::SameLine();
    if (ImGui::Button("Cancel##cage", ImVec2(-1, 0))) cancel_cage_generation();
    return;
  }
  if (cage_job_.pending()) {  // cancelled: the worker stops at its next progress report
    ImGui::TextDisabled("cancelling…");
    return;
  }
  if (draw_cage_generation_options(cage_preview_ ? "Generate again" : "Generate cage",
                                   ImGui::GetContentRegionAvail().x))
    attempt([&] { start_cage_generation(cage_options_); });
  if (!cage_error_.empty() && !cage_preview_) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.45f, 0.40f, 1.0f));
    ImGui::TextWrapped("%s", cage_error_.c_str());
    ImGui::PopStyleColor();
  }
  if (!cage_preview_) return;
  const CageGenerationReport& r = cage_preview_->report;
  static const char* const axes[] = {"x", "y", "z"};
  ImGui::Text("Preview: %d triangles, %d vertices%s", r.triangles, r.vertices,
              previewing_cage() ? "" : " (not shown)");
  char volume[48] = "";
  if (r.volume_ratio > 0)
    std::snprintf(volume, sizeof volume, "volume %.2f× %s, ", r.volume_ratio, r.reference_is_hull ? "hull" : "mesh");
  ImGui::TextDisabled("%ssymmetry %s, %.2f s", volume, r.symmetry_axis >= 0 ? axes[r.symmetry_axis] : "none",
                      r.seconds);
  ImGui::TextDisabled("clearance %.2f%% of diagonal (asked %.2f%%)", 100 * r.clearance / r.diagonal,
                      100 * r.requested_clearance / r.diagonal);
  for (const std::string& w : r.warnings) ImGui::TextWrapped("%s", w.c_str());
  if (ImGui::Button("Accept")) attempt([&] { accept_generated_cage(); });
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("Replace the cage by this one (the pose is reset; one undo step)");
  ImGui::SameLine();
  if (ImGui::Button("Discard")) discard_generated_cage();
}

void Editor::draw_cage_preview_label() {
  if (!previewing_cage()) return;
  ImGui::GetBackgroundDrawList()->AddText(ImVec2(view_x_ + 12 * ui_scale_, view_y_ + 10 * ui_scale_),
                                          IM_COL32(235, 238, 245, 255),
                                          "Generated cage (preview): Accept or Discard in the Cage panel");
}

// generate-cage N [OFFSET] [SYMMETRY]: generated on the worker (frames are drawn meanwhile), then accepted.
bool Editor::run_cage_script_command(const ScriptCommand& c) {
  if (c.verb != "generate-cage") return false;
  CageGenerationOptions o;
  o.max_triangles = int(std::min(c.numbers[0], 1e9));
  if (c.numbers.size() > 1) o.offset = c.numbers[1];
  if (!c.text.empty()) o.symmetry = parse_cage_symmetry(c.text);
  cage_options_ = o;  // as the panel would show them
  start_cage_generation(o);
  settle_frames(1);  // until the worker is done
  if (!cage_preview_)
    throw Error("generate-cage: " + (cage_error_.empty() ? std::string("no cage was generated") : cage_error_));
  accept_generated_cage();
  return true;
}

}  // namespace cw::app
