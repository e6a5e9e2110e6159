#pragma once
// Checks that a mesh can serve as a deformation cage, and fixes what can be fixed.
// A cage must be a closed, edge-manifold, consistently oriented polygon mesh enclosing a volume, with no
// degenerate faces (a repeated vertex, or a zero-area face or fan triangle, since binding works on the
// fan triangulation). Mean value / harmonic / Green coordinates all assume an outward orientation
// (Ju et al. 2005; Lipman et al. 2008): a cage whose signed volume
//   vol = 1/6 * sum over triangles (a . (b x c))
// is negative is flipped in place (every face reversed) and the report says so.
// Input:  cage (V, F; FUV/FN reversed along with F when flipped).
// Output: CageReport; throws cw::Error(cage.path, "cage is not closed: edge (12,40) is used by 1 face")
//         and similar for every error. Vertex numbers in messages are 1-based, as in OBJ files.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/geometry/mesh.h"

namespace cw {

struct CageReport {
  bool flipped = false;               // faces were reversed to point outward
  double volume = 0;                  // enclosed volume (> 0, after any flip)
  std::vector<std::string> warnings;  // "path: ..." lines for the user (flip, unused vertices)
};

CageReport validate_cage(Mesh& cage);

// Merges vertices at identical positions (glTF files split vertices at UV / normal seams, which
// would make a closed cage look open). Faces are re-indexed in place; UV/N are dropped. Returns, for
// each remaining vertex, the original index it came from (first occurrence), so a posed cage with
// the original numbering can be mapped the same way: posed_welded.row(i) = posed.row(kept[i]).
std::vector<int> weld_coincident_vertices(Mesh& cage);

// Number of points P (#P x 3) outside the (validated, outward) cage: generalized winding number < 1/2.
int count_points_outside_cage(const Eigen::MatrixXd& P, const Mesh& cage, int threads = 0);

}  // namespace cw
