#pragma once
// Marching tetrahedra: the zero level set of a scalar field sampled on a regular grid, as a welded,
// consistently oriented triangle mesh.
// Inputs: field f (< 0 inside), grid origin, spacing h and point counts n = (nx, ny, nz).
// Outputs: V (#V x 3), F (#F x 3), triangles counter-clockwise seen from the outside (f > 0 side).
// Each grid cube is split into the 6 tetrahedra of the Kuhn (Freudenthal) triangulation, which is
// conforming across cubes, so iso-vertices are shared exactly by grid edge and the result is a closed
// 2-manifold whenever no sample is exactly zero (samples are nudged off zero for that reason).
// Doi & Koide, "An efficient method of triangulating equi-valued surfaces by using tetrahedral cells" (1991).
#include <Eigen/Core>
#include <functional>
#include <vector>

namespace cw {

void marching_tetrahedra(const std::function<double(const Eigen::Vector3d&)>& f, const Eigen::Vector3d& origin,
                         double h, const Eigen::Vector3i& n, Eigen::MatrixXd& V, Eigen::MatrixXi& F);

// The same from samples already taken: value[(k * ny + j) * nx + i] = f(origin + h (i, j, k)).
void marching_tetrahedra(std::vector<double> value, const Eigen::Vector3d& origin, double h, const Eigen::Vector3i& n,
                         Eigen::MatrixXd& V, Eigen::MatrixXi& F);

}  // namespace cw
