#include "core/coordinates/streamed_cage_deformation.h"

#include <algorithm>
#include <atomic>
#include <mutex>

#include "core/base/error.h"
#include "core/base/thread_count.h"

namespace cw {

namespace {

void keep_top_k(CageBinding& b, int topk) {
  if (topk > 0)
    b.W = b.W.top_k(topk, true, b.method == CoordMethod::Green ? b.rest_cage.rows() : Eigen::Index(-1));
}

// The block's binding with --topk applied (Green coordinates renormalise their vertex columns only).
CageBinding bind_block(const Eigen::MatrixXd& V, Eigen::Index begin, Eigen::Index end, const Mesh& cage,
                       CoordMethod method, const BindOptions& one_thread, int topk) {
  CageBinding b = bind_cage(V.middleRows(begin, end - begin), cage, method, one_thread);
  keep_top_k(b, topk);
  return b;
}

}  // namespace

void check_block_positions(const Eigen::MatrixXd& V) {
  if (V.cols() != 3) throw Error("mesh positions must have 3 coordinates");
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    if (!V.row(i).allFinite())
      throw Error("mesh vertex " + std::to_string(i + 1) + " has a NaN or infinite coordinate");
}

StreamedDeformation deform_cage_streamed(const Eigen::MatrixXd& V, const Mesh& cage, const Eigen::MatrixXd& posed,
                                         CoordMethod method, const BindOptions& options, int topk,
                                         const ProgressFn& progress) {
  if (topk < 0) throw Error("top-K: K must be at least 1 (got " + std::to_string(topk) + ")");
  StreamedDeformation result;
  const Eigen::Index n = V.rows();
  if (method == CoordMethod::Harmonic || n <= kStreamBlockRows) {
    CageBinding b = bind_cage(V, cage, method, options, progress);
    keep_top_k(b, topk);
    result.V = b.W.apply_exact(b.controls(posed));
    result.method = b.method;
    result.outside_count = b.outside_count;
    result.warnings = std::move(b.warnings);
    result.mec = b.mec;
    return result;
  }

  check_block_positions(V);
  BindOptions one_thread = options;
  one_thread.threads = 1;
  // The first vertex alone on this thread: it validates the inputs once (a bad cage fails before any
  // thread starts) and gives the controls, which depend on the cage alone, and the warnings. A whole
  // first block here kept the other threads idle for a block's time.
  const Eigen::Index blocks = (n + kStreamBlockRows - 1) / kStreamBlockRows;
  CageBinding probe = bind_block(V, 0, 1, cage, method, one_thread, topk);
  const Eigen::MatrixXd C = probe.controls(posed);
  result.V.resize(n, 3);
  result.method = probe.method;
  result.warnings = std::move(probe.warnings);
  const MecReport probe_mec = probe.mec;  // mec's warning counts one vertex: replaced by the whole count below
  MecReport mec;
  probe = CageBinding{};

  std::mutex mec_mutex;
  std::atomic<int> outside{0};
  // Every block, one per chunk, taken on demand by the worker threads.
  parallel_chunks(blocks, options.threads, 1, progress, [&](long long chunk, long long, int) {
    const Eigen::Index begin = chunk * kStreamBlockRows, end = std::min(n, begin + kStreamBlockRows);
    const CageBinding b = bind_block(V, begin, end, cage, method, one_thread, topk);
    result.V.middleRows(begin, end - begin) = b.W.apply_exact(C);
    outside += b.outside_count;
    std::lock_guard<std::mutex> lock(mec_mutex);
    mec.add(b.mec);
  });
  result.outside_count = outside;
  result.mec = mec;
  replace_mec_warning(result.warnings, probe_mec, mec, options.mec_prior);
  return result;
}

}  // namespace cw
