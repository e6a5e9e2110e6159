// Partial updates (software rasterisers): which vertices a control upload reaches through a sparse
// W's columns, the runs of vertices the deform and normals passes then redo, and the pass over runs.
#include <algorithm>
#include <cstdint>
#include <utility>

#include "render/gl_common.h"
#include "render/renderer_internal.h"

namespace cw {

void Renderer::Impl::invalidate_deformation() {
  full_update = true;
  deformation_dirty = true;
}

// The columns of a sparse W indexed for partial updates (dense W: null, has none).
void Renderer::Impl::index_control_columns(const SparseRowMatrix* S) {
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

// A new mesh: the CPU copy of its fans (normals to redo around a changed vertex), nothing changed yet.
void Renderer::Impl::reset_partial_updates(const TriangleFans& fans, int nv) {
  fan_spans = fans.spans;
  fan_corners = fans.corners;
  changed.clear();
  changed_mark.assign(static_cast<size_t>(nv), 0);
}

// Before C is uploaded: marks the vertices whose rows use a control that moved, or falls back to a
// full update.
void Renderer::Impl::mark_changed_controls(const std::vector<float>& data) {
  // Software rasterisers only: there the vertex work runs on this thread and dominates a drag
  // frame; a GPU does the full pass in a fraction of what many small draws would cost.
  if (software_rasterizer && !full_update && !control_start.empty() && data.size() == uploaded_controls.size()) {
    for (size_t j = 0; j + 1 < control_start.size() && !full_update; ++j) {
      if (std::equal(data.begin() + 4 * j, data.begin() + 4 * j + 4, uploaded_controls.begin() + 4 * j)) continue;
      moved_controls.push_back(static_cast<int>(j));
      for (int k = control_start[j]; k < control_start[j + 1]; ++k) {
        const int v = control_vertices[static_cast<size_t>(k)];
        if (!changed_mark[static_cast<size_t>(v)]) changed_mark[static_cast<size_t>(v)] = 1, changed.push_back(v);
      }
      if (changed.size() > static_cast<size_t>(num_vertices) / 3) full_update = true;  // cheaper in one pass
    }
  } else {
    full_update = true;
  }
}

// The runs to redo: the changed vertices, then the normals of those and of their neighbours (left
// empty on a full update). Clears the marks.
void Renderer::Impl::plan_partial_update(Runs& deform_runs, Runs& normal_runs) {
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
}

// Sorted vertex ids -> (first, count) runs; gaps up to kGap are filled in (a few extra vertices
// cost less than another draw call).
Renderer::Impl::Runs Renderer::Impl::runs_of(const std::vector<int>& sorted) {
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
void Renderer::Impl::draw_runs(const Runs& runs, GLuint out0, GLsizeiptr stride0, GLuint out1, GLsizeiptr stride1) {
  for (const auto& [first, count] : runs) {
    glBindBufferRange(GL_TRANSFORM_FEEDBACK_BUFFER, 0, out0, first * stride0, count * stride0);
    if (out1) glBindBufferRange(GL_TRANSFORM_FEEDBACK_BUFFER, 1, out1, first * stride1, count * stride1);
    glBeginTransformFeedback(GL_POINTS);
    glDrawArrays(GL_POINTS, first, count);
    glEndTransformFeedback();
  }
}

}  // namespace cw
