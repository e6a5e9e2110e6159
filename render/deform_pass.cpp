// The deform pass: uploads of W (sparse pairs or dense rows, once per bind), C (per frame) and the
// offsets O, and the transform-feedback pass that writes W * C (+ O) and the heat column per vertex.
#include <algorithm>
#include <cstdint>
#include <string>
#include <utility>

#include "core/base/error.h"
#include "render/gl_common.h"
#include "render/renderer_internal.h"

namespace cw {

namespace {

// Rows padded to 4 floats (RGBA32F texels: llvmpipe fetches them several times faster than RGB32F).
std::vector<float> to_float4_rows(const Eigen::MatrixXd& M) {
  std::vector<float> out(static_cast<size_t>(M.rows() * 4), 0.0f);
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    for (int c = 0; c < 3; ++c) out[static_cast<size_t>(i * 4 + c)] = static_cast<float>(M(i, c));
  return out;
}

}  // namespace

// ---- W ---------------------------------------------------------------------------------------------

// Sparse W as RGBA32F texels of two (control index, weight) pairs each: one fetch per two weights.
// A row with an odd count is padded with (0, 0), which adds nothing. Spans count texels. The pairs go
// up in slices of rows, so the only full-size copy is the GL buffer's (1.46M rows of top-16: 187 MB).
void Renderer::Impl::upload_sparse(const SparseRowMatrix& S) {
  std::vector<GLint> spans(static_cast<size_t>(S.rows()) * 2);
  std::size_t texels = 0;
  for (Eigen::Index i = 0; i < S.rows(); ++i) {
    spans[static_cast<size_t>(i) * 2] = static_cast<GLint>(texels);
    const std::size_t row_texels = (static_cast<std::size_t>(S.outerIndexPtr()[i + 1] - S.outerIndexPtr()[i]) + 1) / 2;
    spans[static_cast<size_t>(i) * 2 + 1] = static_cast<GLint>(row_texels);
    texels += row_texels;
  }
  check_texture_buffer_size(texels, "sparse weight matrix");
  glBindBuffer(GL_ARRAY_BUFFER, span_buffer);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(spans.size() * sizeof(GLint)), spans.data(), GL_STATIC_DRAW);
  pairs.upload(nullptr, texels * 4 * sizeof(float), GL_STATIC_DRAW);
  constexpr std::size_t kSliceTexels = 1 << 16;  // 1 MiB of pairs per glBufferSubData
  std::vector<float> slice;
  slice.reserve(4 * kSliceTexels + 64);
  std::size_t slice_start = 0;  // texel offset of slice[0]
  const auto flush = [&] {
    if (slice.empty()) return;
    glBufferSubData(GL_TEXTURE_BUFFER, static_cast<GLintptr>(slice_start * 4 * sizeof(float)),
                    static_cast<GLsizeiptr>(slice.size() * sizeof(float)), slice.data());
    slice_start += slice.size() / 4;
    slice.clear();
  };
  for (Eigen::Index i = 0; i < S.rows(); ++i) {
    for (SparseRowMatrix::InnerIterator it(S, i); it; ++it) {
      slice.push_back(static_cast<float>(it.col()));  // exact below 2^24 controls (checked)
      slice.push_back(static_cast<float>(it.value()));
    }
    if (slice.size() % 4 != 0) slice.insert(slice.end(), {0.0f, 0.0f});
    if (slice.size() >= 4 * kSliceTexels) flush();
  }
  flush();
  dense_weights.upload(nullptr, 0, GL_STATIC_DRAW);
  dense = false;
  weights_changed(&S);
  weight_bytes = spans.size() * sizeof(GLint) + texels * 4 * sizeof(float);
}

void Renderer::Impl::upload_dense(const Eigen::Map<const Eigen::MatrixXf>& D) {
  const std::size_t texels = static_cast<std::size_t>(D.rows()) * static_cast<std::size_t>(D.cols());
  check_texture_buffer_size(texels, "dense weight matrix");
  // The shader reads W row-major: one transposed copy, then the GL buffer owns it.
  {
    std::vector<float> data(texels);
    Eigen::Map<Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(data.data(), D.rows(), D.cols()) = D;
    dense_weights.upload(data.data(), data.size() * sizeof(float), GL_STATIC_DRAW);
  }
  pairs.upload(nullptr, 0, GL_STATIC_DRAW);
  dense = true;
  weights_changed(nullptr);
  weight_bytes = texels * sizeof(float);
}

void Renderer::Impl::bind_identity() {
  SparseRowMatrix I(num_vertices, num_vertices);
  I.setIdentity();
  upload_sparse(I);
  num_controls = num_vertices;
  identity_bound = true;
}

// A new W (sparse S, or dense: null): offsets no longer apply, every vertex is redone, and the
// columns of a sparse W are indexed for partial updates (dense W has none).
void Renderer::Impl::weights_changed(const SparseRowMatrix* S) {
  has_offsets = false;
  invalidate_deformation();
  index_control_columns(S);  // partial_updates.cpp
}

// ---- C ---------------------------------------------------------------------------------------------

void Renderer::Impl::upload_controls(const Eigen::MatrixXd& C) {
  std::vector<float> data = to_float4_rows(C);
  mark_changed_controls(data);  // partial_updates.cpp
  controls.upload(data.data(), data.size() * sizeof(float), GL_STREAM_DRAW);
  uploaded_controls = std::move(data);
  deformation_dirty = true;
}

// ---- the pass --------------------------------------------------------------------------------------

// Transform-feedback outputs: positions, normals (vec4 per vertex), heat column and custom heat values.
void Renderer::Impl::allocate_feedback_outputs(int nv) {
  for (GLuint b : {position_buffer, normal_buffer}) {
    glBindBuffer(GL_ARRAY_BUFFER, b);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(static_cast<size_t>(nv) * 4 * sizeof(float)), nullptr,
                 GL_DYNAMIC_COPY);
  }
  for (GLuint b : {heat_feedback_buffer, heat_custom_buffer}) {
    glBindBuffer(GL_ARRAY_BUFFER, b);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(static_cast<size_t>(nv) * sizeof(float)), nullptr,
                 GL_DYNAMIC_COPY);
  }
}

// W * C (+ O) into position_buffer and W's heat column into heat_feedback_buffer, over `deform_runs`
// (every vertex on a full update). Inside the transform-feedback state update_deformation sets up.
void Renderer::Impl::run_deform_pass(Runs& deform_runs) {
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
}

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
    r.upload_dense(W.dense_float());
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

std::size_t Renderer::weight_gpu_bytes() const { return impl_->weight_bytes; }

}  // namespace cw
