#include "core/coordinates/green_coordinates.h"

#include "core/coordinates/barycentric_coordinates.h"
#include "core/base/error.h"
#include "core/base/thread_count.h"
#include "core/geometry/mesh.h"  // bbox_diagonal
#include "core/weights/simd_math.h"
#include "core/weights/weight_matrix.h"  // simd_avx2_enabled

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <thread>
#include <vector>

#include <immintrin.h>  // also makes GCC declare the x86 builtins used below

// The SIMD kernels pass 32-byte vectors between always-inlined helpers; GCC warns about the ABI of such
// (never emitted) calls, hence file scope.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace cw {

namespace {

using simd::load;
using simd::store;
using simd::sqrt_lanes;
using simd::gather;
using simd::Lanes;
using simd::vatan2;
using simd::vlog_ratio;

constexpr double kPi = 3.14159265358979323846;
constexpr double kInv4Pi = 1.0 / (4 * kPi);

// parallel_chunks over single indices: fn(i) for i in [0, n).
template <class Fn>
void parallel_for(Eigen::Index n, int threads, const std::function<bool(double)>& progress, Fn&& fn) {
  parallel_chunks(n, threads, 64, progress, [&](Eigen::Index begin, Eigen::Index end, int) {
    for (Eigen::Index i = begin; i < end; ++i) fn(i);
  });
}

// Edge integral of 1/r along a segment: ln((R+ + s+) / (R- + s-)), evaluated in a form without
// cancellation (s = signed positions of the endpoints along the edge measured from the foot of eta,
// R = endpoint distances, R0sq = squared distance to the edge's line; (R + s)(R - s) = R0sq at both
// ends): R + s cancels where s < 0, so it is replaced by R0sq / (R - s) there.
double edge_inverse_distance_integral(double s_minus, double s_plus, double R_minus, double R_plus, double R0sq) {
  if (s_minus >= 0) return std::log((R_plus + s_plus) / (R_minus + s_minus));
  if (s_plus <= 0) return std::log((R_minus - s_minus) / (R_plus - s_plus));
  return std::log((R_plus + s_plus) * (R_minus - s_minus) / R0sq);
}

// An edge whose line passes closer than sqrt(kOnLineTol) * length to eta gets L = 0 (eta on the edge:
// the integral diverges, and its face terms are multiplied by a vanishing distance).
constexpr double kOnLineTol = 1e-24;

// Structure-of-arrays copy of the per-face constants (contiguous per-face streams for the per-point
// loops), padded to a multiple of kPad faces with copies of face 0 (whose outputs are ignored).
constexpr size_t kPad = 4;
struct FaceArrays {
  size_t count = 0, padded = 0;
  std::vector<double> v[9];     // corner k coordinate c at v[3k + c]
  std::vector<double> n[3];     // unit outward normal
  std::vector<double> m[9];     // in-plane unit normal of edge (k, k+1), pointing out of the triangle
  std::vector<double> g[9];     // gradient of the hat function of corner k
  std::vector<double> c[3];     // centroid (the hat functions are 1/3 there)
  // Fast kernel only: hat k = hat_offset[k] + g_k . eta; gm[3k + i] = g_k . m_i (k = 0, 1).
  std::vector<double> hat_offset[2], gm[6];
  std::vector<int> edge[3];     // unique edge of edge (k, k+1)
  std::vector<int> corner[3];   // cage vertex of corner k
};

// Everything about the cage that does not depend on the point, shared by all threads.
struct GreenCage {
  const Eigen::MatrixXd& CV;
  const Eigen::MatrixXi& CT;
  Eigen::Index nv = 0, nt = 0;
  Eigen::MatrixXd normals;                 // #T x 3 unit outward normals
  FaceArrays F;
  std::vector<std::pair<int, int>> edges;  // unique edges (a < b)
  std::vector<Eigen::Index> edge_face;     // one face next to each unique edge
  double diag = 0;                         // bounding-box diagonal
  Eigen::MatrixXd edge_dir;                // unit direction a -> b
  Eigen::VectorXd edge_len;
  // Padded structure-of-arrays copies for the SIMD kernel (multiples of kPad; padding is harmless).
  size_t nv_padded = 0, ne_padded = 0;
  std::vector<double> vx, vy, vz;          // cage vertices (padding: far away)
  std::vector<int> edge_a, edge_b;         // padding: edge 0
  // Per edge an orthonormal frame (d = direction, u, w) and the offsets of v_a - center in it, so that
  // s_minus = (v_a - eta) . d and the distance to the line, |((v_a - eta) . u, (v_a - eta) . w)|, are
  // three dot products with eta - center (center = bounding-box center: digits kept far from the origin).
  Eigen::Vector3d center;
  std::vector<double> edge_d[3], edge_u[3], edge_w[3], edge_start, edge_off_u, edge_off_w;
  std::vector<double> edge_length, edge_tol;  // tol = kOnLineTol len^2
  std::vector<int> slot_begin, slots;      // CSR: vertex i's corner slots k * F.padded + t

  GreenCage(const Eigen::MatrixXd& V, const Eigen::MatrixXi& T);
};

GreenCage::GreenCage(const Eigen::MatrixXd& V, const Eigen::MatrixXi& T) : CV(V), CT(T) {
  nv = V.rows();
  nt = T.rows();
  normals.resize(nt, 3);
  const size_t count = static_cast<size_t>(nt), padded = (count + kPad - 1) / kPad * kPad;
  F.count = count;
  F.padded = padded;
  for (auto& a : F.v) a.resize(padded);
  for (auto& a : F.n) a.resize(padded);
  for (auto& a : F.m) a.resize(padded);
  for (auto& a : F.g) a.resize(padded);
  for (auto& a : F.c) a.resize(padded);
  for (auto& a : F.hat_offset) a.resize(padded);
  for (auto& a : F.gm) a.resize(padded);
  for (auto& a : F.edge) a.resize(padded);
  for (auto& a : F.corner) a.resize(padded);
  std::map<std::pair<int, int>, int> edge_index;
  for (size_t jj = 0; jj < padded; ++jj) {
    const Eigen::Index j = jj < count ? static_cast<Eigen::Index>(jj) : 0;
    const Eigen::Vector3d v[3] = {V.row(T(j, 0)).transpose(), V.row(T(j, 1)).transpose(), V.row(T(j, 2)).transpose()};
    const Eigen::Vector3d cr = (v[1] - v[0]).cross(v[2] - v[0]);
    const double area = 0.5 * cr.norm();
    const Eigen::Vector3d n = cr / cr.norm();
    if (jj < count) normals.row(j) = n.transpose();
    const Eigen::Vector3d centroid = (v[0] + v[1] + v[2]) / 3.0;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e = v[(k + 1) % 3] - v[k];
      const Eigen::Vector3d m = e.normalized().cross(n);
      const Eigen::Vector3d grad = n.cross(v[(k + 2) % 3] - v[(k + 1) % 3]) / (2 * area);
      const int a = std::min(T(j, k), T(j, (k + 1) % 3)), b = std::max(T(j, k), T(j, (k + 1) % 3));
      const auto it = edge_index.emplace(std::make_pair(a, b), static_cast<int>(edges.size()));
      if (it.second) {
        edges.emplace_back(a, b);
        edge_face.push_back(j);
      }
      for (int c = 0; c < 3; ++c) {
        F.v[3 * k + c][jj] = v[k](c);
        F.m[3 * k + c][jj] = m(c);
        F.g[3 * k + c][jj] = grad(c);
      }
      F.n[k][jj] = n(k);
      F.c[k][jj] = centroid(k);
      F.edge[k][jj] = it.first->second;
      F.corner[k][jj] = T(j, k);
    }
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector3d grad = n.cross(v[(k + 2) % 3] - v[(k + 1) % 3]) / (2 * area);
      F.hat_offset[k][jj] = 1.0 / 3 - grad.dot(centroid);
      for (int i = 0; i < 3; ++i)
        F.gm[3 * k + i][jj] = grad.dot((v[(i + 1) % 3] - v[i]).normalized().cross(n));
    }
  }
  const size_t ne = edges.size();
  diag = bbox_diagonal(V);
  center = 0.5 * (V.colwise().minCoeff() + V.colwise().maxCoeff()).transpose();
  edge_dir.resize(static_cast<Eigen::Index>(ne), 3);
  edge_len.resize(static_cast<Eigen::Index>(ne));
  ne_padded = (ne + kPad - 1) / kPad * kPad;
  edge_a.assign(ne_padded, edges[0].first);
  edge_b.assign(ne_padded, edges[0].second);
  for (auto& a : edge_d) a.assign(ne_padded, 0.0);
  for (auto& a : edge_u) a.assign(ne_padded, 0.0);
  for (auto& a : edge_w) a.assign(ne_padded, 0.0);
  edge_start.assign(ne_padded, 0.0);
  edge_off_u.assign(ne_padded, 1.0);  // padding: distance 1 from its "line"
  edge_off_w.assign(ne_padded, 0.0);
  edge_length.assign(ne_padded, 1.0);
  edge_tol.assign(ne_padded, kOnLineTol);
  for (size_t e = 0; e < ne; ++e) {
    const Eigen::Index ei = static_cast<Eigen::Index>(e);
    const Eigen::Vector3d d = V.row(edges[e].second) - V.row(edges[e].first);
    edge_len(ei) = d.norm();
    edge_dir.row(ei) = (d / d.norm()).transpose();
    edge_a[e] = edges[e].first;
    edge_b[e] = edges[e].second;
    const Eigen::Vector3d dir = edge_dir.row(ei).transpose();
    Eigen::Index axis = 0;
    dir.cwiseAbs().minCoeff(&axis);
    const Eigen::Vector3d u = dir.cross(Eigen::Vector3d::Unit(axis)).normalized(), w = dir.cross(u);
    for (int c = 0; c < 3; ++c) {
      edge_d[c][e] = dir(c);
      edge_u[c][e] = u(c);
      edge_w[c][e] = w(c);
    }
    const Eigen::Vector3d start = V.row(edges[e].first).transpose() - center;
    edge_start[e] = start.dot(dir);
    edge_off_u[e] = start.dot(u);
    edge_off_w[e] = start.dot(w);
    edge_length[e] = edge_len(ei);
    edge_tol[e] = kOnLineTol * edge_len(ei) * edge_len(ei);
  }
  nv_padded = (static_cast<size_t>(nv) + kPad - 1) / kPad * kPad;
  vx.assign(nv_padded, 1e30);
  vy.assign(nv_padded, 1e30);
  vz.assign(nv_padded, 1e30);
  for (Eigen::Index i = 0; i < nv; ++i) {
    vx[static_cast<size_t>(i)] = V(i, 0);
    vy[static_cast<size_t>(i)] = V(i, 1);
    vz[static_cast<size_t>(i)] = V(i, 2);
  }
  std::vector<int> fill(static_cast<size_t>(nv) + 1, 0);
  for (Eigen::Index j = 0; j < nt; ++j)
    for (int k = 0; k < 3; ++k) ++fill[static_cast<size_t>(T(j, k)) + 1];
  for (size_t i = 1; i < fill.size(); ++i) fill[i] += fill[i - 1];
  slot_begin = fill;
  slots.assign(static_cast<size_t>(fill.back()), 0);
  for (Eigen::Index j = 0; j < nt; ++j)
    for (int k = 0; k < 3; ++k)
      slots[static_cast<size_t>(fill[static_cast<size_t>(T(j, k))]++)] = k * static_cast<int>(padded) + static_cast<int>(j);
}

// Per-thread scratch of the 3D kernels, sized once per chunk of points (resize() then keeps it).
struct GreenScratch {
  std::vector<double> R, L;         // per vertex / unique edge (padded)
  std::vector<double> psi, phi[3];  // reference kernel: per face
  std::vector<double> w, face_psi;  // SIMD kernel: 3 x F.padded corner weights, F.padded psi
  void resize(const GreenCage& G) {
    R.resize(G.nv_padded);
    L.resize(G.ne_padded);
    psi.resize(G.F.count);
    for (auto& p : phi) p.resize(G.F.count);
    w.resize(3 * G.F.padded);
    face_psi.resize(G.F.padded);
  }
};

// Reference kernel for one point: fills out[0, nv) with phi and out[nv, nv + nt) with psi, in plain
// scalar double precision with libm's atan2 and log (see green_coordinates_3d for the formulas).
void green_point_reference(const Eigen::Vector3d& eta, const GreenCage& G, GreenScratch& S, double* out) {
  const FaceArrays& F = G.F;
  const Eigen::MatrixXd& CV = G.CV;
  const Eigen::Index nv = G.nv;
  const size_t nt = F.count;
  // Distances to the cage vertices once per point (shared by the edges and faces that use them).
  for (Eigen::Index k = 0; k < nv; ++k)
    S.R[static_cast<size_t>(k)] = (CV.row(k).transpose() - eta).norm();
  for (size_t e = 0; e < G.edges.size(); ++e) {
    const Eigen::Index a = G.edges[e].first, b = G.edges[e].second;
    const Eigen::Index ei = static_cast<Eigen::Index>(e);
    const double len = G.edge_len(ei);
    const Eigen::Vector3d da = CV.row(a).transpose() - eta, dir = G.edge_dir.row(ei).transpose();
    const double Ra = S.R[static_cast<size_t>(a)], Rb = S.R[static_cast<size_t>(b)];
    const double s_minus = da.dot(dir);
    const double R0sq = da.cross(dir).squaredNorm();  // squared distance to the edge's line
    S.L[e] = R0sq > kOnLineTol * len * len ? edge_inverse_distance_integral(s_minus, s_minus + len, Ra, Rb, R0sq) : 0.0;
  }
  const double* L = S.L.data();
  const double* R = S.R.data();
  const double px = eta.x(), py = eta.y(), pz = eta.z();
  for (size_t j = 0; j < nt; ++j) {
    const double d0x = F.v[0][j] - px, d0y = F.v[1][j] - py, d0z = F.v[2][j] - pz;
    const double d1x = F.v[3][j] - px, d1y = F.v[4][j] - py, d1z = F.v[5][j] - pz;
    const double d2x = F.v[6][j] - px, d2y = F.v[7][j] - py, d2z = F.v[8][j] - pz;
    const double R0 = R[F.corner[0][j]], R1 = R[F.corner[1][j]], R2 = R[F.corner[2][j]];
    const double h = -(d0x * F.n[0][j] + d0y * F.n[1][j] + d0z * F.n[2][j]);
    const double cx = d1y * d2z - d1z * d2y, cy = d1z * d2x - d1x * d2z, cz = d1x * d2y - d1y * d2x;
    const double triple = d0x * cx + d0y * cy + d0z * cz;
    const double d01 = d0x * d1x + d0y * d1y + d0z * d1z, d02 = d0x * d2x + d0y * d2y + d0z * d2z,
                 d12 = d1x * d2x + d1y * d2y + d1z * d2z;
    const double denom = R0 * R1 * R2 + d01 * R2 + d02 * R1 + d12 * R0;
    const double omega = 2 * std::atan2(triple, denom);
    const double L0 = L[F.edge[0][j]], L1 = L[F.edge[1][j]], L2 = L[F.edge[2][j]];
    const double t_sum = (d0x * F.m[0][j] + d0y * F.m[1][j] + d0z * F.m[2][j]) * L0 +
                         (d1x * F.m[3][j] + d1y * F.m[4][j] + d1z * F.m[5][j]) * L1 +
                         (d2x * F.m[6][j] + d2y * F.m[7][j] + d2z * F.m[8][j]) * L2;
    const double mLx = F.m[0][j] * L0 + F.m[3][j] * L1 + F.m[6][j] * L2;
    const double mLy = F.m[1][j] * L0 + F.m[4][j] * L1 + F.m[7][j] * L2;
    const double mLz = F.m[2][j] * L0 + F.m[5][j] * L1 + F.m[8][j] * L2;
    S.psi[j] = kInv4Pi * (t_sum + h * omega);
    const double rx = px - F.c[0][j], ry = py - F.c[1][j], rz = pz - F.c[2][j];
    for (int k = 0; k < 3; ++k) {
      const double gx = F.g[3 * k][j], gy = F.g[3 * k + 1][j], gz = F.g[3 * k + 2][j];
      S.phi[k][j] = kInv4Pi * ((1.0 / 3 + gx * rx + gy * ry + gz * rz) * omega + h * (gx * mLx + gy * mLy + gz * mLz));
    }
  }
  std::fill(out, out + nv, 0.0);
  for (size_t j = 0; j < nt; ++j) {
    const Eigen::Index jj = static_cast<Eigen::Index>(j);
    out[G.CT(jj, 0)] += S.phi[0][j];
    out[G.CT(jj, 1)] += S.phi[1][j];
    out[G.CT(jj, 2)] += S.phi[2][j];
    out[nv + jj] = S.psi[j];
  }
}

// ---------------------------------------------------------------------------------------------------
// Fast kernel: the same closed forms in double precision, SIMD over vertices, edges and faces (2 lanes
// SSE2 or 4 lanes AVX2+FMA), with the polynomial atan2 and log of core/weights/simd_math.h (a few ulps; shared
// with Somigliana coordinates). Being double throughout,
// no (point, face) pair needs a precise fallback (float would not keep partition of unity to 1e-10):
// near the surface it loses the digits the problem's conditioning costs any evaluation, the
// reference's included, ~1e-16 diag / distance; the edge terms avoid cancellation altogether.
// Per point: distances to the cage vertices, then L per unique edge, then per face (Omega, psi, the
// three corner weights), then phi_i = sum of its corner weights (CSR gather, no scatter).

// One point, N lanes: same outputs as green_point_reference.
template <int N>
__attribute__((always_inline)) inline void green_point_simd(const Eigen::Vector3d& eta, const GreenCage& G,
                                                            GreenScratch& S, double* out) {
  typedef typename Lanes<N>::D D;
  typedef typename Lanes<N>::I I;
  const FaceArrays& F = G.F;
  const D px = D{} + eta.x(), py = D{} + eta.y(), pz = D{} + eta.z();
  const D zero = D{} + 0.0, one = D{} + 1.0;
  double* R = S.R.data();
  for (size_t k = 0; k < G.nv_padded; k += N) {
    const D dx = load<D>(&G.vx[k]) - px, dy = load<D>(&G.vy[k]) - py, dz = load<D>(&G.vz[k]) - pz;
    store(R + k, sqrt_lanes(dx * dx + dy * dy + dz * dz));
  }
  double* L = S.L.data();
  // eta from the cage center (see GreenCage::center)
  const D ex = D{} + (eta.x() - G.center.x()), ey = D{} + (eta.y() - G.center.y()), ez = D{} + (eta.z() - G.center.z());
  for (size_t e = 0; e < G.ne_padded; e += N) {
    // (v_a - eta) in the edge's frame: s_minus along it, (pu, pw) across.
    const D ed0 = load<D>(&G.edge_d[0][e]), ed1 = load<D>(&G.edge_d[1][e]), ed2 = load<D>(&G.edge_d[2][e]);
    const D s_minus = load<D>(&G.edge_start[e]) - (ex * ed0 + ey * ed1 + ez * ed2);
    const D pu = load<D>(&G.edge_off_u[e]) -
                 (ex * load<D>(&G.edge_u[0][e]) + ey * load<D>(&G.edge_u[1][e]) + ez * load<D>(&G.edge_u[2][e]));
    const D pw = load<D>(&G.edge_off_w[e]) -
                 (ex * load<D>(&G.edge_w[0][e]) + ey * load<D>(&G.edge_w[1][e]) + ez * load<D>(&G.edge_w[2][e]));
    const D R0sq = pu * pu + pw * pw;
    const D Ra = gather<D>(R, &G.edge_a[e]), Rb = gather<D>(R, &G.edge_b[e]);
    const D s_plus = s_minus + load<D>(&G.edge_length[e]);
    // edge_inverse_distance_integral without branches.
    const I before = s_plus <= 0;              // then s_minus < 0 too
    const I across = (s_minus < 0) & ~before;  // the foot of eta lies on the edge
    D num = before ? Ra - s_minus : Rb + s_plus;
    D den = before ? Rb - s_plus : Ra + s_minus;
    num = across ? num * (Ra - s_minus) : num;
    den = across ? R0sq : den;
    const I ok = (R0sq > load<D>(&G.edge_tol[e])) & (den > 0);
    store(L + e, ok ? vlog_ratio<D, I, typename Lanes<N>::U>(ok ? num : one, ok ? den : one) : zero);
  }
  const size_t np = F.padded;
  double* w = S.w.data();
  for (size_t j = 0; j < np; j += N) {
    const D d0x = load<D>(&F.v[0][j]) - px, d0y = load<D>(&F.v[1][j]) - py, d0z = load<D>(&F.v[2][j]) - pz;
    const D d1x = load<D>(&F.v[3][j]) - px, d1y = load<D>(&F.v[4][j]) - py, d1z = load<D>(&F.v[5][j]) - pz;
    const D d2x = load<D>(&F.v[6][j]) - px, d2y = load<D>(&F.v[7][j]) - py, d2z = load<D>(&F.v[8][j]) - pz;
    const D R0 = gather<D>(R, &F.corner[0][j]), R1 = gather<D>(R, &F.corner[1][j]), R2 = gather<D>(R, &F.corner[2][j]);
    const D h = -(d0x * load<D>(&F.n[0][j]) + d0y * load<D>(&F.n[1][j]) + d0z * load<D>(&F.n[2][j]));
    const D cx = d1y * d2z - d1z * d2y, cy = d1z * d2x - d1x * d2z, cz = d1x * d2y - d1y * d2x;
    const D triple = d0x * cx + d0y * cy + d0z * cz;
    const D d01 = d0x * d1x + d0y * d1y + d0z * d1z, d02 = d0x * d2x + d0y * d2y + d0z * d2z,
            d12 = d1x * d2x + d1y * d2y + d1z * d2z;
    const D denom = R0 * R1 * R2 + d01 * R2 + d02 * R1 + d12 * R0;
    const D omega = 2.0 * vatan2<D, I>(triple, denom);
    const D L0 = gather<D>(L, &F.edge[0][j]), L1 = gather<D>(L, &F.edge[1][j]), L2 = gather<D>(L, &F.edge[2][j]);
    const D m0x = load<D>(&F.m[0][j]), m0y = load<D>(&F.m[1][j]), m0z = load<D>(&F.m[2][j]);
    const D m1x = load<D>(&F.m[3][j]), m1y = load<D>(&F.m[4][j]), m1z = load<D>(&F.m[5][j]);
    const D m2x = load<D>(&F.m[6][j]), m2y = load<D>(&F.m[7][j]), m2z = load<D>(&F.m[8][j]);
    const D t_sum = (d0x * m0x + d0y * m0y + d0z * m0z) * L0 + (d1x * m1x + d1y * m1y + d1z * m1z) * L1 +
                    (d2x * m2x + d2y * m2y + d2z * m2z) * L2;
    const D omega4 = kInv4Pi * omega, h4 = kInv4Pi * h;
    store(&S.face_psi[j], kInv4Pi * t_sum + h4 * omega);
    // phi_k = (hat_k(eta) Omega + h g_k . sum_i m_i L_i) / 4pi; phi_0 + phi_1 + phi_2 = Omega / 4pi (the
    // hat functions sum to 1, their gradients to 0).
    D phi_sum = zero;
    for (int k = 0; k < 2; ++k) {
      const D hat = load<D>(&F.hat_offset[k][j]) + px * load<D>(&F.g[3 * k][j]) + py * load<D>(&F.g[3 * k + 1][j]) +
                    pz * load<D>(&F.g[3 * k + 2][j]);
      const D gmL = load<D>(&F.gm[3 * k][j]) * L0 + load<D>(&F.gm[3 * k + 1][j]) * L1 + load<D>(&F.gm[3 * k + 2][j]) * L2;
      const D phi = hat * omega4 + h4 * gmL;
      store(w + k * np + j, phi);
      phi_sum += phi;
    }
    store(w + 2 * np + j, omega4 - phi_sum);
  }
  // phi_i = sum of its corners' weights (a gather per vertex, no scatter).
  for (Eigen::Index i = 0; i < G.nv; ++i) {
    double sum = 0;
    for (int q = G.slot_begin[static_cast<size_t>(i)]; q < G.slot_begin[static_cast<size_t>(i) + 1]; ++q)
      sum += w[G.slots[static_cast<size_t>(q)]];
    out[i] = sum;
  }
  std::memcpy(out + G.nv, S.face_psi.data(), F.count * sizeof(double));
}

void green_point_sse(const Eigen::Vector3d& eta, const GreenCage& G, GreenScratch& S, double* out) {
  green_point_simd<2>(eta, G, S, out);
}
__attribute__((target("avx2,fma"))) void green_point_avx2(const Eigen::Vector3d& eta, const GreenCage& G,
                                                          GreenScratch& S, double* out) {
  green_point_simd<4>(eta, G, S, out);
}

// row += sign * alpha with x = sum_k alpha_k v_k + alpha_n n_t in face t's frame (alpha_k: barycentric
// coordinates of x's projection onto the face's plane, negative outside it; alpha_n: height).
void add_face_frame(const Eigen::Vector3d& x, const GreenCage& G, Eigen::Index t, double sign, double* row) {
  const Eigen::MatrixXd& CV = G.CV;
  const Eigen::MatrixXi& CT = G.CT;
  const Eigen::Vector3d a = CV.row(CT(t, 0)), b = CV.row(CT(t, 1)), c = CV.row(CT(t, 2));
  const Eigen::Vector3d n = G.normals.row(t).transpose();
  const double alpha_n = (x - a).dot(n);
  const Eigen::Vector3d in_plane = x - alpha_n * n;
  const Eigen::Vector3d m = (b - a).cross(c - a);
  const double m2 = m.squaredNorm();
  const double t0 = (c - b).cross(in_plane - b).dot(m) / m2, t1 = (a - c).cross(in_plane - c).dot(m) / m2;
  row[CT(t, 0)] += sign * t0;
  row[CT(t, 1)] += sign * t1;
  row[CT(t, 2)] += sign * (1 - t0 - t1);
  row[G.nv + t] += sign * alpha_n;
}

// A face next to a cage edge (or vertex) closer than `tol` to eta, or -1.
Eigen::Index face_near_edge(const Eigen::Vector3d& eta, const GreenCage& G, double tol) {
  for (size_t e = 0; e < G.edges.size(); ++e) {
    const Eigen::Index ei = static_cast<Eigen::Index>(e);
    const Eigen::Vector3d d = eta - G.CV.row(G.edges[e].first).transpose(), dir = G.edge_dir.row(ei).transpose();
    const double s = std::clamp(d.dot(dir), 0.0, G.edge_len(ei));
    if ((d - s * dir).squaredNorm() <= tol * tol) return G.edge_face[e];
  }
  return -1;
}

// Exterior extension of one row (eta outside the cage) through the nearest face that has eta on its
// outer side: phi_k += alpha_k, psi_t += alpha_n with eta = sum_k alpha_k v_k + alpha_n n_t.
void extend_exterior_row(const Eigen::Vector3d& eta, const GreenCage& G, double* row) {
  const Eigen::MatrixXd& CV = G.CV;
  const Eigen::MatrixXi& CT = G.CT;
  Eigen::Index best = -1;
  double best_d = std::numeric_limits<double>::infinity();
  bool best_above = false;
  for (Eigen::Index j = 0; j < G.nt; ++j) {
    const Eigen::Vector3d a = CV.row(CT(j, 0)), b = CV.row(CT(j, 1)), c = CV.row(CT(j, 2));
    const bool above = (eta - a).dot(G.normals.row(j).transpose()) > 0;
    if (best_above && !above) continue;
    const Eigen::Vector3d bc = closest_point_triangle_barycentric(eta, a, b, c);
    const double d = (bc(0) * a + bc(1) * b + bc(2) * c - eta).squaredNorm();
    if ((above && !best_above) || d < best_d) {
      best_d = d;
      best = j;
      best_above = above;
    }
  }
  if (best >= 0) add_face_frame(eta, G, best, 1.0, row);
}

// Within kNearEdge diagonals of a cage edge or vertex the closed forms lose ~5e-14 diag / distance (the
// solid angles of the faces there are 0/0), and exactly on one they are undefined. Such a row is
// evaluated at eta' = eta - 2 kNearEdge diag n (n: the normalised sum of the normals of the faces that
// close to eta), then moved back through the frame of a face t at that edge: + alpha_t(eta) -
// alpha_t(eta'), which adds exactly eta - eta' (and 0 to the sum of phi).
constexpr double kNearEdge = 1e-6;

Eigen::Vector3d shifted_point(const Eigen::Vector3d& eta, const GreenCage& G, Eigen::Index near) {
  const double tol = kNearEdge * G.diag;
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (Eigen::Index j = 0; j < G.nt; ++j) {
    const Eigen::Vector3d a = G.CV.row(G.CT(j, 0)), b = G.CV.row(G.CT(j, 1)), c = G.CV.row(G.CT(j, 2));
    const Eigen::Vector3d bc = closest_point_triangle_barycentric(eta, a, b, c);
    if ((bc(0) * a + bc(1) * b + bc(2) * c - eta).squaredNorm() <= tol * tol) n += G.normals.row(j).transpose();
  }
  if (!(n.norm() > 0.1)) n = G.normals.row(near).transpose();  // opposite faces of a thin part
  return eta - 2 * tol * n.normalized();
}

enum class GreenKernel { Reference, Fast };

Eigen::MatrixXd green_coordinates_3d_impl(const Eigen::MatrixXd& P, const Eigen::MatrixXd& CV, const Eigen::MatrixXi& CT,
                                          int* outside_count, bool extend_exterior, int threads,
                                          const std::function<bool(double)>& progress, GreenKernel kernel) {
  // Closed forms per triangle t (corners v_k counter-clockwise from outside, unit normal n), for eta with
  // d_k = v_k - eta, R_k = |d_k|, signed height h = (eta - v_0) . n (negative inside):
  //   L_e   = int_e 1/r ds = ln((R+ + s+) / (R- + s-))          (per edge, shared by its two faces)
  //   Omega = signed solid angle of t (Van Oosterom & Strackee)
  //   psi_t = -int_t G = (1/4pi) int_t 1/r = (1/4pi) (sum_i t_i L_i + h Omega)   (Wilton et al. 1984;
  //           the arctangent sum of that formula equals -sign(h) Omega), t_i = d_i . m_i
  //   phi_k += int_t Gamma_k dG/dn = (1/4pi) (Gamma_k(eta) Omega + h grad(Gamma_k) . sum_i m_i L_i)
  //           (Gamma_k affine; int_t (xi - rho)/r^3 = -sum_i m_i L_i by the divergence theorem).
  const GreenCage G(CV, CT);
  const Eigen::Index nv = G.nv, nt = G.nt, cols = nv + nt;
  void (*point)(const Eigen::Vector3d&, const GreenCage&, GreenScratch&, double*) =
      kernel == GreenKernel::Reference ? green_point_reference
                                       : (simd_avx2_enabled() ? green_point_avx2 : green_point_sse);
  Eigen::MatrixXd W(P.rows(), cols);  // uninitialised: the workers do the first touch
  std::atomic<int> outside{0};
  const Eigen::Index chunk = 32;
  parallel_chunks(P.rows(), kernel == GreenKernel::Reference ? 1 : threads, chunk, progress,
                  [&](Eigen::Index begin, Eigen::Index end, int) {
    // Rows of a chunk are computed into a row-major block, then written column by column (W is
    // column-major: writing rows directly touches one page per column per row).
    thread_local GreenScratch S;
    thread_local std::vector<double> block;
    S.resize(G);
    block.resize(static_cast<size_t>(chunk * cols));
    for (Eigen::Index r = begin; r < end; ++r) {
      double* row = &block[static_cast<size_t>((r - begin) * cols)];
      const Eigen::Vector3d eta = P.row(r).transpose();
      const Eigen::Index near = face_near_edge(eta, G, kNearEdge * G.diag);
      const Eigen::Vector3d at = near < 0 ? eta : shifted_point(eta, G, near);
      point(at, G, S, row);
      double winding = 0;
      for (Eigen::Index i = 0; i < nv; ++i) winding += row[i];
      if (winding < 0.5) {
        ++outside;
        if (extend_exterior) extend_exterior_row(at, G, row);
      }
      if (near >= 0 && (extend_exterior || winding >= 0.5)) {
        add_face_frame(eta, G, near, 1.0, row);
        add_face_frame(at, G, near, -1.0, row);
      }
    }
    for (Eigen::Index c = 0; c < cols; ++c) {
      double* dst = &W(begin, c);
      const double* src = &block[static_cast<size_t>(c)];
      for (Eigen::Index r = 0; r < end - begin; ++r) dst[r] = src[r * cols];
    }
  });
  if (outside_count) *outside_count = outside.load();
  return W;
}

}  // namespace

Eigen::MatrixXd green_coordinates_3d(const Eigen::MatrixXd& P, const Eigen::MatrixXd& CV, const Eigen::MatrixXi& CT,
                                     int* outside_count, bool extend_exterior, int threads,
                                     const std::function<bool(double)>& progress) {
  return green_coordinates_3d_impl(P, CV, CT, outside_count, extend_exterior, threads, progress, GreenKernel::Fast);
}

Eigen::MatrixXd green_coordinates_3d_reference(const Eigen::MatrixXd& P, const Eigen::MatrixXd& CV,
                                               const Eigen::MatrixXi& CT, int* outside_count, bool extend_exterior) {
  return green_coordinates_3d_impl(P, CV, CT, outside_count, extend_exterior, 1, {}, GreenKernel::Reference);
}

Eigen::MatrixXd green_coordinates_2d(const Eigen::MatrixXd& P, const Cage2D& cage, int* outside_count,
                                     bool extend_exterior, int threads, const std::function<bool(double)>& progress) {
  const Eigen::Index nv = cage.P.rows(), ne = static_cast<Eigen::Index>(cage.loop.size());
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(P.rows(), nv + ne);
  std::atomic<int> outside{0};
  auto vert = [&](Eigen::Index j) { return Eigen::Vector2d(cage.P.row(cage.loop[static_cast<size_t>(j % ne)])); };
  // row += sign * alpha with x = (1 - t) v_j + t v_{j+1} + alpha_n n_j in edge j's frame.
  auto add_edge_frame = [&](const Eigen::Vector2d& x, Eigen::Index j, double sign, auto&& row) {
    const Eigen::Vector2d v1 = vert(j), a = vert(j + 1) - v1;
    const Eigen::Vector2d n = Eigen::Vector2d(a.y(), -a.x()).normalized();
    const double t = (x - v1).dot(a) / a.squaredNorm();
    row(cage.loop[static_cast<size_t>(j)]) += sign * (1 - t);
    row(cage.loop[static_cast<size_t>((j + 1) % ne)]) += sign * t;
    row(nv + j) += sign * (x - v1).dot(n);
  };
  // Exactly on a cage vertex the closed forms are 0/0 (and lose digits within ~1e-12 of one): the row is
  // evaluated 2e-6 diagonals inside along the normal of the edge starting there and moved back through
  // that edge's frame, which adds exactly the difference (as in 3D).
  const double diag = (cage.P.colwise().maxCoeff() - cage.P.colwise().minCoeff()).norm();
  const double near_vertex = 1e-12 * diag, shift = 2e-6 * diag;
  parallel_for(P.rows(), threads, progress, [&](Eigen::Index r) {
    const Eigen::Vector2d point(P(r, 0), P(r, 1));
    Eigen::Index near = -1;
    for (Eigen::Index j = 0; j < ne && near < 0; ++j)
      if ((vert(j) - point).norm() <= near_vertex) near = j;
    Eigen::Vector2d eta = point;
    if (near >= 0) {
      const Eigen::Vector2d a = vert(near + 1) - vert(near);
      eta -= shift * Eigen::Vector2d(a.y(), -a.x()).normalized();
    }
    auto row = W.row(r);
    for (Eigen::Index j = 0; j < ne; ++j) {
      const int i1 = cage.loop[static_cast<size_t>(j)], i2 = cage.loop[static_cast<size_t>((j + 1) % ne)];
      const Eigen::Vector2d v1 = vert(j), v2 = vert(j + 1);
      const Eigen::Vector2d e = v2 - v1;
      const double len = e.norm();
      const Eigen::Vector2d s = e / len;
      const Eigen::Vector2d n(s.y(), -s.x());  // outward for a counter-clockwise polygon
      const double h = (eta - v1).dot(n);      // signed distance above the edge (negative inside)
      const double abs_h = std::abs(h);
      const double u0 = (v1 - eta).dot(s), u1 = u0 + len;  // endpoint positions from the foot of eta
      // psi = -(1/2pi) int ln r = -(1/4pi) int_{u0}^{u1} ln(u^2 + h^2) du.
      auto prim = [&](double u) {
        const double r2 = u * u + h * h;
        double value = -2 * u + (r2 > 0 ? u * std::log(r2) : 0.0);
        if (abs_h > 0) value += 2 * abs_h * std::atan(u / abs_h);
        return value;
      };
      row(nv + j) = -(prim(u1) - prim(u0)) / (4 * kPi);
      // phi: (1/2pi) int Gamma_k (-h)/r^2 with Gamma_2 = (u - u0)/len. theta = subtended signed angle,
      // M = -h int u/(u^2+h^2) = -(h/2) ln(r1^2 / r0^2).
      const Eigen::Vector2d d1 = v1 - eta, d2 = v2 - eta;
      const double theta = std::atan2(d1.x() * d2.y() - d1.y() * d2.x(), d1.dot(d2));
      const double r0 = d1.squaredNorm(), r1 = d2.squaredNorm();
      const double M = (r0 > 0 && r1 > 0) ? -0.5 * h * std::log(r1 / r0) : 0.0;
      const double phi2 = (M - u0 * theta) / len / (2 * kPi);
      row(i2) += phi2;
      row(i1) += theta / (2 * kPi) - phi2;
    }
    const double winding = row.head(nv).sum();
    if (near >= 0 && (extend_exterior || winding >= 0.5)) {
      add_edge_frame(point, near, 1.0, row);
      add_edge_frame(eta, near, -1.0, row);
    }
    if (winding >= 0.5) return;
    ++outside;
    if (!extend_exterior) return;
    Eigen::Index best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    bool best_above = false;
    for (Eigen::Index j = 0; j < ne; ++j) {
      const Eigen::Vector2d v1 = vert(j), v2 = vert(j + 1), a = v2 - v1;
      const Eigen::Vector2d n = Eigen::Vector2d(a.y(), -a.x()).normalized();
      const bool above = (eta - v1).dot(n) > 0;
      if (best_above && !above) continue;
      const double t = closest_point_on_segment(eta, v1, v2);
      const double d = (v1 + t * a - eta).squaredNorm();
      if ((above && !best_above) || d < best_d) {
        best_d = d;
        best = j;
        best_above = above;
      }
    }
    if (best >= 0) add_edge_frame(eta, best, 1.0, row);
  });
  if (outside_count) *outside_count = outside.load();
  return W;
}

Eigen::MatrixXd green_face_controls_3d(const Eigen::MatrixXd& rest, const Eigen::MatrixXi& CT,
                                       const Eigen::MatrixXd& posed) {
  Eigen::MatrixXd C(CT.rows(), 3);
  for (Eigen::Index j = 0; j < CT.rows(); ++j) {
    const Eigen::Vector3d a = rest.row(CT(j, 0)), b = rest.row(CT(j, 1)), c = rest.row(CT(j, 2));
    const Eigen::Vector3d a2 = posed.row(CT(j, 0)), b2 = posed.row(CT(j, 1)), c2 = posed.row(CT(j, 2));
    const Eigen::Vector3d u = b - a, v = c - a, u2 = b2 - a2, v2 = c2 - a2;
    const Eigen::Vector3d n2 = u2.cross(v2);
    const double area = 0.5 * u.cross(v).norm();
    const double n2len = n2.norm();
    if (area <= 0 || n2len <= 0) {
      C.row(j).setZero();  // collapsed face: no normal to follow
      continue;
    }
    // Lipman et al. 2008, eq. for s_j: conformal stretch of the face from its edge vectors.
    const double num = u2.squaredNorm() * v.squaredNorm() - 2 * u2.dot(v2) * u.dot(v) + v2.squaredNorm() * u.squaredNorm();
    const double s = std::sqrt(std::max(num, 0.0)) / (std::sqrt(8.0) * area);
    C.row(j) = (s * n2 / n2len).transpose();
  }
  return C;
}

Eigen::MatrixXd green_edge_controls_2d(const Eigen::MatrixXd& rest, const std::vector<int>& loop,
                                       const Eigen::MatrixXd& posed) {
  const size_t ne = loop.size();
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(ne), 3);
  for (size_t j = 0; j < ne; ++j) {
    const int i1 = loop[j], i2 = loop[(j + 1) % ne];
    const Eigen::Vector2d e(rest(i2, 0) - rest(i1, 0), rest(i2, 1) - rest(i1, 1));
    const Eigen::Vector2d e2(posed(i2, 0) - posed(i1, 0), posed(i2, 1) - posed(i1, 1));
    const double len = e.norm(), len2 = e2.norm();
    if (len <= 0 || len2 <= 0) continue;
    // s_j n_j' = (|e'|/|e|) * (e'_y, -e'_x)/|e'| = (e'_y, -e'_x)/|e|.
    C(static_cast<Eigen::Index>(j), 0) = e2.y() / len;
    C(static_cast<Eigen::Index>(j), 1) = -e2.x() / len;
  }
  return C;
}

}  // namespace cw
