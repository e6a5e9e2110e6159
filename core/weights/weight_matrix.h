#pragma once
// The weight matrix W: the one currency between deformers, the CPU deformer, the GPU skinning shader
// and export. Rows = mesh vertices, columns = controls (cage vertices, lattice points, Green face
// terms, ...). Deformed positions = W * C, with C (#controls x 3) built from the posed handles.
// W is stored dense or sparse (row-major); top_k() keeps the K largest-magnitude weights per row.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <cstddef>
#include <functional>
#include <vector>

namespace cw {

using SparseRowMatrix = Eigen::SparseMatrix<double, Eigen::RowMajor>;

class WeightMatrix {
 public:
  WeightMatrix() = default;
  WeightMatrix(const WeightMatrix&) = default;
  WeightMatrix& operator=(const WeightMatrix&) = default;
  // Moves hand the sparse arrays over (Eigen 3.4's SparseMatrix has no move: it would copy them).
  WeightMatrix(WeightMatrix&& other) noexcept { *this = std::move(other); }
  WeightMatrix& operator=(WeightMatrix&& other) noexcept;
  static WeightMatrix from_dense(Eigen::MatrixXd W);
  // Dense W written by the caller in row blocks: fill(begin, end, W) writes rows [begin, end) of every
  // column of the column-major rows x cols W (leading dimension `rows`). Blocks run on `threads`
  // threads (0 = all hardware threads) and each block's float copy and row sums are taken while it is
  // still in cache, so W is written once and never re-read. fill must not throw. Same matrix as
  // from_dense of the filled W, bit for bit.
  using DenseRowFill = std::function<void(Eigen::Index begin, Eigen::Index end, double* W)>;
  static WeightMatrix from_dense_rows(Eigen::Index rows, Eigen::Index cols, const DenseRowFill& fill,
                                      int threads = 0);
  static WeightMatrix from_sparse(SparseRowMatrix W);
  // Dense W kept in single precision only, without the double matrix (the editor's W: a quarter of
  // the memory of from_dense). block(begin, end) returns rows [begin, end) in double; they are rounded
  // to float and their row sums taken in double, so apply() equals that of from_dense of the whole
  // matrix. Blocks of `block_rows` rows run on `threads` threads (0 = all) with progress and cancel
  // as in parallel_chunks (cw::Error("bind cancelled")); an exception of block is rethrown.
  using DenseRowBlock = std::function<Eigen::MatrixXd(Eigen::Index begin, Eigen::Index end)>;
  static WeightMatrix single_precision_from_blocks(Eigen::Index rows, Eigen::Index cols, const DenseRowBlock& block,
                                                   Eigen::Index block_rows, int threads = 0,
                                                   const std::function<bool(double)>& progress = {});
  // This matrix with its double copy dropped (sparse W is returned unchanged).
  WeightMatrix single_precision() const;

  Eigen::Index rows() const { return sparse_ ? S_.rows() : rows_; }
  Eigen::Index cols() const { return sparse_ ? S_.cols() : cols_; }
  bool is_sparse() const { return sparse_; }
  bool is_single_precision() const { return !sparse_ && D_.size() == 0 && Df_.size() > 0; }
  bool empty() const { return rows() == 0; }
  const Eigen::MatrixXd& dense() const { return D_; }   // valid when !is_sparse() && !is_single_precision()
  const SparseRowMatrix& sparse() const { return S_; }  // valid when is_sparse()
  // The single-precision weights the GPU and apply() use, column-major (valid when !is_sparse()).
  Eigen::Map<const Eigen::MatrixXf> dense_float() const { return {Df_.data(), rows_, cols_}; }
  Eigen::MatrixXd to_dense() const;
  Eigen::VectorXd column(Eigen::Index j) const;  // W's column j (the weight heatmap)

  // Keeps the K largest |w| per row; when renormalise, rescales each row so its sum is unchanged
  // (partition of unity is preserved for coordinates that have it). Only the first `affine_cols`
  // columns take part in renormalisation (Green coordinates' face terms are not affine): -1 = all.
  WeightMatrix top_k(int K, bool renormalise = true, Eigen::Index affine_cols = -1) const;
  // The K-th largest |w| of each row (0 where a row has fewer than K non-zero weights): w_ij is among
  // row i's top K when |w_ij| >= result(i) (ties may admit a few more). K >= 1.
  Eigen::VectorXf row_kth_magnitudes(int K) const;
  // Columns `cols` of W as a #rows x cols.size() sparse matrix, keeping w_ij only where it is non-zero
  // and |w_ij| >= floor(i) (floor: #rows, e.g. row_kth_magnitudes). The editor's drag weights: the
  // columns of the controls being moved, each weight kept where it is among its vertex's largest.
  SparseRowMatrix columns_at_least(const std::vector<Eigen::Index>& cols, const Eigen::VectorXf& floor) const;

  // out (#rows x C.cols()) = W * C. C is #cols x k (k = 3 for positions). Multithreaded.
  // Dense W with k = 3 runs on a single-precision copy of W (half the memory traffic; SIMD, AVX2 when
  // available) and computes c0 + W (C - c0) with c0 the centroid of C's rows, so rounding scales with
  // the extent of C, not its distance from the origin: |error| <~ 1e-6 * extent(C).
  void apply(const Eigen::MatrixXd& C, Eigen::MatrixXd& out) const;
  Eigen::MatrixXd apply(const Eigen::MatrixXd& C) const;
  // Same product entirely in double precision (slower; for reference and error measurements). For a
  // single-precision W: the double product of its float weights.
  Eigen::MatrixXd apply_exact(const Eigen::MatrixXd& C) const;

  // Bytes held: the weights (and, for dense W, the float copy used by apply and the row sums).
  std::size_t memory_bytes() const;

 private:
  bool sparse_ = false;
  Eigen::Index rows_ = 0, cols_ = 0;  // dense shape (D_ is empty for a single-precision W)
  Eigen::MatrixXd D_;
  SparseRowMatrix S_;
  Eigen::VectorXf Df_;            // column-major float copy of D_ (dense only; uninitialised on resize)
  Eigen::VectorXd row_sums_;      // D_ row sums (dense only), for the centroid shift in apply

  void allocate_dense_copies();  // Df_, row_sums_ for rows_ x cols_
  // Df_ and row_sums_ of rows [b, e) from column-major doubles at src (leading dimension ld, row b first).
  void copy_dense_rows(const double* src, Eigen::Index ld, Eigen::Index b, Eigen::Index e);
  Eigen::MatrixXd float_rows(Eigen::Index b, Eigen::Index e) const;  // rows [b, e) of Df_ in double
};

// Deformation error of a top-K matrix against the dense one for controls C: per-vertex distance
// |W_topk C - W_dense C|, as maximum and root-mean-square, both divided by the bounding-box diagonal
// of W_dense C. Computed in double precision.
// SIMD dispatch shared by the fast kernels (here and in mean_value_coordinates.cpp): true when the CPU
// has AVX2 + FMA, unless set_simd_baseline_only(true) was called (tests use it to run the SSE kernels).
bool simd_avx2_enabled();
void set_simd_baseline_only(bool baseline_only);

struct TopKError {
  double max_relative = 0;
  double rms_relative = 0;
};
TopKError topk_error(const WeightMatrix& dense, const WeightMatrix& topk, const Eigen::MatrixXd& C);

}  // namespace cw
