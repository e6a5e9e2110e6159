// The mesh draw: triangle upload, the shaded (clay, heatmap-coloured, or material_pass.cpp's) mesh
// with back-face culling of closed meshes, and the heatmap's per-vertex source and range
// (set_heatmap_column / _values).
#include <algorithm>
#include <cstdint>
#include <string>
#include <utility>

#include "core/base/error.h"
#include "render/gl_common.h"
#include "render/renderer_internal.h"

namespace cw {

using render_detail::set_mat4;
using render_detail::set_vec3;

namespace render_detail {

bool is_closed(const Eigen::MatrixXi& T) {
  if (T.rows() == 0) return false;
  std::vector<std::pair<int, int>> edges, reversed;
  edges.reserve(static_cast<size_t>(T.rows()) * 3);
  for (Eigen::Index t = 0; t < T.rows(); ++t)
    for (int c = 0; c < 3; ++c) edges.emplace_back(T(t, c), T(t, (c + 1) % 3));
  reversed.reserve(edges.size());
  for (const auto& e : edges) reversed.emplace_back(e.second, e.first);
  std::sort(edges.begin(), edges.end());
  std::sort(reversed.begin(), reversed.end());
  return edges == reversed && std::adjacent_find(edges.begin(), edges.end()) == edges.end();
}

}  // namespace render_detail

// Element buffer of the triangles (fan-triangulated polygons).
void Renderer::Impl::upload_triangles(const Eigen::MatrixXi& T) {
  std::vector<GLuint> indices(static_cast<size_t>(T.rows()) * 3);
  for (Eigen::Index t = 0; t < T.rows(); ++t)
    for (int c = 0; c < 3; ++c) indices[static_cast<size_t>(t * 3 + c)] = static_cast<GLuint>(T(t, c));
  glBindVertexArray(draw_vao);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(std::max<size_t>(indices.size(), 1) * sizeof(GLuint)),
               indices.empty() ? nullptr : indices.data(), GL_STATIC_DRAW);
  glBindVertexArray(0);
  num_triangle_indices = static_cast<GLsizei>(indices.size());
  triangle_indices = std::move(indices);
  triangle_indices.shrink_to_fit();
  layer_valid = false;
}

// Attribute 2 of the mesh draw (heat): the deform pass's heat column, or set_heatmap_values' values.
void Renderer::Impl::select_heat_source(bool custom) {
  glBindVertexArray(draw_vao);
  glBindBuffer(GL_ARRAY_BUFFER, custom ? heat_custom_buffer : heat_feedback_buffer);
  glVertexAttribPointer(2, 1, GL_FLOAT, GL_FALSE, 0, nullptr);
  glBindVertexArray(0);
  heat_custom = custom;
}

// Depth test on, then the mesh (heatmap program when a heatmap is shown) over the background.
void Renderer::Impl::draw_mesh(const glm::mat4& view, const glm::mat4& projection, GLuint elements, GLsizei first,
                               GLsizei count) {
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  if (style.show_mesh && num_vertices > 0 && num_triangle_indices > 0) {
    // Closed meshes: back faces are hidden unless the deformation folds the surface, so culling
    // them halves the triangles the rasteriser sets up (llvmpipe is setup-bound on big meshes).
    if (style.cull_closed_back_faces && mesh_closed) glEnable(GL_CULL_FACE);
    const bool heat_on = style.show_heatmap && (heat_custom || heat_column >= 0);
    if (!heat_on && style.show_materials && !material_ranges.empty()) {
      draw_materials(view, projection);  // material_pass.cpp
      glDisable(GL_CULL_FACE);
      return;
    }
    const ShaderProgram& program = heat_on ? mesh_heatmap : mesh;
    program.use();
    set_mat4(program.uniform("u_view"), view);
    set_mat4(program.uniform("u_projection"), projection);
    set_vec3(program.uniform("u_albedo"), style.mesh_color * style.mesh_color);  // gamma 2 (common.glsl)
    set_vec3(program.uniform("u_view_up"), glm::normalize(glm::mat3(view) * glm::vec3(0, 1, 0)));
    if (heat_on) {
      glActiveTexture(GL_TEXTURE0);
      glBindTexture(GL_TEXTURE_2D, colormap_texture);
      glUniform1i(program.uniform("u_colormaps"), 0);
      glUniform1f(program.uniform("u_colormap_row"), style.colormap == Colormap::Turbo ? 0.75f : 0.25f);
      glUniform2f(program.uniform("u_heat_range"), static_cast<float>(heat_lo), static_cast<float>(heat_hi));
    }
    glBindVertexArray(draw_vao);
    if (elements) {
      glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, elements);
      glDrawElements(GL_TRIANGLES, count, GL_UNSIGNED_INT,
                     reinterpret_cast<const void*>(static_cast<std::uintptr_t>(first) * sizeof(GLuint)));
      glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, element_buffer);
    } else {
      glDrawElements(GL_TRIANGLES, num_triangle_indices, GL_UNSIGNED_INT, nullptr);
    }
    glDisable(GL_CULL_FACE);
  }
}

void Renderer::set_heatmap_column(int column) {
  auto& r = *impl_;
  r.layer_valid = false;
  if (column < 0 || column >= r.num_controls || r.identity_bound) {
    r.heat_column = -1;
    r.style.show_heatmap = false;
    if (r.heat_custom) r.select_heat_source(false);
    r.invalidate_deformation();
    return;
  }
  if (r.heat_custom) r.select_heat_source(false);
  r.heat_column = column;
  r.invalidate_deformation();
  const std::vector<float> heat = r.read_heat();
  double lo = 0.0, hi = 0.0;
  for (float h : heat) {
    lo = std::min(lo, static_cast<double>(h));
    hi = std::max(hi, static_cast<double>(h));
  }
  if (hi - lo < 1e-12) hi = lo + 1.0;
  r.heat_lo = lo;
  r.heat_hi = hi;
  r.style.show_heatmap = true;
}

void Renderer::set_heatmap_values(const Eigen::VectorXd& values, double lo, double hi) {
  auto& r = *impl_;
  if (values.size() != r.num_vertices)
    throw Error("heatmap", "heatmap has " + std::to_string(values.size()) + " values, expected " +
                               std::to_string(r.num_vertices));
  r.layer_valid = false;
  std::vector<float> data(static_cast<size_t>(values.size()));
  for (Eigen::Index i = 0; i < values.size(); ++i) data[static_cast<size_t>(i)] = static_cast<float>(values(i));
  glBindBuffer(GL_ARRAY_BUFFER, r.heat_custom_buffer);
  glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data());
  r.select_heat_source(true);
  r.heat_column = -1;
  r.heat_lo = lo;
  r.heat_hi = hi > lo ? hi : lo + 1.0;
  r.style.show_heatmap = true;
}

void Renderer::heatmap_range(double& lo, double& hi) const {
  lo = impl_->heat_lo;
  hi = impl_->heat_hi;
}

}  // namespace cw
