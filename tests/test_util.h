#pragma once
// Small helpers shared by the tests.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "core/base/error.h"

namespace cw_test {

// True when `program` is an executable somewhere on $PATH.
inline bool on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  for (std::string d; std::getline(dirs, d, ':');)
    if (!d.empty() && ::access((std::filesystem::path(d) / program).c_str(), X_OK) == 0) return true;
  return false;
}

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The cw::Error message fn throws, or "(no error)".
inline std::string error_of(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const cw::Error& e) {
    return e.what();
  }
  return "(no error)";
}

// A fresh, empty folder for the running test: temp/<prefix>_<pid>_<test name>.
inline std::filesystem::path fresh_test_dir(const std::string& prefix) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    (prefix + "_" + std::to_string(::getpid()) + "_" + (info ? info->name() : "suite"));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Command prefix for the editor (a GUI process): leak checking off for that process only, since the
// X11/Mesa driver stack keeps process-lifetime allocations LeakSanitizer would report (the unit tests
// keep it on).
inline std::string gui_env() { return "env ASAN_OPTIONS=\"${ASAN_OPTIONS}:detect_leaks=0\" "; }

// gui_env() plus a virtual X server of `screen` (W x H x depth). xvfb-run -a picks a free display
// starting at -n; ctest runs tests in parallel, so each process starts its search elsewhere.
inline std::string xvfb_prefix(const std::string& screen = "1280x800x24") {
  return gui_env() + "xvfb-run -a -n " + std::to_string(100 + ::getpid() % 800) + " -s \"-screen 0 " + screen + "\" ";
}

struct CommandResult {
  int status = -1;     // exit status, -1 when the command could not run or was killed
  std::string output;  // stdout and stderr together
};

// Runs a shell command, capturing its output (stderr included).
inline CommandResult run_command(const std::string& command) {
  CommandResult r;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  char buffer[4096];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) r.output.append(buffer, n);
  const int raw = ::pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

}  // namespace cw_test
