// The normals pass: each vertex's incident triangles as fans of neighbours (built once per mesh) and
// the transform-feedback pass that writes the smooth area-weighted normals of the deformed surface.
#include <algorithm>
#include <limits>
#include <utility>

#include "render/gl_common.h"
#include "render/renderer_internal.h"

namespace cw {

namespace render_detail {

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

}  // namespace render_detail

// Fans to the GPU: (offset, count) per vertex as the a_ring_span attribute, corners as a texture buffer.
void Renderer::Impl::upload_fans(const TriangleFans& fans) {
  check_texture_buffer_size(fans.corners.size(), "mesh triangle fans");
  glBindBuffer(GL_ARRAY_BUFFER, ring_span_buffer);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(fans.spans.size() * sizeof(GLint)), fans.spans.data(),
               GL_STATIC_DRAW);
  ring.upload(fans.corners.data(), fans.corners.size() * sizeof(GLint), GL_STATIC_DRAW);
}

// Normals of the deformed positions (read through positions_view) into normal_buffer, over
// `normal_runs` (every vertex on a full update). Runs right after run_deform_pass.
void Renderer::Impl::run_normals_pass(Runs& normal_runs) {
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
}

}  // namespace cw
