#pragma once
// Loading and saving meshes by file extension: .obj (obj_io.h), .gltf / .glb (gltf_io.h).
// load_mesh also checks the result (check_mesh: finite coordinates, indices in range, not empty).
// Every failure is a cw::Error naming the file.
#include <string>

#include "core/geometry/mesh.h"

namespace cw {

// True for the extensions load_mesh / save_mesh understand ("obj", "gltf", "glb").
bool is_mesh_extension(const std::string& path);

// Throws cw::Error(path, "unknown mesh format ...") when the extension is not supported; call before
// doing any work whose result would go to `path`.
void check_mesh_extension(const std::string& path);

Mesh load_mesh(const std::string& path);

struct SaveOptions {
  bool recompute_normals = true;  // normals from the saved (deformed) positions; false keeps mesh.N
};

// Writes atomically. A mesh loaded from glTF saved as .gltf/.glb keeps its model (materials, textures,
// node hierarchy); anything else saved as glTF becomes a fresh single-node model.
void save_mesh(const std::string& path, const Mesh& mesh, const SaveOptions& options = {});

}  // namespace cw
