#pragma once
// Binding a mesh to a cage: the common entry point of every cage-coordinate method.
// bind_cage computes W once (rows = mesh vertices); controls() turns a posed cage into the control
// matrix C so that deformed = W * C. For most methods C is the posed cage vertices; Green coordinates
// append one row per cage face (s_j * n_j', the scaled normal of the posed face).
#include <functional>
#include <string>
#include <vector>

#include "core/coordinates/maximum_entropy_coordinates.h"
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
};

// "bary", "mvc", "mvc2d", "hc", "gc", "qmvc", "smvc", "mec"; throws cw::Error on an unknown name.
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

  // Control matrix for a posed cage (same vertex count as rest_cage).
  Eigen::MatrixXd controls(const Eigen::MatrixXd& posed_cage) const;
  Eigen::MatrixXd deform(const Eigen::MatrixXd& posed_cage) const { return W.apply(controls(posed_cage)); }
};

CageBinding bind_cage(const Eigen::MatrixXd& V, const Mesh& cage, CoordMethod method,
                      const BindOptions& options = {}, const ProgressFn& progress = {});

}  // namespace cw
