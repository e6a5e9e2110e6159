#pragma once
// Whether the open document differs from its file, and the window title that says so.
// "Modified" follows the undo history (History::state()): the document is modified while the history
// is at another state than the one it had when the document was opened or last saved, so undoing back
// to the saved state makes it clean again. A recovered document starts modified (its changes are in no
// file yet) until it is saved. No GL, no ImGui.
#include <optional>
#include <string>

namespace cw::app {

class DocumentState {
 public:
  // A document opened at history state `state`: `path` its scene file ("" when it was made from a mesh,
  // never saved); `name` what the title shows (the scene's or the mesh's file name).
  void opened(const std::string& path, const std::string& name, unsigned long state);
  // A document restored from a crashed session: modified whatever the history does, until saved.
  void restored(const std::string& path, const std::string& name);
  // Saved to `path` at history state `state`: clean until the history moves away from it.
  void saved(const std::string& path, unsigned long state);

  bool modified(unsigned long state) const { return !clean_state_ || *clean_state_ != state; }
  const std::string& path() const { return path_; }
  const std::string& name() const { return name_; }
  // "*scene.json — cagewarp" while modified, "scene.json — cagewarp" when clean.
  std::string title(unsigned long state) const;

 private:
  std::string path_, name_;
  std::optional<unsigned long> clean_state_;  // none: no history state is clean (restored, unsaved)
};

}  // namespace cw::app
