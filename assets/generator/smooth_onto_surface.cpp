#include "assets/generator/smooth_onto_surface.h"

#include <algorithm>
#include <vector>

namespace cw::assets {

void smooth_onto_surface(Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const ImplicitField& field, int iterations,
                         double lambda) {
  std::vector<std::vector<int>> neighbours(size_t(V.rows()));
  for (Eigen::Index t = 0; t < F.rows(); ++t)
    for (int k = 0; k < 3; ++k) {
      neighbours[size_t(F(t, k))].push_back(F(t, (k + 1) % 3));
      neighbours[size_t(F(t, k))].push_back(F(t, (k + 2) % 3));
    }
  for (auto& n : neighbours) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }
  Eigen::MatrixXd next(V.rows(), 3);
  for (int it = 0; it < iterations; ++it) {
    for (Eigen::Index v = 0; v < V.rows(); ++v) {
      const auto& n = neighbours[size_t(v)];
      if (n.empty()) {
        next.row(v) = V.row(v);
        continue;
      }
      Eigen::RowVector3d mean = Eigen::RowVector3d::Zero();
      for (int u : n) mean += V.row(u);
      mean /= double(n.size());
      const Eigen::Vector3d moved = (V.row(v) + lambda * (mean - V.row(v))).transpose();
      next.row(v) = field.project(moved).transpose();
    }
    V.swap(next);
  }
}

}  // namespace cw::assets
