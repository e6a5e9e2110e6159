// The Renderer facade: creates and releases the GL objects, runs a frame (deform pass -> normals pass
// -> mesh draw -> overlays; renderer.h says which file holds each), owns the offscreen target and the
// read-backs.
#include "render/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include "core/base/error.h"
#include "render/context.h"
#include "render/gl_common.h"
#include "render/renderer_internal.h"
#include "render/shader_program.h"

namespace cw {

using render_detail::create_int2_vao;
using render_detail::is_closed;
using render_detail::polygon_edges;
using render_detail::set_vec3;
using render_detail::triangle_fans;
using render_detail::TriangleFans;

namespace render_detail {

void create_int2_vao(GLuint& vao, GLuint& buffer, GLuint divisor) {
  glGenVertexArrays(1, &vao);
  glGenBuffers(1, &buffer);
  glBindVertexArray(vao);
  glBindBuffer(GL_ARRAY_BUFFER, buffer);
  glEnableVertexAttribArray(0);
  glVertexAttribIPointer(0, 2, GL_INT, 0, nullptr);
  glVertexAttribDivisor(0, divisor);
  glBindVertexArray(0);
}

}  // namespace render_detail

// ---- GL resources ----------------------------------------------------------------------------------

Renderer::Impl::Impl() {
  glGetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &max_texture_buffer);
  const auto* name = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  software_rasterizer = name && (std::strstr(name, "llvmpipe") || std::strstr(name, "softpipe"));
  {
    std::vector<std::uint8_t> lut(256 * 2 * 4);
    for (int row = 0; row < 2; ++row)
      for (int i = 0; i < 256; ++i) {
        const glm::vec3 c = colormap(row == 0 ? Colormap::Viridis : Colormap::Turbo, i / 255.0f);
        for (int k = 0; k < 3; ++k)
          lut[static_cast<size_t>((row * 256 + i) * 4 + k)] = static_cast<std::uint8_t>(std::lround(c[k] * 255.0f));
        lut[static_cast<size_t>((row * 256 + i) * 4 + 3)] = 255;
      }
    glGenTextures(1, &colormap_texture);
    glBindTexture(GL_TEXTURE_2D, colormap_texture);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, 256, 2, 0, GL_RGBA, GL_UNSIGNED_BYTE, lut.data());
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glBindTexture(GL_TEXTURE_2D, 0);
  }
  glGenTransformFeedbacks(1, &transform_feedback);
  glGenVertexArrays(1, &empty_vao);
  glGenFramebuffers(1, &feedback_fbo);
  glGenRenderbuffers(1, &feedback_color);
  glBindRenderbuffer(GL_RENDERBUFFER, feedback_color);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, 1, 1);
  glBindFramebuffer(GL_FRAMEBUFFER, feedback_fbo);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, feedback_color);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);

  create_int2_vao(deform_vao, span_buffer, 0);
  create_int2_vao(normals_vao, ring_span_buffer, 0);

  GLuint buffers[5];
  glGenBuffers(5, buffers);
  position_buffer = buffers[0];
  normal_buffer = buffers[1];
  heat_feedback_buffer = buffers[2];
  heat_custom_buffer = buffers[3];
  element_buffer = buffers[4];
  for (GLuint b : {position_buffer, normal_buffer, heat_feedback_buffer, heat_custom_buffer}) {
    glBindBuffer(GL_ARRAY_BUFFER, b);
    glBufferData(GL_ARRAY_BUFFER, 16, nullptr, GL_DYNAMIC_COPY);
  }
  glGenVertexArrays(1, &draw_vao);
  glBindVertexArray(draw_vao);
  glBindBuffer(GL_ARRAY_BUFFER, position_buffer);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 4 * sizeof(float), nullptr);
  glBindBuffer(GL_ARRAY_BUFFER, normal_buffer);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 4 * sizeof(float), nullptr);
  glEnableVertexAttribArray(2);
  glBindVertexArray(0);
  select_heat_source(false);
  glBindVertexArray(draw_vao);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, element_buffer);
  glBindVertexArray(0);

  glGenTextures(1, &positions_view);
  glBindTexture(GL_TEXTURE_BUFFER, positions_view);
  glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32F, position_buffer);

  ring.create(GL_R32I);
  pairs.create(GL_RGBA32F);
  dense_weights.create(GL_R32F);
  controls.create(GL_RGBA32F);
  offsets.create(GL_RGBA32F);
  cage_points.create(GL_RGB32F);
  mesh_edges.create();
  cage_edges.create();

  glGenBuffers(1, &handle_state_buffer);
  glGenVertexArrays(1, &handle_vao);
  glBindVertexArray(handle_vao);
  glBindBuffer(GL_ARRAY_BUFFER, handle_state_buffer);
  glBufferData(GL_ARRAY_BUFFER, 16, nullptr, GL_DYNAMIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 1, GL_FLOAT, GL_FALSE, 0, nullptr);
  glVertexAttribDivisor(0, 1);
  glBindVertexArray(0);
  create_material_objects();  // material_pass.cpp
  gl::check_error("creating renderer resources");
}

Renderer::Impl::~Impl() {
  release_layer();
  if (layer_elements) glDeleteBuffers(1, &layer_elements);
  destroy_material_objects();
  ring.destroy();
  pairs.destroy();
  dense_weights.destroy();
  controls.destroy();
  offsets.destroy();
  cage_points.destroy();
  mesh_edges.destroy();
  cage_edges.destroy();
  GLuint buffers[] = {span_buffer, ring_span_buffer, position_buffer, normal_buffer, heat_feedback_buffer,
                      heat_custom_buffer, element_buffer, handle_state_buffer};
  glDeleteBuffers(8, buffers);
  GLuint vaos[] = {deform_vao, normals_vao, draw_vao, empty_vao, handle_vao};
  glDeleteVertexArrays(5, vaos);
  glDeleteTextures(1, &positions_view);
  glDeleteTextures(1, &colormap_texture);
  glDeleteTransformFeedbacks(1, &transform_feedback);
  glDeleteFramebuffers(1, &feedback_fbo);
  glDeleteRenderbuffers(1, &feedback_color);
  release_target();
}

void Renderer::Impl::check_texture_buffer_size(std::size_t texels, const char* what) const {
  if (texels > static_cast<std::size_t>(max_texture_buffer))
    throw Error("GPU", std::string(what) + " needs " + std::to_string(texels) +
                           " texels, over this GPU's texture buffer limit of " + std::to_string(max_texture_buffer) +
                           (std::string(what) == "dense weight matrix" ? " (use sparse top-K weights)" : ""));
}

// ---- the frame -------------------------------------------------------------------------------------

void Renderer::Impl::update_deformation() {
  if (!deformation_dirty || num_vertices == 0) return;
  // Partial: the changed vertices, then the normals of those and of their neighbours.
  Runs deform_runs, normal_runs;
  plan_partial_update(deform_runs, normal_runs);  // partial_updates.cpp
  GLint previous_draw_fbo = 0;
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &previous_draw_fbo);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, feedback_fbo);
  glEnable(GL_RASTERIZER_DISCARD);
  glBindTransformFeedback(GL_TRANSFORM_FEEDBACK, transform_feedback);
  timer.start();

  run_deform_pass(deform_runs);  // deform_pass.cpp
  timer.mark(pass_times.deform_ms);

  run_normals_pass(normal_runs);  // normals_pass.cpp
  timer.mark(pass_times.normals_ms);

  glBindBufferBase(GL_TRANSFORM_FEEDBACK_BUFFER, 0, 0);
  glBindTransformFeedback(GL_TRANSFORM_FEEDBACK, 0);
  glBindVertexArray(0);
  glDisable(GL_RASTERIZER_DISCARD);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(previous_draw_fbo));
  gl::check_error("GPU deformation pass");
  deformation_dirty = false;
  full_update = false;
}

void Renderer::Impl::draw(const Camera& camera, int x, int y, int width, int height, bool scissored) {
  if (multisample) glEnable(GL_MULTISAMPLE);
  else glDisable(GL_MULTISAMPLE);
  pass_times = PassTimes{};
  const bool changed_all = deformation_dirty && full_update;  // every vertex redone: no static layer
  update_deformation();
  update_handle_states();
  const float aspect = static_cast<float>(width) / static_cast<float>(std::max(height, 1));
  const glm::mat4 view = camera.view_matrix();
  const glm::mat4 projection = camera.projection_matrix(aspect);
  const glm::mat4 view_projection = projection * view;

  timer.start();
  draw_background(x, y, width, height, scissored);
  timer.mark(pass_times.clear_ms);

  // static_layer.cpp (drag frames on software rasterisers), else mesh_pass.cpp
  if (scissored || !draw_mesh_layered(view, projection, width, height, changed_all)) draw_mesh(view, projection);
  moved_controls.clear();
  timer.mark(pass_times.mesh_ms);

  draw_overlays(view_projection, width, height);  // overlays.cpp
  timer.mark(pass_times.overlays_ms);
  glDepthMask(GL_TRUE);
  glDepthFunc(GL_LESS);
  glDisable(GL_BLEND);
  glEnable(GL_MULTISAMPLE);  // GL's default, for whatever draws next (ImGui)
  glBindVertexArray(0);
  glUseProgram(0);
  gl::check_error("drawing");
}

// Viewport (and scissor), depth clear and the background gradient.
void Renderer::Impl::draw_background(int x, int y, int width, int height, bool scissored) {
  glViewport(x, y, width, height);
  if (scissored) {
    glEnable(GL_SCISSOR_TEST);
    glScissor(x, y, width, height);
  } else {
    glDisable(GL_SCISSOR_TEST);
  }
  glDisable(GL_CULL_FACE);
  glDisable(GL_BLEND);
  glDepthMask(GL_TRUE);
  // The background gradient covers every pixel of the viewport, so only depth is cleared.
  glClearDepth(1.0);
  glClear(GL_DEPTH_BUFFER_BIT);
  glDisable(GL_DEPTH_TEST);
  background.use();
  set_vec3(background.uniform("u_top"), style.background_top);
  set_vec3(background.uniform("u_bottom"), style.background_bottom);
  glBindVertexArray(empty_vao);
  glDrawArrays(GL_TRIANGLES, 0, 3);
}

// ---- offscreen target ------------------------------------------------------------------------------

void Renderer::Impl::release_target() {
  if (msaa_fbo) glDeleteFramebuffers(1, &msaa_fbo);
  if (resolve_fbo) glDeleteFramebuffers(1, &resolve_fbo);
  GLuint rbs[] = {msaa_color, msaa_depth, resolve_color};
  for (GLuint rb : rbs)
    if (rb) glDeleteRenderbuffers(1, &rb);
  msaa_fbo = resolve_fbo = msaa_color = msaa_depth = resolve_color = 0;
  target_width = target_height = target_samples = 0;
}

void Renderer::Impl::ensure_target(int width, int height) {
  GLint max_size = 0, max_samples = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
  if (width <= 0 || height <= 0 || width > max_size || height > max_size)
    throw Error("render", "image size " + std::to_string(width) + "x" + std::to_string(height) +
                              " is outside 1.." + std::to_string(max_size) + " pixels per side");
  const int samples = std::min(offscreen_samples, static_cast<int>(max_samples));
  if (width == target_width && height == target_height && samples == target_samples) return;
  release_target();
  glGenFramebuffers(1, &msaa_fbo);
  glGenRenderbuffers(1, &msaa_color);
  glGenRenderbuffers(1, &msaa_depth);
  glBindRenderbuffer(GL_RENDERBUFFER, msaa_color);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, width, height);
  glBindRenderbuffer(GL_RENDERBUFFER, msaa_depth);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH24_STENCIL8, width, height);
  glBindFramebuffer(GL_FRAMEBUFFER, msaa_fbo);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msaa_color);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, msaa_depth);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw Error("OpenGL", "offscreen framebuffer is incomplete");
  glGenFramebuffers(1, &resolve_fbo);
  glGenRenderbuffers(1, &resolve_color);
  glBindRenderbuffer(GL_RENDERBUFFER, resolve_color);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
  glBindFramebuffer(GL_FRAMEBUFFER, resolve_fbo);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, resolve_color);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw Error("OpenGL", "resolve framebuffer is incomplete");
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  gl::check_error("creating the offscreen framebuffer");
  target_width = width;
  target_height = height;
  target_samples = samples;
}

// ---- read-back ---------------------------------------------------------------------------------------

std::vector<float> Renderer::Impl::read_buffer(GLuint buffer, std::size_t floats) {
  std::vector<float> out(floats);
  if (floats == 0) return out;
  glBindBuffer(GL_ARRAY_BUFFER, buffer);
  glGetBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(floats * sizeof(float)), out.data());
  gl::check_error("reading back a GPU buffer");
  return out;
}

std::vector<float> Renderer::Impl::read_heat() {
  update_deformation();
  return read_buffer(heat_feedback_buffer, static_cast<size_t>(num_vertices));
}

// A per-vertex vec3 transform-feedback output (positions or normals), after deforming if needed.
Eigen::MatrixXf Renderer::Impl::read_back_vec3(GLuint buffer) {
  update_deformation();
  const std::vector<float> data = read_buffer(buffer, static_cast<size_t>(num_vertices) * 4);
  return Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>>(data.data(), num_vertices, 4)
      .leftCols<3>();
}

// ---- the facade --------------------------------------------------------------------------------------

Renderer::Renderer() {
  check_current_gl_version(GLVersion{4, 1}, "Renderer");
  impl_ = std::make_unique<Impl>();
}

Renderer::~Renderer() = default;

void Renderer::set_mesh(const Mesh& mesh) {
  check_mesh(mesh);
  auto& r = *impl_;
  const int nv = mesh.num_vertices();
  const Eigen::MatrixXi T = triangulate(mesh.F);
  if (static_cast<std::size_t>(nv) > static_cast<std::size_t>(r.max_texture_buffer))
    throw Error(mesh.path, "mesh has more vertices than this GPU's texture buffer limit");

  r.upload_triangles(T);  // mesh_pass.cpp

  // Incident triangles as fans of neighbours for the normals pass.
  const TriangleFans fans = triangle_fans(T, nv);
  r.upload_fans(fans);                 // normals_pass.cpp
  r.reset_partial_updates(fans, nv);  // partial_updates.cpp

  r.allocate_feedback_outputs(nv);  // deform_pass.cpp
  r.mesh_edges.upload(polygon_edges(mesh.F));
  r.mesh_closed = is_closed(T);

  r.num_vertices = nv;
  const Eigen::Vector3d lo = bbox_min(mesh.V), hi = bbox_max(mesh.V);
  r.rest_min = glm::vec3(lo.x(), lo.y(), lo.z());
  r.rest_max = glm::vec3(hi.x(), hi.y(), hi.z());
  r.mesh_faces = mesh.num_faces();
  r.clear_materials();
  r.heat_column = -1;
  r.select_heat_source(false);
  r.style.show_heatmap = false;
  r.bind_identity();
  r.upload_controls(mesh.V);
  gl::check_error("uploading the mesh");
}

int Renderer::num_vertices() const { return impl_->num_vertices; }

void Renderer::set_multisample(bool on) { impl_->multisample = on; }

void Renderer::set_offscreen_samples(int samples) {
  impl_->offscreen_samples = std::clamp(samples, 0, 16);
}

void Renderer::set_pass_timing(bool on) { impl_->timer.on = on; }

const PassTimes& Renderer::last_pass_times() const { return impl_->pass_times; }

bool Renderer::mesh_is_closed() const { return impl_->mesh_closed; }

bool Renderer::software_rasterizer() const { return impl_->software_rasterizer; }

RenderStyle& Renderer::style() { return impl_->style; }
const RenderStyle& Renderer::style() const { return impl_->style; }

void Renderer::draw(const Camera& camera, int width, int height) { impl_->draw(camera, width, height); }

void Renderer::draw(const Camera& camera, int x, int y, int width, int height) {
  impl_->draw(camera, x, y, width, height, true);
  glDisable(GL_SCISSOR_TEST);
}

void Renderer::render_offscreen(const Camera& camera, int width, int height) {
  auto& r = *impl_;
  r.ensure_target(width, height);
  glBindFramebuffer(GL_FRAMEBUFFER, r.msaa_fbo);
  r.draw(camera, width, height);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

Image Renderer::render_image(const Camera& camera, int width, int height) {
  auto& r = *impl_;
  r.ensure_target(width, height);
  glBindFramebuffer(GL_FRAMEBUFFER, r.msaa_fbo);
  r.draw(camera, width, height);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, r.msaa_fbo);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, r.resolve_fbo);
  glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, r.resolve_fbo);
  Image image;
  image.width = width;
  image.height = height;
  image.rgba.resize(static_cast<size_t>(width) * height * 4);
  std::vector<std::uint8_t> bottom_up(image.rgba.size());
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, bottom_up.data());
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  gl::check_error("reading back the image");
  const size_t row = static_cast<size_t>(width) * 4;
  for (int y = 0; y < height; ++y)
    std::copy_n(bottom_up.data() + static_cast<size_t>(height - 1 - y) * row, row, image.rgba.data() + y * row);
  for (size_t i = 3; i < image.rgba.size(); i += 4) image.rgba[i] = 255;
  return image;
}

Eigen::MatrixXf Renderer::read_back_deformed_positions() { return impl_->read_back_vec3(impl_->position_buffer); }

Eigen::MatrixXf Renderer::read_back_deformed_normals() { return impl_->read_back_vec3(impl_->normal_buffer); }

Eigen::VectorXf Renderer::read_back_heat_column() {
  const std::vector<float> heat = impl_->read_heat();
  return Eigen::Map<const Eigen::VectorXf>(heat.data(), static_cast<Eigen::Index>(heat.size()));
}

}  // namespace cw
