// A cage-pose animation as a glTF skin (see cage_skin.h).
#include "core/animation/cage_skin.h"

#include <cmath>
#include <cstdio>
#include <random>

#include "core/base/error.h"
#include "core/geometry/mesh.h"

namespace cw {

SkinDeviation skin_deviation(const Eigen::MatrixXd& V, const SkinInfluences& influences,
                             const std::vector<Eigen::MatrixXd>& joint_translations,
                             const std::vector<Eigen::MatrixXd>& exact) {
  SkinDeviation d;
  double sum = 0;
  size_t count = 0;
  const int K = influences.influences();
  for (size_t f = 0; f < exact.size() && f < joint_translations.size(); ++f) {
    const Eigen::MatrixXd& T = joint_translations[f];
    for (Eigen::Index i = 0; i < V.rows(); ++i) {
      Eigen::RowVector3d p = V.row(i);
      for (int k = 0; k < K; ++k) p += double(influences.weights(i, k)) * T.row(influences.joints(i, k));
      const double e = (p - exact[f].row(i)).norm();
      d.max = std::max(d.max, e);
      sum += e * e;
      ++count;
    }
  }
  d.rms = count ? std::sqrt(sum / static_cast<double>(count)) : 0.0;
  return d;
}

SkinFitData cage_motion_basis(const CageBinding& binding, int smooth_motions, unsigned seed) {
  const Eigen::MatrixXd& C0 = binding.rest_cage;
  const Eigen::Index J = C0.rows();
  const Eigen::MatrixXd W = binding.W.to_dense();
  const Eigen::MatrixXd controls0 = binding.controls(C0);
  const double amplitude = 0.05 * bbox_diagonal(C0);
  SkinFitData data;
  // D = W (controls(C) - controls(C0)), over the rows that change only (one vertex and, for Green
  // coordinates, its faces, when a single vertex moves).
  auto add = [&](const Eigen::MatrixXd& C) {
    const Eigen::MatrixXd dC = binding.controls(C) - controls0;
    Eigen::MatrixXd D = Eigen::MatrixXd::Zero(W.rows(), 3);
    for (Eigen::Index r = 0; r < dC.rows(); ++r)
      if (dC.row(r).squaredNorm() > 0) D.noalias() += W.col(r) * dC.row(r);
    data.add_pose(C - C0, D);
  };
  for (Eigen::Index j = 0; j < J; ++j)
    for (int axis = 0; axis < 3; ++axis) {
      Eigen::MatrixXd C = C0;
      C(j, axis) += amplitude;
      add(C);
    }
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::RowVector3d centre = 0.5 * (C0.colwise().minCoeff() + C0.colwise().maxCoeff());
  const double size = std::max(bbox_diagonal(C0), 1e-300);
  for (int m = 0; m < smooth_motions; ++m) {
    Eigen::Matrix3d A;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) A(r, c) = normal(rng);
    Eigen::Vector3d dir[2], freq[2];
    double phase[2];
    for (int w = 0; w < 2; ++w) {
      for (int c = 0; c < 3; ++c) {
        dir[w](c) = normal(rng);
        freq[w](c) = normal(rng) * 2.0 * M_PI / size;
      }
      phase[w] = normal(rng);
    }
    Eigen::MatrixXd T(J, 3);
    for (Eigen::Index j = 0; j < J; ++j) {
      const Eigen::Vector3d p = ((C0.row(j) - centre) / size).transpose();
      Eigen::Vector3d t = A * p;
      for (int w = 0; w < 2; ++w) t += dir[w] * std::sin(freq[w].dot(C0.row(j).transpose()) + phase[w]);
      T.row(j) = t.transpose();
    }
    const double peak = T.rowwise().norm().maxCoeff();
    if (peak > 0) add(C0 + T * (amplitude / peak));
  }
  return data;
}

CageSkin make_cage_skin(const Eigen::MatrixXd& V, const CageBinding& binding, const std::vector<double>& times,
                        const std::vector<Eigen::MatrixXd>& posed_cages, const std::vector<Eigen::MatrixXd>& exact,
                        int K, const std::string& path, const SkinFitOptions& options) {
  const Eigen::Index J = binding.rest_cage.rows();
  if (J > kMaxCageSkinJoints)
    throw Error(path, "a cage skin needs one joint per cage vertex: " + std::to_string(J) +
                          " joints is more than the 65,535 a glTF skin can index");
  if (K < 4 || K % 4 != 0) throw Error(path, "skin influences must be a positive multiple of 4, got " + std::to_string(K));
  if (binding.W.rows() != V.rows() || binding.W.cols() < J)
    throw Error(path, "the cage binding does not belong to this mesh and cage");
  if (posed_cages.size() != times.size() || exact.size() != times.size())
    throw Error(path, std::to_string(posed_cages.size()) + " cage poses and " + std::to_string(exact.size()) +
                          " frames for " + std::to_string(times.size()) + " times");
  for (size_t f = 0; f < times.size(); ++f)
    if (posed_cages[f].rows() != J || posed_cages[f].cols() != 3 || exact[f].rows() != V.rows() || exact[f].cols() != 3)
      throw Error(path, "frame " + std::to_string(f) + ": the cage pose or positions have the wrong shape");
  const Eigen::MatrixXd W = binding.W.to_dense().leftCols(J);

  CageSkin out;
  CageSkinReport& report = out.report;
  report.vertices = static_cast<int>(V.rows());
  report.joints = static_cast<int>(J);
  report.influences = K;
  report.frames = static_cast<int>(times.size());
  report.diagonal = bbox_diagonal(V);
  std::vector<Eigen::MatrixXd> translations;
  SkinFitData data;
  for (size_t f = 0; f < times.size(); ++f) {
    translations.push_back(posed_cages[f] - binding.rest_cage);
    data.add_pose(translations.back(), exact[f] - V);
  }
  report.fitted_to_basis = times.empty();
  if (report.fitted_to_basis) data = cage_motion_basis(binding);

  CageSkinAnimation& a = out.animation;
  a.influences = fit_skin_weights(W, data, K, options);
  a.rest_joints = binding.rest_cage;
  a.joint_positions = posed_cages;
  a.times = times;
  report.fitted = skin_deviation(V, a.influences, translations, exact);
  report.topk = skin_deviation(V, topk_skin_weights(W, K), translations, exact);
  return out;
}

std::string describe_cage_skin(const CageSkinReport& r, size_t file_bytes) {
  const double scale = r.diagonal > 0 ? 100.0 / r.diagonal : 0.0;
  const double morph_bytes = 24.0 * r.vertices * r.frames;
  char text[400];
  std::snprintf(text, sizeof text,
                "skin: %d joints, %d influences, deviation from the exact frames max %.3g%% RMS %.3g%% of the "
                "diagonal (top-%d + renormalisation: max %.3g%% RMS %.3g%%), %.2f MB (morph targets ~%.1f MB)",
                r.joints, r.influences, r.fitted.max * scale, r.fitted.rms * scale, r.influences, r.topk.max * scale,
                r.topk.rms * scale, double(file_bytes) / 1e6, morph_bytes / 1e6);
  return text;
}

}  // namespace cw
