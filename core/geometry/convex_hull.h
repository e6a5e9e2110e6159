#pragma once
// Volume of the convex hull of a point set, by incremental insertion (Clarkson & Shor 1989): a
// tetrahedron of extreme points, then each remaining point outside the current hull replaces the faces
// it sees by a fan to their horizon. Points inside the hull of the extreme points along 13 directions
// are skipped first, so large meshes cost little. Input P #P x 3. Output: the hull's volume (0 when
// the points are coplanar, collinear or coincident).
#include <Eigen/Core>

namespace cw {

double convex_hull_volume(const Eigen::MatrixXd& P);

}  // namespace cw
