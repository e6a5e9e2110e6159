#pragma once
// Points in cagewarp's JSON files (scenes, deformer stacks): [x, y, z], and [[x, y, z], ...] for the
// rows of a #P x 3 matrix.
#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace cw {

inline nlohmann::json point_json(const Eigen::Vector3d& p) { return nlohmann::json::array({p.x(), p.y(), p.z()}); }

inline nlohmann::json points_json(const Eigen::MatrixXd& P) {
  nlohmann::json list = nlohmann::json::array();
  for (Eigen::Index i = 0; i < P.rows(); ++i) list.push_back(point_json(P.row(i).transpose()));
  return list;
}

}  // namespace cw
