#pragma once
// Binding a mesh to a cage: the common entry point of every cage-coordinate method.
// bind_cage computes W once (rows = mesh vertices); controls() turns a posed cage into the control
// matrix C so that deformed = W * C. For most methods C is the posed cage vertices; Green coordinates
// append one row per cage face (s_j * n_j', the scaled normal of the posed face); Somigliana coordinates
// append their corotated matrix-coordinate rows (core/coordinates/somigliana_coordinates.h), which carry
// the Poisson ratio, so it changes without a rebind.
#include <functional>
#include <string>
#include <vector>

#include "core/coordinates/maximum_entropy_coordinates.h"
#include "core/coordinates/somigliana_coordinates.h"
#include "core/geometry/mesh.h"
#include "core/weights/weight_matrix.h"

namespace cw {

// One line per method (and one in kCoordMethodNames, cage_binding.cpp).
enum class CoordMethod {
  Barycentric,
  MeanValue,
  MeanValue2D,
  Harmonic,
  Green,
  QuadMeanValue,
  SphericalMeanValue,
  MaximumEntropy,
  Somigliana,
};

// Every method, in the order of the enum (for lists in the UI, the CLI help and tests).
const std::vector<CoordMethod>& all_coord_methods();

// "bary", "mvc", "mvc2d", "hc", "gc", "qmvc", "smvc", "mec", "somig"; throws cw::Error on an unknown name.
CoordMethod parse_coord_method(const std::string& name);
std::string coord_method_name(CoordMethod m);

// Called with progress in [0,1]; return false to cancel (bind then throws cw::Error("bind cancelled")).
using ProgressFn = std::function<bool(double)>;

struct BindOptions {
  int grid = 64;              // harmonic coordinates: grid cells along the longest cage axis
  std::string cache_dir;      // harmonic coordinates: on-disk cache ("" = none)
  int threads = 0;            // 0 = all hardware threads; clamped to them and to the work; < 0 throws
  int qmvc_samples = 2;       // qmvc: integration intervals per side of the projection (accuracy), 1..256
  CoordMethod mec_prior = CoordMethod::QuadMeanValue;  // mec: prior weights (qmvc or mvc), clamped at 0
  double poisson_ratio = kDefaultPoissonRatio;  // Somigliana: nu, only in the controls (CageBinding::poisson_ratio)
};

struct CageBinding {
  CoordMethod method = CoordMethod::MeanValue;
  Eigen::MatrixXd rest_cage;      // #C x 3 cage vertices at bind time
  Eigen::MatrixXi cage_triangles; // triangulated cage faces (outward); planar cages: ear-clipped polygon
                                  // (qmvc weights come from the polygon faces; this is for drawing)
  Eigen::MatrixXi cage_edges;     // planar (2D) cages only: polygon edges, counter-clockwise (#E x 2)
  WeightMatrix W;                 // #mesh vertices x #controls
  int outside_count = 0;          // mesh vertices outside the cage (winding number test)
  std::vector<std::string> warnings;  // for the user, e.g. a clockwise 2D cage used in reverse order
  MecReport mec;                  // mec only: Newton iterations and points that did not converge
  double poisson_ratio = kDefaultPoissonRatio;  // Somigliana: the bound nu, used by controls(posed)

  // Control matrix for a posed cage (same vertex count as rest_cage); the second form with another
  // Poisson ratio than the bound one (Somigliana; ignored by the other methods).
  Eigen::MatrixXd controls(const Eigen::MatrixXd& posed_cage) const { return controls(posed_cage, poisson_ratio); }
  Eigen::MatrixXd controls(const Eigen::MatrixXd& posed_cage, double poisson_ratio) const;
  Eigen::MatrixXd deform(const Eigen::MatrixXd& posed_cage) const { return W.apply(controls(posed_cage)); }
  Eigen::MatrixXd deform(const Eigen::MatrixXd& posed_cage, double nu) const { return W.apply(controls(posed_cage, nu)); }
};

// bind_cage's warning for mec points whose Newton iteration failed (report.failed > 0).
std::string mec_convergence_warning(const MecReport& report, CoordMethod prior);
// For a mesh bound block by block: replaces the first block's mec warning in `warnings` by one for `total`.
void replace_mec_warning(std::vector<std::string>& warnings, const MecReport& first_block, const MecReport& total,
                         CoordMethod prior);

CageBinding bind_cage(const Eigen::MatrixXd& V, const Mesh& cage, CoordMethod method,
                      const BindOptions& options = {}, const ProgressFn& progress = {});

}  // namespace cw
