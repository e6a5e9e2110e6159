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

// The input check of block-by-block binds (here and single_precision_binding): positions are #V x 3 and
// finite, else cw::Error naming the first bad vertex by its mesh index (a block would name it by its own).
void check_block_positions(const Eigen::MatrixXd& V);

StreamedDeformation deform_cage_streamed(const Eigen::MatrixXd& V, const Mesh& cage, const Eigen::MatrixXd& posed,
                                         CoordMethod method, const BindOptions& options = {}, int topk = 0,
                                         const ProgressFn& progress = {});

}  // namespace cw
