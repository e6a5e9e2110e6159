// The overlays drawn over the mesh: ground grid, mesh wireframe, cage lines and cage vertex handles
// (selected / hovered states), translucent and without depth writes.
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "core/base/error.h"
#include "render/gl_common.h"
#include "render/renderer_internal.h"

namespace cw {

using render_detail::polygon_edges;
using render_detail::set_mat4;
using render_detail::set_vec3;

namespace {

std::vector<float> to_float_rows(const Eigen::MatrixXd& M) {
  std::vector<float> out(static_cast<size_t>(M.rows() * 3));
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    for (int c = 0; c < 3; ++c) out[static_cast<size_t>(i * 3 + c)] = static_cast<float>(M(i, c));
  return out;
}

}  // namespace

namespace render_detail {

std::vector<GLint> polygon_edges(const Polygons& F) {
  std::vector<std::pair<int, int>> edges;
  for (const auto& f : F)
    for (size_t k = 0; k < f.size(); ++k) {
      int a = f[k], b = f[(k + 1) % f.size()];
      if (a == b) continue;
      edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  std::vector<GLint> out;
  out.reserve(edges.size() * 2);
  for (const auto& e : edges) {
    out.push_back(e.first);
    out.push_back(e.second);
  }
  return out;
}

}  // namespace render_detail

void Renderer::Impl::update_handle_states() {
  if (!handle_state_dirty) return;
  std::vector<float> state(static_cast<size_t>(cage_vertices), 0.0f);
  for (int i : selected)
    if (i >= 0 && i < cage_vertices) state[static_cast<size_t>(i)] = 1.0f;
  if (hovered >= 0 && hovered < cage_vertices) state[static_cast<size_t>(hovered)] = 2.0f;
  for (int i : hidden)
    if (i >= 0 && i < cage_vertices) state[static_cast<size_t>(i)] = -1.0f;
  glBindBuffer(GL_ARRAY_BUFFER, handle_state_buffer);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(std::max<size_t>(state.size(), 1) * sizeof(float)),
               state.empty() ? nullptr : state.data(), GL_DYNAMIC_DRAW);
  handle_state_dirty = false;
}

void Renderer::Impl::draw_lines(const EdgeList& edges, GLuint points_texture, const glm::mat4& view_projection,
                                int width, int height, float line_width, const glm::vec4& color, float depth_bias) {
  if (edges.count == 0) return;
  lines.use();
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_BUFFER, points_texture);
  glUniform1i(lines.uniform("u_points"), 0);
  set_mat4(lines.uniform("u_view_projection"), view_projection);
  glUniform2f(lines.uniform("u_viewport"), static_cast<float>(width), static_cast<float>(height));
  glUniform1f(lines.uniform("u_width"), line_width);
  glUniform1f(lines.uniform("u_depth_bias"), depth_bias);
  glUniform4f(lines.uniform("u_color"), color.r, color.g, color.b, color.a);
  glBindVertexArray(edges.vao);
  glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, edges.count);
}

void Renderer::Impl::draw_handles(const glm::mat4& view_projection, int width, int height, float alpha) {
  const float scale = style.pixel_scale;
  handles.use();
  cage_points.bind(0);
  glUniform1i(handles.uniform("u_points"), 0);
  set_mat4(handles.uniform("u_view_projection"), view_projection);
  glUniform2f(handles.uniform("u_viewport"), static_cast<float>(width), static_cast<float>(height));
  glUniform1f(handles.uniform("u_size"), style.handle_size * scale);
  glUniform1f(handles.uniform("u_alpha"), alpha);
  set_vec3(handles.uniform("u_color"), style.handle_color);
  set_vec3(handles.uniform("u_selected_color"), style.selected_color);
  set_vec3(handles.uniform("u_hovered_color"), style.hovered_color);
  glBindVertexArray(handle_vao);
  glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, cage_vertices);
}

// Grid, wireframe, cage (faint where hidden) and handles, blended over the mesh without depth writes.
void Renderer::Impl::draw_overlays(const glm::mat4& view_projection, int width, int height) {
  const float scale = style.pixel_scale;
  // Translucent overlays: no depth writes, destination alpha kept opaque.
  glEnable(GL_BLEND);
  glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ZERO, GL_ONE);
  glDepthMask(GL_FALSE);

  if (style.show_grid && num_vertices > 0) {
    const glm::vec3 center = 0.5f * (rest_min + rest_max);
    const float radius = std::max(0.5f * glm::length(rest_max - rest_min), 1e-6f);
    const float spacing = std::pow(10.0f, std::round(std::log10(radius * 0.25f)));
    grid.use();
    set_mat4(grid.uniform("u_view_projection"), view_projection);
    set_vec3(grid.uniform("u_center"), glm::vec3(center.x, rest_min.y - 1e-3f * radius, center.z));
    glUniform1f(grid.uniform("u_extent"), 3.0f * radius);
    glUniform1f(grid.uniform("u_spacing"), spacing);
    glUniform1f(grid.uniform("u_shadow_radius"),
                0.75f * std::max(rest_max.x - rest_min.x, rest_max.z - rest_min.z) + 1e-6f);
    glBindVertexArray(empty_vao);
    glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
  }

  if (style.show_wireframe && style.show_mesh && num_vertices > 0)
    draw_lines(mesh_edges, positions_view, view_projection, width, height, 1.0f * scale,
               glm::vec4(0.08f, 0.09f, 0.10f, 0.45f), 4e-4f);  // bias instead of polygon offset (slow path)

  if (cage_vertices > 0) {
    const glm::vec4 cage_color(style.cage_color, 1.0f);
    if (style.show_cage) {
      glDepthFunc(GL_GREATER);  // parts hidden behind the mesh: faint
      draw_lines(cage_edges, cage_points.texture, view_projection, width, height, 1.5f * scale,
                 glm::vec4(style.cage_color, 0.28f), 0.0f);
      glDepthFunc(GL_LEQUAL);
      draw_lines(cage_edges, cage_points.texture, view_projection, width, height, 2.0f * scale, cage_color,
                 0.0f);
    }
    if (style.show_handles) {
      glDepthFunc(GL_GREATER);
      draw_handles(view_projection, width, height, 0.35f);
      glDepthFunc(GL_LEQUAL);
      draw_handles(view_projection, width, height, 1.0f);
    }
  }
}

void Renderer::set_cage(const Eigen::MatrixXd& cage_V, const Polygons& cage_F) {
  auto& r = *impl_;
  for (const auto& f : cage_F)
    for (int i : f)
      if (i < 0 || i >= cage_V.rows())
        throw Error("cage", "cage face index " + std::to_string(i) + " out of range (cage has " +
                                std::to_string(cage_V.rows()) + " vertices)");
  r.cage_vertices = static_cast<int>(cage_V.rows());
  r.cage_edges.upload(polygon_edges(cage_F));
  r.handle_state_dirty = true;
  set_cage_positions(cage_V);
}

void Renderer::set_cage_positions(const Eigen::MatrixXd& cage_V) {
  auto& r = *impl_;
  if (cage_V.rows() != r.cage_vertices || cage_V.cols() != 3)
    throw Error("cage", "cage positions have " + std::to_string(cage_V.rows()) + " rows, expected " +
                            std::to_string(r.cage_vertices));
  const std::vector<float> data = to_float_rows(cage_V);
  r.cage_points.upload(data.data(), data.size() * sizeof(float), GL_DYNAMIC_DRAW);
}

void Renderer::clear_cage() {
  auto& r = *impl_;
  r.cage_vertices = 0;
  r.cage_edges.count = 0;
  r.selected.clear();
  r.hidden.clear();
  r.hovered = -1;
  r.handle_state_dirty = true;
}

void Renderer::set_selected_handles(const std::vector<int>& indices) {
  impl_->selected = indices;
  impl_->handle_state_dirty = true;
}

void Renderer::set_hidden_handles(const std::vector<int>& indices) {
  if (impl_->hidden == indices) return;
  impl_->hidden = indices;
  impl_->handle_state_dirty = true;
}

void Renderer::set_hovered_handle(int index) {
  if (impl_->hovered == index) return;
  impl_->hovered = index;
  impl_->handle_state_dirty = true;
}

}  // namespace cw
