#include "core/io/mesh_io.h"

#include "core/base/error.h"
#include "core/io/gltf_io.h"
#include "core/io/obj_io.h"
#include "core/base/resources.h"

namespace cw {

bool is_mesh_extension(const std::string& path) {
  const std::string ext = lower_extension(path);
  return ext == "obj" || ext == "gltf" || ext == "glb";
}

void check_mesh_extension(const std::string& path) {
  if (is_mesh_extension(path)) return;
  const std::string ext = lower_extension(path);
  throw Error(path, (ext.empty() ? std::string("file name has no extension") : "unknown mesh format '." + ext + "'") +
                        " (expected .obj, .gltf or .glb)");
}

Mesh load_mesh(const std::string& path) {
  check_mesh_extension(path);
  Mesh mesh = lower_extension(path) == "obj" ? read_obj(path) : read_gltf(path);
  check_mesh(mesh);
  return mesh;
}

void save_mesh(const std::string& path, const Mesh& mesh, const SaveOptions& options) {
  check_mesh_extension(path);
  if (lower_extension(path) == "obj") {
    ObjWriteOptions obj;
    obj.recompute_normals = options.recompute_normals && (mesh.N.rows() > 0 || !mesh.F.empty());
    write_obj(path, mesh, obj);
  } else {
    GltfWriteOptions gltf;
    gltf.recompute_normals = options.recompute_normals;
    write_gltf(path, mesh, gltf);
  }
}

}  // namespace cw
