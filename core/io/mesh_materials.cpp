#include "core/io/mesh_materials.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "core/base/error.h"
#include "core/io/gltf_io.h"

namespace cw {

namespace {

TextureWrap wrap_mode(int gl_wrap) {
  switch (gl_wrap) {
    case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE: return TextureWrap::ClampToEdge;
    case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT: return TextureWrap::MirroredRepeat;
    default: return TextureWrap::Repeat;
  }
}

// "image 0 ('checker.png')": the uri of an external file, else the image's name, in messages.
std::string image_label(const tinygltf::Model& model, int image) {
  const tinygltf::Image& im = model.images[static_cast<size_t>(image)];
  const std::string& label = !im.uri.empty() && im.uri.rfind("data:", 0) != 0 ? im.uri : im.name;
  return "image " + std::to_string(image) + (label.empty() ? "" : " ('" + label + "')");
}

struct Reader {
  const Mesh& mesh;
  const tinygltf::Model& model;
  MeshMaterials& out;
  std::map<int, std::shared_ptr<const TextureImage>> decoded;  // image index -> pixels (null: failed)

  void warn(const std::string& what) { out.warnings.push_back(mesh.path + ": " + what); }

  std::shared_ptr<const TextureImage> image(int index, const std::string& material) {
    auto found = decoded.find(index);
    if (found != decoded.end()) return found->second;
    std::shared_ptr<const TextureImage>& slot = decoded[index];
    const std::vector<unsigned char> bytes = encoded_image_bytes(model, index);
    const std::string fallback = "; material " + material + " is drawn with its base colour factor";
    if (bytes.empty()) {
      warn(image_label(model, index) + " could not be read (missing file or no data)" + fallback);
      return slot;
    }
    try {
      slot = std::make_shared<const TextureImage>(decode_texture_image(bytes, image_label(model, index)));
    } catch (const Error& e) {
      warn(std::string(e.what()) + fallback);
    }
    return slot;
  }

  BaseColorMaterial material(int index) {
    const tinygltf::Material& m = model.materials[static_cast<size_t>(index)];
    BaseColorMaterial out_material;
    out_material.name = m.name;
    const std::string label = std::to_string(index) + (m.name.empty() ? "" : " ('" + m.name + "')");
    const std::vector<double>& f = m.pbrMetallicRoughness.baseColorFactor;
    if (f.size() == 4)
      for (int c = 0; c < 4; ++c) out_material.factor[c] = std::isfinite(f[c]) ? std::clamp(f[c], 0.0, 1.0) : 1.0;
    const tinygltf::TextureInfo& info = m.pbrMetallicRoughness.baseColorTexture;
    if (info.index < 0) return out_material;
    if (info.index >= static_cast<int>(model.textures.size())) {
      warn("material " + label + ": base colour texture " + std::to_string(info.index) + " does not exist (the file has " +
           std::to_string(model.textures.size()) + " textures); drawn with its base colour factor");
      return out_material;
    }
    if (info.texCoord != 0) {
      warn("material " + label + ": base colour texture uses TEXCOORD_" + std::to_string(info.texCoord) +
           ", only TEXCOORD_0 is read; drawn with its base colour factor");
      return out_material;
    }
    if (mesh.UV.rows() == 0 || mesh.FUV.size() != mesh.F.size()) {
      warn("material " + label + " has a base colour texture but the mesh has no TEXCOORD_0; drawn with its base colour factor");
      return out_material;
    }
    const tinygltf::Texture& texture = model.textures[static_cast<size_t>(info.index)];
    if (texture.source < 0 || texture.source >= static_cast<int>(model.images.size())) {
      warn("material " + label + ": texture " + std::to_string(info.index) +
           (texture.extensions.empty() ? " has no image" : " has its image only in an extension (" +
                                                               texture.extensions.begin()->first + ")") +
           "; drawn with its base colour factor");
      return out_material;
    }
    out_material.texture = image(texture.source, label);
    if (texture.sampler >= 0 && texture.sampler < static_cast<int>(model.samplers.size())) {
      const tinygltf::Sampler& s = model.samplers[static_cast<size_t>(texture.sampler)];
      out_material.wrap_s = wrap_mode(s.wrapS);
      out_material.wrap_t = wrap_mode(s.wrapT);
      out_material.nearest = s.magFilter == TINYGLTF_TEXTURE_FILTER_NEAREST;
    }
    return out_material;
  }
};

}  // namespace

bool MeshMaterials::any_texture() const {
  for (const BaseColorMaterial& m : materials)
    if (m.texture) return true;
  return false;
}

MeshMaterials read_mesh_materials(const Mesh& mesh) {
  MeshMaterials out;
  if (!mesh.gltf || !mesh.gltf->model || mesh.gltf->model->materials.empty() ||
      mesh.gltf->face_material.size() != mesh.F.size())
    return out;
  const tinygltf::Model& model = *mesh.gltf->model;
  Reader reader{mesh, model, out, {}};
  // Only the materials some face uses, in the order of the file.
  const int count = static_cast<int>(model.materials.size());
  std::vector<int> slot(static_cast<size_t>(count), -1);
  bool reported_bad_index = false;
  out.face_material.assign(mesh.F.size(), -1);
  for (size_t f = 0; f < mesh.F.size(); ++f) {
    const int m = mesh.gltf->face_material[f];
    if (m < 0) continue;
    if (m >= count) {
      if (!reported_bad_index)
        reader.warn("a primitive refers to material " + std::to_string(m) + " but the file has " +
                    std::to_string(count) + " materials; its faces are drawn as clay");
      reported_bad_index = true;
      continue;
    }
    if (slot[static_cast<size_t>(m)] < 0) slot[static_cast<size_t>(m)] = 0;
  }
  for (int m = 0; m < count; ++m)
    if (slot[static_cast<size_t>(m)] == 0) {
      slot[static_cast<size_t>(m)] = static_cast<int>(out.materials.size());
      out.materials.push_back(reader.material(m));
    }
  for (size_t f = 0; f < mesh.F.size(); ++f) {
    const int m = mesh.gltf->face_material[f];
    if (m >= 0 && m < count) out.face_material[f] = slot[static_cast<size_t>(m)];
  }
  return out;
}

}  // namespace cw
