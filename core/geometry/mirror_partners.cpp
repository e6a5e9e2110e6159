#include "core/geometry/mirror_partners.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/base/error.h"

namespace cw {

std::vector<int> mirror_partners(const Eigen::MatrixXd& V, int axis, double relative_tolerance) {
  if (axis < 0 || axis > 2) throw Error("mirror: the axis must be x, y or z");
  if (V.cols() != 3) throw Error("mirror: expected 3D points");
  std::vector<int> partner(size_t(V.rows()), -1);
  if (V.rows() == 0) return partner;
  if (!V.allFinite()) throw Error("mirror: the points are not all finite");
  const Eigen::Vector3d lo = V.colwise().minCoeff(), hi = V.colwise().maxCoeff();
  const double centre = 0.5 * (lo[axis] + hi[axis]);
  const double tol = relative_tolerance * (hi - lo).norm();
  // Points sorted along the first other axis: the candidates of a reflected point are a window of
  // that order (reflection keeps the other coordinates).
  const int key = axis == 0 ? 1 : 0;
  std::vector<int> order(size_t(V.rows()));
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return V(a, key) < V(b, key); });
  std::vector<double> keys(order.size());
  for (size_t i = 0; i < order.size(); ++i) keys[i] = V(order[i], key);
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    Eigen::Vector3d mirrored = V.row(i).transpose();
    mirrored[axis] = 2.0 * centre - mirrored[axis];
    auto first = std::lower_bound(keys.begin(), keys.end(), mirrored[key] - tol);
    double best = tol;
    for (size_t k = size_t(first - keys.begin()); k < keys.size() && keys[k] <= mirrored[key] + tol; ++k) {
      const double d = (V.row(order[k]).transpose() - mirrored).norm();
      if (d <= best) best = d, partner[size_t(i)] = order[k];
    }
  }
  return partner;
}

int count_mirror_partners(const std::vector<int>& partners) {
  return int(std::count_if(partners.begin(), partners.end(), [](int p) { return p >= 0; }));
}

}  // namespace cw
