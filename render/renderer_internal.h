#pragma once
// Internal to render/renderer*.cpp and the pass files: Renderer::Impl (the renderer's GL objects and
// state, shared by every pass) and the small GL helpers the passes share. Not a public header.
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "render/gl_common.h"
#include "render/renderer.h"
#include "render/shader_program.h"

namespace cw {

namespace render_detail {

// A buffer object viewed as a texture buffer (a 1D array the shaders texelFetch from).
struct TextureBuffer {
  GLuint buffer = 0;
  GLuint texture = 0;
  std::size_t bytes = 0;

  void create(GLenum format) {
    glGenBuffers(1, &buffer);
    glGenTextures(1, &texture);
    glBindBuffer(GL_TEXTURE_BUFFER, buffer);
    glBufferData(GL_TEXTURE_BUFFER, 16, nullptr, GL_STATIC_DRAW);  // never empty: keep the view valid
    glBindTexture(GL_TEXTURE_BUFFER, texture);
    glTexBuffer(GL_TEXTURE_BUFFER, format, buffer);
  }
  void upload(const void* data, std::size_t size, GLenum usage) {
    glBindBuffer(GL_TEXTURE_BUFFER, buffer);
    if (size == bytes && data) {
      glBufferSubData(GL_TEXTURE_BUFFER, 0, static_cast<GLsizeiptr>(size), data);
    } else {
      glBufferData(GL_TEXTURE_BUFFER, static_cast<GLsizeiptr>(std::max<std::size_t>(size, 16)), data, usage);
      bytes = size;
    }
  }
  void bind(int unit) const {
    glActiveTexture(GL_TEXTURE0 + unit);
    glBindTexture(GL_TEXTURE_BUFFER, texture);
  }
  void destroy() {
    glDeleteTextures(1, &texture);
    glDeleteBuffers(1, &buffer);
  }
};

// A new array buffer and a VAO reading it as one ivec2 attribute at location 0, advancing per vertex
// (divisor 0) or per instance (divisor 1): the spans of the deform and normals passes, edge lists.
// (renderer.cpp)
void create_int2_vao(GLuint& vao, GLuint& buffer, GLuint divisor);

// Array buffer + VAO with one integer ivec2 attribute at location 0 advancing per instance.
struct EdgeList {
  GLuint vao = 0, buffer = 0;
  GLsizei count = 0;
  void create() { create_int2_vao(vao, buffer, 1); }
  void upload(const std::vector<GLint>& edges) {
    glBindBuffer(GL_ARRAY_BUFFER, buffer);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(edges.size() * sizeof(GLint)), edges.data(), GL_STATIC_DRAW);
    count = static_cast<GLsizei>(edges.size() / 2);
  }
  void destroy() {
    glDeleteVertexArrays(1, &vao);
    glDeleteBuffers(1, &buffer);
  }
};

// The triangles incident to each vertex v as fans of its neighbours: a run q0 q1 ... qm stands for
// the triangles (v, q_k, q_k+1) in winding order; runs are separated by -1. A closed manifold vertex
// of valence m is one run of m + 1 entries (q0 repeated at the end), so the normals pass fetches each
// neighbour once instead of twice. Open and non-manifold vertices get several runs; every triangle
// appears exactly once. spans: (offset, count) per vertex into corners.
struct TriangleFans {
  std::vector<GLint> spans, corners;
};

TriangleFans triangle_fans(const Eigen::MatrixXi& T, int nv);  // normals_pass.cpp

// Unique undirected edges of polygons, as (a, b) with a < b. (overlays.cpp)
std::vector<GLint> polygon_edges(const Polygons& F);

// Every directed triangle edge has its opposite: a closed, consistently oriented surface. (mesh_pass.cpp)
bool is_closed(const Eigen::MatrixXi& T);

inline void set_mat4(int location, const glm::mat4& m) { glUniformMatrix4fv(location, 1, GL_FALSE, &m[0][0]); }
inline void set_vec3(int location, const glm::vec3& v) { glUniform3f(location, v.x, v.y, v.z); }

// Pass timing for profiling: when on, waits for the GPU and adds the time since the last mark to `slot`.
struct PassTimer {
  bool on = false;
  std::chrono::steady_clock::time_point last;
  void start() {
    if (!on) return;
    glFinish();
    last = std::chrono::steady_clock::now();
  }
  void mark(double& slot) {
    if (!on) return;
    glFinish();
    const auto now = std::chrono::steady_clock::now();
    slot += std::chrono::duration<double, std::milli>(now - last).count();
    last = now;
  }
};

}  // namespace render_detail

// Everything the renderer owns. Its methods are defined in the file of the pass they belong to (the
// file named before each group); renderer.cpp creates and releases the GL objects and runs a frame.
struct Renderer::Impl {
  using TextureBuffer = render_detail::TextureBuffer;
  using EdgeList = render_detail::EdgeList;
  using TriangleFans = render_detail::TriangleFans;
  using Runs = std::vector<std::pair<int, int>>;  // (first vertex, count) ranges of a pass

  RenderStyle style;

  ShaderProgram deform{"deform.vert", "", {"tf_position", "tf_heat"}};
  ShaderProgram normals{"normals.vert", "", {"tf_normal"}};
  ShaderProgram mesh{"mesh.vert", "mesh.frag"};
  ShaderProgram mesh_heatmap{"mesh.vert", "mesh.frag", {}, {"HEATMAP"}};
  ShaderProgram mesh_material{"mesh.vert", "mesh.frag", {}, {"MATERIAL"}};
  ShaderProgram background{"background.vert", "background.frag"};
  ShaderProgram layer_copy{"background.vert", "layer.frag"};
  ShaderProgram grid{"grid.vert", "grid.frag"};
  ShaderProgram lines{"lines.vert", "lines.frag"};
  ShaderProgram handles{"handles.vert", "handles.frag"};

  GLint max_texture_buffer = 0;
  GLuint colormap_texture = 0;  // 256 x 2 lookup of cw::colormap (row 0 viridis, row 1 turbo)

  // ---- mesh ----
  int num_vertices = 0;
  GLsizei num_triangle_indices = 0;
  glm::vec3 rest_min{0.0f}, rest_max{0.0f};
  GLuint transform_feedback = 0;
  GLuint deform_vao = 0, span_buffer = 0;          // a_span (offset, count) per vertex
  GLuint normals_vao = 0, ring_span_buffer = 0;    // a_ring_span per vertex
  GLuint draw_vao = 0, element_buffer = 0;
  GLuint position_buffer = 0, normal_buffer = 0;   // transform-feedback outputs, vec4 per vertex
  GLuint heat_feedback_buffer = 0, heat_custom_buffer = 0;
  GLuint positions_view = 0;                       // RGBA32F texture view of position_buffer
  GLuint empty_vao = 0;
  // 1x1 framebuffer bound during the transform-feedback passes: headless contexts have no default
  // framebuffer, and drawing (even with rasterizer discard) needs a complete one.
  GLuint feedback_fbo = 0, feedback_color = 0;
  TextureBuffer ring, pairs, dense_weights, controls, offsets;  // ring: triangle fans (see triangle_fans)
  EdgeList mesh_edges;

  // ---- weights / controls ----
  bool dense = false;
  bool identity_bound = false;
  bool has_offsets = false;  // set_vertex_offsets: added to W * C
  bool software_rasterizer = false;
  int num_controls = 0;
  std::size_t weight_bytes = 0;
  bool deformation_dirty = true;
  // Partial updates (software rasterisers). When only some controls change (a handle drag), only the
  // vertices whose rows of a sparse W use them are re-deformed, and only the normals of those and
  // their neighbours redone.
  // Anything else (new W, mesh, offsets, heat column, most controls moved) redoes every vertex.
  bool full_update = true;
  std::vector<int> control_start, control_vertices;  // sparse W by column (vertices per control)
  std::vector<float> uploaded_controls;               // the float4 rows the GPU holds
  std::vector<int> changed;                           // vertices to re-deform (unsorted, unique)
  std::vector<std::uint8_t> changed_mark;
  std::vector<int> fan_spans, fan_corners;            // CPU copy of the normals pass's fans
  std::vector<int> moved_controls;                    // controls changed since the last frame (partial)

  // ---- static layer (static_layer.cpp) ----
  // While the frames of a drag move the same controls, the triangles whose vertices they cannot reach
  // are drawn once into layer_color / layer_depth; each frame copies them and draws only the others.
  std::vector<GLuint> triangle_indices;  // CPU copy of element_buffer
  GLuint layer_fbo = 0, layer_color = 0, layer_depth = 0, layer_elements = 0;
  int layer_width = 0, layer_height = 0;
  bool layer_valid = false;
  std::vector<int> layer_controls;       // sorted: the controls the layer lets move
  GLsizei layer_still_indices = 0, layer_moving_indices = 0;  // layer_elements: still, then moving
  glm::mat4 layer_view{1.0f}, layer_projection{1.0f};
  RenderStyle layer_style;
  int layer_heat_column = -1;
  bool layer_heat_custom = false;

  // ---- heatmap ----
  int heat_column = -1;
  bool heat_custom = false;
  double heat_lo = 0.0, heat_hi = 1.0;

  // ---- materials (material_pass.cpp) ----
  // The material draw: corners split where a vertex has several UVs, triangles grouped by material into
  // index ranges, one texture per (image, sampler) uploaded by set_materials.
  struct MaterialRange {
    GLsizei first = 0, count = 0;  // in indices of material_element_buffer
    glm::vec4 base_color{1.0f};    // linear
    bool clay = false;             // faces without a material: style.mesh_color
    GLuint texture = 0;            // sRGB texture, or white_texture
  };
  GLuint material_vao = 0, material_corner_buffer = 0, material_element_buffer = 0;
  GLuint normals_view = 0;  // RGBA32F texture view of normal_buffer
  GLuint white_texture = 0;
  std::vector<GLuint> material_textures;
  std::vector<MaterialRange> material_ranges;  // empty: no materials, the clay draw
  int mesh_faces = 0;                          // faces of set_mesh's mesh

  // ---- cage ----
  int cage_vertices = 0;
  TextureBuffer cage_points;
  EdgeList cage_edges;
  GLuint handle_vao = 0, handle_state_buffer = 0;
  std::vector<int> selected, hidden;
  int hovered = -1;
  bool handle_state_dirty = true;

  // ---- offscreen target ----
  GLuint msaa_fbo = 0, msaa_color = 0, msaa_depth = 0, resolve_fbo = 0, resolve_color = 0;
  int target_width = 0, target_height = 0, target_samples = 0;
  int offscreen_samples = 4;
  bool multisample = true;  // GL_MULTISAMPLE while drawing (set_multisample)
  bool mesh_closed = false;

  render_detail::PassTimer timer;
  PassTimes pass_times;

  // ---- renderer.cpp: resources, the frame, the offscreen target, read-back ----
  Impl();
  ~Impl();
  void check_texture_buffer_size(std::size_t texels, const char* what) const;
  // Deform pass then normals pass (whole mesh, or the ranges of a partial update) when dirty.
  void update_deformation();
  void draw(const Camera& camera, int width, int height) { draw(camera, 0, 0, width, height, false); }
  // Into the sub-rectangle (x, y, width, height) of the bound framebuffer (GL pixels, origin bottom-left);
  // `scissored` keeps the clear and every draw inside it (side-by-side views).
  void draw(const Camera& camera, int x, int y, int width, int height, bool scissored);
  void draw_background(int x, int y, int width, int height, bool scissored);
  void release_target();
  void ensure_target(int width, int height);
  std::vector<float> read_buffer(GLuint buffer, std::size_t floats);
  std::vector<float> read_heat();
  Eigen::MatrixXf read_back_vec3(GLuint buffer);

  // ---- deform_pass.cpp: W and C uploads, the W * C (+ O) transform-feedback pass ----
  void upload_sparse(const SparseRowMatrix& S);
  void upload_dense(const Eigen::Map<const Eigen::MatrixXf>& D);  // W's float copy, column-major
  void bind_identity();
  void weights_changed(const SparseRowMatrix* S);
  void upload_controls(const Eigen::MatrixXd& C);
  void allocate_feedback_outputs(int nv);
  void run_deform_pass(Runs& deform_runs);

  // ---- normals_pass.cpp: the triangle fans, the deformed-normals transform-feedback pass ----
  void upload_fans(const TriangleFans& fans);
  void run_normals_pass(Runs& normal_runs);

  // ---- mesh_pass.cpp: triangles, heatmap source, the shaded mesh draw ----
  void upload_triangles(const Eigen::MatrixXi& T);
  void select_heat_source(bool custom);
  // The shaded mesh: every triangle, or `count` indices of `elements` from `first` (the static layer's).
  void draw_mesh(const glm::mat4& view, const glm::mat4& projection, GLuint elements = 0, GLsizei first = 0,
                 GLsizei count = -1);

  // ---- static_layer.cpp ----
  // The mesh drawn through the static layer when this frame may use it (returns false: draw it whole).
  bool draw_mesh_layered(const glm::mat4& view, const glm::mat4& projection, int width, int height,
                         bool changed_all);
  bool layer_matches(const glm::mat4& view, const glm::mat4& projection, int width, int height) const;
  void build_layer(const glm::mat4& view, const glm::mat4& projection, int width, int height);
  void ensure_layer_target(int width, int height);
  void copy_layer(int width, int height);
  void release_layer();

  // ---- material_pass.cpp: material corners and ranges, textures, the material draw ----
  void create_material_objects();
  void destroy_material_objects();
  void clear_materials();
  void draw_materials(const glm::mat4& view, const glm::mat4& projection);

  // ---- overlays.cpp: grid, wireframe, cage lines, handles ----
  void update_handle_states();
  void draw_lines(const EdgeList& edges, GLuint points_texture, const glm::mat4& view_projection, int width,
                  int height, float line_width, const glm::vec4& color, float depth_bias);
  void draw_handles(const glm::mat4& view_projection, int width, int height, float alpha);
  void draw_overlays(const glm::mat4& view_projection, int width, int height);

  // ---- partial_updates.cpp: which vertices a control upload touches, passes over vertex ranges ----
  void invalidate_deformation();
  void index_control_columns(const SparseRowMatrix* S);
  void reset_partial_updates(const TriangleFans& fans, int nv);
  void mark_changed_controls(const std::vector<float>& data);
  void plan_partial_update(Runs& deform_runs, Runs& normal_runs);
  static Runs runs_of(const std::vector<int>& sorted);
  static void draw_runs(const Runs& runs, GLuint out0, GLsizeiptr stride0, GLuint out1, GLsizeiptr stride1);
};

}  // namespace cw
