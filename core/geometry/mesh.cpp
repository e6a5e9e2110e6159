#include "core/geometry/mesh.h"

#include <Eigen/Geometry>  // cross()
#include <cmath>

#include "core/base/error.h"

namespace cw {

Eigen::MatrixXi triangulate(const Polygons& F) {
  size_t count = 0;
  for (const auto& f : F) count += f.size() >= 3 ? f.size() - 2 : 0;
  Eigen::MatrixXi T(static_cast<Eigen::Index>(count), 3);
  Eigen::Index row = 0;
  for (const auto& f : F)
    for (size_t k = 1; k + 1 < f.size(); ++k) T.row(row++) << f[0], f[k], f[k + 1];
  return T;
}

Eigen::Vector3d bbox_min(const Eigen::MatrixXd& P) {
  return P.rows() ? Eigen::Vector3d(P.colwise().minCoeff().transpose()) : Eigen::Vector3d::Zero();
}
Eigen::Vector3d bbox_max(const Eigen::MatrixXd& P) {
  return P.rows() ? Eigen::Vector3d(P.colwise().maxCoeff().transpose()) : Eigen::Vector3d::Zero();
}
double bbox_diagonal(const Eigen::MatrixXd& P) { return (bbox_max(P) - bbox_min(P)).norm(); }

AxisSegment longest_axis_segment(const Eigen::MatrixXd& P) {
  const Eigen::Vector3d lo = bbox_min(P), hi = bbox_max(P);
  Eigen::Index axis = 0;
  (hi - lo).maxCoeff(&axis);
  AxisSegment s;
  s.axis = static_cast<int>(axis);
  s.start = s.end = 0.5 * (lo + hi);
  s.start(axis) = lo(axis);
  s.end(axis) = hi(axis);
  return s;
}

Eigen::MatrixXd vertex_normals(const Eigen::MatrixXd& V, const Eigen::MatrixXi& T) {
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(V.rows(), 3);
  for (Eigen::Index t = 0; t < T.rows(); ++t) {
    const Eigen::Vector3d a = V.row(T(t, 0)), b = V.row(T(t, 1)), c = V.row(T(t, 2));
    const Eigen::RowVector3d n = (b - a).cross(c - a).transpose();  // length = 2 * area
    for (int k = 0; k < 3; ++k) N.row(T(t, k)) += n;
  }
  for (Eigen::Index i = 0; i < N.rows(); ++i) {
    const double len = N.row(i).norm();
    if (len > 0) N.row(i) /= len;
  }
  return N;
}

void check_mesh(const Mesh& mesh) {
  if (mesh.V.rows() == 0) throw Error(mesh.path, "mesh has no vertices");
  if (mesh.V.cols() != 3) throw Error(mesh.path, "positions must have 3 coordinates");
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i)
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(mesh.V(i, c)))
        throw Error(mesh.path, "vertex " + std::to_string(i + 1) + " has a NaN or infinite coordinate");
  for (size_t f = 0; f < mesh.F.size(); ++f) {
    if (mesh.F[f].size() < 3)
      throw Error(mesh.path, "face " + std::to_string(f + 1) + " has fewer than 3 vertices");
    for (int i : mesh.F[f])
      if (i < 0 || i >= mesh.V.rows())
        throw Error(mesh.path, "face " + std::to_string(f + 1) + " references vertex " + std::to_string(i + 1) +
                                   " but there are only " + std::to_string(mesh.V.rows()));
  }
}

}  // namespace cw
