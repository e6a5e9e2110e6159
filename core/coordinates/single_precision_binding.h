#pragma once
// A cage binding whose W is kept in single precision only (the editor's binding: the GPU draws with
// float weights and the CPU apply() runs on the same floats). Rows are bound block by block of
// kStreamBlockRows vertices on the worker threads, each block rounded to float and dropped, so the
// double W is never stored whole: the bind's peak is the float W plus threads x block x controls.
// Harmonic coordinates solve one grid for all rows: they are bound whole, then the double copy dropped.
// Inputs:  V #V x 3 mesh positions, cage, method, options, progress (0..1, false cancels) as bind_cage.
// Output:  the binding of bind_cage(V, cage, method, options) with W.single_precision(): the same
//          method, triangles, outside count and warnings, and W.apply() equal to bind_cage's.
#include "core/coordinates/cage_binding.h"

namespace cw {

CageBinding bind_cage_single_precision(const Eigen::MatrixXd& V, const Mesh& cage, CoordMethod method,
                                       const BindOptions& options = {}, const ProgressFn& progress = {});

}  // namespace cw
