#include "app/document_state.h"

#include <filesystem>

namespace cw::app {

void DocumentState::opened(const std::string& path, const std::string& name, unsigned long state) {
  path_ = path;
  name_ = name.empty() ? "untitled" : name;
  clean_state_ = state;
}

void DocumentState::restored(const std::string& path, const std::string& name) {
  path_ = path;
  name_ = name.empty() ? "untitled" : name;
  clean_state_.reset();
}

void DocumentState::saved(const std::string& path, unsigned long state) {
  path_ = path;
  name_ = std::filesystem::path(path).filename().string();
  clean_state_ = state;
}

std::string DocumentState::title(unsigned long state) const {
  return (modified(state) ? "*" : "") + name_ + " — cagewarp";
}

}  // namespace cw::app
