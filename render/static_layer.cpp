// The static layer (software rasterisers, frames drawn without multisampling, i.e. the editor's drag
// frames). llvmpipe sets up every triangle on the calling thread and bins it for its raster threads,
// so at a million vertices the mesh draw costs far more than the partial deform of a one-handle drag.
// While consecutive frames move only the same controls, the triangles none of whose vertices those
// controls reach (through the sparse W's columns, plus one ring for the normals) keep their
// positions, normals and pixels: they are drawn once into a colour + depth texture pair, and each
// frame copies that layer (depth included) and draws only the remaining triangles over it. The picture
// is the full draw's, up to which of two fragments at exactly equal depth wins.
#include <algorithm>
#include <cstdint>
#include <cstring>

#include "core/base/error.h"
#include "render/gl_common.h"
#include "render/renderer_internal.h"

namespace cw {

namespace {

bool same_look(const RenderStyle& a, const RenderStyle& b) {
  return a.show_mesh == b.show_mesh && a.show_heatmap == b.show_heatmap && a.show_materials == b.show_materials &&
         a.cull_closed_back_faces == b.cull_closed_back_faces && a.colormap == b.colormap &&
         a.mesh_color == b.mesh_color && a.background_top == b.background_top &&
         a.background_bottom == b.background_bottom;
}

}  // namespace

bool Renderer::Impl::layer_matches(const glm::mat4& view, const glm::mat4& projection, int width, int height) const {
  return layer_valid && width == layer_width && height == layer_height && view == layer_view &&
         projection == layer_projection && same_look(style, layer_style) && heat_column == layer_heat_column &&
         heat_custom == layer_heat_custom;
}

bool Renderer::Impl::draw_mesh_layered(const glm::mat4& view, const glm::mat4& projection, int width, int height,
                                       bool changed_all) {
  const bool eligible = software_rasterizer && !multisample && style.show_mesh && num_triangle_indices > 0 &&
                        !control_start.empty() && material_ranges.empty() && !changed_all;
  if (!eligible) {
    layer_valid = false;
    return false;
  }
  std::sort(moved_controls.begin(), moved_controls.end());
  moved_controls.erase(std::unique(moved_controls.begin(), moved_controls.end()), moved_controls.end());
  const bool reusable = layer_matches(view, projection, width, height) &&
                        std::includes(layer_controls.begin(), layer_controls.end(), moved_controls.begin(),
                                      moved_controls.end());
  if (!reusable) {
    if (moved_controls.empty()) {  // nothing moves: no layer to gain from
      layer_valid = false;
      return false;
    }
    build_layer(view, projection, width, height);
  }
  copy_layer(width, height);
  draw_mesh(view, projection, layer_elements, layer_still_indices, layer_moving_indices);
  pass_times.static_layer = true;
  return true;
}

// Splits the triangles by the moved controls' reach, draws the still ones into the layer.
void Renderer::Impl::build_layer(const glm::mat4& view, const glm::mat4& projection, int width, int height) {
  std::vector<std::uint8_t> moving(static_cast<size_t>(num_vertices), 0);
  std::vector<int> reached;
  for (int j : moved_controls)
    for (int k = control_start[static_cast<size_t>(j)]; k < control_start[static_cast<size_t>(j) + 1]; ++k) {
      const int v = control_vertices[static_cast<size_t>(k)];
      if (!moving[static_cast<size_t>(v)]) moving[static_cast<size_t>(v)] = 1, reached.push_back(v);
    }
  for (int v : reached)  // their neighbours' normals change too
    for (int k = fan_spans[2 * static_cast<size_t>(v)], e = k + fan_spans[2 * static_cast<size_t>(v) + 1]; k < e; ++k) {
      const int q = fan_corners[static_cast<size_t>(k)];
      if (q >= 0) moving[static_cast<size_t>(q)] = 1;
    }
  std::vector<GLuint> split(triangle_indices.size());
  size_t still = 0, back = split.size();
  for (size_t t = 0; t + 2 < triangle_indices.size(); t += 3) {
    const GLuint a = triangle_indices[t], b = triangle_indices[t + 1], c = triangle_indices[t + 2];
    const bool moves = moving[a] || moving[b] || moving[c];
    GLuint* out = moves ? &split[back -= 3] : &split[(still += 3) - 3];
    out[0] = a, out[1] = b, out[2] = c;
  }
  // The moving triangles were written from the back: their order is reversed, which only changes
  // which of two equal-depth fragments wins.
  if (!layer_elements) glGenBuffers(1, &layer_elements);
  glBindVertexArray(0);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, layer_elements);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(std::max<size_t>(split.size(), 1) * sizeof(GLuint)),
               split.data(), GL_STATIC_DRAW);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
  layer_still_indices = static_cast<GLsizei>(still);
  layer_moving_indices = static_cast<GLsizei>(split.size() - still);

  GLint previous_fbo = 0;
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &previous_fbo);
  ensure_layer_target(width, height);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, layer_fbo);
  draw_background(0, 0, width, height, false);
  draw_mesh(view, projection, layer_elements, 0, layer_still_indices);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(previous_fbo));
  gl::check_error("drawing the static layer");

  layer_controls = moved_controls;
  layer_view = view;
  layer_projection = projection;
  layer_style = style;
  layer_heat_column = heat_column;
  layer_heat_custom = heat_custom;
  layer_valid = true;
}

void Renderer::Impl::ensure_layer_target(int width, int height) {
  if (layer_fbo && width == layer_width && height == layer_height) return;
  release_layer();
  glGenFramebuffers(1, &layer_fbo);
  glGenTextures(1, &layer_color);
  glGenTextures(1, &layer_depth);
  for (GLuint texture : {layer_color, layer_depth}) {
    glBindTexture(GL_TEXTURE_2D, texture);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    if (texture == layer_color)
      glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    else
      glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, width, height, 0, GL_DEPTH_COMPONENT, GL_UNSIGNED_INT, nullptr);
  }
  glBindTexture(GL_TEXTURE_2D, 0);
  glBindFramebuffer(GL_FRAMEBUFFER, layer_fbo);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, layer_color, 0);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, layer_depth, 0);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw Error("OpenGL", "static layer framebuffer is incomplete");
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  layer_width = width;
  layer_height = height;
}

// The layer over the whole viewport (it replaces the background), depth written as drawn.
void Renderer::Impl::copy_layer(int width, int height) {
  glViewport(0, 0, width, height);
  glDisable(GL_CULL_FACE);
  glDisable(GL_BLEND);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_ALWAYS);
  glDepthMask(GL_TRUE);
  layer_copy.use();
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, layer_color);
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, layer_depth);
  glUniform1i(layer_copy.uniform("u_layer_color"), 0);
  glUniform1i(layer_copy.uniform("u_layer_depth"), 1);
  glUniform2i(layer_copy.uniform("u_origin"), 0, 0);
  glBindVertexArray(empty_vao);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, 0);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, 0);
  glDepthFunc(GL_LESS);
}

void Renderer::Impl::release_layer() {
  if (layer_fbo) glDeleteFramebuffers(1, &layer_fbo);
  if (layer_color) glDeleteTextures(1, &layer_color);
  if (layer_depth) glDeleteTextures(1, &layer_depth);
  layer_fbo = layer_color = layer_depth = 0;
  layer_width = layer_height = 0;
  layer_valid = false;
}

}  // namespace cw
