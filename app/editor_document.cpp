// No lost work: the unsaved-changes prompt (Quit, New, Open, the window's close button), the window
// title, autosave into this process's recovery session and the offer to restore a crashed one.
#include <imgui.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <thread>

#include "app/editor.h"
#include "core/base/error.h"
#include "core/base/resources.h"

namespace fs = std::filesystem;

namespace cw::app {

// ---- unsaved changes ----

void Editor::request(GuardedAction action, const std::string& path) {
  if (!document_.modified(history_.state())) return perform(action, path);
  prompt_ = PendingAction{action, path};
}

void Editor::on_window_close() {
  glfwSetWindowShouldClose(window_.window(), GLFW_FALSE);  // until the prompt is answered
  request(GuardedAction::Quit);
}

void Editor::perform(GuardedAction action, const std::string& path) {
  switch (action) {
    case GuardedAction::Quit: quit_ = true; break;
    case GuardedAction::New: {
      Scene scene = load_scene(resource_path("assets/default_scene.json"));
      scene.path.clear();  // untitled: Save asks for a name
      open_document(std::move(scene));
      break;
    }
    case GuardedAction::Open:
      if (path.empty()) open_file_dialog(FileAction::Open);
      else open_path(path);
      break;
  }
}

void Editor::answer_prompt(PromptAnswer answer) {
  if (!prompt_) throw Error("no unsaved-changes prompt is open");
  const PendingAction pending = *prompt_;
  prompt_.reset();
  if (answer == PromptAnswer::Cancel) return;
  if (answer == PromptAnswer::Save) {
    if (scene_.path.empty()) {
      if (scripted_) throw Error("the document has no file yet: save-scene PATH first");
      save_then_ = pending;  // the Save dialog first; the action follows a successful save
      open_file_dialog(FileAction::SaveScene);
      return;
    }
    save_scene_as(scene_.path);  // throws: the action does not happen, the document stays as it is
  }
  perform(pending.action, pending.path);
}

// ---- title, autosave ----

void Editor::document_tick() {
  const unsigned long state = history_.state();
  const std::string title = document_.title(state);
  if (title != shown_title_) {
    glfwSetWindowTitle(window_.window(), title.c_str());
    shown_title_ = title;
  }
  if (!recovery_) return;
  const auto now = AutosaveSchedule::Clock::now();
  autosave_.observe(state, now);
  const bool modified = document_.modified(state);
  if (!modified && autosave_.holds_anything()) {  // saved, or undone back to the file
    recovery_->remove_document();
    autosave_.forget();
  }
  if (autosave_.due(modified, now)) write_recovery();
}

void Editor::write_recovery() {
  const unsigned long state = history_.state();
  try {
    recovery_->write(document_snapshot(), document_.path());
    if (!autosave_error_.empty()) show_info("Autosave works again");
    autosave_error_.clear();
  } catch (const std::exception& e) {
    if (autosave_error_ != e.what()) show_error(std::string("Autosave failed: ") + e.what());
    autosave_error_ = e.what();
  }
  autosave_.written(state);  // after a failure too: tried again after the next change, not every frame
}

void Editor::start_recovery(double autosave_delay) {
  try {
    autosave_.set_delay(autosave_delay);
    recovery_folder_ = recovery_folder();
    crashed_ = CrashedSession::find(recovery_folder_);
    recovery_ = std::make_unique<RecoverySession>(recovery_folder_);
  } catch (const std::exception& e) {
    show_error(std::string("Autosave is off: ") + e.what());
  }
}

void Editor::restore_crashed_session() {
  if (!crashed_) throw Error("no crashed session to restore in " + recovery_folder_);
  Scene scene = crashed_->load();  // throws: the session stays on offer
  open_document(std::move(scene));
  document_.restored(document_.path(), document_.name());
  if (recovery_) write_recovery();  // ours holds it before the crashed session's files go
  crashed_->discard();
  crashed_.reset();
  document_tick();
  show_info("Restored the unsaved changes of " + document_.name());
}

void Editor::discard_crashed_session() {
  if (!crashed_) throw Error("no crashed session to discard in " + recovery_folder_);
  crashed_->discard();
  crashed_.reset();
}

// ---- UI ----

void Editor::draw_autosave_setting() {
  int seconds = int(autosave_.delay());
  ImGui::SetNextItemWidth(140 * ui_scale_);
  if (ImGui::SliderInt("Autosave (s idle)", &seconds, 0, 600, seconds == 0 ? "off" : "%d s"))
    autosave_.set_delay(seconds);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("%s", recovery_ ? ("Recovery file: " + recovery_->scene_path()).c_str()
                                      : ("Autosave is off: " + autosave_error_).c_str());
}

void Editor::draw_document_prompts() {
  const ImGuiIO& io = ImGui::GetIO();
  const ImVec2 centre(io.DisplaySize.x * 0.5f, io.DisplaySize.y * 0.5f);
  const ImVec2 button(110 * ui_scale_, 0);
  const ImGuiWindowFlags flags = ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings;

  // An untitled document's Save dialog closed: the pending action follows only if it saved.
  if (save_then_ && !dialog_.requested && !ImGui::IsPopupOpen("File##dialog")) {
    const PendingAction then = *save_then_;
    save_then_.reset();
    if (!document_.modified(history_.state())) attempt([&] { perform(then.action, then.path); }, true);
  }

  // Opened only while no other popup is: opening one at the same level would close the other.
  const bool other_popup = ImGui::IsPopupOpen(nullptr, ImGuiPopupFlags_AnyPopupId | ImGuiPopupFlags_AnyPopupLevel);
  if (prompt_ && !other_popup) ImGui::OpenPopup("Unsaved changes");
  ImGui::SetNextWindowPos(centre, ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
  if (ImGui::BeginPopupModal("Unsaved changes", nullptr, flags)) {
    if (!prompt_) {
      ImGui::CloseCurrentPopup();
    } else {
      static const char* what[] = {"quitting", "starting a new document", "opening another file"};
      ImGui::Text("Save the changes to %s before %s?", document_.name().c_str(), what[int(prompt_->action)]);
      ImGui::TextDisabled("Your changes are lost if you don't save them.");
      ImGui::Spacing();
      std::optional<PromptAnswer> answer;
      if (ImGui::Button("Save", button) || ImGui::IsKeyPressed(GLFW_KEY_ENTER)) answer = PromptAnswer::Save;
      ImGui::SameLine();
      if (ImGui::Button("Discard", button)) answer = PromptAnswer::Discard;
      ImGui::SameLine();
      if (ImGui::Button("Cancel", button) || ImGui::IsKeyPressed(GLFW_KEY_ESCAPE)) answer = PromptAnswer::Cancel;
      if (answer) {
        ImGui::CloseCurrentPopup();
        attempt([&] { answer_prompt(*answer); }, true);
      }
    }
    ImGui::EndPopup();
  }

  if (crashed_ && !scripted_ && !other_popup && !prompt_) ImGui::OpenPopup("Restore unsaved work");
  ImGui::SetNextWindowPos(centre, ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
  if (ImGui::BeginPopupModal("Restore unsaved work", nullptr, flags)) {
    if (!crashed_) {
      ImGui::CloseCurrentPopup();
    } else {
      const std::time_t when = crashed_->saved_at();
      char stamp[64] = "";
      std::strftime(stamp, sizeof stamp, "%Y-%m-%d %H:%M:%S", std::localtime(&when));
      const std::string name = crashed_->document().empty() ? "an untitled document" : fs::path(crashed_->document()).filename().string();
      ImGui::Text("cagewarp did not exit cleanly last time.");
      ImGui::Text("Restore the unsaved changes to %s, autosaved %s?", name.c_str(), stamp);
      ImGui::TextDisabled("%s", crashed_->scene_path().c_str());
      ImGui::Spacing();
      if (ImGui::Button("Restore", button)) {
        ImGui::CloseCurrentPopup();
        attempt([&] { restore_crashed_session(); }, true);
      }
      ImGui::SameLine();
      if (ImGui::Button("Discard", button)) {
        ImGui::CloseCurrentPopup();
        discard_crashed_session();
      }
      ImGui::SameLine();
      if (ImGui::Button("Not now", button)) {  // offered again at the next start
        ImGui::CloseCurrentPopup();
        crashed_.reset();
      }
    }
    ImGui::EndPopup();
  }
}

// ---- script verbs: autosave, wait-autosave, simulate-crash, restore-session, discard-session,
// expect-recovery, close-window, request, answer, expect-prompt, expect-modified ----

bool Editor::run_document_script_command(const ScriptCommand& c) {
  const std::string& v = c.verb;
  if (v == "autosave") {
    autosave_.set_delay(c.numbers[0], "autosave");
  } else if (v == "wait-autosave") {
    if (!recovery_) throw Error("wait-autosave: autosave is off (" + autosave_error_ + ")");
    if (autosave_.delay() <= 0) throw Error("wait-autosave: autosave is off (autosave 0)");
    if (!document_.modified(history_.state())) throw Error("wait-autosave: the document has no unsaved changes");
    const auto give_up = AutosaveSchedule::Clock::now() + std::chrono::duration<double>(autosave_.delay() + 30.0);
    while (!autosave_.holds(history_.state())) {
      if (AutosaveSchedule::Clock::now() > give_up) throw Error("wait-autosave: no autosave happened");
      window_.poll_events();
      frame();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (!autosave_error_.empty()) throw Error("wait-autosave: " + autosave_error_);
  } else if (v == "simulate-crash") {
    std::fflush(nullptr);
    std::raise(SIGKILL);
  } else if (v == "restore-session") {
    restore_crashed_session();
  } else if (v == "discard-session") {
    discard_crashed_session();
  } else if (v == "expect-recovery") {
    const bool offered = crashed_ != nullptr;
    if (offered != (c.text == "offered"))
      throw Error(std::string("expected ") + (c.text == "offered" ? "a crashed session on offer" : "no crashed session") +
                  (offered ? ", but " + crashed_->scene_path() + " is offered" : ", but none is"));
  } else if (v == "close-window") {
    glfwSetWindowShouldClose(window_.window(), GLFW_TRUE);  // as the window manager's close button
  } else if (v == "request") {
    if (c.text == "quit") request(GuardedAction::Quit);
    else if (c.text == "new") request(GuardedAction::New);
    else request(GuardedAction::Open, c.text.substr(5));
  } else if (v == "answer") {
    answer_prompt(c.text == "save" ? PromptAnswer::Save : c.text == "discard" ? PromptAnswer::Discard : PromptAnswer::Cancel);
  } else if (v == "expect-prompt") {
    if (bool(prompt_) != (c.text == "yes"))
      throw Error(std::string("expected ") + (c.text == "yes" ? "the unsaved-changes prompt" : "no prompt") + ", but " +
                  (prompt_ ? "it is open" : "none is open"));
  } else if (v == "expect-modified") {
    const bool modified = document_.modified(history_.state());
    const std::string title = document_.title(history_.state());
    if (modified != (c.text == "yes") || (title.rfind("*", 0) == 0) != modified || shown_title_ != title)
      throw Error("expected the document " + std::string(c.text == "yes" ? "modified" : "clean") + ", the title is '" +
                  shown_title_ + "'");
  } else {
    return false;
  }
  return true;
}

}  // namespace cw::app
