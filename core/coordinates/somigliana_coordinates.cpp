#include "core/coordinates/somigliana_coordinates.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "core/base/error.h"
#include "core/base/thread_count.h"
#include "core/coordinates/green_coordinates.h"
#include "core/geometry/closest_point.h"
#include "core/geometry/mesh.h"  // bbox_diagonal

namespace cw {

namespace {

using Eigen::Index;
using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;
constexpr double kInv4Pi = 1.0 / (4 * kPi);
constexpr double kOnLineTol = 1e-24;  // squared distance to an edge's line, relative to its squared length
constexpr double kNear = 1e-6;        // near-cage band, in bounding-box diagonals

// Edge integrals along a cage edge from a to a + len e, for the point x (s measured along e from the foot
// of x on the edge's line, R = distance to x, R0 = distance of x to the line):
//   L = int 1/R ds, J = int 1/R^3 ds, K1 = int s/R^3 ds, K2 = int s^2/R^3 ds, D = int s/R ds.
struct EdgeIntegrals {
  double L = 0, J = 0, K1 = 0, K2 = 0, D = 0;
  // The same edge walked the other way: s -> -s flips the odd integrals.
  EdgeIntegrals reversed() const { return {L, J, -K1, K2, -D}; }
};

EdgeIntegrals edge_integrals(const Vector3d& x, const Vector3d& a, const Vector3d& e, double len) {
  const Vector3d da = a - x;
  const double sm = da.dot(e), sp = sm + len;
  const double Rm = da.norm(), Rp = (da + len * e).norm();
  const double R0sq = da.cross(e).squaredNorm();
  EdgeIntegrals I;
  I.K1 = 1 / Rm - 1 / Rp;
  I.D = Rp - Rm;
  if (!(R0sq > kOnLineTol * len * len)) {
    // x on the edge's line (outside the edge: near-cage points are moved off it): L and J diverge there,
    // but every use multiplies them by a distance to the line; K2 = int ds / |s| over the edge.
    I.K2 = std::log(std::abs(sp / sm));
    return I;
  }
  // L without cancellation: R + s is replaced by R0^2 / (R - s) where s < 0.
  if (sm >= 0)
    I.L = std::log((Rp + sp) / (Rm + sm));
  else if (sp <= 0)
    I.L = std::log((Rm - sm) / (Rp - sp));
  else
    I.L = std::log((Rp + sp) * (Rm - sm) / R0sq);
  // J = (s+/R+ - s-/R-) / R0^2; when s+ and s- have the same sign the difference cancels, and equals
  // R0^2 (s+^2 - s-^2) / ((s+ R- + s- R+) R+ R-).
  const double diff = sm * sp > 0 ? (sp * sp - sm * sm) * R0sq / ((sp * Rm + sm * Rp) * Rp * Rm) : sp / Rp - sm / Rm;
  I.J = diff / R0sq;
  I.K2 = I.L - diff;
  return I;
}

// A rest cage triangle's constants: corners, unit normal, edge directions and lengths, in-plane outward
// edge normals m_i = e_i x n, hat-function gradients, and the cage vertex farthest from its plane.
struct Face {
  Vector3d p[3], n, e[3], m[3], g[3];
  double len[3] = {0, 0, 0}, area = 0;
  int corner[3] = {0, 0, 0};
  int far_vertex = 0;
};

Face make_face(const Eigen::MatrixXd& CV, const Eigen::MatrixXi& CT, Index t) {
  Face f;
  for (int k = 0; k < 3; ++k) {
    f.corner[k] = CT(t, k);
    f.p[k] = CV.row(CT(t, k)).transpose();
  }
  const Vector3d cr = (f.p[1] - f.p[0]).cross(f.p[2] - f.p[0]);
  f.area = 0.5 * cr.norm();
  f.n = cr / cr.norm();
  for (int k = 0; k < 3; ++k) {
    const Vector3d d = f.p[(k + 1) % 3] - f.p[k];
    f.len[k] = d.norm();
    f.e[k] = d / f.len[k];
    f.m[k] = f.e[k].cross(f.n);
    f.g[k] = f.n.cross(f.p[(k + 2) % 3] - f.p[(k + 1) % 3]) / (2 * f.area);
  }
  double best = -1;
  for (Index i = 0; i < CV.rows(); ++i) {
    const double h = std::abs((CV.row(i).transpose() - f.p[0]).dot(f.n));
    if (h > best) best = h, f.far_vertex = static_cast<int>(i);
  }
  return f;
}

// What one face contributes for one point: per corner the solid-angle weight Omega_k = d int Gamma_k / r^3,
// the matrix M_k = d int Gamma_k r r^T / r^5 and the vector w_k = n x int Gamma_k r / r^3; for the face the
// single-layer integrals I1 = int 1/r and S = int r r^T / r^3.
struct FaceTerms {
  double omega[3], I1;
  Matrix3d M[3], S;
  Vector3d w[3];
};

Matrix3d sym(const Vector3d& a, const Vector3d& b) { return a * b.transpose() + b * a.transpose(); }

// The closed forms, for x and face f with its three edge integrals E[i] (edge i from corner i to i+1).
// In the face's plane u = y - rho (rho: foot of x), r = u + d n, d = (p_0 - x) . n, t_i = (p_i - x) . m_i,
// P = I - n n^T, and the in-plane divergence theorem (int_t grad h = sum_i m_i int_{e_i} h):
//   Omega           = d int 1/r^3 (signed solid angle, Van Oosterom & Strackee)
//   I1  = int 1/r   = sum_i t_i L_i - d Omega                      (Wilton et al. 1984)
//   Iu  = int u/r^3 = -sum_i m_i L_i                               (grad_u 1/r = -u/r^3)
//   Iuu = int u u^T/r^3 = P I1 - sum_i (t_i L_i m_i + D_i e_i) m_i^T
//   S   = Iuu + d (Iu n^T + n Iu^T) + d Omega n n^T
//   d Gu   = d int u/r^5     = -(d/3) sum_i m_i J_i                 (grad_u r^-3 = -3 u / r^5)
//   d Guu  = d int u u^T/r^5 = -(1/3) [d sum_i (t_i J_i m_i + K1_i e_i) m_i^T - P Omega]
//   d3F5   = d^3 int 1/r^5   = (Omega + d sum_i t_i J_i) / 3         (div(u/r^3) = -1/r^3 + 3 d^2/r^5)
//   d Guuu(g) = d int (g.u) u u^T / r^5 = -(d/3) [sum_i (g.m_i) Euu_i - sym(g, Iu)],
//       Euu_i = int_{e_i} u u^T / r^3 = t_i^2 J_i m_i m_i^T + t_i K1_i sym(m_i, e_i) + K2_i e_i e_i^T
//   E0 = d int r r^T/r^5 = d Guu + d sym(d Gu, n) + d3F5 n n^T
//   E1(g) = d int (g.u) r r^T/r^5 = d Guuu(g) + d sym(d Guu g, n) + d^2 (g . d Gu) n n^T
// and per corner k (Gamma_k = gamma_k + g_k . u, gamma_k = Gamma_k(rho)):
//   Omega_k = gamma_k Omega + d g_k . Iu,  M_k = gamma_k E0 + E1(g_k),  w_k = n x (gamma_k Iu + Iuu g_k).
void face_terms(const Vector3d& x, const Face& f, const EdgeIntegrals E[3], FaceTerms& out) {
  const Vector3d& n = f.n;
  const Vector3d d0 = f.p[0] - x, d1 = f.p[1] - x, d2 = f.p[2] - x;
  const double R0 = d0.norm(), R1 = d1.norm(), R2 = d2.norm();
  const double d = d0.dot(n);
  const double omega =
      2 * std::atan2(d0.dot(d1.cross(d2)), R0 * R1 * R2 + d0.dot(d1) * R2 + d0.dot(d2) * R1 + d1.dot(d2) * R0);
  const Matrix3d P = Matrix3d::Identity() - n * n.transpose();
  const Vector3d* dk[3] = {&d0, &d1, &d2};
  double t[3];
  double tL = 0, tJ = 0;
  Vector3d Iu = Vector3d::Zero(), dGu = Vector3d::Zero();
  Matrix3d Iuu_edges = Matrix3d::Zero(), dGuu_edges = Matrix3d::Zero(), Euu[3];
  for (int i = 0; i < 3; ++i) {
    t[i] = dk[i]->dot(f.m[i]);
    tL += t[i] * E[i].L;
    tJ += t[i] * E[i].J;
    Iu -= f.m[i] * E[i].L;
    dGu -= (d / 3) * E[i].J * f.m[i];
    Iuu_edges += (t[i] * E[i].L * f.m[i] + E[i].D * f.e[i]) * f.m[i].transpose();
    dGuu_edges += (t[i] * E[i].J * f.m[i] + E[i].K1 * f.e[i]) * f.m[i].transpose();
    Euu[i] = t[i] * t[i] * E[i].J * f.m[i] * f.m[i].transpose() + t[i] * E[i].K1 * sym(f.m[i], f.e[i]) +
             E[i].K2 * f.e[i] * f.e[i].transpose();
  }
  const double I1 = tL - d * omega;
  Matrix3d Iuu = P * I1 - Iuu_edges;
  Iuu = 0.5 * (Iuu + Iuu.transpose()).eval();
  Matrix3d dGuu = -(1.0 / 3) * (d * dGuu_edges - P * omega);
  dGuu = 0.5 * (dGuu + dGuu.transpose()).eval();
  const double d3F5 = (omega + d * tJ) / 3;
  const Matrix3d nn = n * n.transpose();
  out.I1 = I1;
  out.S = Iuu + d * sym(Iu, n) + d * omega * nn;
  const Matrix3d E0 = dGuu + d * sym(dGu, n) + d3F5 * nn;
  // Barycentric coordinates of the foot rho = x + d n.
  const Vector3d rho = x + d * n;
  for (int k = 0; k < 3; ++k) {
    const Vector3d& g = f.g[k];
    const double gamma = 1.0 / 3 + g.dot(rho - (f.p[0] + f.p[1] + f.p[2]) / 3);
    Matrix3d dGuuu = Matrix3d::Zero();
    for (int i = 0; i < 3; ++i) dGuuu += g.dot(f.m[i]) * Euu[i];
    dGuuu = -(d / 3) * (dGuuu - sym(g, Iu));
    const Matrix3d E1 = dGuuu + d * sym(dGuu * g, n) + d * d * g.dot(dGu) * nn;
    out.omega[k] = gamma * omega + d * g.dot(Iu);
    out.M[k] = gamma * E0 + E1;
    out.w[k] = n.cross(gamma * Iu + Iuu * g);
  }
}

// row += sign * (barycentric coordinates of x in the tetrahedron of face f and its farthest cage vertex),
// on the phi columns: an affine combination of cage vertices equal to x.
void add_tetrahedron_barycentric(const Vector3d& x, const Face& f, const Eigen::MatrixXd& CV, double sign,
                                 double* row) {
  const Vector3d q = CV.row(f.far_vertex).transpose();
  Matrix3d A;
  A << f.p[0] - q, f.p[1] - q, f.p[2] - q;
  const Vector3d l = A.partialPivLu().solve(x - q);
  for (int k = 0; k < 3; ++k) row[f.corner[k]] += sign * l(k);
  row[f.far_vertex] += sign * (1 - l.sum());
}

// Everything about the cage that does not depend on the point.
struct SomiglianaCage {
  const Eigen::MatrixXd& CV;
  Index nv = 0, nt = 0, cols = 0;
  std::vector<Face> faces;
  std::vector<std::pair<int, int>> edges;     // unique edges, first < second
  std::vector<int> face_edge, face_edge_sign;  // 3 per face: unique edge, +1 if walked first -> second
  Eigen::MatrixXd edge_dir;                    // unit direction first -> second
  std::vector<double> edge_len;
  double diag = 0;
  SomiglianaCage(const Eigen::MatrixXd& V, const Eigen::MatrixXi& T) : CV(V) {
    nv = V.rows();
    nt = T.rows();
    cols = somigliana_columns(nv, nt);
    diag = bbox_diagonal(V);
    std::map<std::pair<int, int>, int> index;
    for (Index t = 0; t < nt; ++t) {
      faces.push_back(make_face(V, T, t));
      for (int k = 0; k < 3; ++k) {
        const int a = T(t, k), b = T(t, (k + 1) % 3);
        const auto key = std::make_pair(std::min(a, b), std::max(a, b));
        const auto it = index.emplace(key, static_cast<int>(edges.size()));
        if (it.second) edges.push_back(key);
        face_edge.push_back(it.first->second);
        face_edge_sign.push_back(a < b ? 1 : -1);
      }
    }
    edge_dir.resize(static_cast<Index>(edges.size()), 3);
    for (size_t e = 0; e < edges.size(); ++e) {
      const Vector3d d = V.row(edges[e].second) - V.row(edges[e].first);
      edge_len.push_back(d.norm());
      edge_dir.row(static_cast<Index>(e)) = d.normalized().transpose();
    }
  }
};

// Traceless symmetric 3x3 as 5 numbers (xx, yy, xy, xz, yz); zz = -xx - yy.
void store_traceless(const Matrix3d& A, double* out) {
  const double third = A.trace() / 3;
  out[0] = A(0, 0) - third;
  out[1] = A(1, 1) - third;
  out[2] = 0.5 * (A(0, 1) + A(1, 0));
  out[3] = 0.5 * (A(0, 2) + A(2, 0));
  out[4] = 0.5 * (A(1, 2) + A(2, 1));
}

// Accumulated per-point sums, written into the row in the documented column layout.
void write_row(const SomiglianaCage& G, const std::vector<FaceTerms>& terms, double* row) {
  const Index nv = G.nv, nt = G.nt;
  std::fill(row, row + G.cols, 0.0);
  thread_local std::vector<Matrix3d> M;
  thread_local std::vector<Vector3d> w;
  M.assign(static_cast<size_t>(nv), Matrix3d::Zero());
  w.assign(static_cast<size_t>(nv), Vector3d::Zero());
  for (Index t = 0; t < nt; ++t) {
    const FaceTerms& ft = terms[static_cast<size_t>(t)];
    const Face& f = G.faces[static_cast<size_t>(t)];
    for (int k = 0; k < 3; ++k) {
      row[f.corner[k]] += kInv4Pi * ft.omega[k];
      M[static_cast<size_t>(f.corner[k])] += ft.M[k];
      w[static_cast<size_t>(f.corner[k])] += ft.w[k];
    }
    row[nv + t] = kInv4Pi * ft.I1;
    store_traceless(ft.S, row + nv + nt + 8 * nv + 5 * t);
  }
  for (Index i = 0; i < nv; ++i) {
    store_traceless(M[static_cast<size_t>(i)], row + nv + nt + 5 * i);
    for (int c = 0; c < 3; ++c) row[nv + nt + 5 * nv + 3 * i + c] = w[static_cast<size_t>(i)](c);
  }
}

// Fast per-point kernel: each unique edge's integrals once, shared by its two faces.
void somigliana_point_fast(const Vector3d& x, const SomiglianaCage& G, double* row) {
  thread_local std::vector<EdgeIntegrals> edge;
  thread_local std::vector<FaceTerms> terms;
  edge.resize(G.edges.size());
  terms.resize(static_cast<size_t>(G.nt));
  for (size_t e = 0; e < G.edges.size(); ++e)
    edge[e] = edge_integrals(x, G.CV.row(G.edges[e].first).transpose(),
                             G.edge_dir.row(static_cast<Index>(e)).transpose(), G.edge_len[e]);
  for (Index t = 0; t < G.nt; ++t) {
    EdgeIntegrals E[3];
    for (int k = 0; k < 3; ++k) {
      const size_t slot = static_cast<size_t>(3 * t + k);
      const EdgeIntegrals& ei = edge[static_cast<size_t>(G.face_edge[slot])];
      E[k] = G.face_edge_sign[slot] > 0 ? ei : ei.reversed();
    }
    face_terms(x, G.faces[static_cast<size_t>(t)], E, terms[static_cast<size_t>(t)]);
  }
  write_row(G, terms, row);
}

// Reference per-point kernel: every face from its corners alone (frame, edges and integrals recomputed).
void somigliana_point_reference(const Vector3d& x, const SomiglianaCage& G, double* row) {
  std::vector<FaceTerms> terms(static_cast<size_t>(G.nt));
  for (Index t = 0; t < G.nt; ++t) {
    const Face& f = G.faces[static_cast<size_t>(t)];
    EdgeIntegrals E[3];
    for (int k = 0; k < 3; ++k) E[k] = edge_integrals(x, f.p[k], f.e[k], f.len[k]);
    face_terms(x, f, E, terms[static_cast<size_t>(t)]);
  }
  write_row(G, terms, row);
}

// The nearest face to x (Euclidean, through closest points); with its squared distance. Faces whose
// plane is farther than `cutoff` (or than the best so far) are skipped without a closest-point query.
Index nearest_face(const Vector3d& x, const SomiglianaCage& G, double* dist2,
                   double cutoff = std::numeric_limits<double>::infinity()) {
  Index best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (Index t = 0; t < G.nt; ++t) {
    const Face& f = G.faces[static_cast<size_t>(t)];
    const double plane = (x - f.p[0]).dot(f.n);
    if (plane * plane > std::min(best_d, cutoff * cutoff)) continue;
    const Vector3d bc = closest_point_triangle_barycentric(x, f.p[0], f.p[1], f.p[2]);
    const double d = (bc(0) * f.p[0] + bc(1) * f.p[1] + bc(2) * f.p[2] - x).squaredNorm();
    if (d < best_d) best_d = d, best = t;
  }
  *dist2 = best_d;
  return best;
}

// x moved 2 kNear diagonals inside: along the sum of the normals of the faces within kNear (the nearest
// face's normal when they cancel, on thin parts).
Vector3d moved_inside(const Vector3d& x, const SomiglianaCage& G, Index nearest) {
  const double tol = kNear * G.diag;
  Vector3d n = Vector3d::Zero();
  for (const Face& f : G.faces) {
    const Vector3d bc = closest_point_triangle_barycentric(x, f.p[0], f.p[1], f.p[2]);
    if ((bc(0) * f.p[0] + bc(1) * f.p[1] + bc(2) * f.p[2] - x).squaredNorm() <= tol * tol) n += f.n;
  }
  if (!(n.norm() > 0.1)) n = G.faces[static_cast<size_t>(nearest)].n;
  return x - 2 * tol * n.normalized();
}

enum class Kernel { Reference, Fast };

Eigen::MatrixXd somigliana_impl(const Eigen::MatrixXd& P, const Eigen::MatrixXd& CV, const Eigen::MatrixXi& CT,
                                int* outside_count, int threads, const std::function<bool(double)>& progress,
                                Kernel kernel) {
  if (P.cols() != 3 || CV.cols() != 3 || CT.cols() != 3) throw Error("somig: points, cage vertices and triangles need 3 columns");
  if (CT.rows() < 4) throw Error("somig: the cage must be a closed triangle surface (fewer than 4 triangles)");
  const SomiglianaCage G(CV, CT);
  for (Index t = 0; t < G.nt; ++t)
    if (!(G.faces[static_cast<size_t>(t)].area > 1e-14 * G.diag * G.diag))
      throw Error("somig: cage triangle " + std::to_string(t + 1) + " has zero area");
  const Index cols = G.cols, nv = G.nv;
  auto point = kernel == Kernel::Reference ? somigliana_point_reference : somigliana_point_fast;
  Eigen::MatrixXd W(P.rows(), cols);
  std::atomic<int> outside{0};
  // Rows are computed into a row-major block and written column by column: 64 rows make each column
  // write 512 contiguous bytes (W is column-major and wide: 9 nv + 6 nt columns).
  const Index chunk = 64;
  parallel_chunks(P.rows(), kernel == Kernel::Reference ? 1 : threads, chunk, progress, [&](Index begin, Index end, int) {
    thread_local std::vector<double> block;
    block.resize(static_cast<size_t>(chunk * cols));
    for (Index r = begin; r < end; ++r) {
      double* row = &block[static_cast<size_t>((r - begin) * cols)];
      const Vector3d x = P.row(r).transpose();
      // Only faces whose plane passes within the band can be near (most points skip every query).
      double near_d2 = 0;
      Index nearest = nearest_face(x, G, &near_d2, kNear * G.diag);
      const bool near = near_d2 <= kNear * G.diag * kNear * G.diag;
      const Vector3d at = near ? moved_inside(x, G, nearest) : x;
      point(at, G, row);
      double winding = 0;
      for (Index i = 0; i < nv; ++i) winding += row[i];
      if (winding < 0.5) {
        ++outside;
        if (!near) nearest = nearest_face(x, G, &near_d2);
        add_tetrahedron_barycentric(at, G.faces[static_cast<size_t>(nearest)], CV, 1.0, row);
      }
      const Face& f = G.faces[static_cast<size_t>(nearest)];
      if (near) {
        add_tetrahedron_barycentric(x, f, CV, 1.0, row);
        add_tetrahedron_barycentric(at, f, CV, -1.0, row);
      }
    }
    // W is column-major: write the block column by column.
    for (Index c = 0; c < cols; ++c) {
      double* dst = &W(begin, c);
      const double* src = &block[static_cast<size_t>(c)];
      for (Index r = 0; r < end - begin; ++r) dst[r] = src[r * cols];
    }
  });
  if (outside_count) *outside_count = outside.load();
  return W;
}

// Rotation of the polar decomposition A = R S (det R = +1); identity for a non-finite A.
Matrix3d polar_rotation(const Matrix3d& A) {
  if (!A.allFinite()) return Matrix3d::Identity();
  const Eigen::JacobiSVD<Matrix3d> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Matrix3d U = svd.matrixU();
  if ((U * svd.matrixV().transpose()).determinant() < 0) U.col(2) *= -1;
  return U * svd.matrixV().transpose();
}

const Matrix3d& traceless_basis(int q) {
  static const Matrix3d B[5] = {
      (Matrix3d() << 1, 0, 0, 0, 0, 0, 0, 0, -1).finished(), (Matrix3d() << 0, 0, 0, 0, 1, 0, 0, 0, -1).finished(),
      (Matrix3d() << 0, 1, 0, 1, 0, 0, 0, 0, 0).finished(), (Matrix3d() << 0, 0, 1, 0, 0, 0, 1, 0, 0).finished(),
      (Matrix3d() << 0, 0, 0, 0, 0, 1, 0, 1, 0).finished()};
  return B[q];
}

}  // namespace

void check_poisson_ratio(double nu) {
  if (!std::isfinite(nu) || nu < kMinPoissonRatio || nu > kMaxPoissonRatio) {
    char text[160];
    std::snprintf(text, sizeof text, "somig: Poisson ratio %g is outside [%g, %g] (1/2 is incompressible)", nu,
                  kMinPoissonRatio, kMaxPoissonRatio);
    throw Error(text);
  }
}

Index somigliana_columns(Index nv, Index nt) { return 9 * nv + 6 * nt; }

Eigen::MatrixXd somigliana_coordinates_3d(const Eigen::MatrixXd& P, const Eigen::MatrixXd& CV,
                                          const Eigen::MatrixXi& CT, int* outside_count, int threads,
                                          const std::function<bool(double)>& progress) {
  return somigliana_impl(P, CV, CT, outside_count, threads, progress, Kernel::Fast);
}

Eigen::MatrixXd somigliana_coordinates_3d_reference(const Eigen::MatrixXd& P, const Eigen::MatrixXd& CV,
                                                    const Eigen::MatrixXi& CT, int* outside_count) {
  return somigliana_impl(P, CV, CT, outside_count, 1, {}, Kernel::Reference);
}

Eigen::MatrixXd somigliana_controls_3d(const Eigen::MatrixXd& rest, const Eigen::MatrixXi& CT,
                                       const Eigen::MatrixXd& posed, double nu) {
  check_poisson_ratio(nu);
  const Index nv = rest.rows(), nt = CT.rows();
  const double a = (1 - 2 * nu) / (8 * kPi * (1 - nu)), b = 3 / (8 * kPi * (1 - nu));
  const double kappa = (1 + nu) * (5 - 6 * nu) / (3 * (1 - nu) * (1 - 2 * nu));
  const double k2 = (1 + nu) / (8 * kPi * (1 - nu) * (1 - 2 * nu));
  const Eigen::MatrixXd stretched_normals = green_face_controls_3d(rest, CT, posed);  // s_t n'_t
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(somigliana_columns(nv, nt), 3);
  C.topRows(nv) = posed;
  std::vector<Matrix3d> vertex_map(static_cast<size_t>(nv), Matrix3d::Zero());
  std::vector<Matrix3d> face_rotation(static_cast<size_t>(nt));
  std::vector<Vector3d> traction(static_cast<size_t>(nt));
  for (Index t = 0; t < nt; ++t) {
    const Vector3d p0 = rest.row(CT(t, 0)), p1 = rest.row(CT(t, 1)), p2 = rest.row(CT(t, 2));
    const Vector3d q0 = posed.row(CT(t, 0)), q1 = posed.row(CT(t, 1)), q2 = posed.row(CT(t, 2));
    const Vector3d cr = (p1 - p0).cross(p2 - p0);
    const double area = 0.5 * cr.norm(), scale = std::sqrt(2 * area);
    Matrix3d rest_frame, posed_frame;
    rest_frame << p1 - p0, p2 - p0, cr.normalized() * scale;
    posed_frame << q1 - q0, q2 - q0, stretched_normals.row(t).transpose() * scale;
    const Matrix3d A = posed_frame * rest_frame.inverse();
    const Matrix3d R = polar_rotation(A);
    Matrix3d S = R.transpose() * A;
    S = 0.5 * (S + S.transpose()).eval();
    if (!S.allFinite()) S.setZero();
    const Vector3d n = cr.normalized();
    face_rotation[static_cast<size_t>(t)] = R;
    traction[static_cast<size_t>(t)] = R * (nu * S.trace() * n + (1 - 2 * nu) * (S * n)) / (1 + nu);
    for (int k = 0; k < 3; ++k)
      if (A.allFinite()) vertex_map[static_cast<size_t>(CT(t, k))] += area * A;
  }
  for (Index t = 0; t < nt; ++t) {
    const Matrix3d& R = face_rotation[static_cast<size_t>(t)];
    const Vector3d& tau = traction[static_cast<size_t>(t)];
    C.row(nv + t) = kappa * tau.transpose();
    for (int q = 0; q < 5; ++q)
      C.row(nv + nt + 8 * nv + 5 * t + q) = k2 * (R * traceless_basis(q) * R.transpose() * tau).transpose();
  }
  for (Index i = 0; i < nv; ++i) {
    const Matrix3d R = polar_rotation(vertex_map[static_cast<size_t>(i)]);
    const Vector3d v = posed.row(i).transpose();
    for (int q = 0; q < 5; ++q)
      C.row(nv + nt + 5 * i + q) = b * (R * traceless_basis(q) * R.transpose() * v).transpose();
    for (int c = 0; c < 3; ++c)
      C.row(nv + nt + 5 * nv + 3 * i + c) = -a * (R.col(c).cross(v)).transpose();
  }
  return C;
}

}  // namespace cw
