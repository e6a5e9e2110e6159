#include "core/green_coordinates.h"

#include "core/barycentric_coordinates.h"
#include "core/error.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <thread>
#include <vector>

namespace cw {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Runs fn(i) for i in [0, n) over `threads` threads (0 = all). The calling thread works too and is the
// only one that calls `progress`; when it returns false the remaining chunks are skipped and
// cw::Error("cancelled") is thrown.
template <class Fn>
void parallel_chunks(Eigen::Index n, int threads, const std::function<bool(double)>& progress, Fn&& fn) {
  const unsigned hw = std::thread::hardware_concurrency();
  int count = threads > 0 ? threads : static_cast<int>(hw ? hw : 1);
  const Eigen::Index chunk = 64;
  count = static_cast<int>(std::max<Eigen::Index>(1, std::min<Eigen::Index>(count, (n + chunk - 1) / chunk)));
  std::atomic<Eigen::Index> next{0}, done{0};
  std::atomic<bool> cancelled{false};
  auto worker = [&](bool report) {
    for (;;) {
      if (cancelled.load(std::memory_order_relaxed)) return;
      const Eigen::Index begin = next.fetch_add(chunk);
      if (begin >= n) return;
      const Eigen::Index end = std::min(n, begin + chunk);
      for (Eigen::Index i = begin; i < end; ++i) fn(i);
      const Eigen::Index finished = done.fetch_add(end - begin) + (end - begin);
      if (report && progress && !progress(static_cast<double>(finished) / static_cast<double>(n)))
        cancelled.store(true);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < count; ++t) pool.emplace_back(worker, false);
  worker(true);
  for (auto& t : pool) t.join();
  if (cancelled.load()) throw Error("cancelled");
  if (progress && !progress(1.0)) throw Error("cancelled");
}

// Edge integral of 1/r along a segment: ln((R+ + s+) / (R- + s-)), evaluated in the form without
// cancellation (s = signed positions of the endpoints along the edge measured from the foot of eta,
// R = endpoint distances; (R + s)(R - s) is the same at both ends).
double edge_inverse_distance_integral(double s_minus, double s_plus, double R_minus, double R_plus) {
  if (s_minus >= 0) return std::log((R_plus + s_plus) / (R_minus + s_minus));
  if (s_plus <= 0) return std::log((R_minus - s_minus) / (R_plus - s_plus));
  const double a = R_plus + s_plus, b = R_minus + s_minus;
  return b > 0 ? std::log(a / b) : 0.0;
}

// Per-face constants of the closed forms (see green_coordinates_3d).
struct FaceFrame {
  Eigen::Vector3d n;         // unit outward normal
  Eigen::Vector3d centroid;  // for the hat functions' values
  Eigen::Vector3d m[3];      // in-plane unit normals of edges (k, k+1), pointing out of the triangle
  Eigen::Vector3d grad[3];   // gradients of the hat functions of the three corners
  int edge[3];               // unique-edge index of edge (k, k+1)
};

// Structure-of-arrays copy of the face frames (contiguous per-face streams for the per-point loop).
struct FaceArrays {
  size_t count = 0;
  std::vector<double> v[9];     // corner k coordinate c at v[3k + c]
  std::vector<double> n[3];     // unit normal
  std::vector<double> m[9];     // edge normal of edge k, coordinate c at m[3k + c]
  std::vector<double> g[9];     // hat gradient of corner k, coordinate c at g[3k + c]
  std::vector<double> c[3];     // centroid
  std::vector<int> edge[3];     // unique edge of edge k
  std::vector<int> corner[3];   // cage vertex of corner k
};

// Per-thread scratch of the 3D kernel.
struct GreenScratch {
  std::vector<double> R, L, psi, phi[3];
};

// One point: fills out[0, nv) with phi and out[nv, nv + nt) with psi (see green_coordinates_3d).
void green_point_3d(const Eigen::Vector3d& eta, const FaceArrays& F, const Eigen::MatrixXi& CT,
                    const std::vector<std::pair<int, int>>& edges, const Eigen::MatrixXd& edge_dir,
                    const Eigen::VectorXd& edge_len, const Eigen::MatrixXd& CV, GreenScratch& S, double* out,
                    Eigen::Index nv) {
  const double inv4pi = 1.0 / (4 * kPi);
  const size_t nt = F.count;
  // Distances to the cage vertices once per point (shared by the edges and faces that use them).
  S.R.resize(static_cast<size_t>(nv));
  for (Eigen::Index k = 0; k < nv; ++k)
    S.R[static_cast<size_t>(k)] = (CV.row(k).transpose() - eta).norm();
  S.L.resize(edges.size());
  for (size_t e = 0; e < edges.size(); ++e) {
    const Eigen::Index a = edges[e].first, b = edges[e].second;
    const double len = edge_len(static_cast<Eigen::Index>(e));
    const double ax = CV(a, 0) - eta.x(), ay = CV(a, 1) - eta.y(), az = CV(a, 2) - eta.z();
    const double Ra = S.R[static_cast<size_t>(a)], Rb = S.R[static_cast<size_t>(b)];
    const Eigen::Index ei = static_cast<Eigen::Index>(e);
    const double s_minus = ax * edge_dir(ei, 0) + ay * edge_dir(ei, 1) + az * edge_dir(ei, 2);
    const double R0sq = Ra * Ra - s_minus * s_minus;  // squared distance to the edge's line
    S.L[e] = R0sq > 1e-24 * len * len ? edge_inverse_distance_integral(s_minus, s_minus + len, Ra, Rb) : 0.0;
  }
  S.psi.resize(nt);
  for (auto& p : S.phi) p.resize(nt);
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
    S.psi[j] = inv4pi * (t_sum + h * omega);
    const double rx = px - F.c[0][j], ry = py - F.c[1][j], rz = pz - F.c[2][j];
    for (int k = 0; k < 3; ++k) {
      const double gx = F.g[3 * k][j], gy = F.g[3 * k + 1][j], gz = F.g[3 * k + 2][j];
      S.phi[k][j] = inv4pi * ((1.0 / 3 + gx * rx + gy * ry + gz * rz) * omega + h * (gx * mLx + gy * mLy + gz * mLz));
    }
  }
  std::fill(out, out + nv, 0.0);
  for (size_t j = 0; j < nt; ++j) {
    const Eigen::Index jj = static_cast<Eigen::Index>(j);
    out[CT(jj, 0)] += S.phi[0][j];
    out[CT(jj, 1)] += S.phi[1][j];
    out[CT(jj, 2)] += S.phi[2][j];
    out[nv + jj] = S.psi[j];
  }
}

}  // namespace

Eigen::MatrixXd green_coordinates_3d(const Eigen::MatrixXd& P, const Eigen::MatrixXd& CV, const Eigen::MatrixXi& CT,
                                     int* outside_count, bool extend_exterior, int threads,
                                     const std::function<bool(double)>& progress) {
  // Closed forms per triangle t (corners v_k counter-clockwise from outside, unit normal n), for eta with
  // d_k = v_k - eta, R_k = |d_k|, signed height h = (eta - v_0) . n (negative inside):
  //   L_e   = int_e 1/r ds = ln((R+ + s+) / (R- + s-))          (per edge, shared by its two faces)
  //   Omega = signed solid angle of t (Van Oosterom & Strackee)
  //   psi_t = -int_t G = (1/4pi) int_t 1/r = (1/4pi) (sum_i t_i L_i + h Omega)   (Wilton et al. 1984;
  //           the arctangent sum of that formula equals -sign(h) Omega), t_i = d_i . m_i
  //   phi_k += int_t Gamma_k dG/dn = (1/4pi) (Gamma_k(eta) Omega + h grad(Gamma_k) . sum_i m_i L_i)
  //           (Gamma_k affine; int_t (xi - rho)/r^3 = -sum_i m_i L_i by the divergence theorem).
  const Eigen::Index nv = CV.rows(), nt = CT.rows();
  Eigen::MatrixXd normals(nt, 3);
  std::vector<FaceFrame> faces(static_cast<size_t>(nt));
  std::map<std::pair<int, int>, int> edge_index;
  std::vector<std::pair<int, int>> edges;
  for (Eigen::Index j = 0; j < nt; ++j) {
    FaceFrame& f = faces[static_cast<size_t>(j)];
    const Eigen::Vector3d v[3] = {CV.row(CT(j, 0)).transpose(), CV.row(CT(j, 1)).transpose(),
                                  CV.row(CT(j, 2)).transpose()};
    const Eigen::Vector3d cr = (v[1] - v[0]).cross(v[2] - v[0]);
    const double area = 0.5 * cr.norm();
    f.n = cr / cr.norm();
    normals.row(j) = f.n.transpose();
    f.centroid = (v[0] + v[1] + v[2]) / 3.0;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e = v[(k + 1) % 3] - v[k];
      f.m[k] = e.normalized().cross(f.n);
      f.grad[k] = f.n.cross(v[(k + 2) % 3] - v[(k + 1) % 3]) / (2 * area);
      const int a = std::min(CT(j, k), CT(j, (k + 1) % 3)), b = std::max(CT(j, k), CT(j, (k + 1) % 3));
      const auto it = edge_index.emplace(std::make_pair(a, b), static_cast<int>(edges.size()));
      if (it.second) edges.emplace_back(a, b);
      f.edge[k] = it.first->second;
    }
  }
  Eigen::MatrixXd edge_dir(static_cast<Eigen::Index>(edges.size()), 3);
  Eigen::VectorXd edge_len(static_cast<Eigen::Index>(edges.size()));
  for (size_t e = 0; e < edges.size(); ++e) {
    const Eigen::Vector3d d = CV.row(edges[e].second) - CV.row(edges[e].first);
    edge_len(static_cast<Eigen::Index>(e)) = d.norm();
    edge_dir.row(static_cast<Eigen::Index>(e)) = (d / d.norm()).transpose();
  }
  FaceArrays FA;
  FA.count = static_cast<size_t>(nt);
  for (auto& a : FA.v) a.resize(FA.count);
  for (auto& a : FA.n) a.resize(FA.count);
  for (auto& a : FA.m) a.resize(FA.count);
  for (auto& a : FA.g) a.resize(FA.count);
  for (auto& a : FA.c) a.resize(FA.count);
  for (auto& a : FA.edge) a.resize(FA.count);
  for (auto& a : FA.corner) a.resize(FA.count);
  for (size_t j = 0; j < FA.count; ++j) {
    const FaceFrame& f = faces[j];
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) {
        FA.v[3 * k + c][j] = CV(CT(static_cast<Eigen::Index>(j), k), c);
        FA.m[3 * k + c][j] = f.m[k](c);
        FA.g[3 * k + c][j] = f.grad[k](c);
      }
      FA.n[k][j] = f.n(k);
      FA.c[k][j] = f.centroid(k);
      FA.edge[k][j] = f.edge[k];
      FA.corner[k][j] = CT(static_cast<Eigen::Index>(j), k);
    }
  }
  Eigen::MatrixXd W(P.rows(), nv + nt);
  std::atomic<int> outside{0};
  parallel_chunks(P.rows(), threads, progress, [&](Eigen::Index r) {
    thread_local GreenScratch scratch;
    thread_local Eigen::VectorXd row_buffer;
    const Eigen::Vector3d eta = P.row(r).transpose();
    row_buffer.resize(nv + nt);
    green_point_3d(eta, FA, CT, edges, edge_dir, edge_len, CV, scratch, row_buffer.data(), nv);
    auto row = W.row(r);
    row = row_buffer.transpose();
    const double winding = row.head(nv).sum();
    if (winding >= 0.5) return;
    ++outside;
    if (!extend_exterior) return;
    // Exterior extension through the nearest face that has eta on its outer side.
    Eigen::Index best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    bool best_above = false;
    for (Eigen::Index j = 0; j < nt; ++j) {
      const Eigen::Vector3d a = CV.row(CT(j, 0)), b = CV.row(CT(j, 1)), c = CV.row(CT(j, 2));
      const bool above = (eta - a).dot(normals.row(j).transpose()) > 0;
      if (best_above && !above) continue;
      const Eigen::Vector3d bc = closest_point_triangle_barycentric(eta, a, b, c);
      const double d = (bc(0) * a + bc(1) * b + bc(2) * c - eta).squaredNorm();
      if ((above && !best_above) || d < best_d) {
        best_d = d;
        best = j;
        best_above = above;
      }
    }
    if (best < 0) return;
    const Eigen::Vector3d a = CV.row(CT(best, 0)), b = CV.row(CT(best, 1)), c = CV.row(CT(best, 2));
    const Eigen::Vector3d n = normals.row(best).transpose();
    const double alpha_n = (eta - a).dot(n);
    const Eigen::Vector3d in_plane = eta - alpha_n * n;
    // Barycentric coordinates of the in-plane projection (may be negative: linear continuation).
    const Eigen::Vector3d m = (b - a).cross(c - a);
    const double m2 = m.squaredNorm();
    const double t0 = (c - b).cross(in_plane - b).dot(m) / m2, t1 = (a - c).cross(in_plane - c).dot(m) / m2;
    row(CT(best, 0)) += t0;
    row(CT(best, 1)) += t1;
    row(CT(best, 2)) += 1 - t0 - t1;
    row(nv + best) += alpha_n;
  });
  if (outside_count) *outside_count = outside.load();
  return W;
}

Eigen::MatrixXd green_coordinates_2d(const Eigen::MatrixXd& P, const Cage2D& cage, int* outside_count,
                                     bool extend_exterior, int threads, const std::function<bool(double)>& progress) {
  const Eigen::Index nv = cage.P.rows(), ne = static_cast<Eigen::Index>(cage.loop.size());
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(P.rows(), nv + ne);
  std::atomic<int> outside{0};
  auto vert = [&](Eigen::Index j) { return Eigen::Vector2d(cage.P.row(cage.loop[static_cast<size_t>(j % ne)])); };
  parallel_chunks(P.rows(), threads, progress, [&](Eigen::Index r) {
    const Eigen::Vector2d eta(P(r, 0), P(r, 1));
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
    if (best < 0) return;
    const Eigen::Vector2d v1 = vert(best), v2 = vert(best + 1), a = v2 - v1;
    const Eigen::Vector2d n = Eigen::Vector2d(a.y(), -a.x()).normalized();
    const double t = (eta - v1).dot(a) / a.squaredNorm();
    row(cage.loop[static_cast<size_t>(best)]) += 1 - t;
    row(cage.loop[static_cast<size_t>((best + 1) % ne)]) += t;
    row(nv + best) += (eta - v1).dot(n);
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
