#include "core/coordinates/single_precision_binding.h"

#include <atomic>
#include <mutex>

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
  check_block_positions(V);
  BindOptions one_thread = options;
  one_thread.threads = 1;
  // The first block, on this thread: it validates the inputs once (a bad cage fails before any worker
  // starts) and gives the binding's cage data, which depend on the cage alone.
  CageBinding binding = bind_cage(V.topRows(kStreamBlockRows), cage, method, one_thread);
  if (binding.W.is_sparse())  // a sparse W (barycentric coordinates of a polygon) is small already
    return bind_cage(V, cage, method, options, progress);
  Eigen::MatrixXd first = binding.W.to_dense();
  std::atomic<int> outside{binding.outside_count};
  const MecReport first_mec = binding.mec;  // mec's warning counts one block: replaced by the whole count below
  std::mutex mec_mutex;
  binding.W = WeightMatrix::single_precision_from_blocks(
      n, first.cols(),
      [&](Eigen::Index begin, Eigen::Index end) {
        if (begin == 0) return Eigen::MatrixXd(std::move(first));
        const CageBinding block = bind_cage(V.middleRows(begin, end - begin), cage, method, one_thread);
        outside += block.outside_count;
        {
          std::lock_guard<std::mutex> lock(mec_mutex);
          binding.mec.add(block.mec);
        }
        return block.W.to_dense();
      },
      kStreamBlockRows, options.threads, progress);
  binding.outside_count = outside;
  replace_mec_warning(binding.warnings, first_mec, binding.mec, options.mec_prior);
  return binding;
}

}  // namespace cw
