#include "app/cli_options.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <filesystem>

#include "core/base/error.h"
#include "core/io/mesh_io.h"

namespace cw::app {

int parse_int(const std::string& option, const std::string& text, int min_value) {
  char* end = nullptr;
  errno = 0;
  const long value = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno == ERANGE || value < min_value || value > 1000000000)
    throw Error(option, "expects an integer >= " + std::to_string(min_value) + ", got '" + text + "'");
  return static_cast<int>(value);
}

double parse_double(const std::string& option, const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
    throw Error(option, "expects a number, got '" + text + "'");
  return v;
}

void check_output_path(const std::string& path) {
  check_mesh_extension(path);
  namespace fs = std::filesystem;
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec)) throw Error(path, "output folder does not exist");
  if (fs::is_directory(path, ec)) throw Error(path, "output path is a folder");
}

std::string one_line(std::string message) {
  for (char& c : message)
    if (c == '\n' || c == '\r') c = ' ';
  return message;
}

int run_reporting_errors(const std::function<int()>& body) {
  try {
    return body();
  } catch (const Error& e) {
    std::fprintf(stderr, "cagewarp: %s\n", one_line(e.what()).c_str());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "cagewarp: out of memory\n");
    return 1;
  }
}

}  // namespace cw::app
