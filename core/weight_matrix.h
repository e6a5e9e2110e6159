#pragma once
// The weight matrix W: the one currency between deformers, the CPU deformer, the GPU skinning shader
// and export. Rows = mesh vertices, columns = controls (cage vertices, lattice points, Green face
// terms, ...). Deformed positions = W * C, with C (#controls x 3) built from the posed handles.
// W is stored dense or sparse (row-major); top_k() keeps the K largest-magnitude weights per row.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <cstddef>

namespace cw {

using SparseRowMatrix = Eigen::SparseMatrix<double, Eigen::RowMajor>;

class WeightMatrix {
 public:
  WeightMatrix() = default;
  static WeightMatrix from_dense(Eigen::MatrixXd W);
  static WeightMatrix from_sparse(SparseRowMatrix W);

  Eigen::Index rows() const { return sparse_ ? S_.rows() : D_.rows(); }
  Eigen::Index cols() const { return sparse_ ? S_.cols() : D_.cols(); }
  bool is_sparse() const { return sparse_; }
  bool empty() const { return rows() == 0; }
  const Eigen::MatrixXd& dense() const { return D_; }   // valid when !is_sparse()
  const SparseRowMatrix& sparse() const { return S_; }  // valid when is_sparse()
  Eigen::MatrixXd to_dense() const;

  // Keeps the K largest |w| per row; when renormalise, rescales each row so its sum is unchanged
  // (partition of unity is preserved for coordinates that have it). Only the first `affine_cols`
  // columns take part in renormalisation (Green coordinates' face terms are not affine): -1 = all.
  WeightMatrix top_k(int K, bool renormalise = true, Eigen::Index affine_cols = -1) const;

  // out (#rows x 3) = W * C. C is #cols x 3. Multithreaded.
  void apply(const Eigen::MatrixXd& C, Eigen::MatrixXd& out) const;
  Eigen::MatrixXd apply(const Eigen::MatrixXd& C) const;

  std::size_t memory_bytes() const;

 private:
  bool sparse_ = false;
  Eigen::MatrixXd D_;
  SparseRowMatrix S_;
};

}  // namespace cw
