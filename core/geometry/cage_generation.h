#pragma once
// Automatic cages: a tight, closed, intersection-free triangle cage around any mesh.
//  1. Samples: the mesh's vertices plus points spread over its larger faces (any polygons, open or
//     not, several parts, duplicated vertices: only positions matter). With a mirror plane, the
//     samples are made symmetric (the mesh and its mirror image are enclosed).
//  2. Offset volume (offset_surface.h): the samples' offset by the clearance plus a grid margin,
//     morphologically closed, as a fine closed surface (Calderon & Boubekeur 2017).
//  3. Simplification from the outside (enclosing_simplification.h) to at most max_triangles,
//     each collapse keeping the surface manifold, intersection-free, and every sample inside with the
//     clearance.
//  4. The guarantees are checked again by check_cage_guarantees, independently of the steps above;
//     a cage that fails them is never returned.
// Input: mesh (V, F); options. Output: the cage (triangles, outward) and a report; throws cw::Error
// naming mesh.path for bad input (empty, non-finite, all points coincident, max_triangles < 4) and
// when no valid cage of at most max_triangles triangles was found (the message gives the smallest
// count that works, which a second run with that count reproduces).
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "core/geometry/mesh.h"

namespace cw {

enum class CageSymmetry { automatic, x, y, z, none };

struct CageGenerationOptions {
  int max_triangles = 300;
  double offset = 0;  // minimum clearance as a fraction of the bounding-box diagonal; 0 = automatic
  CageSymmetry symmetry = CageSymmetry::automatic;
  // Progress: a stage name and the fraction of it done; return false to cancel (throws cw::Error "cancelled").
  std::function<bool(const std::string& stage, double fraction)> progress;
};

struct CageGenerationReport {
  int triangles = 0, vertices = 0;
  int initial_triangles = 0;        // of the offset surface before simplification
  double volume = 0;                // cage volume
  double reference_volume = 0;      // the mesh's volume if it is closed, else its convex hull's
  bool reference_is_hull = false;
  double volume_ratio = 0;          // volume / reference_volume (0 when the reference is flat)
  double diagonal = 0;              // of the mesh's bounding box
  double requested_clearance = 0;   // absolute
  double clearance = 0;             // smallest distance from a mesh vertex to the cage (absolute)
  int symmetry_axis = -1;           // 0, 1, 2 or -1
  double seconds = 0;               // in all, and by stage:
  double seconds_surface = 0, seconds_simplify = 0, seconds_check = 0;
  std::vector<std::string> warnings;
};

Mesh generate_cage(const Mesh& mesh, const CageGenerationOptions& options, CageGenerationReport* report = nullptr);

// Mirror plane of the mesh through its bounding-box centre: the first axis (x, y, z) for which every
// vertex's mirror image is a vertex, or lies on the mesh's surface, within tolerance x diagonal; -1 if none.
int detect_mirror_axis(const Mesh& mesh, double tolerance = 5e-3);

// The guarantees of a generated cage, checked from scratch:
//  closed, consistently oriented 2-manifold with positive volume; no degenerate face; no
//  self-intersecting pair; winding number > 1/2 at every point, each at least `clearance` from the
//  cage; at most max_triangles triangles; with mirror_axis >= 0, every cage vertex's mirror image is a
//  cage vertex exactly.
struct CageGuarantees {
  std::string problem;         // "" when every guarantee holds, else the first that fails
  int points_outside = 0;
  double min_winding = 0;
  double min_clearance = 0;    // absolute
  int intersecting_pairs = 0;
  int unpaired_vertices = 0;
};
CageGuarantees check_cage_guarantees(const Eigen::MatrixXd& points, const Mesh& cage, double clearance,
                                     int max_triangles, int mirror_axis = -1, double mirror_center = 0);

// Distance from each point to the triangle mesh (V, T), searched within `radius` (points farther
// away get `radius`), and the smallest of them.
Eigen::VectorXd distances_to_surface(const Eigen::MatrixXd& points, const Eigen::MatrixXd& V, const Eigen::MatrixXi& T,
                                     double radius);
double min_distance_to_surface(const Eigen::MatrixXd& points, const Eigen::MatrixXd& V, const Eigen::MatrixXi& T,
                               double radius);

}  // namespace cw
