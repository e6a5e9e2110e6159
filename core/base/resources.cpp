#include "core/base/resources.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>

#include "core/base/error.h"

namespace fs = std::filesystem;

namespace cw {

static fs::path executable_dir() {
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

std::string resource_path(const std::string& relative) {
  std::vector<fs::path> roots;
  if (const char* env = std::getenv("CAGEWARP_DATA")) roots.emplace_back(env);
  fs::path dir = executable_dir();
  for (int up = 0; up < 4 && !dir.empty(); ++up, dir = dir.parent_path()) roots.push_back(dir);
#ifdef CAGEWARP_SOURCE_DIR
  roots.emplace_back(CAGEWARP_SOURCE_DIR);
#endif
  for (const auto& root : roots) {
    fs::path candidate = root / relative;
    std::error_code ec;
    if (fs::exists(candidate, ec)) return fs::absolute(candidate).lexically_normal().string();
  }
  throw Error(relative, "bundled resource not found (set CAGEWARP_DATA to the cagewarp source folder)");
}

void write_file_atomic(const std::string& path, const std::string& bytes) {
  write_file_atomic(path, std::vector<std::string_view>{std::string_view(bytes)});
}

void write_file_atomic(const std::string& path, const std::vector<std::string_view>& pieces) {
  // The bytes reach the disk (fsync) before the rename makes them the file: after a kill or a power cut
  // the path holds either the old file or the whole new one (the folder is not synced: after a power cut
  // the rename itself may be lost, which leaves the old file, never a torn one; it would double the cost,
  // bench_atomic_write). The temporary is hidden (".name.tmp…") and removed on every failure.
  fs::path target(path);
  fs::path dir = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(path, "output folder does not exist");
  std::random_device rd;
  const fs::path tmp = dir / ("." + target.filename().string() + ".tmp" + std::to_string(::getpid()) + "-" +
                              std::to_string(rd()));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) throw Error(path, std::string("cannot create output file: ") + std::strerror(errno));
  auto fail = [&](const std::string& problem) {
    const std::string reason = std::strerror(errno);
    ::close(fd);
    fs::remove(tmp, ec);
    throw Error(path, problem + ": " + reason);
  };
  struct stat old {};
  if (::stat(path.c_str(), &old) == 0) ::fchmod(fd, old.st_mode & 07777);  // a replaced file keeps its mode
  for (const std::string_view bytes : pieces)
    for (size_t done = 0; done < bytes.size();) {
      const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) fail("write failed (disk full?)");
      done += size_t(n);
    }
  if (::fsync(fd) != 0) fail("write failed (fsync)");
  if (::close(fd) != 0) {
    const std::string reason = std::strerror(errno);
    fs::remove(tmp, ec);
    throw Error(path, "write failed: " + reason);
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    const std::string reason = ec.message();
    fs::remove(tmp, ec);
    throw Error(path, "cannot replace output file: " + reason);
  }
}

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

}  // namespace cw
