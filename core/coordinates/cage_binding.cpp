#include "core/coordinates/cage_binding.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/coordinates/barycentric_coordinates.h"
#include "core/geometry/cage_2d.h"
#include "core/base/error.h"
#include "core/coordinates/green_coordinates.h"
#include "core/coordinates/harmonic_coordinates.h"
#include "core/coordinates/mean_value_coordinates.h"
#include "core/coordinates/mean_value_coordinates_2d.h"
#include "core/coordinates/quad_mean_value_coordinates.h"
#include "core/coordinates/spherical_mean_value_coordinates.h"
#include "core/coordinates/somigliana_coordinates.h"
#include "core/base/thread_count.h"
#include "core/geometry/winding_number.h"

namespace cw {

namespace {
struct NamedMethod {
  CoordMethod method;
  const char* name;
};
// In the order of the enum.
const NamedMethod kCoordMethodNames[] = {
    {CoordMethod::Barycentric, "bary"},
    {CoordMethod::MeanValue, "mvc"},
    {CoordMethod::MeanValue2D, "mvc2d"},
    {CoordMethod::Harmonic, "hc"},
    {CoordMethod::Green, "gc"},
    {CoordMethod::QuadMeanValue, "qmvc"},
    {CoordMethod::SphericalMeanValue, "smvc"},
    {CoordMethod::MaximumEntropy, "mec"},
    {CoordMethod::Somigliana, "somig"},
};
}  // namespace

const std::vector<CoordMethod>& all_coord_methods() {
  static const std::vector<CoordMethod> methods = [] {
    std::vector<CoordMethod> all;
    for (const NamedMethod& m : kCoordMethodNames) all.push_back(m.method);
    return all;
  }();
  return methods;
}

CoordMethod parse_coord_method(const std::string& name) {
  std::string expected;
  for (const NamedMethod& m : kCoordMethodNames) {
    if (name == m.name) return m.method;
    expected += (expected.empty() ? "" : ", ") + std::string(m.name);
  }
  throw Error("unknown coordinate method '" + name + "' (expected one of " + expected + ")");
}

std::string coord_method_name(CoordMethod m) {
  for (const NamedMethod& n : kCoordMethodNames)
    if (n.method == m) return n.name;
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
    case CoordMethod::QuadMeanValue:
    case CoordMethod::SphericalMeanValue:
    case CoordMethod::MaximumEntropy:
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

// Triangle-only methods split polygon faces (fan triangulation); the user is told, since the result then
// depends on the diagonal chosen.
static void warn_if_triangulated(const Mesh& cage, CoordMethod method, std::vector<std::string>& warnings) {
  const auto polygons = std::count_if(cage.F.begin(), cage.F.end(), [](const auto& f) { return f.size() > 3; });
  if (polygons > 0)
    warnings.push_back(coord_method_name(method) + ": " + std::to_string(polygons) +
                       " polygon faces of the cage are split into triangles (the result depends on the "
                       "diagonals); qmvc keeps quads");
}

// The faces a tri/quad method works on: triangles and quads as they are, larger polygons fan-split
// (with a warning). Each quad must be a convex, unfolded bilinear patch: its four corner normals
// point to the same side.
static Polygons tri_quad_faces(const Mesh& cage, const std::string& method, std::vector<std::string>& warnings) {
  Polygons faces;
  int split = 0;
  for (size_t f = 0; f < cage.F.size(); ++f) {
    const auto& face = cage.F[f];
    if (face.size() <= 4) {
      faces.push_back(face);
    } else {
      ++split;
      for (size_t k = 1; k + 1 < face.size(); ++k) faces.push_back({face[0], face[k], face[k + 1]});
    }
    if (face.size() != 4) continue;
    Eigen::Vector3d corner_normal[4], sum = Eigen::Vector3d::Zero();
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d p = cage.V.row(face[k]), next = cage.V.row(face[(k + 1) % 4]),
                            prev = cage.V.row(face[(k + 3) % 4]);
      corner_normal[k] = (next - p).cross(prev - p);
      sum += corner_normal[k];
    }
    for (int k = 0; k < 4; ++k)
      if (!(corner_normal[k].dot(sum) > 1e-12 * corner_normal[k].norm() * sum.norm()))
        throw Error(cage.path, method + ": cage face " + std::to_string(f + 1) + " is not convex");
  }
  if (split > 0)
    warnings.push_back(method + ": " + std::to_string(split) +
                       " cage faces with more than 4 vertices are split into triangles");
  return faces;
}

static bool all_triangles(const Polygons& faces) {
  return std::all_of(faces.begin(), faces.end(), [](const auto& f) { return f.size() == 3; });
}

// MVC weights of V by the SIMD kernel, which counts the points outside the cage on the way.
static Eigen::MatrixXd mvc_weights(const Eigen::MatrixXd& V, const Mesh& cage, CageBinding& binding,
                                   const BindOptions& options, const ProgressFn& progress) {
  Eigen::VectorXd winding;
  Eigen::MatrixXd W = mean_value_coordinates(cage.V, binding.cage_triangles, V, options.threads, progress, &winding);
  binding.outside_count = count_outside(winding);
  return W;
}

// QMVC weights of V (the prior of mec too, then named so in messages). All-triangle cages go to the SIMD
// MVC kernel: QMVC is MVC on triangles (test_quad_mean_value_coordinates).
static Eigen::MatrixXd qmvc_weights(const Eigen::MatrixXd& V, const Mesh& cage, CageBinding& binding,
                                    const std::string& method, const BindOptions& options, const ProgressFn& progress) {
  const Polygons faces = tri_quad_faces(cage, method, binding.warnings);
  if (all_triangles(faces) && options.qmvc_samples >= 1 && options.qmvc_samples <= 256)
    return mvc_weights(V, cage, binding, options, progress);
  return quad_mean_value_coordinates(cage.V, faces, V, options.qmvc_samples, options.threads, progress);
}

// W of the methods on polygon faces (qmvc, smvc, mec), with mec's report and warnings in `binding`.
static Eigen::MatrixXd polygon_face_weights(const Eigen::MatrixXd& V, const Mesh& cage, CoordMethod method,
                                            const BindOptions& options, const ProgressFn& progress,
                                            CageBinding& binding) {
  if (method == CoordMethod::QuadMeanValue) return qmvc_weights(V, cage, binding, "qmvc", options, progress);
  if (method == CoordMethod::SphericalMeanValue) {
    // On an all-triangle cage SMVC is MVC (test_spherical_mean_value_coordinates): the SIMD MVC kernel.
    if (all_triangles(cage.F)) return mvc_weights(V, cage, binding, options, progress);
    return spherical_mean_value_coordinates(cage.V, cage.F, V, options.threads, progress);
  }
  Eigen::MatrixXd prior;
  if (options.mec_prior == CoordMethod::QuadMeanValue)
    prior = qmvc_weights(V, cage, binding, "mec", options, {});
  else if (options.mec_prior == CoordMethod::MeanValue)
    prior = mvc_weights(V, cage, binding, options, {});
  else
    throw Error("mec: the prior must be qmvc or mvc, not " + coord_method_name(options.mec_prior));
  Eigen::MatrixXd W = maximum_entropy_coordinates(cage.V, V, prior, &binding.mec, options.threads, progress);
  if (binding.mec.failed > 0) binding.warnings.push_back(mec_convergence_warning(binding.mec, options.mec_prior));
  return W;
}

void replace_mec_warning(std::vector<std::string>& warnings, const MecReport& first_block, const MecReport& total,
                         CoordMethod prior) {
  if (first_block.failed > 0)
    warnings.erase(std::remove(warnings.begin(), warnings.end(), mec_convergence_warning(first_block, prior)),
                   warnings.end());
  if (total.failed > 0) warnings.push_back(mec_convergence_warning(total, prior));
}

std::string mec_convergence_warning(const MecReport& report, CoordMethod prior) {
  return "mec: Newton did not converge for " + std::to_string(report.failed) + " of " +
         std::to_string(report.points) + " points (outside the convex hull of their prior's support); they keep the " +
         coord_method_name(prior) + " coordinates";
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
    case CoordMethod::QuadMeanValue:
    case CoordMethod::SphericalMeanValue:
    case CoordMethod::MaximumEntropy:
      throw Error(cage.path, coord_method_name(method) + " needs a closed 3D cage; use mvc2d for a 2D cage");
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

  if (method == CoordMethod::MeanValue || method == CoordMethod::Harmonic || method == CoordMethod::Green ||
      method == CoordMethod::Somigliana)
    warn_if_triangulated(cage, method, binding.warnings);

  switch (method) {
    case CoordMethod::QuadMeanValue:
    case CoordMethod::SphericalMeanValue:
    case CoordMethod::MaximumEntropy:
      binding.outside_count = -1;  // not counted yet: the MVC kernel counts on the way, if it runs
      binding.W = WeightMatrix::from_dense(polygon_face_weights(V, cage, method, options, progress, binding));
      if (binding.outside_count < 0)
        binding.outside_count = count_outside(winding_number(cage.V, binding.cage_triangles, V, options.threads));
      return binding;
    case CoordMethod::MeanValue:
      binding.W = WeightMatrix::from_dense(mvc_weights(V, cage, binding, options, progress));
      return binding;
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
