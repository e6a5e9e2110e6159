#include "core/animation/linear_blend_skinning.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/base/error.h"

namespace cw {

void Skeleton::validate(const std::string& context) const {
  if (joints.empty()) throw Error(context, "skeleton has no joints");
  for (int b = 0; b < size(); ++b) {
    const Joint& j = joints[static_cast<size_t>(b)];
    const std::string who = "joint " + std::to_string(b) + " ('" + j.name + "')";
    if (j.parent >= b) throw Error(context, who + ": parent " + std::to_string(j.parent) + " must come before it");
    if (j.parent < -1) throw Error(context, who + ": invalid parent " + std::to_string(j.parent));
    if (!j.translation.allFinite() || !j.tip.allFinite() || !j.rotation.coeffs().allFinite())
      throw Error(context, who + " has a NaN or infinite transform");
    if (std::abs(j.rotation.norm() - 1.0) > 1e-6) throw Error(context, who + ": rest rotation is not a unit quaternion");
  }
}

static Eigen::Affine3d local_transform(const Joint& j, const Eigen::Quaterniond& pose) {
  Eigen::Affine3d T = Eigen::Affine3d::Identity();
  T.translate(j.translation);
  T.rotate(j.rotation * pose);
  return T;
}

std::vector<Eigen::Affine3d> Skeleton::posed_transforms(const std::vector<Eigen::Quaterniond>& pose) const {
  if (pose.size() != joints.size())
    throw Error("pose has " + std::to_string(pose.size()) + " rotations for " + std::to_string(joints.size()) +
                " joints");
  std::vector<Eigen::Affine3d> G(joints.size());
  for (size_t b = 0; b < joints.size(); ++b) {
    const Eigen::Affine3d L = local_transform(joints[b], pose[b].normalized());
    G[b] = joints[b].parent < 0 ? L : G[static_cast<size_t>(joints[b].parent)] * L;
  }
  return G;
}

std::vector<Eigen::Affine3d> Skeleton::rest_transforms() const { return posed_transforms(rest_pose(*this)); }

std::vector<Eigen::Affine3d> Skeleton::skinning_transforms(const std::vector<Eigen::Quaterniond>& pose) const {
  std::vector<Eigen::Affine3d> rest = rest_transforms(), posed = posed_transforms(pose);
  std::vector<Eigen::Affine3d> M(joints.size());
  for (size_t b = 0; b < joints.size(); ++b) M[b] = posed[b] * rest[b].inverse(Eigen::Isometry);
  return M;
}

void Skeleton::rest_segments(Eigen::MatrixXd& from, Eigen::MatrixXd& to) const {
  const std::vector<Eigen::Affine3d> G = rest_transforms();
  from.resize(size(), 3);
  to.resize(size(), 3);
  for (int b = 0; b < size(); ++b) {
    from.row(b) = G[static_cast<size_t>(b)].translation().transpose();
    to.row(b) = (G[static_cast<size_t>(b)] * joints[static_cast<size_t>(b)].tip).transpose();
  }
}

Skeleton make_bone_chain(const Eigen::Vector3d& start, const Eigen::Vector3d& end, int bones,
                         const std::string& prefix) {
  if (bones < 1) throw Error("bone chain needs at least one bone, got " + std::to_string(bones));
  const Eigen::Vector3d step = (end - start) / bones;
  if (!(step.norm() > 0) || !step.allFinite()) throw Error("bone chain start and end must differ and be finite");
  Skeleton s;
  for (int b = 0; b < bones; ++b) {
    Joint j;
    j.name = prefix + std::to_string(b);
    j.parent = b - 1;
    j.translation = b == 0 ? start : step;
    j.tip = step;
    s.joints.push_back(j);
  }
  return s;
}

std::vector<Eigen::Quaterniond> rest_pose(const Skeleton& skeleton) {
  return std::vector<Eigen::Quaterniond>(skeleton.joints.size(), Eigen::Quaterniond::Identity());
}

static double point_segment_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double s = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + s * ab)).norm();
}

// Keeps the k largest entries of a non-negative row and rescales it to sum 1.
static void keep_top_k_normalised(Eigen::MatrixXd& W, Eigen::Index i, int k) {
  auto row = W.row(i);
  const int n = static_cast<int>(row.size());
  if (k < n) {
    std::vector<int> order(static_cast<size_t>(n));
    std::iota(order.begin(), order.end(), 0);
    std::partial_sort(order.begin(), order.begin() + k, order.end(),
                      [&](int a, int b) { return row(a) > row(b) || (row(a) == row(b) && a < b); });
    for (size_t r = static_cast<size_t>(k); r < order.size(); ++r) row(order[r]) = 0;
  }
  const double sum = row.sum();
  if (sum > 0) row /= sum;
}

Eigen::MatrixXd bone_weights(const Eigen::MatrixXd& V, const Polygons& F, const Skeleton& skeleton,
                             const BoneWeightOptions& options) {
  skeleton.validate();
  if (options.max_influences < 1) throw Error("bone weights: max_influences must be at least 1");
  if (!(options.power > 0)) throw Error("bone weights: power must be positive");
  if (options.smoothing_iterations < 0 || !(options.smoothing_alpha >= 0 && options.smoothing_alpha <= 1))
    throw Error("bone weights: smoothing iterations must be >= 0 and alpha in [0, 1]");
  Eigen::MatrixXd from, to;
  skeleton.rest_segments(from, to);
  const double eps = 1e-3 * std::max(bbox_diagonal(V), 1e-12);
  const Eigen::Index nb = skeleton.size();
  Eigen::MatrixXd W(V.rows(), nb);
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const Eigen::Vector3d p = V.row(i).transpose();
    // Normalise by the nearest distance first so the power cannot underflow for far-away vertices.
    Eigen::VectorXd d(nb);
    for (Eigen::Index b = 0; b < nb; ++b)
      d(b) = point_segment_distance(p, from.row(b).transpose(), to.row(b).transpose()) + eps;
    const double dmin = d.minCoeff();
    for (Eigen::Index b = 0; b < nb; ++b) W(i, b) = std::pow(dmin / d(b), options.power);
    W.row(i) /= W.row(i).sum();
  }
  if (options.smoothing_iterations > 0) {
    std::vector<std::vector<int>> neighbours(static_cast<size_t>(V.rows()));
    for (const auto& f : F)
      for (size_t k = 0; k < f.size(); ++k) {
        const int a = f[k], b = f[(k + 1) % f.size()];
        if (a < 0 || b < 0 || a >= V.rows() || b >= V.rows()) throw Error("bone weights: face index out of range");
        neighbours[static_cast<size_t>(a)].push_back(b);
        neighbours[static_cast<size_t>(b)].push_back(a);
      }
    for (auto& n : neighbours) {
      std::sort(n.begin(), n.end());
      n.erase(std::unique(n.begin(), n.end()), n.end());
    }
    Eigen::MatrixXd next(W.rows(), W.cols());
    for (int it = 0; it < options.smoothing_iterations; ++it) {
      for (Eigen::Index i = 0; i < W.rows(); ++i) {
        const auto& n = neighbours[static_cast<size_t>(i)];
        if (n.empty()) {
          next.row(i) = W.row(i);
          continue;
        }
        Eigen::RowVectorXd mean = Eigen::RowVectorXd::Zero(W.cols());
        for (int j : n) mean += W.row(j);
        mean /= static_cast<double>(n.size());
        next.row(i) = (1 - options.smoothing_alpha) * W.row(i) + options.smoothing_alpha * mean;
      }
      W.swap(next);
    }
  }
  for (Eigen::Index i = 0; i < W.rows(); ++i) keep_top_k_normalised(W, i, options.max_influences);
  return W;
}

WeightMatrix lbs_weight_matrix(const Eigen::MatrixXd& V, const Eigen::MatrixXd& bone_weights) {
  if (bone_weights.rows() != V.rows())
    throw Error("skinning weights have " + std::to_string(bone_weights.rows()) + " rows for " +
                std::to_string(V.rows()) + " vertices");
  std::vector<Eigen::Triplet<double>> entries;
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    for (Eigen::Index b = 0; b < bone_weights.cols(); ++b) {
      const double w = bone_weights(i, b);
      if (w == 0) continue;
      for (int k = 0; k < 3; ++k) entries.emplace_back(i, 4 * b + k, w * V(i, k));
      entries.emplace_back(i, 4 * b + 3, w);
    }
  SparseRowMatrix S(V.rows(), 4 * bone_weights.cols());
  S.setFromTriplets(entries.begin(), entries.end());
  return WeightMatrix::from_sparse(std::move(S));
}

Eigen::MatrixXd lbs_controls(const std::vector<Eigen::Affine3d>& skinning) {
  Eigen::MatrixXd C(4 * static_cast<Eigen::Index>(skinning.size()), 3);
  for (size_t b = 0; b < skinning.size(); ++b) {
    const Eigen::Index r = 4 * static_cast<Eigen::Index>(b);
    C.block(r, 0, 3, 3) = skinning[b].linear().transpose();
    C.row(r + 3) = skinning[b].translation().transpose();
  }
  return C;
}

Eigen::MatrixXd linear_blend_skinning(const Eigen::MatrixXd& V, const Eigen::MatrixXd& bone_weights,
                                      const std::vector<Eigen::Affine3d>& skinning) {
  if (bone_weights.rows() != V.rows() || bone_weights.cols() != static_cast<Eigen::Index>(skinning.size()))
    throw Error("skinning weights do not match the vertices and bones");
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(V.rows(), 3);
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const Eigen::Vector3d v = V.row(i).transpose();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (size_t b = 0; b < skinning.size(); ++b) {
      const double w = bone_weights(i, static_cast<Eigen::Index>(b));
      if (w != 0) sum += w * (skinning[b] * v);
    }
    out.row(i) = sum.transpose();
  }
  return out;
}

}  // namespace cw
