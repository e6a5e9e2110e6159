#pragma once
// Topology and geometry checks the generator runs on everything it writes (V #V x 3, F #F x 3):
//  - closed edge-manifold with consistent orientation: every directed edge appears once and its
//    reverse once;
//  - vertex-manifold: the faces around each vertex form a single fan;
//  - connected components, Euler characteristic, signed volume (> 0 = outward orientation);
//  (winding numbers come from core/winding_number.h)
//  - point-triangle distance, minimum triangle angle, and triangle-pair self-intersection.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace cw::assets {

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

// Euclidean distance from p to triangle (a, b, c) (closest point from core/barycentric_coordinates.h).
double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               const Eigen::Vector3d& c);

// Smallest interior angle (radians) over all triangles.
double min_triangle_angle(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);

// Number of pairs of triangles that intersect other than in shared vertices/edges (O(#F^2): for cages).
int self_intersections(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);

}  // namespace cw::assets
