#pragma once
// Simplifies a closed triangle surface that encloses a point set into a coarse cage by quadric-error
// edge collapse (Garland & Heckbert 1997), accepting only collapses that keep what a cage needs
// (Sacht et al. 2015 and Calderon & Boubekeur 2017 simplify "from the outside" the same way):
//  - topology: the link condition and valence >= 3, so the surface stays a closed 2-manifold;
//  - shape: no face normal turns by more than max_normal_turn, no new angle below min_angle (unless
//    the collapse raises the worst angle around it), no degenerate face;
//  - no self-intersection: every changed face is tested against its neighbours in a face grid
//    (mesh_checks' triangles_intersect, conservative);
//  - enclosure: no sample changes side. A sample's winding number can only change if it lies in the
//    region swept by a changed face, which is inside the hull of the face's old corners and the new
//    point; for the samples there, the change sum(new solid angles) - sum(old) over the changed
//    faces must be 0 (Jacobson et al. 2013), an exact local test;
//  - clearance: no sample comes closer than `clearance` to a changed face (exact point-triangle
//    distances).
// With mirror partners, each collapse is made together with its mirror image (vertices on the plane
// stay on it), so a symmetric input stays exactly symmetric. When no collapse is left and the face
// count is still above the target, collapse points may also move outward along the normal.
// Inputs: V, F (closed, outward, enclosing every sample with the clearance), samples #S x 3.
// Outputs: V, F with at most max_faces faces where the constraints allow; the result says how far it got.
#include <Eigen/Core>
#include <functional>
#include <vector>

namespace cw {

struct EnclosingSimplificationOptions {
  int max_faces = 300;
  double clearance = 0;               // minimal distance from every sample to the surface
  double min_angle_degrees = 4.0;
  double max_normal_turn_degrees = 45.0;
  double length_weight = 0.3;         // weight of the squared edge length in the collapse cost (even triangles)
  std::vector<int> mirror_partner;    // empty, or each vertex's mirror vertex (itself on the plane)
  int mirror_axis = -1;
  double mirror_center = 0;
  std::function<bool(double)> progress;  // fraction done in [0, 1]; return false to cancel
};

struct EnclosingSimplificationResult {
  int faces = 0;
  bool reached = false;    // faces <= max_faces
  bool cancelled = false;
  int collapses = 0;
};

EnclosingSimplificationResult simplify_enclosing(Eigen::MatrixXd& V, Eigen::MatrixXi& F, const Eigen::MatrixXd& samples,
                                                 const EnclosingSimplificationOptions& options);

}  // namespace cw
