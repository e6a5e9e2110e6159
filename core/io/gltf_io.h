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
// Skinned meshes (a node with a skin): the glTF spec ignores the node's transform and places the
// vertices by the joints, so their block is read in the BIND POSE, the positions exactly as stored
// (mesh space = the space of the inverse bind matrices; the identity as Block::world). That is where
// the mesh is when the skeleton is at its bind pose, so a cage drawn around the character at rest fits.
// The skin is checked: the skin index, every joint's node, the skeleton node, the inverseBindMatrices
// accessor (MAT4, at least one per joint), and every JOINTS_n value against the joint count.
//
// write_gltf: a Mesh with a GltfSource writes the SAME model with the new positions (converted back
// into each node's local space with the inverse world transform; min/max updated) and, when asked,
// recomputed NORMALs; UVs, materials, textures, animations and everything else are kept, so a skinned
// mesh keeps its skin (joints, inverse bind matrices, JOINTS_n/WEIGHTS_n) and the source's animations,
// which now drive the deformed bind pose. The first
// node using a mesh gets its accessors rewritten; every further node instancing that mesh gets its own
// copy of the mesh (and new accessors), so instances deform independently. Images are embedded.
// A Mesh without a GltfSource (e.g. from OBJ), or with a material-only one (an OBJ's MTL materials,
// material_source), becomes a fresh model: one node, one primitive per material (all sharing the
// vertex attributes), uint32 indices, positions, normals, UVs if present; vertices are split where
// OBJ corners have different UV/normal indices.
// Every written primitive has a material: one without (or every face of an OBJ without MTL) gets
// add_default_material's plain grey dielectric, not glTF's implicit default (fully metallic, which looks
// black in viewers without an environment map).
// TANGENT is dropped from deformed primitives when normals are recomputed (stale tangents would skew
// normal maps; viewers derive MikkTSpace tangents when none are given) and kept otherwise.
// Not handled: Draco/meshopt compression (rejected with an error).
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
    Eigen::Matrix4d world = Eigen::Matrix4d::Identity();  // identity for a skinned node (bind pose)
    int skin = -1;                                        // the node's skin, -1 = not skinned
  };
  std::vector<Block> blocks;  // empty for a material-only source (material_source)
  // Per face of the Mesh (same order as Mesh::F): the material of the primitive it came from, -1 = none.
  std::vector<int> face_material;
  // Problems found while loading that did not stop it ("path: ..." lines for the user), e.g. an MTL
  // texture that is missing.
  std::vector<std::string> warnings;
};

struct MtlMaterial;

// A source holding only materials (model with materials, textures and images, no nodes; no blocks):
// how an OBJ carries its MTL materials (mtl_io.h has the PBR mapping) to every glTF writer. Textures
// are embedded as read; one that is neither PNG nor JPEG is left out with a warning (appended to
// `warnings`). Materials sharing a texture file share one image.
std::shared_ptr<const GltfSource> material_source(const std::vector<MtlMaterial>& materials,
                                                  std::vector<int> face_material, std::vector<std::string> warnings);

// Appends cagewarp's default material (light grey, metallic 0, roughness 0.6, named "default") to
// `model` and returns its index: for writers whose primitives would otherwise have no material.
int add_default_material(tinygltf::Model& model);

// Bind-pose joint positions of the skins of the mesh's skinned blocks: for each skin in increasing
// index, each joint in skin order, the translation of the inverse of its inverse bind matrix (the
// identity when the skin has none), in the Mesh's coordinates. #joints x 3; empty when not skinned.
Eigen::MatrixXd skin_joint_positions(const Mesh& mesh);

// Moves the joints to `moved` (rows as skin_joint_positions; e.g. the joint positions carried by the
// same cage deformation as the mesh) in the mesh's glTF source, so the skeleton fits the deformed bind
// pose. For joint j with bind matrix B_j = IBM_j^-1 moved by d_j = moved_j - B_j's translation:
//   * new IBM_j = (T(d_j) B_j)^-1: the joint's rotation and scale are kept, its position moves;
//   * its node's rest transform moves so that G_j IBM_j (the rest pose relative to the bind pose, the
//     identity in a file whose rest pose is its bind pose) is unchanged: the global rest transform
//     G_j becomes T(A_j d_j) G_j (A_j: linear part of G_j IBM_j), i.e. the local translation grows by
//     P^-1 (e_j - e_parent) (P: linear part of the parent's global rest transform, e: the world
//     translations applied to joint and parent; children that are not joints follow their parent);
//   * animation channels on the translation of a moved joint get the same local offset added to every
//     key (CUBICSPLINE tangents unchanged), so animations keep playing around the moved joints.
// A joint node shared by several skins moves as its first skin says; every skin's IBMs are recomputed.
// Throws cw::Error(mesh.path, ...) when the mesh has no skin or `moved` has the wrong shape.
void move_skin_joints(Mesh& mesh, const Eigen::MatrixXd& moved);

// Copies every material of `source` into `target`, which must have no materials, textures, samplers
// or images yet (so indices, extension ones included, stay valid), with all textures, samplers and
// images; image bytes are embedded as bufferViews of target's buffer 0 so the output stands alone.
// Material and texture extensions in use are declared again. For writers that build a fresh model
// from a glTF-sourced mesh (animated export).
void copy_materials(const tinygltf::Model& source, tinygltf::Model& target);

// The encoded bytes (PNG, JPEG, ...) of image `image_index` of `model`: as loaded (data URI, external file
// or GLB bufferView; read_gltf keeps them undecoded), else read from its bufferView. Empty when the index,
// the view or the file is missing (tinygltf only warns about a missing external image).
std::vector<unsigned char> encoded_image_bytes(const tinygltf::Model& model, int image_index);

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
