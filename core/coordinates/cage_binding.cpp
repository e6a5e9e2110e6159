#include "core/coordinates/cage_binding.h"

#include <Eigen/Geometry>
#include <cmath>

#include "core/coordinates/barycentric_coordinates.h"
#include "core/geometry/cage_2d.h"
#include "core/base/error.h"
#include "core/coordinates/green_coordinates.h"
#include "core/coordinates/harmonic_coordinates.h"
#include "core/coordinates/mean_value_coordinates.h"
#include "core/coordinates/mean_value_coordinates_2d.h"
#include "core/coordinates/somigliana_coordinates.h"
#include "core/base/thread_count.h"
#include "core/geometry/winding_number.h"

namespace cw {

const std::vector<CoordMethod>& all_coord_methods() {
  static const std::vector<CoordMethod> methods = {
      CoordMethod::Barycentric,
      CoordMethod::MeanValue,
      CoordMethod::MeanValue2D,
      CoordMethod::Harmonic,
      CoordMethod::Green,
      CoordMethod::Somigliana,
  };
  return methods;
}

CoordMethod parse_coord_method(const std::string& name) {
  std::string expected;
  for (CoordMethod m : all_coord_methods()) {
    if (coord_method_name(m) == name) return m;
    expected += (expected.empty() ? "" : ", ") + coord_method_name(m);
  }
  throw Error("unknown coordinate method '" + name + "' (expected one of " + expected + ")");
}

std::string coord_method_name(CoordMethod m) {
  switch (m) {
    case CoordMethod::Barycentric: return "bary";
    case CoordMethod::MeanValue: return "mvc";
    case CoordMethod::MeanValue2D: return "mvc2d";
    case CoordMethod::Harmonic: return "hc";
    case CoordMethod::Green: return "gc";
    case CoordMethod::Somigliana: return "somig";
  }
  return "unknown";
}

static Error not_available(CoordMethod m) {
  return Error("coordinate method '" + coord_method_name(m) + "' is not available");
}

Eigen::MatrixXd CageBinding::controls(const Eigen::MatrixXd& posed_cage, double nu) const {
  if (posed_cage.rows() != rest_cage.rows() || posed_cage.cols() != 3)
    throw Error("posed cage has " + std::to_string(posed_cage.rows()) + " vertices but the bound cage has " +
                std::to_string(rest_cage.rows()));
  switch (method) {
    case CoordMethod::Barycentric:
    case CoordMethod::MeanValue:
    case CoordMethod::MeanValue2D:
    case CoordMethod::Harmonic:
      return posed_cage;  // vertex-only methods: the controls are the posed cage vertices
    case CoordMethod::Green: {
      // Green coordinates append one scaled-normal row per cage face (2D: per polygon edge).
      Eigen::MatrixXd C(W.cols(), 3);
      const Eigen::Index nv = posed_cage.rows();
      C.topRows(nv) = posed_cage;
      if (cage_edges.rows() > 0) {
        std::vector<int> loop(static_cast<size_t>(cage_edges.rows()));
        for (Eigen::Index e = 0; e < cage_edges.rows(); ++e) loop[static_cast<size_t>(e)] = cage_edges(e, 0);
        C.bottomRows(cage_edges.rows()) = green_edge_controls_2d(rest_cage, loop, posed_cage);
      } else {
        C.bottomRows(cage_triangles.rows()) = green_face_controls_3d(rest_cage, cage_triangles, posed_cage);
      }
      return C;
    }
    case CoordMethod::Somigliana:
      return somigliana_controls_3d(rest_cage, cage_triangles, posed_cage, nu);
  }
  throw not_available(method);
}

// Rejects inputs that would make any method produce NaNs, naming the cage file.
static void check_bind_input(const Eigen::MatrixXd& V, const Mesh& cage, const Eigen::MatrixXi& T) {
  check_mesh(cage);
  if (V.cols() != 3) throw Error("mesh positions must have 3 coordinates");
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(V(i, c)))
        throw Error("mesh vertex " + std::to_string(i + 1) + " has a NaN or infinite coordinate");
  if (T.rows() < 4) throw Error(cage.path, "cage must be a closed surface (it has fewer than 4 triangles)");
  if (bbox_diagonal(cage.V) <= 0) throw Error(cage.path, "cage has zero extent");
}

// Green and harmonic coordinates divide by face areas / need face planes: reject degenerate triangles.
static void check_triangle_areas(const Mesh& cage, const Eigen::MatrixXi& T) {
  const double diag = bbox_diagonal(cage.V);
  for (Eigen::Index t = 0; t < T.rows(); ++t) {
    const Eigen::Vector3d a = cage.V.row(T(t, 0)), b = cage.V.row(T(t, 1)), c = cage.V.row(T(t, 2));
    if ((b - a).cross(c - a).norm() <= 1e-14 * diag * diag)
      throw Error(cage.path, "cage triangle " + std::to_string(t + 1) + " has zero area");
  }
}

// Planar cages (one polygon face, constant z): every 2D method; mesh z is ignored by the weights.
static CageBinding bind_planar_cage(const Eigen::MatrixXd& V, const Mesh& cage, CoordMethod method,
                                    const BindOptions& options, const ProgressFn& progress) {
  if (V.cols() != 3) throw Error("mesh positions must have 3 coordinates");
  if (!V.allFinite()) throw Error("mesh has a NaN or infinite coordinate");
  const Cage2D cage2 = make_cage_2d(cage);
  CageBinding binding;
  binding.method = method;
  binding.rest_cage = cage.V;
  binding.cage_triangles = ear_clip_triangulate(cage2.P, cage2.loop);
  const Eigen::Index ne = static_cast<Eigen::Index>(cage2.loop.size());
  binding.cage_edges.resize(ne, 2);
  for (Eigen::Index e = 0; e < ne; ++e)
    binding.cage_edges.row(e) << cage2.loop[static_cast<size_t>(e)], cage2.loop[static_cast<size_t>((e + 1) % ne)];
  int outside = 0;
  switch (method) {
    case CoordMethod::Barycentric:
      binding.W = polygon_barycentric_weights(V, cage2, &outside);
      break;
    case CoordMethod::MeanValue:
    case CoordMethod::MeanValue2D:
      binding.method = CoordMethod::MeanValue2D;  // 3D MVC of a planar cage is its 2D MVC
      binding.W = WeightMatrix::from_dense(mean_value_coordinates_2d(V, cage2));
      for (Eigen::Index i = 0; i < V.rows(); ++i)
        if (polygon_winding_number(cage2.P, cage2.loop, Eigen::Vector2d(V(i, 0), V(i, 1))) == 0) ++outside;
      break;
    case CoordMethod::Harmonic:
      binding.W = WeightMatrix::from_dense(harmonic_coordinates_2d(V, cage2, options, progress, &outside));
      break;
    case CoordMethod::Green:
      binding.W = WeightMatrix::from_dense(green_coordinates_2d(V, cage2, &outside, true, options.threads, progress));
      break;
    case CoordMethod::Somigliana:
      throw Error(cage.path, "somig needs a closed 3D triangle or polygon cage; this one is planar (use gc or mvc2d)");
  }
  binding.outside_count = outside;
  if (cage2.reversed)
    binding.warnings.push_back("the 2D cage polygon is clockwise; its loop is used in reverse (counter-clockwise) "
                               "order, which leaves every vertex's weight unchanged");
  return binding;
}

CageBinding bind_cage(const Eigen::MatrixXd& V, const Mesh& cage, CoordMethod method, const BindOptions& options,
                      const ProgressFn& progress) {
  worker_thread_count(options.threads, 1);  // rejects a negative count before any work
  if (method == CoordMethod::Barycentric && cage.F.size() == 1 && cage.F[0].size() == 3 && cage.V.cols() == 3) {
    // A single triangle (2D or 3D): signed area ratios of the point projected onto its plane (affine, so
    // points outside the triangle are extrapolated linearly; they are counted as outside).
    check_mesh(cage);
    if (V.cols() != 3 || !V.allFinite()) throw Error("mesh positions must be finite 3D coordinates");
    CageBinding binding;
    binding.method = method;
    binding.rest_cage = cage.V;
    binding.cage_triangles = triangulate(cage.F);
    const int a = cage.F[0][0], b = cage.F[0][1], c = cage.F[0][2];
    const Eigen::MatrixXd B = barycentric_coordinates(V, cage.V.row(a), cage.V.row(b), cage.V.row(c));
    if (!B.allFinite()) throw Error(cage.path, "triangle cage has zero area");
    Eigen::MatrixXd W = Eigen::MatrixXd::Zero(V.rows(), cage.V.rows());
    W.col(a) += B.col(0);
    W.col(b) += B.col(1);
    W.col(c) += B.col(2);
    for (Eigen::Index i = 0; i < V.rows(); ++i) binding.outside_count += B.row(i).minCoeff() < -1e-12 ? 1 : 0;
    binding.W = WeightMatrix::from_dense(std::move(W));
    return binding;
  }
  if (cage.F.size() == 1 && is_planar_cage(cage)) return bind_planar_cage(V, cage, method, options, progress);
  if (method == CoordMethod::MeanValue2D)
    throw Error(cage.path, "mvc2d needs a 2D cage (one polygon face with constant z); use mvc for a 3D cage");
  if (method == CoordMethod::Barycentric)
    throw Error(cage.path, "barycentric coordinates need a triangle or a 2D polygon cage; closed 3D cages "
                           "(tetrahedralisation) are not supported, use mvc");
  CageBinding binding;
  binding.method = method;
  binding.rest_cage = cage.V;
  binding.cage_triangles = triangulate(cage.F);
  check_bind_input(V, cage, binding.cage_triangles);

  switch (method) {
    case CoordMethod::MeanValue: {
      Eigen::VectorXd winding;
      binding.W = WeightMatrix::from_dense(
          mean_value_coordinates(cage.V, binding.cage_triangles, V, options.threads, progress, &winding));
      binding.outside_count = count_outside(winding);
      return binding;
    }
    case CoordMethod::Harmonic:
      check_triangle_areas(cage, binding.cage_triangles);
      binding.W = WeightMatrix::from_dense(harmonic_coordinates_3d(V, cage.V, binding.cage_triangles, options,
                                                                   progress, &binding.outside_count));
      return binding;
    case CoordMethod::Green:
      check_triangle_areas(cage, binding.cage_triangles);
      binding.W = WeightMatrix::from_dense(green_coordinates_3d(V, cage.V, binding.cage_triangles,
                                                                &binding.outside_count, true, options.threads,
                                                                progress));
      return binding;
    case CoordMethod::Somigliana:
      check_poisson_ratio(options.poisson_ratio);
      check_triangle_areas(cage, binding.cage_triangles);
      binding.poisson_ratio = options.poisson_ratio;
      binding.W = somigliana_weights_3d(V, cage.V, binding.cage_triangles, &binding.outside_count, options.threads,
                                        progress);
      return binding;
    case CoordMethod::Barycentric:
    case CoordMethod::MeanValue2D:
      break;
  }
  throw not_available(method);
}

}  // namespace cw
