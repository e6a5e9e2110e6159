#pragma once
// Crash recovery files. Each running editor keeps, in the recovery folder
// ($XDG_STATE_HOME/cagewarp, else ~/.local/state/cagewarp, as the XDG base directory spec says):
//   session-ID.json   the document as a scene file (core/scene/scene.h's save format: posed cage, stack,
//                     timeline, skeleton), written atomically; `cagewarp session-ID.json` opens it too
//   session-ID.info   which file the document came from, so a restored document saves back there
//   session-ID-mesh.* a copy of the mesh, only when its file no longer exists
//   session-ID.lock   held with flock() while the process lives
// A clean exit removes them all. A crash or SIGKILL leaves them, and the kernel drops the lock, so the
// next editor finds a session whose lock it can take: that one is offered for recovery (and its lock
// held meanwhile, so two editors never offer the same session). No GL, no ImGui.
#include <ctime>
#include <memory>
#include <string>

#include "core/scene/scene.h"

namespace cw::app {

// The recovery folder (not created). Throws cw::Error when neither $XDG_STATE_HOME nor $HOME is an
// absolute path.
std::string recovery_folder();

// This process's recovery files.
class RecoverySession {
 public:
  // Creates `folder` when missing and takes a free session name in it; throws cw::Error naming the
  // folder when it cannot.
  explicit RecoverySession(const std::string& folder);
  ~RecoverySession();  // a clean exit removes every file of the session; unwinding an exception keeps them
  RecoverySession(const RecoverySession&) = delete;
  RecoverySession& operator=(const RecoverySession&) = delete;

  // Writes the document (the old recovery file stays intact on failure: cw::Error). `document` is its
  // own scene file ("" = never saved). A mesh whose file is gone is copied next to it (once per mesh),
  // a cage or stack whose file is gone is written inline.
  void write(const Scene& scene, const std::string& document);
  // The document is clean again (saved, or undone back to its file): nothing to recover.
  void remove_document();
  const std::string& scene_path() const { return scene_path_; }

 private:
  std::string folder_, stem_, scene_path_, info_path_, lock_path_, mesh_copy_;
  std::shared_ptr<const Mesh> copied_mesh_;
  int lock_fd_ = -1;
};

// A session left by an editor that did not exit cleanly; holds its lock while it exists.
class CrashedSession {
 public:
  // The newest such session in `folder`, or null. Leftovers without a document (a crash before the
  // first autosave) are removed on the way. Never throws: an unreadable folder has no sessions.
  static std::unique_ptr<CrashedSession> find(const std::string& folder);
  ~CrashedSession();  // releases the lock, keeps the files (offered again next time)
  CrashedSession(const CrashedSession&) = delete;
  CrashedSession& operator=(const CrashedSession&) = delete;

  // The autosaved document, its path set to the file it came from ("" when never saved); throws
  // cw::Error (naming the recovery file) when it cannot be read, and the files are kept.
  Scene load() const;
  void discard();  // removes the session's files
  const std::string& scene_path() const { return scene_path_; }
  const std::string& document() const { return document_; }  // "" = never saved
  std::time_t saved_at() const { return saved_at_; }

 private:
  CrashedSession() = default;
  std::string stem_path_, scene_path_, document_;
  std::time_t saved_at_ = 0;
  int lock_fd_ = -1;
};

}  // namespace cw::app
