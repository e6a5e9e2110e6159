#include "core/coordinates/streamed_cage_deformation.h"

#include <algorithm>

#include "core/base/error.h"
#include "core/base/thread_count.h"

namespace cw {

namespace {

void keep_top_k(CageBinding& b, int topk) {
  if (topk > 0)
    b.W = b.W.top_k(topk, true, b.method == CoordMethod::Green ? b.rest_cage.rows() : Eigen::Index(-1));
}

}  // namespace

BlockBinder::BlockBinder(const Eigen::MatrixXd& V, const Mesh& cage, CoordMethod method, const BindOptions& options)
    : V_(V), cage_(cage), method_(method), one_thread_(options) {
  if (V.cols() != 3) throw Error("mesh positions must have 3 coordinates");
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    if (!V.row(i).allFinite())
      throw Error("mesh vertex " + std::to_string(i + 1) + " has a NaN or infinite coordinate");
  one_thread_.threads = 1;
  probe_ = bind_cage(V.topRows(1), cage, method, one_thread_);
  probe_mec_ = probe_.mec;
}

CageBinding BlockBinder::bind(Eigen::Index begin, Eigen::Index end) {
  CageBinding b = bind_cage(V_.middleRows(begin, end - begin), cage_, method_, one_thread_);
  std::lock_guard<std::mutex> lock(mutex_);
  outside_ += b.outside_count;
  mec_.add(b.mec);
  return b;
}

void BlockBinder::finish(int& outside_count, MecReport& mec, std::vector<std::string>& warnings) const {
  outside_count = outside_;
  mec = mec_;
  replace_mec_warning(warnings, probe_mec_, mec_, one_thread_.mec_prior);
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

  BlockBinder binder(V, cage, method, options);
  const Eigen::MatrixXd C = binder.probe().controls(posed);
  result.V.resize(n, 3);
  result.method = binder.probe().method;
  result.warnings = std::move(binder.probe().warnings);
  // Every block, one per chunk, taken on demand by the worker threads.
  const Eigen::Index blocks = (n + kStreamBlockRows - 1) / kStreamBlockRows;
  parallel_chunks(blocks, options.threads, 1, progress, [&](long long chunk, long long, int) {
    const Eigen::Index begin = chunk * kStreamBlockRows, end = std::min(n, begin + kStreamBlockRows);
    CageBinding b = binder.bind(begin, end);
    keep_top_k(b, topk);
    result.V.middleRows(begin, end - begin) = b.W.apply_exact(C);
  });
  binder.finish(result.outside_count, result.mec, result.warnings);
  return result;
}

}  // namespace cw
