#pragma once
// The look of a mesh's faces as its file describes it, for the viewport: per face, the base colour of
// glTF 2.0's metallic-roughness material (section 3.9.2), colour = baseColorFactor * baseColorTexture
// sampled at TEXCOORD_0 (Mesh::UV / FUV). The texture is sRGB-encoded, the factor linear. An OBJ's MTL
// materials arrive as glTF materials too (mtl_io.h: Kd -> factor, map_Kd -> texture), so both formats
// are read here. Other material terms (metallic-roughness, normal, occlusion, emissive maps, alpha
// modes) are not read: the viewport lights every surface alike.
//
// Input: a Mesh from load_mesh (its GltfSource). Output: the materials the faces use, each image
// decoded once however many materials share it, and a face -> material map.
// Problems never stop anything: an image that is missing (an external file not found), undecodable
// (not PNG/JPEG, corrupt), only reachable through an extension (KHR_texture_basisu, EXT_texture_webp), a
// texture bound to TEXCOORD_n with n > 0, or a textured mesh without TEXCOORD_0 each give one warning
// naming the mesh file, the image and the material, and the material keeps its factor alone.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "core/geometry/mesh.h"
#include "core/io/texture_image.h"

namespace cw {

enum class TextureWrap { Repeat, ClampToEdge, MirroredRepeat };

struct BaseColorMaterial {
  std::string name;
  Eigen::Vector4d factor = Eigen::Vector4d::Ones();  // linear RGBA, glTF's default white
  std::shared_ptr<const TextureImage> texture;       // sRGB RGBA8; null: the factor alone
  TextureWrap wrap_s = TextureWrap::Repeat, wrap_t = TextureWrap::Repeat;
  bool nearest = false;  // the sampler asks for NEAREST magnification (pixel art); else linear
};

struct MeshMaterials {
  std::vector<BaseColorMaterial> materials;
  std::vector<int> face_material;  // per face of Mesh::F: index into materials, -1 = none (drawn as clay)
  std::vector<std::string> warnings;
  bool empty() const { return materials.empty(); }
  bool any_texture() const;
};

// The mesh's materials; empty (no warning) for a mesh without a glTF source or materials (e.g. an OBJ
// without MTL). A face whose material index does not exist gets -1 and a warning.
MeshMaterials read_mesh_materials(const Mesh& mesh);

}  // namespace cw
