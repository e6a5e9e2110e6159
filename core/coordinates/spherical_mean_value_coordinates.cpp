#include "core/coordinates/spherical_mean_value_coordinates.h"

#include <Eigen/Geometry>
#include <cmath>
#include <string>
#include <vector>

#include "core/base/error.h"
#include "core/base/thread_count.h"
#include "core/coordinates/spherical_polygon.h"

namespace cw {
namespace {

using Vec3 = Eigen::Vector3d;

constexpr double kOnSurface = 1e-12;  // times the cage diagonal: on a vertex, edge or face

// When eta lies on a planar face (within tol), the face's interpolation: linear on an edge, the 2D mean
// value coordinates inside (signed half-angle tangents, so non-convex faces work). Returns false when
// eta is not on the face.
bool on_face_weights(const Eigen::MatrixXd& CV, const std::vector<int>& face, const Vec3& eta, double tol,
                     Eigen::RowVectorXd& row) {
  const int n = static_cast<int>(face.size());
  Vec3 normal = Vec3::Zero();  // Newell's normal
  for (int i = 0; i < n; ++i) {
    const Vec3 a = CV.row(face[i]), b = CV.row(face[(i + 1) % n]);
    normal += a.cross(b);
  }
  const double area2 = normal.norm();
  if (area2 == 0) return false;
  normal /= area2;
  const Vec3 p0 = CV.row(face[0]);
  for (int i = 0; i < n; ++i)
    if (std::abs((CV.row(face[i]).transpose() - p0).dot(normal)) > tol) return false;  // not planar
  if (std::abs((eta - p0).dot(normal)) > tol) return false;
  std::vector<Vec3> x(static_cast<size_t>(n));
  std::vector<double> r(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    x[static_cast<size_t>(i)] = CV.row(face[i]).transpose() - eta;
    r[static_cast<size_t>(i)] = x[static_cast<size_t>(i)].norm();
  }
  double winding = 0;
  std::vector<double> tan_half(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const Vec3 &a = x[static_cast<size_t>(i)], &b = x[static_cast<size_t>((i + 1) % n)];
    const Vec3 e = b - a;
    const double t = std::clamp(-a.dot(e) / e.squaredNorm(), 0.0, 1.0);
    if ((a + t * e).norm() <= tol) {  // on edge i
      row.setZero();
      row[face[i]] = 1 - t;
      row[face[(i + 1) % n]] += t;
      return true;
    }
    const double sine = normal.dot(a.cross(b)), cosine = a.dot(b);
    winding += std::atan2(sine, cosine);
    tan_half[static_cast<size_t>(i)] = sine / (r[static_cast<size_t>(i)] * r[static_cast<size_t>((i + 1) % n)] + cosine);
  }
  if (std::abs(winding) < M_PI) return false;  // in the face's plane, outside it
  row.setZero();
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const double w = (tan_half[static_cast<size_t>((i + n - 1) % n)] + tan_half[static_cast<size_t>(i)]) /
                     r[static_cast<size_t>(i)];
    row[face[i]] += w;
    sum += w;
  }
  row /= sum;
  return true;
}

// Per-thread scratch of smvc_point (sized once per thread, no allocation per point).
struct Scratch {
  std::vector<Vec3> u, fu, across;     // per cage vertex: direction from eta; per face vertex: it, s x it
  std::vector<double> r, inv_r, mu, sine_of;  // per cage vertex: distance, its inverse; per face vertex: mu_k, |s x u_k|
  std::vector<Vec3> edge_terms;        // fast: per cage edge, its term of the faces' mean vectors
};

// Fast path for a triangle face: its MVC (Ju et al. 2005, Cramer on sum w_i d_i = m), which is what the
// general formula gives on a triangle (test_spherical_mean_value_coordinates). Returns false, adding
// nothing, for eta near the triangle's plane (|det| small against r0 r1 r2), left to the general path.
bool triangle_weights(const std::vector<int>& face, const Vec3* fu, const Vec3& m, const std::vector<double>& r,
                      Eigen::RowVectorXd& row) {
  Vec3 d[3];
  for (int k = 0; k < 3; ++k) d[k] = r[static_cast<size_t>(face[k])] * fu[k];
  const double det = d[0].dot(d[1].cross(d[2]));
  const double scale = r[static_cast<size_t>(face[0])] * r[static_cast<size_t>(face[1])] * r[static_cast<size_t>(face[2])];
  if (!(std::abs(det) > 1e-6 * scale)) return false;
  row[face[0]] += m.dot(d[1].cross(d[2])) / det;
  row[face[1]] += d[0].dot(m.cross(d[2])) / det;
  row[face[2]] += d[0].dot(d[1].cross(m)) / det;
  return true;
}

// One point's row. `fast`: half-angle tangents from cross/dot products; otherwise angles first.
template <bool fast>
void smvc_point(const Eigen::MatrixXd& CV, const Polygons& F, const PolygonEdges& edges, const Vec3& eta, double tol,
                Scratch& scratch, Eigen::RowVectorXd& row) {
  std::vector<Vec3>&u = scratch.u, &fu = scratch.fu, &across = scratch.across;
  std::vector<double>&r = scratch.r, &inv_r = scratch.inv_r, &mu = scratch.mu, &sine_of = scratch.sine_of;
  const Eigen::Index nc = CV.rows();
  row.setZero(nc);
  u.resize(static_cast<size_t>(nc));
  r.resize(static_cast<size_t>(nc));
  inv_r.resize(static_cast<size_t>(nc));
  for (Eigen::Index i = 0; i < nc; ++i) {
    const Vec3 d = CV.row(i).transpose() - eta;
    r[static_cast<size_t>(i)] = d.norm();
    if (r[static_cast<size_t>(i)] <= tol) {
      row[i] = 1;
      return;
    }
    inv_r[static_cast<size_t>(i)] = 1 / r[static_cast<size_t>(i)];
    u[static_cast<size_t>(i)] = d * inv_r[static_cast<size_t>(i)];
  }
  if (fast) edge_mean_terms(edges, u, scratch.edge_terms);  // each edge once, for both of its faces
  for (size_t f = 0; f < F.size(); ++f) {
    const auto& face = F[f];
    const int n = static_cast<int>(face.size());
    fu.resize(static_cast<size_t>(n));
    mu.resize(static_cast<size_t>(n));
    for (int k = 0; k < n; ++k) fu[static_cast<size_t>(k)] = u[static_cast<size_t>(face[k])];
    const Vec3 m = fast ? face_mean_vector(edges, scratch.edge_terms, f, static_cast<size_t>(n))
                        : spherical_mean_vector(fu.data(), n);
    if (fast && n == 3 && triangle_weights(face, fu.data(), m, r, row)) continue;
    const double mlen = m.norm();
    // Seen edge-on (m = 0) or from on the face (the denominator below vanishes): the face's own
    // interpolation if eta is on it. The reference always checks.
    if ((mlen <= 1e-13 || !fast) && on_face_weights(CV, face, eta, tol, row)) return;
    if (mlen <= 1e-13) continue;  // in the face's plane beside it: no solid angle
    const Vec3 s = m / mlen;
    // fast: s x u_k and its length (sin theta_k) once per vertex, shared by the two half angles at u_k.
    if (fast) {
      across.resize(static_cast<size_t>(n));
      sine_of.resize(static_cast<size_t>(n));
      for (int k = 0; k < n; ++k) {
        across[static_cast<size_t>(k)] = s.cross(fu[static_cast<size_t>(k)]);
        sine_of[static_cast<size_t>(k)] = across[static_cast<size_t>(k)].norm();
      }
    }
    // tan(alpha_k / 2) for the angle at s from vertex k to vertex k+1 (signed about s).
    auto tan_half = [&](int k) {
      const size_t k1 = static_cast<size_t>((k + 1) % n);
      if (fast) {
        const Vec3 &a = across[static_cast<size_t>(k)], &b = across[k1];
        return s.dot(a.cross(b)) / (sine_of[static_cast<size_t>(k)] * sine_of[k1] + a.dot(b));
      }
      const Vec3 a = s.cross(fu[static_cast<size_t>(k)]), b = s.cross(fu[k1]);
      return std::tan(0.5 * std::atan2(s.dot(a.cross(b)), a.dot(b)));
    };
    double denominator = 0, magnitude = 0, previous = tan_half(n - 1);
    int at_vertex = -1;
    for (int k = 0; k < n; ++k) {
      const double next = tan_half(k);
      const Vec3& uk = fu[static_cast<size_t>(k)];
      const double sine =
          fast ? sine_of[static_cast<size_t>(k)] : std::sin(std::acos(std::clamp(s.dot(uk), -1.0, 1.0)));
      if (sine <= 1e-14) at_vertex = k;
      mu[static_cast<size_t>(k)] = (previous + next) / sine;
      denominator += mu[static_cast<size_t>(k)] * s.dot(uk);
      magnitude += std::abs(mu[static_cast<size_t>(k)]);
      previous = next;
    }
    if (fast && std::abs(denominator) <= 1e-9 * magnitude && on_face_weights(CV, face, eta, tol, row)) return;
    if (at_vertex >= 0) {  // m points at a vertex: all of it is that vertex's
      const size_t k = static_cast<size_t>(at_vertex);
      row[face[k]] += mlen / fu[k].dot(s) / r[static_cast<size_t>(face[k])];
      continue;
    }
    bool finite = std::isfinite(denominator) && denominator != 0;
    for (int k = 0; k < n && finite; ++k) finite = std::isfinite(mu[static_cast<size_t>(k)]);
    if (!finite) {
      // A sliver seen edge-on (m along one of its edges): the formula is 0/0 there. Its fan triangles'
      // MVC (Cramer on sum w_i d_i = m, exact for a triangle) gives the same small contribution.
      for (int k = 1; k + 1 < n; ++k) {
        const int t[3] = {face[0], face[k], face[k + 1]};
        Vec3 d[3], tu[3];
        for (int j = 0; j < 3; ++j) {
          tu[j] = u[static_cast<size_t>(t[j])];
          d[j] = r[static_cast<size_t>(t[j])] * tu[j];
        }
        const double det = d[0].dot(d[1].cross(d[2]));
        if (det == 0) continue;
        const Vec3 mt = spherical_mean_vector(tu, 3);
        row[t[0]] += mt.dot(d[1].cross(d[2])) / det;
        row[t[1]] += d[0].dot(mt.cross(d[2])) / det;
        row[t[2]] += d[0].dot(d[1].cross(mt)) / det;
      }
      continue;
    }
    const double scale = mlen / denominator;  // one division per face, not two per vertex
    for (int k = 0; k < n; ++k) row[face[k]] += scale * mu[static_cast<size_t>(k)] * inv_r[static_cast<size_t>(face[k])];
  }
  row /= row.sum();
}

void check_faces(const Eigen::MatrixXd& CV, const Polygons& F) {
  for (size_t f = 0; f < F.size(); ++f) {
    if (F[f].size() < 3) throw Error("smvc: cage face " + std::to_string(f + 1) + " has fewer than 3 vertices");
    Vec3 newell = Vec3::Zero();
    for (size_t k = 0; k < F[f].size(); ++k) {
      const int i = F[f][k], j = F[f][(k + 1) % F[f].size()];
      if (i < 0 || i >= CV.rows() || j < 0 || j >= CV.rows()) throw Error("smvc: cage face index out of range");
      newell += Vec3(CV.row(i)).cross(Vec3(CV.row(j)));
    }
    if (!(newell.norm() > 1e-14 * std::pow(bbox_diagonal(CV), 2)))
      throw Error("smvc: cage face " + std::to_string(f + 1) + " has zero area");
  }
}

}  // namespace

Eigen::MatrixXd spherical_mean_value_coordinates(const Eigen::MatrixXd& CV, const Polygons& F,
                                                 const Eigen::MatrixXd& P, int threads,
                                                 const std::function<bool(double)>& progress) {
  check_faces(CV, F);
  const double tol = kOnSurface * bbox_diagonal(CV);
  const PolygonEdges edges = polygon_edges(F);
  Eigen::MatrixXd W(P.rows(), CV.rows());
  parallel_chunks(P.rows(), threads, 32, progress, [&](Eigen::Index begin, Eigen::Index end, int) {
    Scratch scratch;
    Eigen::RowVectorXd row;
    Eigen::MatrixXd block(end - begin, CV.rows());  // written into column-major W a column at a time
    for (Eigen::Index i = begin; i < end; ++i) {
      smvc_point<true>(CV, F, edges, P.row(i).transpose(), tol, scratch, row);
      block.row(i - begin) = row;
    }
    W.middleRows(begin, end - begin) = block;
  });
  return W;
}

Eigen::MatrixXd spherical_mean_value_coordinates_reference(const Eigen::MatrixXd& CV, const Polygons& F,
                                                           const Eigen::MatrixXd& P) {
  check_faces(CV, F);
  const double tol = kOnSurface * bbox_diagonal(CV);
  Eigen::MatrixXd W(P.rows(), CV.rows());
  Scratch scratch;
  Eigen::RowVectorXd row;
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    smvc_point<false>(CV, F, PolygonEdges{}, P.row(i).transpose(), tol, scratch, row);
    W.row(i) = row;
  }
  return W;
}

}  // namespace cw
