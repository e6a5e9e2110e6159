#pragma once
// Nesting depth of a JSON document read from a user's file. nlohmann's copies and dumps recurse once per
// level, so a few hundred KB of "[[[[...]]]]" would overflow the stack; loaders refuse such files right
// after parsing (the parser itself does not recurse). Input: the parsed document; output: a cw::Error
// naming the file, or nothing.
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/base/error.h"

namespace cw {

// Scene and stack files nest a few dozen levels at most (16 levels of stack children are about 35).
constexpr std::size_t kMaxJsonDepth = 100;

inline void check_json_depth(const nlohmann::json& doc, const std::string& path) {
  std::vector<std::pair<const nlohmann::json*, std::size_t>> todo{{&doc, 1}};  // no recursion here either
  while (!todo.empty()) {
    const auto [value, depth] = todo.back();
    todo.pop_back();
    if (!value->is_structured()) continue;
    if (depth > kMaxJsonDepth)
      throw Error(path, "JSON nested more than " + std::to_string(kMaxJsonDepth) + " levels deep");
    for (const nlohmann::json& child : *value) todo.emplace_back(&child, depth + 1);
  }
}

}  // namespace cw
