#pragma once
// Mirror partners of control points for symmetric editing: across the plane x, y or z = the centre of
// the points' bounding box, point j is the partner of point i when j's position is i's reflected
// position within `relative_tolerance` times the bounding-box diagonal (1e-6 by default). A point on
// the plane (its reflection is itself) is its own partner.
// Input: rest positions V (#points x 3), the plane's axis 0..2. Output: partner index per point, -1
// when none (several candidates: the nearest).
#include <Eigen/Core>
#include <vector>

namespace cw {

std::vector<int> mirror_partners(const Eigen::MatrixXd& V, int axis, double relative_tolerance = 1e-6);

// Number of points with a partner (themselves included).
int count_mirror_partners(const std::vector<int>& partners);

}  // namespace cw
