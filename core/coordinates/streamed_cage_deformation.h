#pragma once
// One-shot cage deformation without storing W: deformed = W * C evaluated block by block of rows.
// Each worker thread binds a block of mesh vertices (the rows of W they own, the same numbers
// bind_cage gives them, since every row depends on its own vertex only), keeps the block's top K when
// asked, multiplies it by C in double precision and drops it. Peak memory beyond the input and output
// positions is threads x kStreamBlockRows x controls weights.
// Harmonic coordinates solve one grid for all rows, so they are bound whole (bind_cage) and applied.
// Inputs:  V #V x 3 mesh positions, cage (rest, as for bind_cage), posed #C x 3 posed cage vertices,
//          method, options (threads = worker threads), topk (0 = all weights; K = the K largest per row,
//          renormalised; Green coordinates: over the vertex columns), progress (0..1, false cancels).
// Output:  deformed #V x 3, equal to bind_cage(...).W (top-K'd) .apply_exact(controls(posed)) row for row,
//          plus the binding's outside count, warnings and effective method.
#include <mutex>
#include <string>
#include <vector>

#include "core/coordinates/cage_binding.h"

namespace cw {

constexpr Eigen::Index kStreamBlockRows = 1024;

struct StreamedDeformation {
  Eigen::MatrixXd V;                  // #V x 3 deformed positions
  CoordMethod method = CoordMethod::MeanValue;  // as bound (a planar cage turns mvc into mvc2d)
  int outside_count = 0;
  std::vector<std::string> warnings;
  MecReport mec;                      // mec only: over every block
};

// The block-by-block bind shared by deform_cage_streamed and bind_cage_single_precision. The constructor
// checks V (#V x 3, finite, a bad vertex named by its mesh index, not its index in a block) and binds its
// first vertex alone: the probe carries what depends on the cage only (effective method, controls,
// warnings), and a bad cage fails there, before any worker starts. bind() then binds any rows on one
// thread and may be called from many threads at once; finish() writes the outside count and mec's
// report summed over every block bound, with mec's warning counting them all.
class BlockBinder {
 public:
  BlockBinder(const Eigen::MatrixXd& V, const Mesh& cage, CoordMethod method, const BindOptions& options);
  CageBinding& probe() { return probe_; }
  CageBinding bind(Eigen::Index begin, Eigen::Index end);
  void finish(int& outside_count, MecReport& mec, std::vector<std::string>& warnings) const;

 private:
  const Eigen::MatrixXd& V_;
  const Mesh& cage_;
  CoordMethod method_;
  BindOptions one_thread_;
  CageBinding probe_;
  MecReport probe_mec_;  // the probe's own report, whose count its warning states
  std::mutex mutex_;
  int outside_ = 0;
  MecReport mec_;
};

StreamedDeformation deform_cage_streamed(const Eigen::MatrixXd& V, const Mesh& cage, const Eigen::MatrixXd& posed,
                                         CoordMethod method, const BindOptions& options = {}, int topk = 0,
                                         const ProgressFn& progress = {});

}  // namespace cw
