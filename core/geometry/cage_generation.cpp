#include "core/geometry/cage_generation.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>

#include "core/base/error.h"
#include "core/base/thread_count.h"
#include "core/geometry/cage_validation.h"
#include "core/geometry/closest_point.h"
#include "core/geometry/convex_hull.h"
#include "core/geometry/enclosing_simplification.h"
#include "core/geometry/mesh_checks.h"
#include "core/geometry/offset_surface.h"
#include "core/geometry/winding_number.h"

namespace cw {
namespace {

using Vec3 = Eigen::Vector3d;

// Default clearance (fraction of the diagonal) and the offset grid's cells along the diagonal.
constexpr double kDefaultOffset = 0.003;
constexpr double kGridCells = 48;

// Vertices plus points on a barycentric lattice of every face longer than `spacing` (fan triangles).
Eigen::MatrixXd surface_samples(const Mesh& mesh, double spacing) {
  std::vector<Vec3> extra;
  const Eigen::MatrixXi T = triangulate(mesh.F);
  for (Eigen::Index t = 0; t < T.rows(); ++t) {
    const Vec3 a = mesh.V.row(T(t, 0)), b = mesh.V.row(T(t, 1)), c = mesh.V.row(T(t, 2));
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const int m = int(std::min(512.0, std::ceil(longest / spacing)));
    if (m <= 1) continue;
    for (int i = 0; i <= m; ++i)
      for (int j = 0; i + j <= m; ++j) {
        if ((i == 0 && j == 0) || (i == m && j == 0) || (i == 0 && j == m)) continue;  // the corners
        extra.push_back(a + (b - a) * (double(i) / m) + (c - a) * (double(j) / m));
      }
  }
  Eigen::MatrixXd S(mesh.V.rows() + Eigen::Index(extra.size()), 3);
  S.topRows(mesh.V.rows()) = mesh.V;
  for (size_t i = 0; i < extra.size(); ++i) S.row(mesh.V.rows() + Eigen::Index(i)) = extra[i].transpose();
  return S;
}

Eigen::MatrixXd with_mirror_image(const Eigen::MatrixXd& S, int axis, double center) {
  Eigen::MatrixXd out(2 * S.rows(), 3);
  out.topRows(S.rows()) = S;
  out.bottomRows(S.rows()) = S;
  out.bottomRows(S.rows()).col(axis) = (2.0 * center - S.col(axis).array()).matrix();
  return out;
}

// Hash of positions in cells of `cell`, for near-duplicate look-ups.
struct PointHash {
  double cell;
  std::unordered_map<int64_t, std::vector<int>> bins;
  static int64_t key(int64_t x, int64_t y, int64_t z) {  // wrapping (unsigned) hash of the cell
    return int64_t((uint64_t(x) * 73856093u) ^ (uint64_t(y) * 19349663u) ^ (uint64_t(z) * 83492791u));
  }
  PointHash(const Eigen::MatrixXd& P, double cell_size) : cell(cell_size) {
    for (Eigen::Index i = 0; i < P.rows(); ++i) {
      const Eigen::Vector3d q = P.row(i).transpose() / cell;
      bins[key(std::llround(q.x()), std::llround(q.y()), std::llround(q.z()))].push_back(int(i));
    }
  }
  template <class Fn>
  void near(const Vec3& p, Fn&& fn) const {
    const Eigen::Vector3d q = p / cell;
    const int64_t x = std::llround(q.x()), y = std::llround(q.y()), z = std::llround(q.z());
    for (int64_t dz = -1; dz <= 1; ++dz)
      for (int64_t dy = -1; dy <= 1; ++dy)
        for (int64_t dx = -1; dx <= 1; ++dx) {
          auto it = bins.find(key(x + dx, y + dy, z + dz));
          if (it != bins.end())
            for (int i : it->second) fn(i);
        }
  }
};

int unmatched_mirror_images(const Eigen::MatrixXd& P, int axis, double center, double tolerance) {
  const PointHash hash(P, std::max(tolerance, 1e-300));
  int unmatched = 0;
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    Vec3 m = P.row(i).transpose();
    m[axis] = 2.0 * center - m[axis];
    bool found = false;
    hash.near(m, [&](int j) { found |= (Vec3(P.row(j).transpose()) - m).norm() <= tolerance; });
    unmatched += !found;
  }
  return unmatched;
}

// Uniform grid of points (CSR cells) for nearest-point queries.
class NearestPoint {
 public:
  NearestPoint(const Eigen::MatrixXd& P, double cell) : P_(P), cell_(cell) {
    lo_ = P.colwise().minCoeff().transpose();
    const Vec3 hi = P.colwise().maxCoeff().transpose();
    for (int c = 0; c < 3; ++c) dims_[c] = std::max(1, int(std::ceil((hi[c] - lo_[c]) / cell_)) + 1);
    start_.assign(size_t(dims_.prod()) + 1, 0);
    for (Eigen::Index i = 0; i < P.rows(); ++i) ++start_[size_t(cell_index(P.row(i).transpose())) + 1];
    for (size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    items_.resize(size_t(P.rows()));
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (Eigen::Index i = 0; i < P.rows(); ++i) items_[size_t(fill[size_t(cell_index(P.row(i).transpose()))]++)] = int(i);
  }
  // Index of the point nearest to q (searching rings of cells until no nearer one can exist).
  int nearest(const Vec3& q) const {
    const Eigen::Vector3i c = cell_of(q);
    int best = -1;
    double best_d2 = std::numeric_limits<double>::infinity();
    for (int r = 0;; ++r) {
      for (int z = c.z() - r; z <= c.z() + r; ++z)
        for (int y = c.y() - r; y <= c.y() + r; ++y)
          for (int x = c.x() - r; x <= c.x() + r; ++x) {
            if (std::max({std::abs(x - c.x()), std::abs(y - c.y()), std::abs(z - c.z())}) != r) continue;
            if (x < 0 || y < 0 || z < 0 || x >= dims_.x() || y >= dims_.y() || z >= dims_.z()) continue;
            const size_t id = size_t((z * dims_.y() + y) * dims_.x() + x);
            for (int k = start_[id]; k < start_[id + 1]; ++k) {
              const double d2 = (Vec3(P_.row(items_[size_t(k)]).transpose()) - q).squaredNorm();
              if (d2 < best_d2) best_d2 = d2, best = items_[size_t(k)];
            }
          }
      // every point in a ring beyond r is at least r cells away from q's cell
      if (best >= 0 && std::sqrt(best_d2) <= r * cell_) return best;
      if (r > dims_.maxCoeff() + 1) return best;
    }
  }

 private:
  Eigen::Vector3i cell_of(const Vec3& p) const {
    Eigen::Vector3i c;
    for (int k = 0; k < 3; ++k) c[k] = int(std::floor((p[k] - lo_[k]) / cell_));
    return c;
  }
  int cell_index(const Vec3& p) const {
    Eigen::Vector3i c = cell_of(p);
    for (int k = 0; k < 3; ++k) c[k] = std::clamp(c[k], 0, dims_[k] - 1);
    return (c.z() * dims_.y() + c.y()) * dims_.x() + c.x();
  }
  const Eigen::MatrixXd& P_;
  double cell_;
  Vec3 lo_;
  Eigen::Vector3i dims_;
  std::vector<int> start_, items_;
};

// Moves every vertex of the offset surface to the distance `target` from its nearest sample, along the
// line from that sample (a few rounds, as the nearest sample changes): the grid's margin is taken back,
// so the surface is as tight as a much finer grid would make it. Mirror partners move as mirror images.
Eigen::MatrixXd tighten(const OffsetSurface& surface, const Eigen::MatrixXd& samples, double target, double cell,
                        int axis, double center) {
  const NearestPoint nearest(samples, cell);
  Eigen::MatrixXd V = surface.V;
  const bool mirrored = axis >= 0 && surface.mirror_partner.size() == size_t(V.rows());
  for (int round = 0; round < 3; ++round)
    for (Eigen::Index v = 0; v < V.rows(); ++v) {
      if (mirrored && V(v, axis) < center) continue;  // set from its partner below
      const Vec3 x = V.row(v).transpose();
      const Vec3 s = samples.row(nearest.nearest(x)).transpose();
      const double d = (x - s).norm();
      if (d > target) V.row(v) = (s + (x - s) * (target / d)).transpose();
    }
  if (mirrored)
    for (Eigen::Index v = 0; v < V.rows(); ++v) {
      const int m = surface.mirror_partner[size_t(v)];
      if (m == int(v)) V(v, axis) = center;
      else if (V(v, axis) < center) {
        V.row(v) = V.row(m);
        V(v, axis) = 2.0 * center - V(m, axis);
      }
    }
  return V;
}

}  // namespace

int detect_mirror_axis(const Mesh& mesh, double tolerance) {
  const Eigen::MatrixXd& V = mesh.V;
  if (V.rows() == 0) return -1;
  const double diag = bbox_diagonal(V);
  if (!(diag > 0)) return -1;
  const Vec3 center = 0.5 * (bbox_min(V) + bbox_max(V));
  const Eigen::MatrixXi T = triangulate(mesh.F);
  for (int axis = 0; axis < 3; ++axis) {
    // vertices paired exactly, or every mirrored vertex on the surface (symmetric shapes meshed
    // without a symmetric triangulation)
    if (unmatched_mirror_images(V, axis, center[axis], tolerance * diag) == 0) return axis;
    if (T.rows() == 0) continue;
    Eigen::MatrixXd M = V;
    M.col(axis) = (2.0 * center[axis] - V.col(axis).array()).matrix();
    if (distances_to_surface(M, V, T, 2.0 * tolerance * diag).maxCoeff() <= tolerance * diag) return axis;
  }
  return -1;
}

Eigen::VectorXd distances_to_surface(const Eigen::MatrixXd& points, const Eigen::MatrixXd& V, const Eigen::MatrixXi& T,
                                     double radius) {
  Eigen::VectorXd out = Eigen::VectorXd::Constant(points.rows(), radius);
  if (points.rows() == 0 || T.rows() == 0) return out;
  // Triangles binned by their boxes grown by the radius; a point looks only at its own cell.
  Eigen::AlignedBox3d domain;
  for (Eigen::Index i = 0; i < points.rows(); ++i) domain.extend(Vec3(points.row(i).transpose()));
  const double cell = std::max(radius, domain.diagonal().norm() / 64.0) + 1e-300;
  const Vec3 lo = domain.min();
  Eigen::Vector3i dims;
  for (int c = 0; c < 3; ++c) dims[c] = std::max(1, int(std::ceil(domain.sizes()[c] / cell)) + 1);
  auto cell_of = [&](const Vec3& p) {
    Eigen::Vector3i g;
    for (int k = 0; k < 3; ++k) g[k] = std::clamp(int(std::floor((p[k] - lo[k]) / cell)), 0, dims[k] - 1);
    return g;
  };
  std::vector<std::vector<int>> bins(size_t(dims.prod()));
  for (Eigen::Index t = 0; t < T.rows(); ++t) {
    Eigen::AlignedBox3d box;
    for (int k = 0; k < 3; ++k) box.extend(Vec3(V.row(T(t, k)).transpose()));
    box.min().array() -= radius;
    box.max().array() += radius;
    if (!box.intersects(domain)) continue;
    const Eigen::Vector3i a = cell_of(box.min()), b = cell_of(box.max());
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int x = a.x(); x <= b.x(); ++x) bins[size_t((z * dims.y() + y) * dims.x() + x)].push_back(int(t));
  }
  parallel_ranges(points.rows(), 0, 256, [&](Eigen::Index begin, Eigen::Index end, int) {
    for (Eigen::Index i = begin; i < end; ++i) {
      const Vec3 p = points.row(i).transpose();
      const Eigen::Vector3i g = cell_of(p);
      double best = radius;
      for (int t : bins[size_t((g.z() * dims.y() + g.y()) * dims.x() + g.x())])
        best = std::min(best, point_triangle_distance(p, V.row(T(t, 0)).transpose(), V.row(T(t, 1)).transpose(),
                                                      V.row(T(t, 2)).transpose()));
      out[i] = best;
    }
  });
  return out;
}

double min_distance_to_surface(const Eigen::MatrixXd& points, const Eigen::MatrixXd& V, const Eigen::MatrixXi& T,
                               double radius) {
  return points.rows() ? distances_to_surface(points, V, T, radius).minCoeff() : radius;
}

CageGuarantees check_cage_guarantees(const Eigen::MatrixXd& points, const Mesh& cage, double clearance,
                                     int max_triangles, int mirror_axis, double mirror_center) {
  CageGuarantees g;
  for (const auto& f : cage.F)
    if (f.size() != 3) {
      g.problem = "the cage has a face that is not a triangle";
      return g;
    }
  const Eigen::MatrixXi T = triangulate(cage.F);
  const Eigen::MatrixXd& V = cage.V;
  if (T.rows() == 0 || !V.allFinite()) {
    g.problem = "the cage is empty or not finite";
    return g;
  }
  if (int(T.rows()) > max_triangles) {
    g.problem = "the cage has " + std::to_string(T.rows()) + " triangles, more than " + std::to_string(max_triangles);
    return g;
  }
  const std::string topology = closed_manifold_problem(V, T);
  if (!topology.empty()) {
    g.problem = "the cage is not a closed oriented 2-manifold: " + topology;
    return g;
  }
  const double diag = bbox_diagonal(V);
  for (Eigen::Index t = 0; t < T.rows(); ++t) {
    const Vec3 a = V.row(T(t, 0)), b = V.row(T(t, 1)), c = V.row(T(t, 2));
    if (!((b - a).cross(c - a).norm() > 1e-12 * diag * diag)) {
      g.problem = "cage face " + std::to_string(t + 1) + " is degenerate";
      return g;
    }
  }
  if (!(signed_volume(V, T) > 0)) {
    g.problem = "the cage does not face outward (volume <= 0)";
    return g;
  }
  g.intersecting_pairs = int(self_intersecting_pairs(V, T, 1000).size());
  if (g.intersecting_pairs) {
    g.problem = "the cage intersects itself (" + std::to_string(g.intersecting_pairs) + " face pairs)";
    return g;
  }
  if (points.rows()) {
    const Eigen::VectorXd w = winding_number(V, T, points);
    g.min_winding = w.minCoeff();
    g.points_outside = int((w.array() <= 0.5).count());
    if (g.points_outside) {
      g.problem = std::to_string(g.points_outside) + " mesh vertices are outside the cage";
      return g;
    }
    g.min_clearance = min_distance_to_surface(points, V, T, 4.0 * clearance + 1e-9 * diag);
    if (g.min_clearance < clearance) {
      g.problem = "a mesh vertex is " + std::to_string(g.min_clearance) + " from the cage, less than the clearance " +
                  std::to_string(clearance);
      return g;
    }
  }
  if (mirror_axis >= 0) {
    g.unpaired_vertices = unmatched_mirror_images(V, mirror_axis, mirror_center, 1e-12 * diag);
    if (g.unpaired_vertices) {
      g.problem = std::to_string(g.unpaired_vertices) + " cage vertices have no mirror partner";
      return g;
    }
  }
  return g;
}

Mesh generate_cage(const Mesh& mesh, const CageGenerationOptions& opt, CageGenerationReport* report_out) {
  const auto start = std::chrono::steady_clock::now();
  auto since = [](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  };
  const std::string& path = mesh.path;
  if (mesh.V.rows() == 0) throw Error(path, "the mesh is empty: no vertices to enclose");
  check_mesh(mesh);
  if (opt.max_triangles < 4) throw Error(path, "a cage needs at least 4 triangles (asked for " +
                                                   std::to_string(opt.max_triangles) + ")");
  if (!(opt.offset >= 0 && opt.offset <= 1)) throw Error(path, "the cage offset must be between 0 and 1 (a fraction of the diagonal)");
  const double diag = bbox_diagonal(mesh.V);
  const double scale = std::max(1.0, mesh.V.cwiseAbs().maxCoeff());
  if (!(diag > 1e-12 * scale)) throw Error(path, "the mesh is degenerate: all its vertices are at one point");
  auto progress = [&](const char* stage, double f) {
    if (opt.progress && !opt.progress(stage, f)) throw Error(path, "cage generation cancelled");
  };

  CageGenerationReport report;
  report.diagonal = diag;
  const Vec3 center = 0.5 * (bbox_min(mesh.V) + bbox_max(mesh.V));
  int axis = -1;
  switch (opt.symmetry) {
    case CageSymmetry::automatic: axis = detect_mirror_axis(mesh); break;
    case CageSymmetry::x: axis = 0; break;
    case CageSymmetry::y: axis = 1; break;
    case CageSymmetry::z: axis = 2; break;
    case CageSymmetry::none: axis = -1; break;
  }
  report.symmetry_axis = axis;

  const double clearance = (opt.offset > 0 ? opt.offset : kDefaultOffset) * diag;
  // The grid only has to resolve the parts: tightening takes its margin back afterwards.
  const double h = std::max(diag / kGridCells, 0.5 * clearance);
  report.requested_clearance = clearance;
  progress("sampling", 0);
  Eigen::MatrixXd seeds = surface_samples(mesh, 0.5 * h);
  Eigen::MatrixXd checks = surface_samples(mesh, std::max(2.0 * h, clearance));
  if (axis >= 0) {
    seeds = with_mirror_image(seeds, axis, center[axis]);
    checks = with_mirror_image(checks, axis, center[axis]);
  }

  // The offset surface, grown by a grid step until it keeps the clearance at every sample.
  OffsetSurfaceOptions so;
  so.spacing = h;
  so.closing = 0;
  so.mirror_axis = axis;
  so.mirror_center = axis >= 0 ? center[axis] : 0.0;
  OffsetSurface surface;
  for (int attempt = 0;; ++attempt) {
    progress("offset surface", attempt / 4.0);
    so.offset = clearance + (1.0 + attempt) * h;
    surface = offset_surface(seeds, so);
    const double d = min_distance_to_surface(checks, surface.V, surface.F, 2.0 * clearance);
    if (d >= clearance) break;
    if (attempt == 3) throw Error(path, "could not build an offset surface with the requested clearance");
  }
  // Take back the grid margin where that keeps the surface valid.
  {
    progress("tightening", 0);
    OffsetSurface tight = surface;
    tight.V = tighten(surface, checks, clearance + 0.2 * h, h, axis, so.mirror_center);
    // Where tightening made faces cross (both sides of a narrow gap pulled into it), put the vertices
    // of the crossing faces and their neighbours back, until nothing crosses.
    std::vector<std::vector<int>> vertex_faces(size_t(tight.V.rows()));
    for (Eigen::Index t = 0; t < tight.F.rows(); ++t)
      for (int k = 0; k < 3; ++k) vertex_faces[size_t(tight.F(t, k))].push_back(int(t));
    bool valid = false;
    for (int round = 0; round < 8 && !valid; ++round) {
      const auto pairs = self_intersecting_pairs(tight.V, tight.F);
      valid = pairs.empty();
      std::vector<int> restore;
      for (const auto& [s0, s1] : pairs)
        for (int t : {s0, s1})
          for (int k = 0; k < 3; ++k)
            for (int f : vertex_faces[size_t(tight.F(t, k))])
              for (int j = 0; j < 3; ++j) restore.push_back(tight.F(f, j));
      for (int v : restore) {
        tight.V.row(v) = surface.V.row(v);
        if (axis >= 0) tight.V.row(surface.mirror_partner[size_t(v)]) = surface.V.row(surface.mirror_partner[size_t(v)]);
      }
    }
    if (valid && min_distance_to_surface(checks, tight.V, tight.F, 2.0 * clearance) >= clearance)
      surface = std::move(tight);
    else
      report.warnings.push_back("the offset surface could not be tightened; the cage is looser");
  }
  report.initial_triangles = int(surface.F.rows());
  report.seconds_surface = since(start);
  const auto simplify_start = std::chrono::steady_clock::now();

  EnclosingSimplificationOptions eo;
  eo.max_faces = opt.max_triangles;
  eo.clearance = clearance;
  eo.mirror_partner = surface.mirror_partner;
  eo.mirror_axis = axis;
  eo.mirror_center = so.mirror_center;
  eo.progress = [&](double f) { return !opt.progress || opt.progress("simplifying", f); };
  Eigen::MatrixXd CV = surface.V;
  Eigen::MatrixXi CF = surface.F;
  const EnclosingSimplificationResult simplified = simplify_enclosing(CV, CF, checks, eo);
  if (simplified.cancelled) throw Error(path, "cage generation cancelled");
  if (!simplified.reached)
    throw Error(path, "no valid cage with at most " + std::to_string(opt.max_triangles) +
                          " triangles was found; the smallest has " + std::to_string(simplified.faces) +
                          ": allow at least that many triangles, or a larger offset");

  Mesh cage;
  cage.V = CV;
  cage.F.resize(size_t(CF.rows()));
  for (Eigen::Index t = 0; t < CF.rows(); ++t) cage.F[size_t(t)] = {CF(t, 0), CF(t, 1), CF(t, 2)};
  cage.path = path.empty() ? std::string("generated cage") : path + " (generated cage)";

  report.seconds_simplify = since(simplify_start);
  const auto check_start = std::chrono::steady_clock::now();
  progress("checking", 0);
  // Independent check of every guarantee (a slightly smaller clearance absorbs rounding in distances).
  const CageGuarantees g =
      check_cage_guarantees(mesh.V, cage, clearance * (1 - 1e-9), opt.max_triangles, axis, so.mirror_center);
  if (!g.problem.empty()) throw Error(path, "the generated cage failed its check: " + g.problem);
  const CageReport validation = validate_cage(cage);
  if (validation.flipped) throw Error(path, "the generated cage failed its check: it faced inward");

  report.seconds_check = since(check_start);
  const Eigen::MatrixXi MT = triangulate(mesh.F);
  report.triangles = int(CF.rows());
  report.vertices = int(CV.rows());
  report.volume = validation.volume;
  if (MT.rows() && closed_manifold_problem(mesh.V, MT).empty() && std::abs(signed_volume(mesh.V, MT)) > 0) {
    report.reference_volume = std::abs(signed_volume(mesh.V, MT));
  } else {
    report.reference_volume = convex_hull_volume(mesh.V);
    report.reference_is_hull = true;
  }
  report.volume_ratio = report.reference_volume > 0 ? report.volume / report.reference_volume : 0.0;
  report.clearance = g.min_clearance;
  report.seconds = since(start);
  if (report_out) *report_out = report;
  return cage;
}

}  // namespace cw
