#pragma once
// Topology and geometry checks of triangle meshes (the asset generator's output, generated cages) (V #V x 3, F #F x 3):
//  - closed edge-manifold with consistent orientation: every directed edge appears once and its
//    reverse once;
//  - vertex-manifold: the faces around each vertex form a single fan;
//  - connected components, Euler characteristic, signed volume (> 0 = outward orientation);
//  (winding numbers come from core/geometry/winding_number.h)
//  - minimum triangle angle, and triangle-pair self-intersection (robust to touching and folds).
#include <Eigen/Core>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace cw {

// "" when F is closed, edge-manifold, consistently oriented and vertex-manifold; otherwise what is wrong.
std::string closed_manifold_problem(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);

// Component id per face (faces connected through shared edges); returns the number of components.
int face_components(const Eigen::MatrixXi& F, std::vector<int>& component);

// Keeps the component with the most faces, drops unreferenced vertices.
void keep_largest_component(Eigen::MatrixXd& V, Eigen::MatrixXi& F);

// Drops vertices no face references and renumbers F.
void remove_unreferenced(Eigen::MatrixXd& V, Eigen::MatrixXi& F);

int euler_characteristic(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);
double signed_volume(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);

// Cosine of the smallest angle of triangle (a, b, c), 1 for a degenerate one (no trigonometry: collapse
// checks call it per candidate).
double max_angle_cosine(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c);

// Smallest interior angle (radians) over all triangles.
double min_triangle_angle(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);

// Do triangles A and B (corners A[0..2], B[0..2], vertex indices ia, ib) intersect other than in the
// corners they share by index? Conservative: closer than eps counts as touching. Faces sharing an edge
// intersect only when folded flat onto each other; faces sharing a corner when an opposite edge comes
// within eps of the other face or an edge from the shared corner runs inside the other face's angle.
bool triangles_intersect(const Eigen::Vector3d* A, const int* ia, const Eigen::Vector3d* B, const int* ib, double eps);

// Pairs (s < t) of faces of the triangle mesh (V, F) that intersect (triangles_intersect with
// eps = 1e-9 x the bounding-box diagonal), found through a uniform grid over the face boxes; stops
// after max_pairs.
std::vector<std::pair<int, int>> self_intersecting_pairs(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                                         size_t max_pairs = std::numeric_limits<size_t>::max());

// Number of self-intersecting face pairs (self_intersecting_pairs).
int self_intersections(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);

}  // namespace cw
