#pragma once
// Wavefront MTL material libraries (the `mtllib` files of an OBJ) and their mapping to glTF's
// metallic-roughness PBR, the rules Blender's OBJ importer and obj2gltf follow:
//   baseColorFactor  = (Kd, d); (1, 1, 1, d) when map_Kd gives a texture (the texture is the colour,
//                      as in Blender, instead of being darkened by the Kd most exporters write with it)
//   baseColorTexture = map_Kd (PNG or JPEG, embedded byte for byte)
//   alpha            = d, or 1 - Tr when only Tr is given; below 1 the material is alphaMode BLEND
//   metallicFactor   = Pm when given, else 0 (OBJ materials are dielectrics)
//   roughnessFactor  = Pr when given, else 1 - sqrt(Ns / 1000) clamped to [0, 1], else 0.6
//   Ks               = KHR_materials_specular specularColorFactor (the specular reflectance scales the
//                      dielectric F0 as Ks scales Phong highlights: Ks 0 is matte, Ks 1 the glTF default)
// Other statements (Ka, Ke, illum, Ni, map_Ks, bump, ...) are ignored.
// Texture paths are relative to the MTL file's folder (backslashes read as '/'); map_Kd options
// (-s, -o, -bm, -clamp, ...) are skipped.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace cw {

struct MtlMaterial {
  std::string name;
  Eigen::Vector3d Kd = Eigen::Vector3d::Constant(0.8);  // diffuse colour (Blender's default without Kd)
  double d = 1.0;                                       // dissolve = opacity
  double Ns = -1;                                       // specular exponent 0..1000, -1 = not given
  double Pr = -1, Pm = -1;                              // PBR roughness / metallic, -1 = not given
  bool has_Ks = false;
  Eigen::Vector3d Ks = Eigen::Vector3d::Zero();
  std::string map_Kd;                      // texture path as resolved against the MTL folder ("" = none)
  std::vector<unsigned char> texture;      // map_Kd's encoded bytes; empty when missing or unusable
};

struct PbrMaterial {
  Eigen::Vector4d base_color = Eigen::Vector4d(0.8, 0.8, 0.8, 1.0);
  double metallic = 0.0;
  double roughness = 0.6;
  bool has_specular = false;
  Eigen::Vector3d specular_color = Eigen::Vector3d::Ones();
  bool textured = false;  // base colour from MtlMaterial::texture
};

// The mapping above.
PbrMaterial mtl_to_pbr(const MtlMaterial& material);

// Parses MTL text; `path` names the file in warnings, its folder resolves map_Kd. Does not read textures.
// Malformed numbers are warnings ("lib.mtl:7: ..."), never errors: materials only decorate the mesh.
std::vector<MtlMaterial> parse_mtl(const std::string& text, const std::string& path,
                                   std::vector<std::string>& warnings);

// Reads an MTL file and the textures it names. A missing or unreadable MTL file and a missing texture
// are warnings (the material is then untextured; gltf_io's material_source also refuses, with a
// warning, a texture that is neither PNG nor JPEG).
std::vector<MtlMaterial> read_mtl(const std::string& path, std::vector<std::string>& warnings);

}  // namespace cw
