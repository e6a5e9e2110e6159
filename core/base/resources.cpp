#include "core/base/resources.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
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
  fs::path target(path);
  fs::path dir = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(path, "output folder does not exist");
  std::random_device rd;
  fs::path tmp = dir / ("." + target.filename().string() + ".tmp" + std::to_string(rd()));
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw Error(path, "cannot create output file");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      out.close();
      fs::remove(tmp, ec);
      throw Error(path, "write failed (disk full?)");
    }
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw Error(path, "cannot replace output file");
  }
}

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  if (!ext.empty() && ext[0] == '.') ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

}  // namespace cw
