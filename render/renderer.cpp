#include "render/renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <utility>

#include "core/error.h"
#include "render/context.h"
#include "render/gl_common.h"
#include "render/shader_program.h"

namespace cw {

namespace {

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

// Rows padded to 4 floats (RGBA32F texels: llvmpipe fetches them several times faster than RGB32F).
std::vector<float> to_float4_rows(const Eigen::MatrixXd& M) {
  std::vector<float> out(static_cast<size_t>(M.rows() * 4), 0.0f);
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    for (int c = 0; c < 3; ++c) out[static_cast<size_t>(i * 4 + c)] = static_cast<float>(M(i, c));
  return out;
}

std::vector<float> to_float_rows(const Eigen::MatrixXd& M) {
  std::vector<float> out(static_cast<size_t>(M.rows() * 3));
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    for (int c = 0; c < 3; ++c) out[static_cast<size_t>(i * 3 + c)] = static_cast<float>(M(i, c));
  return out;
}

// Unique undirected edges of polygons, as (a, b) with a < b.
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

// A new array buffer and a VAO reading it as one ivec2 attribute at location 0, advancing per vertex
// (divisor 0) or per instance (divisor 1): the spans of the deform and normals passes, edge lists.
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

// Every directed triangle edge has its opposite: a closed, consistently oriented surface.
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

// The triangles incident to each vertex v as fans of its neighbours: a run q0 q1 ... qm stands for
// the triangles (v, q_k, q_k+1) in winding order; runs are separated by -1. A closed manifold vertex
// of valence m is one run of m + 1 entries (q0 repeated at the end), so the normals pass fetches each
// neighbour once instead of twice. Open and non-manifold vertices get several runs; every triangle
// appears exactly once. spans: (offset, count) per vertex into corners.
struct TriangleFans {
  std::vector<GLint> spans, corners;
};

TriangleFans triangle_fans(const Eigen::MatrixXi& T, int nv) {
  using Pair = std::pair<int, int>;  // (b, c) of a triangle (v, b, c)
  // Incident pairs per vertex (CSR).
  std::vector<size_t> start(static_cast<size_t>(nv) + 1, 0);
  for (Eigen::Index t = 0; t < T.rows(); ++t)
    for (int c = 0; c < 3; ++c) ++start[static_cast<size_t>(T(t, c)) + 1];
  for (size_t v = 0; v < static_cast<size_t>(nv); ++v) start[v + 1] += start[v];
  std::vector<Pair> pairs(start.back());
  std::vector<size_t> fill(start.begin(), start.end() - 1);
  for (Eigen::Index t = 0; t < T.rows(); ++t)
    for (int c = 0; c < 3; ++c) pairs[fill[static_cast<size_t>(T(t, c))]++] = {T(t, (c + 1) % 3), T(t, (c + 2) % 3)};

  TriangleFans fans;
  fans.spans.resize(static_cast<size_t>(nv) * 2);
  fans.corners.reserve(pairs.size() + static_cast<size_t>(nv));
  std::vector<char> used;
  std::vector<int> ends;  // every pair's c, sorted: b is a fan start when it is nobody's c
  for (size_t v = 0; v < static_cast<size_t>(nv); ++v) {
    Pair* first = pairs.data() + start[v];
    Pair* last = pairs.data() + start[v + 1];
    std::sort(first, last);  // by b: the pair continuing a fan at c is found by binary search
    used.assign(static_cast<size_t>(last - first), 0);
    ends.clear();
    for (const Pair* p = first; p != last; ++p) ends.push_back(p->second);
    std::sort(ends.begin(), ends.end());
    const size_t offset = fans.corners.size();
    // Pass 0 starts the fans that begin at a boundary edge, so an open fan is one run; pass 1 the
    // closed ones (and whatever a non-manifold vertex has left).
    for (int pass = 0; pass < 2; ++pass)
      for (Pair* s = first; s != last; ++s) {
        if (used[static_cast<size_t>(s - first)]) continue;
        if (pass == 0 && std::binary_search(ends.begin(), ends.end(), s->first)) continue;
        if (fans.corners.size() > offset) fans.corners.push_back(-1);
        fans.corners.push_back(s->first);
        for (Pair* cur = s; cur;) {
          used[static_cast<size_t>(cur - first)] = 1;
          const int c = cur->second;
          fans.corners.push_back(c);
          Pair* next = std::lower_bound(first, last, Pair{c, std::numeric_limits<int>::min()});
          while (next != last && next->first == c && used[static_cast<size_t>(next - first)]) ++next;
          cur = next != last && next->first == c ? next : nullptr;
        }
      }
    fans.spans[v * 2] = static_cast<GLint>(offset);
    fans.spans[v * 2 + 1] = static_cast<GLint>(fans.corners.size() - offset);
  }
  return fans;
}

void set_mat4(int location, const glm::mat4& m) { glUniformMatrix4fv(location, 1, GL_FALSE, &m[0][0]); }
void set_vec3(int location, const glm::vec3& v) { glUniform3f(location, v.x, v.y, v.z); }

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

}  // namespace

struct Renderer::Impl {
  RenderStyle style;

  ShaderProgram deform{"deform.vert", "", {"tf_position", "tf_heat"}};
  ShaderProgram normals{"normals.vert", "", {"tf_normal"}};
  ShaderProgram mesh{"mesh.vert", "mesh.frag"};
  ShaderProgram mesh_heatmap{"mesh.vert", "mesh.frag", {}, {"HEATMAP"}};
  ShaderProgram background{"background.vert", "background.frag"};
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

  // ---- heatmap ----
  int heat_column = -1;
  bool heat_custom = false;
  double heat_lo = 0.0, heat_hi = 1.0;

  // ---- cage ----
  int cage_vertices = 0;
  TextureBuffer cage_points;
  EdgeList cage_edges;
  GLuint handle_vao = 0, handle_state_buffer = 0;
  std::vector<int> selected;
  int hovered = -1;
  bool handle_state_dirty = true;

  // ---- offscreen target ----
  GLuint msaa_fbo = 0, msaa_color = 0, msaa_depth = 0, resolve_fbo = 0, resolve_color = 0;
  int target_width = 0, target_height = 0, target_samples = 0;
  int offscreen_samples = 4;
  bool multisample = true;  // GL_MULTISAMPLE while drawing (set_multisample)
  bool mesh_closed = false;

  PassTimer timer;
  PassTimes pass_times;

  Impl() {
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
    gl::check_error("creating renderer resources");
  }

  ~Impl() {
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

  void select_heat_source(bool custom) {
    glBindVertexArray(draw_vao);
    glBindBuffer(GL_ARRAY_BUFFER, custom ? heat_custom_buffer : heat_feedback_buffer);
    glVertexAttribPointer(2, 1, GL_FLOAT, GL_FALSE, 0, nullptr);
    glBindVertexArray(0);
    heat_custom = custom;
  }

  void check_texture_buffer_size(std::size_t texels, const char* what) const {
    if (texels > static_cast<std::size_t>(max_texture_buffer))
      throw Error("GPU", std::string(what) + " needs " + std::to_string(texels) +
                             " texels, over this GPU's texture buffer limit of " + std::to_string(max_texture_buffer) +
                             (std::string(what) == "dense weight matrix" ? " (use sparse top-K weights)" : ""));
  }

  // Sparse W as RGBA32F texels of two (control index, weight) pairs each: one fetch per two weights.
  // A row with an odd count is padded with (0, 0), which adds nothing. Spans count texels.
  void upload_sparse(const SparseRowMatrix& S) {
    std::vector<GLint> spans(static_cast<size_t>(S.rows()) * 2);
    std::vector<float> data;
    data.reserve(static_cast<size_t>(S.nonZeros()) * 2 + static_cast<size_t>(S.rows()) * 2);
    for (Eigen::Index i = 0; i < S.rows(); ++i) {
      spans[static_cast<size_t>(i) * 2] = static_cast<GLint>(data.size() / 4);
      for (SparseRowMatrix::InnerIterator it(S, i); it; ++it) {
        data.push_back(static_cast<float>(it.col()));  // exact below 2^24 controls (checked)
        data.push_back(static_cast<float>(it.value()));
      }
      if (data.size() % 4 != 0) data.insert(data.end(), {0.0f, 0.0f});
      spans[static_cast<size_t>(i) * 2 + 1] = static_cast<GLint>(data.size() / 4) - spans[static_cast<size_t>(i) * 2];
    }
    check_texture_buffer_size(data.size() / 4, "sparse weight matrix");
    glBindBuffer(GL_ARRAY_BUFFER, span_buffer);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(spans.size() * sizeof(GLint)), spans.data(), GL_STATIC_DRAW);
    pairs.upload(data.data(), data.size() * sizeof(float), GL_STATIC_DRAW);
    dense_weights.upload(nullptr, 0, GL_STATIC_DRAW);
    dense = false;
    weights_changed(&S);
    weight_bytes = spans.size() * sizeof(GLint) + data.size() * sizeof(float);
  }

  void upload_dense(const Eigen::MatrixXd& D) {
    const std::size_t texels = static_cast<std::size_t>(D.rows()) * static_cast<std::size_t>(D.cols());
    check_texture_buffer_size(texels, "dense weight matrix");
    std::vector<float> data(texels);
    for (Eigen::Index i = 0; i < D.rows(); ++i)
      for (Eigen::Index j = 0; j < D.cols(); ++j)
        data[static_cast<size_t>(i * D.cols() + j)] = static_cast<float>(D(i, j));
    dense_weights.upload(data.data(), data.size() * sizeof(float), GL_STATIC_DRAW);
    pairs.upload(nullptr, 0, GL_STATIC_DRAW);
    dense = true;
    weights_changed(nullptr);
    weight_bytes = data.size() * sizeof(float);
  }

  void bind_identity() {
    SparseRowMatrix I(num_vertices, num_vertices);
    I.setIdentity();
    upload_sparse(I);
    num_controls = num_vertices;
    identity_bound = true;
  }

  void invalidate_deformation() {
    full_update = true;
    deformation_dirty = true;
  }

  // A new W (sparse S, or dense: null): offsets no longer apply, every vertex is redone, and the
  // columns of a sparse W are indexed for partial updates (dense W has none).
  void weights_changed(const SparseRowMatrix* S) {
    has_offsets = false;
    invalidate_deformation();
    control_start.clear();
    control_vertices.clear();
    if (!S) return;
    control_start.assign(static_cast<size_t>(S->cols()) + 1, 0);
    for (int k = 0; k < S->outerSize(); ++k)
      for (SparseRowMatrix::InnerIterator it(*S, k); it; ++it) ++control_start[static_cast<size_t>(it.col()) + 1];
    for (size_t j = 1; j < control_start.size(); ++j) control_start[j] += control_start[j - 1];
    control_vertices.resize(static_cast<size_t>(control_start.back()));
    std::vector<int> fill(control_start.begin(), control_start.end() - 1);
    for (int k = 0; k < S->outerSize(); ++k)
      for (SparseRowMatrix::InnerIterator it(*S, k); it; ++it)
        control_vertices[static_cast<size_t>(fill[static_cast<size_t>(it.col())]++)] = static_cast<int>(it.row());
  }

  void upload_controls(const Eigen::MatrixXd& C) {
    std::vector<float> data = to_float4_rows(C);
    // Software rasterisers only: there the vertex work runs on this thread and dominates a drag
    // frame; a GPU does the full pass in a fraction of what many small draws would cost.
    if (software_rasterizer && !full_update && !control_start.empty() && data.size() == uploaded_controls.size()) {
      for (size_t j = 0; j + 1 < control_start.size() && !full_update; ++j) {
        if (std::equal(data.begin() + 4 * j, data.begin() + 4 * j + 4, uploaded_controls.begin() + 4 * j)) continue;
        for (int k = control_start[j]; k < control_start[j + 1]; ++k) {
          const int v = control_vertices[static_cast<size_t>(k)];
          if (!changed_mark[static_cast<size_t>(v)]) changed_mark[static_cast<size_t>(v)] = 1, changed.push_back(v);
        }
        if (changed.size() > static_cast<size_t>(num_vertices) / 3) full_update = true;  // cheaper in one pass
      }
    } else {
      full_update = true;
    }
    controls.upload(data.data(), data.size() * sizeof(float), GL_STREAM_DRAW);
    uploaded_controls = std::move(data);
    deformation_dirty = true;
  }

  // Sorted vertex ids -> (first, count) runs; gaps up to kGap are filled in (a few extra vertices
  // cost less than another draw call).
  static std::vector<std::pair<int, int>> runs_of(const std::vector<int>& sorted) {
    constexpr int kGap = 48;
    std::vector<std::pair<int, int>> runs;
    for (int v : sorted) {
      if (!runs.empty() && v - (runs.back().first + runs.back().second) <= kGap)
        runs.back().second = v - runs.back().first + 1;
      else
        runs.push_back({v, 1});
    }
    return runs;
  }

  // One transform-feedback draw per run, outputs written into the same ranges of the buffers.
  static void draw_runs(const std::vector<std::pair<int, int>>& runs, GLuint out0, GLsizeiptr stride0, GLuint out1,
                        GLsizeiptr stride1) {
    for (const auto& [first, count] : runs) {
      glBindBufferRange(GL_TRANSFORM_FEEDBACK_BUFFER, 0, out0, first * stride0, count * stride0);
      if (out1) glBindBufferRange(GL_TRANSFORM_FEEDBACK_BUFFER, 1, out1, first * stride1, count * stride1);
      glBeginTransformFeedback(GL_POINTS);
      glDrawArrays(GL_POINTS, first, count);
      glEndTransformFeedback();
    }
  }

  void update_deformation() {
    if (!deformation_dirty || num_vertices == 0) return;
    // Partial: the changed vertices, then the normals of those and of their neighbours.
    std::vector<std::pair<int, int>> deform_runs, normal_runs;
    if (!full_update) {
      std::vector<int> normal_vertices = changed;
      for (int v : changed)
        for (int k = fan_spans[2 * static_cast<size_t>(v)], e = k + fan_spans[2 * static_cast<size_t>(v) + 1]; k < e; ++k) {
          const int q = fan_corners[static_cast<size_t>(k)];
          if (q >= 0 && !changed_mark[static_cast<size_t>(q)]) changed_mark[static_cast<size_t>(q)] = 2, normal_vertices.push_back(q);
        }
      for (int v : normal_vertices) changed_mark[static_cast<size_t>(v)] = 0;
      std::sort(changed.begin(), changed.end());
      std::sort(normal_vertices.begin(), normal_vertices.end());
      deform_runs = runs_of(changed);
      normal_runs = runs_of(normal_vertices);
    } else {
      for (int v : changed) changed_mark[static_cast<size_t>(v)] = 0;
    }
    changed.clear();
    GLint previous_draw_fbo = 0;
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &previous_draw_fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, feedback_fbo);
    glEnable(GL_RASTERIZER_DISCARD);
    glBindTransformFeedback(GL_TRANSFORM_FEEDBACK, transform_feedback);
    timer.start();

    deform.use();
    glUniform1i(deform.uniform("u_dense"), dense ? 1 : 0);
    glUniform1i(deform.uniform("u_num_controls"), num_controls);
    glUniform1i(deform.uniform("u_heat_column"), heat_custom ? -1 : heat_column);
    controls.bind(0);
    pairs.bind(1);
    dense_weights.bind(2);
    glUniform1i(deform.uniform("u_controls"), 0);
    glUniform1i(deform.uniform("u_pairs"), 1);
    glUniform1i(deform.uniform("u_dense_w"), 2);
    offsets.bind(3);
    glUniform1i(deform.uniform("u_offsets"), 3);
    glUniform1i(deform.uniform("u_has_offsets"), has_offsets ? 1 : 0);
    glBindVertexArray(deform_vao);
    if (full_update) deform_runs = {{0, num_vertices}};
    draw_runs(deform_runs, position_buffer, 4 * sizeof(float), heat_feedback_buffer, sizeof(float));
    timer.mark(pass_times.deform_ms);

    normals.use();
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_BUFFER, positions_view);
    ring.bind(1);
    glUniform1i(normals.uniform("u_positions"), 0);
    glUniform1i(normals.uniform("u_ring"), 1);
    glBindVertexArray(normals_vao);
    glBindBufferBase(GL_TRANSFORM_FEEDBACK_BUFFER, 1, 0);
    if (full_update) normal_runs = {{0, num_vertices}};
    draw_runs(normal_runs, normal_buffer, 4 * sizeof(float), 0, 0);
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

  std::vector<float> read_buffer(GLuint buffer, std::size_t floats) {
    std::vector<float> out(floats);
    if (floats == 0) return out;
    glBindBuffer(GL_ARRAY_BUFFER, buffer);
    glGetBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(floats * sizeof(float)), out.data());
    gl::check_error("reading back a GPU buffer");
    return out;
  }

  // A per-vertex vec3 transform-feedback output (positions or normals), after deforming if needed.
  std::vector<float> read_heat() {
    update_deformation();
    return read_buffer(heat_feedback_buffer, static_cast<size_t>(num_vertices));
  }

  Eigen::MatrixXf read_back_vec3(GLuint buffer) {
    update_deformation();
    const std::vector<float> data = read_buffer(buffer, static_cast<size_t>(num_vertices) * 4);
    return Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>>(data.data(), num_vertices, 4)
        .leftCols<3>();
  }

  void update_handle_states() {
    if (!handle_state_dirty) return;
    std::vector<float> state(static_cast<size_t>(cage_vertices), 0.0f);
    for (int i : selected)
      if (i >= 0 && i < cage_vertices) state[static_cast<size_t>(i)] = 1.0f;
    if (hovered >= 0 && hovered < cage_vertices) state[static_cast<size_t>(hovered)] = 2.0f;
    glBindBuffer(GL_ARRAY_BUFFER, handle_state_buffer);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(std::max<size_t>(state.size(), 1) * sizeof(float)),
                 state.empty() ? nullptr : state.data(), GL_DYNAMIC_DRAW);
    handle_state_dirty = false;
  }

  void release_target() {
    if (msaa_fbo) glDeleteFramebuffers(1, &msaa_fbo);
    if (resolve_fbo) glDeleteFramebuffers(1, &resolve_fbo);
    GLuint rbs[] = {msaa_color, msaa_depth, resolve_color};
    for (GLuint rb : rbs)
      if (rb) glDeleteRenderbuffers(1, &rb);
    msaa_fbo = resolve_fbo = msaa_color = msaa_depth = resolve_color = 0;
    target_width = target_height = target_samples = 0;
  }

  void ensure_target(int width, int height) {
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

  void draw_lines(const EdgeList& edges, GLuint points_texture, const glm::mat4& view_projection, int width,
                  int height, float line_width, const glm::vec4& color, float depth_bias) {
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

  void draw_handles(const glm::mat4& view_projection, int width, int height, float alpha) {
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

  void draw(const Camera& camera, int width, int height) { draw(camera, 0, 0, width, height, false); }
  // Into the sub-rectangle (x, y, width, height) of the bound framebuffer (GL pixels, origin bottom-left);
  // `scissored` keeps the clear and every draw inside it (side-by-side views).
  void draw(const Camera& camera, int x, int y, int width, int height, bool scissored) {
    if (multisample) glEnable(GL_MULTISAMPLE);
    else glDisable(GL_MULTISAMPLE);
    pass_times = PassTimes{};
    update_deformation();
    update_handle_states();
    const float aspect = static_cast<float>(width) / static_cast<float>(std::max(height, 1));
    const glm::mat4 view = camera.view_matrix();
    const glm::mat4 projection = camera.projection_matrix(aspect);
    const glm::mat4 view_projection = projection * view;
    const float scale = style.pixel_scale;

    timer.start();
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
    timer.mark(pass_times.clear_ms);

    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    if (style.show_mesh && num_vertices > 0 && num_triangle_indices > 0) {
      // Closed meshes: back faces are hidden unless the deformation folds the surface, so culling
      // them halves the triangles the rasteriser sets up (llvmpipe is setup-bound on big meshes).
      if (style.cull_closed_back_faces && mesh_closed) glEnable(GL_CULL_FACE);
      const bool heat_on = style.show_heatmap && (heat_custom || heat_column >= 0);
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
      glDrawElements(GL_TRIANGLES, num_triangle_indices, GL_UNSIGNED_INT, nullptr);
      glDisable(GL_CULL_FACE);
    }
    timer.mark(pass_times.mesh_ms);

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

    timer.mark(pass_times.overlays_ms);
    glDepthMask(GL_TRUE);
    glDepthFunc(GL_LESS);
    glDisable(GL_BLEND);
    glEnable(GL_MULTISAMPLE);  // GL's default, for whatever draws next (ImGui)
    glBindVertexArray(0);
    glUseProgram(0);
    gl::check_error("drawing");
  }
};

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

  // Element buffer.
  std::vector<GLuint> indices(static_cast<size_t>(T.rows()) * 3);
  for (Eigen::Index t = 0; t < T.rows(); ++t)
    for (int c = 0; c < 3; ++c) indices[static_cast<size_t>(t * 3 + c)] = static_cast<GLuint>(T(t, c));
  glBindVertexArray(r.draw_vao);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(std::max<size_t>(indices.size(), 1) * sizeof(GLuint)),
               indices.empty() ? nullptr : indices.data(), GL_STATIC_DRAW);
  glBindVertexArray(0);
  r.num_triangle_indices = static_cast<GLsizei>(indices.size());

  // Incident triangles as fans of neighbours for the normals pass.
  const TriangleFans fans = triangle_fans(T, nv);
  r.check_texture_buffer_size(fans.corners.size(), "mesh triangle fans");
  glBindBuffer(GL_ARRAY_BUFFER, r.ring_span_buffer);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(fans.spans.size() * sizeof(GLint)), fans.spans.data(),
               GL_STATIC_DRAW);
  r.ring.upload(fans.corners.data(), fans.corners.size() * sizeof(GLint), GL_STATIC_DRAW);
  r.fan_spans = fans.spans;
  r.fan_corners = fans.corners;
  r.changed.clear();
  r.changed_mark.assign(static_cast<size_t>(nv), 0);

  // Transform-feedback outputs.
  for (GLuint b : {r.position_buffer, r.normal_buffer}) {
    glBindBuffer(GL_ARRAY_BUFFER, b);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(static_cast<size_t>(nv) * 4 * sizeof(float)), nullptr,
                 GL_DYNAMIC_COPY);
  }
  for (GLuint b : {r.heat_feedback_buffer, r.heat_custom_buffer}) {
    glBindBuffer(GL_ARRAY_BUFFER, b);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(static_cast<size_t>(nv) * sizeof(float)), nullptr,
                 GL_DYNAMIC_COPY);
  }
  r.mesh_edges.upload(polygon_edges(mesh.F));
  r.mesh_closed = is_closed(T);

  r.num_vertices = nv;
  const Eigen::Vector3d lo = bbox_min(mesh.V), hi = bbox_max(mesh.V);
  r.rest_min = glm::vec3(lo.x(), lo.y(), lo.z());
  r.rest_max = glm::vec3(hi.x(), hi.y(), hi.z());
  r.heat_column = -1;
  r.select_heat_source(false);
  r.style.show_heatmap = false;
  r.bind_identity();
  r.upload_controls(mesh.V);
  gl::check_error("uploading the mesh");
}

int Renderer::num_vertices() const { return impl_->num_vertices; }

void Renderer::set_weights(const WeightMatrix& W) {
  auto& r = *impl_;
  if (W.rows() != r.num_vertices)
    throw Error("weights", "weight matrix has " + std::to_string(W.rows()) + " rows but the mesh has " +
                               std::to_string(r.num_vertices) + " vertices");
  if (W.cols() <= 0) throw Error("weights", "weight matrix has no columns");
  if (W.cols() >= (1 << 24)) throw Error("weights", "too many controls for the GPU path (limit 16777215)");
  r.check_texture_buffer_size(static_cast<size_t>(W.cols()), "control matrix");
  if (W.is_sparse())
    r.upload_sparse(W.sparse());
  else
    r.upload_dense(W.dense());
  r.num_controls = static_cast<int>(W.cols());
  r.identity_bound = false;
  r.upload_controls(Eigen::MatrixXd::Zero(W.cols(), 3));
  if (r.heat_column >= r.num_controls) r.heat_column = -1;
  if (!r.heat_custom && r.heat_column >= 0) set_heatmap_column(r.heat_column);
  gl::check_error("uploading the weight matrix");
}

void Renderer::set_controls(const Eigen::MatrixXd& C) {
  auto& r = *impl_;
  if (C.rows() != r.num_controls || C.cols() != 3)
    throw Error("controls", "control matrix is " + std::to_string(C.rows()) + "x" + std::to_string(C.cols()) +
                                ", expected " + std::to_string(r.num_controls) + "x3");
  r.upload_controls(C);
}

void Renderer::set_vertex_offsets(const Eigen::MatrixXd& O) {
  auto& r = *impl_;
  if (O.size() == 0) {
    r.has_offsets = false;
    r.invalidate_deformation();
    return;
  }
  if (O.rows() != r.num_vertices || O.cols() != 3)
    throw Error("offsets", "vertex offsets are " + std::to_string(O.rows()) + "x" + std::to_string(O.cols()) +
                               ", expected " + std::to_string(r.num_vertices) + "x3");
  if (!O.allFinite()) throw Error("offsets", "vertex offsets are not all finite");
  const std::vector<float> data = to_float4_rows(O);
  r.offsets.upload(data.data(), data.size() * sizeof(float), GL_STREAM_DRAW);
  r.has_offsets = true;
  r.invalidate_deformation();
}

void Renderer::set_deformed_positions(const Eigen::MatrixXd& V) {
  auto& r = *impl_;
  if (V.rows() != r.num_vertices || V.cols() != 3)
    throw Error("positions", "deformed positions are " + std::to_string(V.rows()) + "x" + std::to_string(V.cols()) +
                                 ", expected " + std::to_string(r.num_vertices) + "x3");
  if (!r.identity_bound) r.bind_identity();
  r.has_offsets = false;
  r.upload_controls(V);
}

void Renderer::set_multisample(bool on) { impl_->multisample = on; }

void Renderer::set_offscreen_samples(int samples) {
  impl_->offscreen_samples = std::clamp(samples, 0, 16);
}

void Renderer::set_pass_timing(bool on) { impl_->timer.on = on; }

const PassTimes& Renderer::last_pass_times() const { return impl_->pass_times; }

bool Renderer::mesh_is_closed() const { return impl_->mesh_closed; }

bool Renderer::software_rasterizer() const { return impl_->software_rasterizer; }

std::size_t Renderer::weight_gpu_bytes() const { return impl_->weight_bytes; }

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
  r.hovered = -1;
  r.handle_state_dirty = true;
}

void Renderer::set_selected_handles(const std::vector<int>& indices) {
  impl_->selected = indices;
  impl_->handle_state_dirty = true;
}

void Renderer::set_hovered_handle(int index) {
  if (impl_->hovered == index) return;
  impl_->hovered = index;
  impl_->handle_state_dirty = true;
}

void Renderer::set_heatmap_column(int column) {
  auto& r = *impl_;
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
