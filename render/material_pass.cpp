// The material draw (Renderer::set_materials): the mesh's base colour factors and textures.
// Texture coordinates live on corners (a vertex on a UV seam has several), positions on vertices (W * C
// gives one per vertex). So each distinct (vertex, UV) pair becomes one draw corner that names its
// vertex; the vertex shader (mesh.vert, MATERIAL) fetches the deformed position and normal from the
// transform-feedback buffers, and the UVs, fixed at bind time, ride along: the deformed mesh keeps its
// texture coordinates with no extra pass. Triangles are grouped by material, one draw per group.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <unordered_map>
#include <string>
#include <tuple>
#include <utility>

#include "core/base/error.h"
#include "core/io/mesh_materials.h"
#include "render/gl_common.h"
#include "render/renderer_internal.h"

namespace cw {

using render_detail::set_mat4;
using render_detail::set_vec3;

namespace {

// One draw corner: its mesh vertex and texture coordinates (glTF convention, v down).
struct Corner {
  GLint vertex;
  GLfloat u, v;
};

GLint gl_wrap(TextureWrap wrap) {
  switch (wrap) {
    case TextureWrap::ClampToEdge: return GL_CLAMP_TO_EDGE;
    case TextureWrap::MirroredRepeat: return GL_MIRRORED_REPEAT;
    default: return GL_REPEAT;
  }
}

// sRGB texture with mipmaps, rows uploaded top first, so t = 0 is the image's top as glTF's v = 0 is.
GLuint upload_texture(const TextureImage& image, GLint wrap_s, GLint wrap_t, bool nearest) {
  GLuint texture = 0;
  glGenTextures(1, &texture);
  glBindTexture(GL_TEXTURE_2D, texture);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_SRGB8_ALPHA8, image.width, image.height, 0, GL_RGBA, GL_UNSIGNED_BYTE,
               image.rgba.data());
  glGenerateMipmap(GL_TEXTURE_2D);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, nearest ? GL_NEAREST_MIPMAP_LINEAR : GL_LINEAR_MIPMAP_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, nearest ? GL_NEAREST : GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, wrap_s);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, wrap_t);
  glBindTexture(GL_TEXTURE_2D, 0);
  return texture;
}

float srgb_to_linear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }

}  // namespace

void Renderer::Impl::create_material_objects() {
  glGenBuffers(1, &material_corner_buffer);
  glGenBuffers(1, &material_element_buffer);
  glGenVertexArrays(1, &material_vao);
  glBindVertexArray(material_vao);
  glBindBuffer(GL_ARRAY_BUFFER, material_corner_buffer);
  glBufferData(GL_ARRAY_BUFFER, sizeof(Corner), nullptr, GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribIPointer(0, 1, GL_INT, sizeof(Corner), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, sizeof(Corner), reinterpret_cast<const void*>(offsetof(Corner, u)));
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, material_element_buffer);
  glBindVertexArray(0);

  glGenTextures(1, &normals_view);
  glBindTexture(GL_TEXTURE_BUFFER, normals_view);
  glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32F, normal_buffer);
  glBindTexture(GL_TEXTURE_BUFFER, 0);

  const TextureImage white{1, 1, {255, 255, 255, 255}};
  white_texture = upload_texture(white, GL_REPEAT, GL_REPEAT, true);
}

void Renderer::Impl::clear_materials() {
  layer_valid = false;
  if (!material_textures.empty())
    glDeleteTextures(static_cast<GLsizei>(material_textures.size()), material_textures.data());
  material_textures.clear();
  material_ranges.clear();
}

void Renderer::Impl::destroy_material_objects() {
  clear_materials();
  glDeleteTextures(1, &white_texture);
  glDeleteTextures(1, &normals_view);
  glDeleteVertexArrays(1, &material_vao);
  GLuint buffers[] = {material_corner_buffer, material_element_buffer};
  glDeleteBuffers(2, buffers);
}

void Renderer::set_materials(const Mesh& mesh, const MeshMaterials& materials) {
  auto& r = *impl_;
  r.clear_materials();
  if (materials.empty()) return;
  check_mesh(mesh);
  if (mesh.num_vertices() != r.num_vertices || mesh.num_faces() != r.mesh_faces)
    throw Error(mesh.path, "set_materials: the mesh has " + std::to_string(mesh.num_vertices()) + " vertices and " +
                               std::to_string(mesh.num_faces()) + " faces, the renderer's " +
                               std::to_string(r.num_vertices) + " and " + std::to_string(r.mesh_faces));
  if (materials.face_material.size() != mesh.F.size())
    throw Error(mesh.path, "set_materials: " + std::to_string(materials.face_material.size()) +
                               " face materials for " + std::to_string(mesh.F.size()) + " faces");
  const bool has_uv = mesh.UV.rows() > 0 && mesh.FUV.size() == mesh.F.size();
  const int groups = static_cast<int>(materials.materials.size()) + 1;  // group 0: no material (clay)

  // Corners: one per distinct (vertex, UV index); triangles (the fan of triangulate()) by material.
  // Most vertices have one UV (glTF files always): the first corner of each vertex is found by index,
  // only the extra UVs of seam vertices by hashing.
  std::vector<Corner> corners;
  std::vector<int> first_uv(static_cast<size_t>(r.num_vertices), -2);
  std::vector<GLuint> first_corner(static_cast<size_t>(r.num_vertices), 0);
  std::unordered_map<std::uint64_t, GLuint> seam_corner;
  std::vector<std::vector<GLuint>> indices(static_cast<size_t>(groups));
  auto corner = [&](size_t f, size_t k) {
    const int vertex = mesh.F[f][k];
    const int uv = has_uv ? mesh.FUV[f][k] : -1;
    const auto add = [&] {
      const bool valid = uv >= 0 && uv < mesh.UV.rows();
      corners.push_back({vertex, valid ? static_cast<GLfloat>(mesh.UV(uv, 0)) : 0.0f,
                         valid ? static_cast<GLfloat>(1.0 - mesh.UV(uv, 1)) : 0.0f});  // back to glTF's v
      return static_cast<GLuint>(corners.size() - 1);
    };
    const size_t v = static_cast<size_t>(vertex);
    if (first_uv[v] == uv) return first_corner[v];
    if (first_uv[v] == -2) {
      first_uv[v] = uv;
      return first_corner[v] = add();
    }
    const std::uint64_t key = (static_cast<std::uint64_t>(v) << 32) | static_cast<std::uint32_t>(uv);
    auto found = seam_corner.find(key);
    return found != seam_corner.end() ? found->second : seam_corner[key] = add();
  };
  for (size_t f = 0; f < mesh.F.size(); ++f) {
    const int m = materials.face_material[f];
    std::vector<GLuint>& group = indices[static_cast<size_t>(m >= 0 && m + 1 < groups ? m + 1 : 0)];
    for (size_t k = 1; k + 1 < mesh.F[f].size(); ++k)
      for (size_t c : {size_t{0}, k, k + 1}) group.push_back(corner(f, c));
  }

  // Textures: one per (image, sampler settings), however many materials share it.
  std::map<std::tuple<const TextureImage*, GLint, GLint, bool>, GLuint> texture_of;
  std::vector<GLuint> all;
  for (int g = 0; g < groups; ++g) {
    Impl::MaterialRange range;
    range.first = static_cast<GLsizei>(all.size());
    range.count = static_cast<GLsizei>(indices[static_cast<size_t>(g)].size());
    all.insert(all.end(), indices[static_cast<size_t>(g)].begin(), indices[static_cast<size_t>(g)].end());
    range.texture = r.white_texture;
    if (g == 0) {
      range.clay = true;
    } else {
      const BaseColorMaterial& m = materials.materials[static_cast<size_t>(g - 1)];
      range.base_color = glm::vec4(m.factor.x(), m.factor.y(), m.factor.z(), m.factor.w());
      if (m.texture && has_uv) {
        const auto key = std::make_tuple(m.texture.get(), gl_wrap(m.wrap_s), gl_wrap(m.wrap_t), m.nearest);
        auto found = texture_of.find(key);
        if (found == texture_of.end()) {
          const GLuint texture = upload_texture(*m.texture, std::get<1>(key), std::get<2>(key), m.nearest);
          r.material_textures.push_back(texture);
          found = texture_of.emplace(key, texture).first;
        }
        range.texture = found->second;
      }
    }
    if (range.count > 0) r.material_ranges.push_back(range);
  }
  glBindVertexArray(r.material_vao);
  glBindBuffer(GL_ARRAY_BUFFER, r.material_corner_buffer);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(std::max<size_t>(corners.size(), 1) * sizeof(Corner)),
               corners.empty() ? nullptr : corners.data(), GL_STATIC_DRAW);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(std::max<size_t>(all.size(), 1) * sizeof(GLuint)),
               all.empty() ? nullptr : all.data(), GL_STATIC_DRAW);
  glBindVertexArray(0);
  gl::check_error("uploading the materials");
}

bool Renderer::has_materials() const { return !impl_->material_ranges.empty(); }

// Called by draw_mesh with depth test (and culling of closed meshes) set up.
void Renderer::Impl::draw_materials(const glm::mat4& view, const glm::mat4& projection) {
  const ShaderProgram& program = mesh_material;
  program.use();
  set_mat4(program.uniform("u_view"), view);
  set_mat4(program.uniform("u_projection"), projection);
  set_vec3(program.uniform("u_view_up"), glm::normalize(glm::mat3(view) * glm::vec3(0, 1, 0)));
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_BUFFER, positions_view);
  glUniform1i(program.uniform("u_positions"), 1);
  glActiveTexture(GL_TEXTURE2);
  glBindTexture(GL_TEXTURE_BUFFER, normals_view);
  glUniform1i(program.uniform("u_normals"), 2);
  glUniform1i(program.uniform("u_base_color_texture"), 0);
  glActiveTexture(GL_TEXTURE0);
  glBindVertexArray(material_vao);
  const glm::vec3& clay = style.mesh_color;  // sRGB, like the clay draw's
  const glm::vec4 clay_linear(srgb_to_linear(clay.x), srgb_to_linear(clay.y), srgb_to_linear(clay.z), 1.0f);
  for (const MaterialRange& range : material_ranges) {
    const glm::vec4& color = range.clay ? clay_linear : range.base_color;
    glBindTexture(GL_TEXTURE_2D, range.texture);
    glUniform4f(program.uniform("u_base_color"), color.r, color.g, color.b, color.a);
    glDrawElements(GL_TRIANGLES, range.count, GL_UNSIGNED_INT,
                   reinterpret_cast<const void*>(static_cast<std::size_t>(range.first) * sizeof(GLuint)));
  }
  glBindTexture(GL_TEXTURE_2D, 0);
}

}  // namespace cw
