#include "app/recovery_files.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/base/error.h"
#include "core/base/resources.h"
#include "core/io/mesh_io.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace cw::app {

namespace {

const char* const kMeshCopyExtensions[] = {"obj", "gltf", "glb"};

// Opens (creating when asked) and locks `path` without waiting; -1 when the lock is held elsewhere.
int try_lock(const std::string& path, int extra_flags) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC | extra_flags, 0600);
  if (fd < 0) return -1;
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

void remove_quietly(const std::string& path) {
  std::error_code ec;
  fs::remove(path, ec);
}

// Every file of the session `stem_path` (folder/session-ID) except its lock.
void remove_session_files(const std::string& stem_path) {
  remove_quietly(stem_path + ".json");
  remove_quietly(stem_path + ".info");
  for (const char* ext : kMeshCopyExtensions) remove_quietly(stem_path + "-mesh." + ext);
}

bool file_exists(const std::string& path) {
  std::error_code ec;
  return !path.empty() && fs::is_regular_file(path, ec);
}

}  // namespace

std::string recovery_folder() {
  // The XDG spec: an unset, empty or relative $XDG_STATE_HOME means $HOME/.local/state.
  const char* state = std::getenv("XDG_STATE_HOME");
  if (state && fs::path(state).is_absolute()) return (fs::path(state) / "cagewarp").string();
  const char* home = std::getenv("HOME");
  if (home && fs::path(home).is_absolute()) return (fs::path(home) / ".local" / "state" / "cagewarp").string();
  throw Error("autosave", "no recovery folder: neither $XDG_STATE_HOME nor $HOME is an absolute path");
}

// ---- this process's session ----

RecoverySession::RecoverySession(const std::string& folder) : folder_(folder) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (!fs::is_directory(folder, ec)) throw Error(folder, "cannot create the recovery folder");
  const std::string pid = std::to_string(::getpid());
  // The lock is taken under a private name and then linked into place, so no other editor ever sees
  // this session's lock file unlocked. A name left by a crashed process with our pid is skipped.
  const std::string private_lock = (fs::path(folder) / (".lock-" + pid)).string();
  for (int n = 0; n < 100 && lock_fd_ < 0; ++n) {
    stem_ = "session-" + pid + (n ? "-" + std::to_string(n) : "");
    const std::string stem_path = (fs::path(folder) / stem_).string();
    if (file_exists(stem_path + ".json")) continue;
    remove_quietly(private_lock);
    const int fd = try_lock(private_lock, O_CREAT | O_EXCL);
    if (fd < 0) break;
    if (::link(private_lock.c_str(), (stem_path + ".lock").c_str()) == 0) {
      lock_fd_ = fd;
      scene_path_ = stem_path + ".json";
      info_path_ = stem_path + ".info";
      lock_path_ = stem_path + ".lock";
    } else {
      ::close(fd);
    }
    remove_quietly(private_lock);
  }
  if (lock_fd_ < 0) throw Error(folder, "cannot create a recovery session in this folder (not writable?)");
}

RecoverySession::~RecoverySession() {
  if (std::uncaught_exceptions() > 0) {  // leaving by an internal error: the work stays recoverable
    ::close(lock_fd_);
    return;
  }
  remove_session_files((fs::path(folder_) / stem_).string());
  remove_quietly(lock_path_);  // before the lock goes, so nobody takes a lock on a vanishing file
  ::close(lock_fd_);
}

void RecoverySession::write(const Scene& scene, const std::string& document) {
  Scene copy = scene;
  if (!file_exists(copy.mesh_file)) {  // an unsaved mesh: keep a copy with the session
    if (copied_mesh_ != scene.mesh) {
      std::string ext = lower_extension(copy.mesh_file);
      if (!is_mesh_extension("x." + ext)) ext = "obj";
      const std::string path = (fs::path(folder_) / (stem_ + "-mesh." + ext)).string();
      if (!mesh_copy_.empty() && mesh_copy_ != path) remove_quietly(mesh_copy_);
      save_mesh(path, *scene.mesh);
      mesh_copy_ = path;
      copied_mesh_ = scene.mesh;
    }
    copy.mesh_file = mesh_copy_;
  }
  if (!copy.cage_file.empty() && !file_exists(copy.cage_file)) copy.cage_file.clear();     // written inline
  if (!copy.stack_file.empty() && !file_exists(copy.stack_file)) copy.stack_file.clear();  // inline, paths absolute
  write_file_atomic(scene_path_, scene_to_json(copy, scene_path_));
  write_file_atomic(info_path_, json{{"document", document}}.dump() + "\n");
}

void RecoverySession::remove_document() {
  remove_session_files((fs::path(folder_) / stem_).string());
  mesh_copy_.clear();
  copied_mesh_.reset();
}

// ---- sessions left by crashed editors ----

std::unique_ptr<CrashedSession> CrashedSession::find(const std::string& folder) {
  std::unique_ptr<CrashedSession> newest;
  fs::file_time_type newest_time{};
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path p = it->path();
    const std::string name = p.filename().string();
    if (name.rfind(".lock-", 0) == 0) {  // a private lock left by a crash while a session was being named
      const int fd = try_lock(p.string(), 0);
      if (fd >= 0) remove_quietly(p.string()), ::close(fd);
      continue;
    }
    const bool scene = p.extension() == ".json", lock = p.extension() == ".lock";
    if (name.rfind("session-", 0) != 0 || !(scene || lock)) continue;
    const std::string stem_path = (p.parent_path() / p.stem()).string();
    if (lock && file_exists(stem_path + ".json")) continue;  // seen through its .json
    const int fd = try_lock(stem_path + ".lock", O_CREAT);
    if (fd < 0) continue;  // its editor is running
    std::error_code e2;
    const auto written = fs::last_write_time(stem_path + ".json", e2);
    if (e2) {  // a lock without a document: a crash before the first autosave
      remove_session_files(stem_path);
      remove_quietly(stem_path + ".lock");
      ::close(fd);
      continue;
    }
    if (newest && written <= newest_time) {
      ::close(fd);
      continue;
    }
    newest.reset(new CrashedSession());
    newest_time = written;
    newest->lock_fd_ = fd;
    newest->stem_path_ = stem_path;
    newest->scene_path_ = stem_path + ".json";
    newest->saved_at_ = std::chrono::system_clock::to_time_t(
        std::chrono::time_point_cast<std::chrono::system_clock::duration>(
            written - fs::file_time_type::clock::now() + std::chrono::system_clock::now()));
    std::ifstream info(stem_path + ".info");
    std::stringstream text;
    text << info.rdbuf();
    const json doc = json::parse(text.str(), nullptr, false);  // a missing or torn .info: document unknown
    if (doc.is_object() && doc.contains("document") && doc["document"].is_string())
      newest->document_ = doc["document"].get<std::string>();
  }
  return newest;
}

CrashedSession::~CrashedSession() {
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

Scene CrashedSession::load() const {
  Scene scene = load_scene(scene_path_);
  scene.path = document_;
  return scene;
}

void CrashedSession::discard() {
  remove_session_files(stem_path_);
  remove_quietly(stem_path_ + ".lock");
  if (lock_fd_ >= 0) ::close(lock_fd_);
  lock_fd_ = -1;
}

}  // namespace cw::app
