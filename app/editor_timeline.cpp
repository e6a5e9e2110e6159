// The editor's timeline strip: keys on the cage pose (or, while there is one, the skeleton pose: it
// replaces the cage as the control source) and on deformer parameters (set / delete through the
// History), play / pause / loop / fps, and a scrubber that shows every key as a diamond.
// The current time is view state: scrubbing evaluates the tracks into the scene (apply_timeline) but
// is not an undo step; setting or deleting a key is. Also the timeline's --script verbs.
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "app/editor.h"
#include "app/editor_deformers.h"
#include "core/base/error.h"

namespace cw::app {

void Editor::set_time(double t) {
  if (!std::isfinite(t) || t < 0) throw Error("time must be a finite number >= 0");
  scene_.timeline.time = t;
  apply_timeline(scene_);
  apply_skin_keys(skin_, t, scene_.timeline.loop);
}

bool Editor::timeline_has_keys() const { return scene_.timeline.has_keys() || (skin_.present() && !skin_.keys.empty()); }

double Editor::timeline_end() const {
  const double skeleton = skin_.present() ? skin_.keys.end_time() : 0.0;
  return std::max(scene_.timeline.end_time(), skeleton);
}

void Editor::key_pose(double t) {
  if (skin_.present()) {
    if (!std::isfinite(t) || t < 0) throw Error("key-pose: time must be a finite number >= 0");
    execute(make_set_skin_keys(skin_, with_key(skin_.keys, t, skin_.pose),
                               "Key skeleton pose at " + std::to_string(t).substr(0, 5) + " s"));
    return;
  }
  if (!scene_.has_cage()) throw Error("key-pose: the scene has no cage or skeleton to key");
  KeyframeTrack pose = scene_.timeline.pose;
  if (!pose.empty() && pose.rows() != scene_.posed_cage.rows()) pose = KeyframeTrack(pose.name(), pose.source());
  execute(make_set_keys(scene_, with_key(pose, t, scene_.posed_cage), scene_.timeline.params,
                        "Key pose at " + std::to_string(t).substr(0, 5) + " s"));
}

void Editor::key_param(int entry, const std::string& field, double t) {
  const nlohmann::json document = stack_document(scene_);
  if (entry < 0 || entry >= int(document["deformers"].size()))
    throw Error("key-param: deformer " + std::to_string(entry) + " does not exist");
  const nlohmann::json& e = document["deformers"][size_t(entry)];
  // A number (twist k, bend rate, ...) or control points as [[x, y, z], ...] (a lattice's "points",
  // a polyline's "posed"): both are keyed and interpolated as matrices.
  Eigen::MatrixXd value;
  if (e.contains(field) && e[field].is_number()) {
    value = Eigen::MatrixXd::Constant(1, 1, e[field].get<double>());
  } else if (e.contains(field) && e[field].is_array() && !e[field].empty()) {
    value = points_of_json(e[field], "key-param: field '" + field + "'");
  } else {
    throw Error("key-param: deformer " + std::to_string(entry) + " has no numeric or point field '" + field + "'");
  }
  auto params = scene_.timeline.params;
  const std::string name = std::to_string(entry) + "." + field;
  KeyframeTrack track = params.count(name) ? params[name] : KeyframeTrack("stack_keys." + name);
  if (!track.empty() && (track.rows() != value.rows() || track.cols() != value.cols()))
    throw Error("key-param: '" + name + "' was keyed with " + std::to_string(track.rows()) + " x " +
                std::to_string(track.cols()) + " values, now it has " + std::to_string(value.rows()) + " x 3");
  params[name] = with_key(track, t, value);
  execute(make_set_keys(scene_, scene_.timeline.pose, params, "Key " + e.value("type", "") + " " + field));
}

void Editor::delete_keys_at(double t) {
  KeyframeTrack pose = without_key(scene_.timeline.pose, t);
  auto params = scene_.timeline.params;
  size_t removed = size_t(scene_.timeline.pose.size() - pose.size());
  for (auto it = params.begin(); it != params.end();) {
    const int before = it->second.size();
    it->second = without_key(it->second, t);
    removed += size_t(before - it->second.size());
    if (it->second.empty()) it = params.erase(it);
    else ++it;
  }
  KeyframeTrack skeleton_keys = skin_.keys;
  if (skin_.present()) {
    skeleton_keys = without_key(skin_.keys, t);
    removed += size_t(skin_.keys.size() - skeleton_keys.size());
  }
  if (removed == 0) throw Error("delete-key: no key at " + std::to_string(t) + " s");
  std::vector<std::unique_ptr<EditCommand>> steps;
  steps.push_back(make_set_keys(scene_, pose, params, "Delete keys"));
  if (skin_.present()) steps.push_back(make_set_skin_keys(skin_, skeleton_keys, "Delete keys"));
  execute(make_compound(std::move(steps), "Delete keys"));
}

void Editor::set_playing(bool playing) {
  playing_ = playing && timeline_has_keys();
  last_tick_ = std::chrono::steady_clock::now();
}

void Editor::advance_playback(double seconds) {
  if (!playing_) return;
  SceneTimeline& tl = scene_.timeline;
  const double end = timeline_end();
  double t = tl.time + seconds;
  if (t > end) {
    if (tl.loop && end > 0) {
      t = std::fmod(t, end);
    } else {
      t = end;
      playing_ = false;
    }
  }
  attempt([&] { set_time(t); });
}

void Editor::draw_timeline() {
  const float h = 64.0f * ui_scale_;
  timeline_h_ = h;
  const float status_h = ImGui::GetFrameHeight() + 6.0f * ui_scale_;
  ImGui::SetNextWindowPos(ImVec2(view_x_, view_y_ + view_h_ - status_h - h));
  ImGui::SetNextWindowSize(ImVec2(view_w_, h));
  ImGui::SetNextWindowBgAlpha(0.82f);
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                                 ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoScrollbar |
                                 ImGuiWindowFlags_NoBringToFrontOnFocus;
  ImGui::Begin("Timeline", nullptr, flags);
  SceneTimeline& tl = scene_.timeline;
  const double end = std::max(timeline_end(), 1.0);

  if (ImGui::Button(playing_ ? "Pause" : "Play", ImVec2(60 * ui_scale_, 0))) set_playing(!playing_);
  ImGui::SameLine();
  if (ImGui::Button("|<")) attempt([&] { set_time(0.0); });
  ImGui::SameLine();
  ImGui::SetNextItemWidth(90 * ui_scale_);
  float t = float(tl.time);
  if (ImGui::DragFloat("##time", &t, 0.01f, 0.0f, 1e4f, "t = %.2f s")) attempt([&] { set_time(std::max(0.0f, t)); });
  ImGui::SameLine();
  ImGui::BeginDisabled(!scene_.has_cage() && !skin_.present());
  if (ImGui::Button(skin_.present() ? "Key skeleton" : "Key pose")) attempt([&] { key_pose(tl.time); });
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip(skin_.present() ? "Key every joint's rotation at t" : "Key the cage pose at t");
  ImGui::EndDisabled();
  ImGui::SameLine();
  if (ImGui::Button("Delete key")) attempt([&] { delete_keys_at(tl.time); });
  ImGui::SameLine();
  ImGui::Checkbox("Loop", &tl.loop);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(80 * ui_scale_);
  float fps = float(tl.fps);
  if (ImGui::DragFloat("##fps", &fps, 0.5f, 1.0f, 240.0f, "%.0f fps")) tl.fps = std::clamp(double(fps), 1.0, 240.0);

  // Scrubber: time ruler, one row of key diamonds (pose keys orange, parameter keys teal), playhead.
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  const float width = ImGui::GetContentRegionAvail().x, height = ImGui::GetContentRegionAvail().y;
  ImGui::InvisibleButton("##scrub", ImVec2(std::max(width, 10.0f), std::max(height, 8.0f)));
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const float x0 = p0.x + 6 * ui_scale_, x1 = p0.x + width - 6 * ui_scale_, ym = p0.y + height * 0.5f;
  auto to_x = [&](double time) { return float(x0 + (x1 - x0) * time / end); };
  if (ImGui::IsItemActive()) {
    const double at = std::clamp((ImGui::GetIO().MousePos.x - x0) / (x1 - x0), 0.0f, 1.0f) * end;
    // Snap to a key within 6 px so keys are easy to land on for "Delete key".
    double snapped = at;
    for (const KeyframeTrack* track : {&tl.pose, &skin_.keys})
      for (const Keyframe& k : track->keys())
        if (std::abs(to_x(k.time) - to_x(at)) < 6 * ui_scale_) snapped = k.time;
    attempt([&] { set_time(snapped); });
  }
  dl->AddRectFilled(ImVec2(x0, ym - 2), ImVec2(x1, ym + 2), IM_COL32(70, 76, 88, 255), 2.0f);
  const double step = end > 10 ? 1.0 : (end > 2 ? 0.5 : 0.1);
  for (double s = 0; s <= end + 1e-9; s += step) {
    const bool major = std::abs(std::round(s) - s) < 1e-9;
    dl->AddLine(ImVec2(to_x(s), ym + 4), ImVec2(to_x(s), ym + (major ? 10 : 7) * ui_scale_), IM_COL32(140, 146, 160, 200));
  }
  auto diamond = [&](double time, ImU32 colour, float dy) {
    const float x = to_x(time), r = 5.0f * ui_scale_, y = ym + dy;
    dl->AddQuadFilled(ImVec2(x, y - r), ImVec2(x + r, y), ImVec2(x, y + r), ImVec2(x - r, y), colour);
  };
  for (const Keyframe& k : tl.pose.keys()) diamond(k.time, IM_COL32(255, 160, 40, 255), -6 * ui_scale_);
  if (skin_.present())  // skeleton keys: the bone colour
    for (const Keyframe& k : skin_.keys.keys()) diamond(k.time, IM_COL32(150, 170, 255, 255), -6 * ui_scale_);
  for (const auto& [name, track] : tl.params)
    for (const Keyframe& k : track.keys()) diamond(k.time, IM_COL32(60, 210, 200, 255), 0);
  const float xp = to_x(std::min(tl.time, end));
  dl->AddLine(ImVec2(xp, p0.y), ImVec2(xp, p0.y + height), IM_COL32(240, 240, 245, 255), 2.0f * ui_scale_);
  if (!timeline_has_keys())
    dl->AddText(ImVec2(x0 + 8, p0.y), IM_COL32(150, 155, 165, 255),
                skin_.present() ? "No keys: pose the joints, then Key skeleton" : "No keys: pose the cage, then Key pose");
  ImGui::End();
}

// ---- script verbs ----

// Script verbs of the timeline: key-pose, key-param, delete-key, time, play, pause, fps, loop,
// expect-time. Returns false for any other verb (Editor::run_script).
bool Editor::run_timeline_script_command(const ScriptCommand& c) {
  const auto& n = c.numbers;
  const std::string& v = c.verb;
  if (v == "key-pose") {
    key_pose(n.empty() ? scene_.timeline.time : n[0]);
  } else if (v == "key-param") {
    std::istringstream words(c.text);
    int entry = -1;
    std::string field;
    double t = scene_.timeline.time;
    if (!(words >> entry >> field)) throw Error("key-param: expected ENTRY FIELD [TIME]");
    if (!(words >> t)) t = scene_.timeline.time;
    key_param(entry, field, t);
  } else if (v == "delete-key") {
    delete_keys_at(n.empty() ? scene_.timeline.time : n[0]);
  } else if (v == "time") {
    set_time(n[0]);
  } else if (v == "play") {
    set_playing(true);
    if (!playing_) throw Error("play: the timeline has no keys");
  } else if (v == "pause") {
    set_playing(false);
  } else if (v == "fps") {
    if (!(n[0] > 0)) throw Error("fps must be positive");
    scene_.timeline.fps = n[0];
  } else if (v == "loop") {
    scene_.timeline.loop = c.text == "on";
  } else if (v == "expect-time") {
    if (std::abs(scene_.timeline.time - n[0]) > 1e-6)
      throw Error("expected time " + std::to_string(n[0]) + ", have " + std::to_string(scene_.timeline.time));
  } else {
    return false;
  }
  return true;
}

}  // namespace cw::app
