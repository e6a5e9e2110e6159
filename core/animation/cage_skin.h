#pragma once
// A cage-pose animation as a glTF skin: one translation-only joint per cage vertex, K fitted weights
// per mesh vertex (core/animation/skin_weight_fit), and how far the skin is from the exact
// deformation. One implementation for `cagewarp export-anim` ("export": "skin") and the editor's
// Export animation.
//
// Inputs: the rest mesh positions V, the cage binding (W; its cage-vertex columns rank the joints),
// the frame times with the posed cage and the exact deformed positions of each frame (W * C(t),
// Green coordinates' face terms included), K. When no frames are given the weights are fitted to a
// basis of cage motions instead (cage_motion_basis). Output: the CageSkinAnimation to write and a
// report of the maximum and RMS deviation of the skin from the exact frames, for the fitted weights
// and for top-K + renormalisation, relative to the rest mesh's bounding-box diagonal.
#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "core/animation/gltf_animation_export.h"
#include "core/animation/skin_weight_fit.h"
#include "core/coordinates/cage_binding.h"

namespace cw {

// Per-vertex distance |skin - exact| over all frames and vertices.
struct SkinDeviation {
  double max = 0;
  double rms = 0;
};

// Deviation of v_i + sum_k w_ik t_{j_ik}(f) (translation-only joints; what a glTF viewer computes)
// from exact[f], with t(f) = joint_translations[f] (#J x 3), weights as stored (float).
SkinDeviation skin_deviation(const Eigen::MatrixXd& V, const SkinInfluences& influences,
                             const std::vector<Eigen::MatrixXd>& joint_translations,
                             const std::vector<Eigen::MatrixXd>& exact);

// Normal equations over a basis of cage motions, for a fit without animation poses: each cage vertex
// moved alone along x, y and z (by 5% of the cage's bounding-box diagonal), plus `smooth_motions`
// random smooth fields (a random affine map plus two random low-frequency sine waves over the cage,
// same amplitude; fixed seed, so the basis is reproducible). Targets are binding.deform of the moved
// cage minus binding.deform of the rest cage, so Green coordinates' face terms are included.
SkinFitData cage_motion_basis(const CageBinding& binding, int smooth_motions = 24, unsigned seed = 1);

struct CageSkinReport {
  int vertices = 0;
  int joints = 0;
  int influences = 0;
  int frames = 0;
  double diagonal = 0;           // rest mesh bounding-box diagonal
  bool fitted_to_basis = false;  // no frames were given: the weights fit cage_motion_basis
  SkinDeviation fitted, topk;    // absolute; zero without frames
};

struct CageSkin {
  CageSkinAnimation animation;
  CageSkinReport report;
};

// Throws cw::Error(path, ...) for more than kMaxCageSkinJoints cage vertices, K not a positive
// multiple of 4, frames of the wrong shape.
CageSkin make_cage_skin(const Eigen::MatrixXd& V, const CageBinding& binding, const std::vector<double>& times,
                        const std::vector<Eigen::MatrixXd>& posed_cages, const std::vector<Eigen::MatrixXd>& exact,
                        int K, const std::string& path, const SkinFitOptions& options = {});

// "skin: 150 joints, 4 influences, deviation from the exact frames max 0.41% RMS 0.05% of the
// diagonal (top-4 + renormalisation: max 1.5% RMS 0.21%), 1.2 MB (morph targets ~66 MB)": the
// summary the CLI and the editor print. The morph size is estimated as frames x vertices x 24 bytes
// (a POSITION and a NORMAL displacement per vertex and frame), what dominates that export.
std::string describe_cage_skin(const CageSkinReport& report, size_t file_bytes);

}  // namespace cw
