#include "core/coordinates/single_precision_binding.h"

#include "core/coordinates/streamed_cage_deformation.h"

namespace cw {

CageBinding bind_cage_single_precision(const Eigen::MatrixXd& V, const Mesh& cage, CoordMethod method,
                                       const BindOptions& options, const ProgressFn& progress) {
  const Eigen::Index n = V.rows();
  if (method == CoordMethod::Harmonic || n <= kStreamBlockRows) {
    CageBinding whole = bind_cage(V, cage, method, options, progress);
    whole.W = whole.W.single_precision();
    return whole;
  }
  BlockBinder binder(V, cage, method, options);
  if (binder.probe().W.is_sparse())  // a sparse W (barycentric coordinates of a polygon) is small already
    return bind_cage(V, cage, method, options, progress);
  CageBinding binding = std::move(binder.probe());
  binding.W = WeightMatrix::single_precision_from_blocks(
      n, binding.W.cols(), [&](Eigen::Index begin, Eigen::Index end) { return binder.bind(begin, end).W.to_dense(); },
      kStreamBlockRows, options.threads, progress);
  binder.finish(binding.outside_count, binding.mec, binding.warnings);
  return binding;
}

}  // namespace cw
