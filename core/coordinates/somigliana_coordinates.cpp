#include "core/coordinates/somigliana_coordinates.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <exception>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/base/error.h"
#include "core/base/thread_count.h"
#include "core/coordinates/green_coordinates.h"
#include "core/geometry/closest_point.h"
#include "core/geometry/mesh.h"  // bbox_diagonal
#include "core/weights/huge_pages.h"
#include "core/weights/simd_math.h"
#include "core/weights/weight_matrix.h"  // simd_avx2_enabled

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

// One face's constants for the fast kernel (broadcast to all lanes).
struct FastFace {
  double p[3][3], n[3];
  double m[3][3], e[3][3];
  double MM[3][6], H[3][6], EE[3][6];  // per edge: m m^T, (m e^T + e m^T) / 2, e e^T
  double P[6], NN[6];                  // I - n n^T, n n^T
  double g[2][3], hat0[2], gm[2][3];   // corners 0, 1: hat gradient, hat(x) = hat0 + g . x, g . m_i
  int edge[3], corner[3];
  double sign[3];                      // +1: the face walks its unique edge first -> second
};

void sym_outer(const double a[3], const double b[3], double out[6]) {
  out[0] = a[0] * b[0];
  out[1] = a[1] * b[1];
  out[2] = a[2] * b[2];
  out[3] = 0.5 * (a[0] * b[1] + a[1] * b[0]);
  out[4] = 0.5 * (a[0] * b[2] + a[2] * b[0]);
  out[5] = 0.5 * (a[1] * b[2] + a[2] * b[1]);
}

// The fast kernel's constants of face f; edge[i] / sign[i]: its unique edge i and the walking direction.
FastFace make_fast_face(const Face& f, const int edge[3], const int sign[3]) {
  FastFace q{};
  for (int k = 0; k < 3; ++k)
    for (int c = 0; c < 3; ++c) {
      q.p[k][c] = f.p[k](c);
      q.m[k][c] = f.m[k](c);
      q.e[k][c] = f.e[k](c);
    }
  for (int c = 0; c < 3; ++c) q.n[c] = f.n(c);
  for (int i = 0; i < 3; ++i) {
    sym_outer(q.m[i], q.m[i], q.MM[i]);
    sym_outer(q.m[i], q.e[i], q.H[i]);
    sym_outer(q.e[i], q.e[i], q.EE[i]);
    q.edge[i] = edge[i];
    q.sign[i] = sign[i];
    q.corner[i] = f.corner[i];
  }
  sym_outer(q.n, q.n, q.NN);
  for (int c = 0; c < 6; ++c) q.P[c] = (c < 3 ? 1.0 : 0.0) - q.NN[c];
  const Vector3d centroid = (f.p[0] + f.p[1] + f.p[2]) / 3;
  for (int k = 0; k < 2; ++k) {
    q.hat0[k] = 1.0 / 3 - f.g[k].dot(centroid);
    for (int c = 0; c < 3; ++c) q.g[k][c] = f.g[k](c);
    for (int i = 0; i < 3; ++i) q.gm[k][i] = f.g[k].dot(f.m[i]);
  }
  return q;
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
// on the phi columns: an affine combination of cage vertices equal to x. Entry c of the row is
// row[c * stride] (a row of column-major W: stride = its row count).
void add_tetrahedron_barycentric(const Vector3d& x, const Face& f, const Eigen::MatrixXd& CV, double sign,
                                 double* row, Index stride) {
  const Vector3d q = CV.row(f.far_vertex).transpose();
  Matrix3d A;
  A << f.p[0] - q, f.p[1] - q, f.p[2] - q;
  const Vector3d l = A.partialPivLu().solve(x - q);
  for (int k = 0; k < 3; ++k) row[f.corner[k] * stride] += sign * l(k);
  row[f.far_vertex * stride] += sign * (1 - l.sum());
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
  std::vector<FastFace> fast;                  // the fast kernel's per-face constants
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
    for (Index t = 0; t < nt; ++t)
      fast.push_back(make_fast_face(faces[static_cast<size_t>(t)], &face_edge[static_cast<size_t>(3 * t)],
                                    &face_edge_sign[static_cast<size_t>(3 * t)]));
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

// ---------------------------------------------------------------------------------------------------
// Fast kernel: the same closed forms in double precision, SIMD over points (2 lanes SSE2 or 4 lanes
// AVX2+FMA; each lane one point, every face constant a broadcast), with the polynomial atan2 and log of
// Green coordinates (core/weights/simd_math.h). Per group of points: distances to the cage vertices, the
// edge integrals once per unique edge, then per face the terms of face_terms written out component by
// component on 6-entry symmetric matrices (xx, yy, zz, xy, xz, yz), with the face's constant outer
// products m m^T, (m e^T + e m^T) / 2 and e e^T precomputed; the third corner is the face total minus the
// other two (hat functions sum to 1, their gradients to 0). Sums per cage vertex stay in lane registers'
// scratch and are written to the rows once. No allocation per point.

// Per-thread scratch, N lanes per entry: per cage vertex R, 1/R and the sums (phi, M: 6, w: 3); per unique
// edge the five integrals.
struct FastScratch {
  std::vector<double> R, inv_R, acc, edge;
  void resize(const SomiglianaCage& G, int lanes) {
    const size_t nv = static_cast<size_t>(G.nv), ne = G.edges.size(), N = static_cast<size_t>(lanes);
    R.resize(nv * N);
    inv_R.resize(nv * N);
    acc.resize(10 * nv * N);
    edge.resize(5 * ne * N);
  }
};

// A g for a symmetric A in 6-entry storage.
template <class D>
__attribute__((always_inline)) inline void sym_times(const D A[6], const double g[3], D out[3]) {
  out[0] = A[0] * g[0] + A[3] * g[1] + A[4] * g[2];
  out[1] = A[3] * g[0] + A[1] * g[1] + A[5] * g[2];
  out[2] = A[4] * g[0] + A[5] * g[1] + A[2] * g[2];
}
// a b^T + b a^T for a lane vector a and a constant b.
template <class D>
__attribute__((always_inline)) inline void sym2(const D a[3], const double b[3], D out[6]) {
  out[0] = 2.0 * a[0] * b[0];
  out[1] = 2.0 * a[1] * b[1];
  out[2] = 2.0 * a[2] * b[2];
  out[3] = a[0] * b[1] + a[1] * b[0];
  out[4] = a[0] * b[2] + a[2] * b[0];
  out[5] = a[1] * b[2] + a[2] * b[1];
}

// N points (lanes of X, Y, Z): column c of their rows (documented layout) is written to the N doubles at
// out + c * ld (column-major W at the group's first row: ld = W's row count); winding[l] = sum of phi.
template <int N>
__attribute__((always_inline)) inline void somigliana_points_simd(const double* X, const double* Y, const double* Z,
                                                                  const SomiglianaCage& G, FastScratch& S,
                                                                  double* out, Index ld, double* winding) {
  typedef typename simd::Lanes<N>::D D;
  typedef typename simd::Lanes<N>::I I;
  typedef typename simd::Lanes<N>::U U;
  using simd::load;
  using simd::store;
  const D px = load<D>(X), py = load<D>(Y), pz = load<D>(Z);
  const D zero = D{} + 0.0, one = D{} + 1.0;
  const Index nv = G.nv, nt = G.nt;
  const size_t ne = G.edges.size();
  double* R = S.R.data();
  double* iR = S.inv_R.data();
  for (Index i = 0; i < nv; ++i) {
    const D dx = G.CV(i, 0) - px, dy = G.CV(i, 1) - py, dz = G.CV(i, 2) - pz;
    const D r = simd::sqrt_lanes(dx * dx + dy * dy + dz * dz);
    store(R + i * N, r);
    store(iR + i * N, 1.0 / r);
  }
  // Edge integrals (see edge_integrals), branch-free; lanes with x on the edge's line get L = J = 0 and
  // K2 = ln |s+ / s-|.
  double* E = S.edge.data();
  for (size_t e = 0; e < ne; ++e) {
    const int a = G.edges[e].first, b = G.edges[e].second;
    const double ex = G.edge_dir(static_cast<Index>(e), 0), ey = G.edge_dir(static_cast<Index>(e), 1),
                 ez = G.edge_dir(static_cast<Index>(e), 2), len = G.edge_len[e];
    const D dax = G.CV(a, 0) - px, day = G.CV(a, 1) - py, daz = G.CV(a, 2) - pz;
    const D sm = dax * ex + day * ey + daz * ez, sp = sm + len;
    const D cx = day * ez - daz * ey, cy = daz * ex - dax * ez, cz = dax * ey - day * ex;
    const D R0sq = cx * cx + cy * cy + cz * cz;
    const D Rm = load<D>(R + a * N), Rp = load<D>(R + b * N);
    const D iRm = load<D>(iR + a * N), iRp = load<D>(iR + b * N);
    const I off = R0sq > kOnLineTol * len * len;
    const I before = sp <= 0, across = (sm < 0) & ~before;
    D num = before ? Rm - sm : Rp + sp;
    D den = before ? Rp - sp : Rm + sm;
    num = across ? num * (Rm - sm) : num;
    den = across ? R0sq : den;
    num = off ? num : simd::vabs<D, I>(sp);
    den = off ? den : simd::vabs<D, I>(sm);
    const I ok = (num > 0) & (den > 0);
    const D lg = ok ? simd::vlog_ratio<D, I, U>(ok ? num : one, ok ? den : one) : zero;
    // diff = s+/R+ - s-/R- and J = diff / R0^2 with one division: where s+ and s- have the same sign
    // J = (s+^2 - s-^2) / ((s+ R- + s- R+) R+ R-) (no cancellation) and diff = J R0^2.
    const I same = sm * sp > 0;
    const D other = sp * iRp - sm * iRm;
    const D J = off ? (same ? sp * sp - sm * sm : other) / (same ? (sp * Rm + sm * Rp) * Rp * Rm : off ? R0sq : one)
                    : zero;
    const D diff = same ? J * R0sq : other;
    const D L = off ? lg : zero;
    store(E + (5 * e + 0) * N, L);
    store(E + (5 * e + 1) * N, J);
    store(E + (5 * e + 2) * N, iRm - iRp);                                // K1
    store(E + (5 * e + 3) * N, off ? L - diff : lg);                      // K2
    store(E + (5 * e + 4) * N, Rp - Rm);                                  // D
  }
  double* acc = S.acc.data();
  std::fill(acc, acc + 10 * nv * N, 0.0);
  const Index face_cols = nv + nt + 8 * nv;
  D omega_total = zero;
  for (Index t = 0; t < nt; ++t) {
    const FastFace& f = G.fast[static_cast<size_t>(t)];
    D dv[3][3];
    for (int k = 0; k < 3; ++k) {
      dv[k][0] = f.p[k][0] - px;
      dv[k][1] = f.p[k][1] - py;
      dv[k][2] = f.p[k][2] - pz;
    }
    const D R0 = load<D>(R + f.corner[0] * N), R1 = load<D>(R + f.corner[1] * N), R2 = load<D>(R + f.corner[2] * N);
    const D d = dv[0][0] * f.n[0] + dv[0][1] * f.n[1] + dv[0][2] * f.n[2];
    const D c12x = dv[1][1] * dv[2][2] - dv[1][2] * dv[2][1], c12y = dv[1][2] * dv[2][0] - dv[1][0] * dv[2][2],
            c12z = dv[1][0] * dv[2][1] - dv[1][1] * dv[2][0];
    const D triple = dv[0][0] * c12x + dv[0][1] * c12y + dv[0][2] * c12z;
    const D d01 = dv[0][0] * dv[1][0] + dv[0][1] * dv[1][1] + dv[0][2] * dv[1][2];
    const D d02 = dv[0][0] * dv[2][0] + dv[0][1] * dv[2][1] + dv[0][2] * dv[2][2];
    const D d12 = dv[1][0] * dv[2][0] + dv[1][1] * dv[2][1] + dv[1][2] * dv[2][2];
    const D omega = 2.0 * simd::vatan2<D, I>(triple, R0 * R1 * R2 + d01 * R2 + d02 * R1 + d12 * R0);
    omega_total += omega;
    D Li[3], Ji[3], K1i[3], K2i[3], Di[3], ti[3];
    for (int i = 0; i < 3; ++i) {
      const double* Ei = E + 5 * static_cast<size_t>(f.edge[i]) * N;
      Li[i] = load<D>(Ei);
      Ji[i] = load<D>(Ei + N);
      K1i[i] = f.sign[i] * load<D>(Ei + 2 * N);
      K2i[i] = load<D>(Ei + 3 * N);
      Di[i] = f.sign[i] * load<D>(Ei + 4 * N);
      ti[i] = dv[i][0] * f.m[i][0] + dv[i][1] * f.m[i][1] + dv[i][2] * f.m[i][2];
    }
    const D tL[3] = {ti[0] * Li[0], ti[1] * Li[1], ti[2] * Li[2]};
    const D tJ[3] = {ti[0] * Ji[0], ti[1] * Ji[1], ti[2] * Ji[2]};
    D Iu[3], dGu[3];
    const D d3 = d * (1.0 / 3);
    for (int c = 0; c < 3; ++c) {
      Iu[c] = -(f.m[0][c] * Li[0] + f.m[1][c] * Li[1] + f.m[2][c] * Li[2]);
      dGu[c] = -d3 * (f.m[0][c] * Ji[0] + f.m[1][c] * Ji[1] + f.m[2][c] * Ji[2]);
    }
    const D I1 = tL[0] + tL[1] + tL[2] - d * omega;
    const D d3F5 = (omega + d * (tJ[0] + tJ[1] + tJ[2])) * (1.0 / 3);
    D Iuu[6], dGuu[6], Sm[6], E0[6], Euu[3][6];
    const D dom = d * omega;
    D sIn[6], sGn[6];
    sym2<D>(Iu, f.n, sIn);
    sym2<D>(dGu, f.n, sGn);
    for (int c = 0; c < 6; ++c) {
      Iuu[c] = f.P[c] * I1 - (tL[0] * f.MM[0][c] + Di[0] * f.H[0][c] + tL[1] * f.MM[1][c] + Di[1] * f.H[1][c] +
                              tL[2] * f.MM[2][c] + Di[2] * f.H[2][c]);
      dGuu[c] = (1.0 / 3) * (f.P[c] * omega) -
                d3 * (tJ[0] * f.MM[0][c] + K1i[0] * f.H[0][c] + tJ[1] * f.MM[1][c] + K1i[1] * f.H[1][c] +
                      tJ[2] * f.MM[2][c] + K1i[2] * f.H[2][c]);
      Sm[c] = Iuu[c] + d * sIn[c] + dom * f.NN[c];
      E0[c] = dGuu[c] + d * sGn[c] + d3F5 * f.NN[c];
    }
    for (int i = 0; i < 3; ++i) {
      const D a = ti[i] * tJ[i], b = 2.0 * ti[i] * K1i[i];
      for (int c = 0; c < 6; ++c) Euu[i][c] = a * f.MM[i][c] + b * f.H[i][c] + K2i[i] * f.EE[i][c];
    }
    D Msum[6], wsum[3], osum = zero;
    for (int c = 0; c < 6; ++c) Msum[c] = zero;
    for (int c = 0; c < 3; ++c) wsum[c] = zero;
    for (int k = 0; k < 2; ++k) {
      const double* g = f.g[k];
      const D gamma = f.hat0[k] + g[0] * px + g[1] * py + g[2] * pz;
      D sgI[6], Gg[3], Ig[3], sGgn[6];
      sym2<D>(Iu, g, sgI);
      sym_times<D>(dGuu, g, Gg);
      sym_times<D>(Iuu, g, Ig);
      sym2<D>(Gg, f.n, sGgn);
      const D gdGu = d * d * (g[0] * dGu[0] + g[1] * dGu[1] + g[2] * dGu[2]);
      double* Mk = acc + (10 * static_cast<size_t>(f.corner[k]) + 1) * N;
      for (int c = 0; c < 6; ++c) {
        const D SumE = f.gm[k][0] * Euu[0][c] + f.gm[k][1] * Euu[1][c] + f.gm[k][2] * Euu[2][c];
        const D M = gamma * E0[c] - d3 * (SumE - sgI[c]) + d * sGgn[c] + gdGu * f.NN[c];
        Msum[c] += M;
        store(Mk + c * N, load<D>(Mk + c * N) + M);
      }
      const D ux = gamma * Iu[0] + Ig[0], uy = gamma * Iu[1] + Ig[1], uz = gamma * Iu[2] + Ig[2];
      const D w[3] = {f.n[1] * uz - f.n[2] * uy, f.n[2] * ux - f.n[0] * uz, f.n[0] * uy - f.n[1] * ux};
      double* wk = acc + (10 * static_cast<size_t>(f.corner[k]) + 7) * N;
      for (int c = 0; c < 3; ++c) {
        wsum[c] += w[c];
        store(wk + c * N, load<D>(wk + c * N) + w[c]);
      }
      const D om = gamma * omega + d * (g[0] * Iu[0] + g[1] * Iu[1] + g[2] * Iu[2]);
      osum += om;
      double* ok = acc + 10 * static_cast<size_t>(f.corner[k]) * N;
      store(ok, load<D>(ok) + om);
    }
    // Corner 2: the face totals (E0, n x Iu, Omega) minus corners 0 and 1.
    double* a2 = acc + 10 * static_cast<size_t>(f.corner[2]) * N;
    store(a2, load<D>(a2) + (omega - osum));
    for (int c = 0; c < 6; ++c) store(a2 + (1 + c) * N, load<D>(a2 + (1 + c) * N) + (E0[c] - Msum[c]));
    const D nI[3] = {f.n[1] * Iu[2] - f.n[2] * Iu[1], f.n[2] * Iu[0] - f.n[0] * Iu[2], f.n[0] * Iu[1] - f.n[1] * Iu[0]};
    for (int c = 0; c < 3; ++c) store(a2 + (7 + c) * N, load<D>(a2 + (7 + c) * N) + (nI[c] - wsum[c]));
    // The face's own columns: psi and the traceless part of S.
    const D psi = kInv4Pi * I1, third = (Sm[0] + Sm[1] + Sm[2]) * (1.0 / 3);
    const D St[5] = {Sm[0] - third, Sm[1] - third, Sm[3], Sm[4], Sm[5]};
    store(out + (nv + t) * ld, psi);
    for (int q = 0; q < 5; ++q) store(out + (face_cols + 5 * t + q) * ld, St[q]);
  }
  // The per-vertex sums into the rows.
  for (Index i = 0; i < nv; ++i) {
    const double* a = acc + 10 * static_cast<size_t>(i) * N;
    store(out + i * ld, kInv4Pi * load<D>(a));
    D M[6];
    for (int c = 0; c < 6; ++c) M[c] = load<D>(a + (1 + c) * N);
    const D third = (M[0] + M[1] + M[2]) * (1.0 / 3);
    const D Mt[5] = {M[0] - third, M[1] - third, M[3], M[4], M[5]};
    for (int q = 0; q < 5; ++q) store(out + (nv + nt + 5 * i + q) * ld, Mt[q]);
    for (int c = 0; c < 3; ++c) store(out + (nv + nt + 5 * nv + 3 * i + c) * ld, load<D>(a + (7 + c) * N));
  }
  store(winding, kInv4Pi * omega_total);
}

void somigliana_points_sse(const double* X, const double* Y, const double* Z, const SomiglianaCage& G,
                           FastScratch& S, double* out, Index ld, double* winding) {
  somigliana_points_simd<2>(X, Y, Z, G, S, out, ld, winding);
}
__attribute__((target("avx2,fma"))) void somigliana_points_avx2(const double* X, const double* Y, const double* Z,
                                                               const SomiglianaCage& G, FastScratch& S,
                                                               double* out, Index ld, double* winding) {
  somigliana_points_simd<4>(X, Y, Z, G, S, out, ld, winding);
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

// The checked cage and the kernel to run on it.
struct SomiglianaBinder {
  SomiglianaCage G;
  Kernel kernel;
  SomiglianaBinder(const Eigen::MatrixXd& P, const Eigen::MatrixXd& CV, const Eigen::MatrixXi& CT, Kernel k)
      : G(checked(P, CV, CT), CT), kernel(k) {
    for (Index t = 0; t < G.nt; ++t)
      if (!(G.faces[static_cast<size_t>(t)].area > 1e-14 * G.diag * G.diag))
        throw Error("somig: cage triangle " + std::to_string(t + 1) + " has zero area");
  }
  static const Eigen::MatrixXd& checked(const Eigen::MatrixXd& P, const Eigen::MatrixXd& CV, const Eigen::MatrixXi& CT) {
    if (P.cols() != 3 || CV.cols() != 3 || CT.cols() != 3)
      throw Error("somig: points, cage vertices and triangles need 3 columns");
    if (CT.rows() < 4) throw Error("somig: the cage must be a closed triangle surface (fewer than 4 triangles)");
    return CV;
  }
  // Rows [begin, end) (at most kRowChunk) of W into column-major storage W (entry (r, c) at W[r + c * ld]);
  // returns how many of the points lie outside the cage.
  static constexpr Index kRowChunk = 64;
  int rows(const Eigen::MatrixXd& P, Index begin, Index end, double* W, Index ld) const;
};

int SomiglianaBinder::rows(const Eigen::MatrixXd& P, Index begin, Index end, double* W, Index ld) const {
  const Index cols = G.cols, nv = G.nv, count = end - begin;
  const bool avx2 = simd_avx2_enabled();
  const int lanes = avx2 ? 4 : 2;
  auto points = avx2 ? somigliana_points_avx2 : somigliana_points_sse;
  thread_local std::vector<double> spare;
  thread_local FastScratch scratch;
  double* const first = W + begin;  // entry (begin + r, c) at first[r + c * ld]
  // Where each point is evaluated: only faces whose plane passes within the band can be near (most
  // points skip every closest-point query); near points move inside.
  Vector3d at[kRowChunk];
  Index nearest[kRowChunk];
  bool near[kRowChunk];
  double winding[kRowChunk];
  for (Index r = 0; r < count; ++r) {
    const Vector3d x = P.row(begin + r).transpose();
    double near_d2 = 0;
    nearest[r] = nearest_face(x, G, &near_d2, kNear * G.diag);
    near[r] = near_d2 <= kNear * G.diag * kNear * G.diag;
    at[r] = near[r] ? moved_inside(x, G, nearest[r]) : x;
  }
  if (kernel == Kernel::Reference) {
    spare.resize(static_cast<size_t>(cols));
    for (Index r = 0; r < count; ++r) {
      somigliana_point_reference(at[r], G, spare.data());
      winding[r] = 0;
      for (Index i = 0; i < nv; ++i) winding[r] += spare[static_cast<size_t>(i)];
      for (Index c = 0; c < cols; ++c) first[r + c * ld] = spare[static_cast<size_t>(c)];
    }
  } else {
    // Groups of `lanes` rows, written as lane vectors straight into W's columns; a last short group
    // goes through a spare lanes x cols block.
    scratch.resize(G, lanes);
    for (Index r0 = 0; r0 < count; r0 += lanes) {
      double X[4], Y[4], Z[4];
      for (int l = 0; l < lanes; ++l) {
        const Index r = std::min(r0 + l, count - 1);
        X[l] = at[r].x();
        Y[l] = at[r].y();
        Z[l] = at[r].z();
      }
      const Index valid = std::min<Index>(lanes, count - r0);
      if (valid == lanes) {
        points(X, Y, Z, G, scratch, first + r0, ld, winding + r0);
      } else {
        double lane_winding[4];
        spare.resize(static_cast<size_t>(cols * lanes));
        points(X, Y, Z, G, scratch, spare.data(), lanes, lane_winding);
        for (Index l = 0; l < valid; ++l) {
          winding[r0 + l] = lane_winding[l];
          for (Index c = 0; c < cols; ++c) first[r0 + l + c * ld] = spare[static_cast<size_t>(c * lanes + l)];
        }
      }
    }
  }
  int outside = 0;
  for (Index r = 0; r < count; ++r) {
    double* row = first + r;
    const Vector3d x = P.row(begin + r).transpose();
    Index face = nearest[r];
    if (winding[r] < 0.5) {
      ++outside;
      double d2 = 0;
      if (!near[r]) face = nearest_face(x, G, &d2);
      add_tetrahedron_barycentric(at[r], G.faces[static_cast<size_t>(face)], G.CV, 1.0, row, ld);
    }
    if (near[r]) {
      const Face& f = G.faces[static_cast<size_t>(face)];
      add_tetrahedron_barycentric(x, f, G.CV, 1.0, row, ld);
      add_tetrahedron_barycentric(at[r], f, G.CV, -1.0, row, ld);
    }
  }
  return outside;
}

Eigen::MatrixXd somigliana_impl(const Eigen::MatrixXd& P, const Eigen::MatrixXd& CV, const Eigen::MatrixXi& CT,
                                int* outside_count, int threads, const std::function<bool(double)>& progress,
                                Kernel kernel) {
  const SomiglianaBinder binder(P, CV, CT, kernel);
  // Uninitialised, first touched by the workers, on huge pages where possible: W is 7 times as wide as
  // Green coordinates', and in 4 KiB pages its page faults cost more than the kernel.
  Eigen::MatrixXd W(P.rows(), binder.G.cols);
  advise_huge_pages(W.data(), static_cast<size_t>(W.size()) * sizeof(double));
  std::atomic<int> outside{0};
  parallel_chunks(P.rows(), kernel == Kernel::Reference ? 1 : threads, SomiglianaBinder::kRowChunk, progress,
                  [&](Index begin, Index end, int) { outside += binder.rows(P, begin, end, W.data(), W.rows()); });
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

WeightMatrix somigliana_weights_3d(const Eigen::MatrixXd& P, const Eigen::MatrixXd& CV, const Eigen::MatrixXi& CT,
                                   int* outside_count, int threads, const std::function<bool(double)>& progress) {
  const SomiglianaBinder binder(P, CV, CT, Kernel::Fast);
  const Index n = P.rows();
  const std::thread::id caller = std::this_thread::get_id();
  std::atomic<Index> done{0};
  std::atomic<int> outside{0};
  std::atomic<bool> cancelled{false};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  // from_dense_rows hands out blocks of rows (multiples of 64) and takes their float copy while they are
  // in cache. It may not throw: a failure or a cancel skips the remaining blocks and is raised after.
  WeightMatrix W = WeightMatrix::from_dense_rows(
      n, binder.G.cols,
      [&](Index begin, Index end, double* data) {
        if (cancelled.load(std::memory_order_relaxed)) return;
        try {
          for (Index b = begin; b < end; b += SomiglianaBinder::kRowChunk)
            outside += binder.rows(P, b, std::min(end, b + SomiglianaBinder::kRowChunk), data, n);
        } catch (...) {
          const std::lock_guard<std::mutex> lock(failure_mutex);
          if (!failure) failure = std::current_exception();
          cancelled = true;
          return;
        }
        const Index finished = done += end - begin;
        if (progress && std::this_thread::get_id() == caller && !progress(static_cast<double>(finished) / n))
          cancelled = true;
      },
      threads);
  if (failure) std::rethrow_exception(failure);
  if (cancelled.load() || (progress && !progress(1.0))) throw Error("bind cancelled");
  if (outside_count) *outside_count = outside.load();
  return W;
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
