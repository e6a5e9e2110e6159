#pragma once
// Locates bundled resources (assets/, shaders/) so the executable works from any working directory:
// $CAGEWARP_DATA, then next to / above the executable, then the source tree it was built from.
#include <string>
#include <string_view>
#include <vector>

namespace cw {

// Absolute path of a resource such as "assets/default_scene.json" or "shaders/mesh.vert";
// throws cw::Error when it cannot be found.
std::string resource_path(const std::string& relative);

// Writes `bytes` to `path` atomically: a hidden temp file in the same folder, flushed to disk (fsync),
// then renamed over `path` (a replaced file keeps its permissions). Every writer of the project uses it.
// On failure the existing file is untouched and cw::Error names the path.
void write_file_atomic(const std::string& path, const std::string& bytes);
// The same for a file made of `pieces` in order (text formatted in parallel parts, not concatenated).
void write_file_atomic(const std::string& path, const std::vector<std::string_view>& pieces);

// File extension in lower case, without the dot ("obj", "gltf", "glb", ...).
std::string lower_extension(const std::string& path);

}  // namespace cw
