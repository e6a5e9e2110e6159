#pragma once
// One exception type for every user-facing failure: the message names the file (when there is one)
// and the problem, ready to print as the CLI's single stderr line or the editor's status message.
#include <stdexcept>
#include <string>

namespace cw {

struct Error : std::runtime_error {
  explicit Error(const std::string& message) : std::runtime_error(message) {}
  // "path: problem"
  Error(const std::string& path, const std::string& problem)
      : std::runtime_error(path.empty() ? problem : path + ": " + problem) {}
};

}  // namespace cw
