#pragma once
// glTF 2.0 reading and writing (.gltf with embedded base64 buffers, and .glb), through tinygltf.
//
// read_gltf: every mesh primitive reached from the default scene (or scene 0; or every root node
// when the file has no scenes) becomes part of one Mesh in WORLD space (node matrix or TRS,
// hierarchical, applied on import). Triangles, triangle strips and fans become faces (a node whose
// transform mirrors has its triangles reversed so faces stay outward); points and lines contribute
// vertices only. Indexed and non-indexed primitives, uint8/16/32 indices, strided, normalized and
// sparse accessors are read. TEXCOORD_0 becomes UV (flipped to OBJ convention, v up), NORMAL becomes N.
// Vertices: one block per (node, POSITION accessor); primitives of a node sharing a POSITION
// accessor share vertices. A mesh instanced by several nodes gives each instance its own block.
// Every accessor range, bufferView length, buffer size and index value is checked: bad files give
// cw::Error naming the file; tinygltf's own parse errors are passed on the same way.
//
// write_gltf: a Mesh with a GltfSource writes the SAME model with the new positions (converted back
// into each node's local space with the inverse world transform; min/max updated) and, when asked,
// recomputed NORMALs; UVs, materials, textures, animations and everything else are kept. The first
// node using a mesh gets its accessors rewritten; every further node instancing that mesh gets its own
// copy of the mesh (and new accessors), so instances deform independently. Images are embedded.
// A Mesh without a GltfSource (e.g. from OBJ) becomes a fresh model: one node, one primitive, uint32
// indices, positions, normals, UVs if present, a default PBR material; vertices are split where OBJ
// corners have different UV/normal indices.
// TANGENT is dropped from deformed primitives when normals are recomputed (stale tangents would skew
// normal maps; viewers derive MikkTSpace tangents when none are given) and kept otherwise.
// Not handled: skinning (skinned meshes are deformed as placed by their node transform),
// Draco/meshopt compression (rejected with an error).
#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "core/geometry/mesh.h"

namespace tinygltf {
class Model;
}

namespace cw {

// Appends raw bytes to buffer 0 of `model` (created if missing) as a new bufferView, 4-byte aligned;
// returns the view's index. Shared by every glTF writer.
int append_buffer_view(tinygltf::Model& model, const void* data, size_t size, int target);

struct GltfSource {
  std::shared_ptr<const tinygltf::Model> model;
  // Mesh vertices [first_vertex, first_vertex + vertex_count) are the elements of accessor
  // `position_accessor`, placed by node `node` whose world transform is `world`.
  struct Block {
    int node = -1;
    int mesh = -1;
    int position_accessor = -1;
    int first_vertex = 0;
    int vertex_count = 0;
    Eigen::Matrix4d world = Eigen::Matrix4d::Identity();
  };
  std::vector<Block> blocks;
  // Per face of the Mesh (same order as Mesh::F): the material of the primitive it came from, -1 = none.
  std::vector<int> face_material;
};

// Copies every material of `source` into `target`, which must have no materials, textures, samplers
// or images yet (so indices, extension ones included, stay valid), with all textures, samplers and
// images; image bytes are embedded as bufferViews of target's buffer 0 so the output stands alone.
// Material and texture extensions in use are declared again. For writers that build a fresh model
// from a glTF-sourced mesh (animated export).
void copy_materials(const tinygltf::Model& source, tinygltf::Model& target);

Mesh read_gltf(const std::string& path);
// Parses a .gltf (JSON) or .glb (binary, detected by its magic) held in memory. base_dir resolves
// external URIs; `path` is used in messages.
Mesh parse_gltf(const std::string& bytes, const std::string& path, const std::string& base_dir);

struct GltfWriteOptions {
  bool recompute_normals = true;  // NORMAL from the (deformed) geometry; false keeps the source normals
};

// Serialises to .glb bytes (binary) or .gltf JSON text with embedded buffers and images.
std::string format_gltf(const Mesh& mesh, bool binary, const GltfWriteOptions& options = {});
// Binary when the extension is .glb. Written atomically; `path` names the file in errors.
void write_gltf(const std::string& path, const Mesh& mesh, const GltfWriteOptions& options = {});

}  // namespace cw
