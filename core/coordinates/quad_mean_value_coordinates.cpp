#include "core/coordinates/quad_mean_value_coordinates.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "core/base/error.h"
#include "core/base/thread_count.h"
#include "core/coordinates/spherical_polygon.h"
#include "core/weights/weight_matrix.h"  // simd_avx2_enabled

// The AVX2 far rule passes 32-byte vectors between always-inlined helpers; GCC warns about the ABI of
// such (never emitted) calls, hence file scope.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace cw {
namespace {

using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;

// A point closer than this (times the cage diagonal) to a vertex or face is on it.
constexpr double kOnSurface = 1e-12;

double det3(const Vec3& a, const Vec3& b, const Vec3& c) { return a.dot(b.cross(c)); }

Vec4 bilinear_basis(double u, double v) { return Vec4((1 - u) * (1 - v), u * (1 - v), u * v, (1 - u) * v); }

// Nodes and weights of two-point Gauss-Legendre on `samples` intervals on [0, c] and on [c, 1],
// shrinking quadratically towards c; samples = 0 is one interval [0, 1] (for far points).
void graded_rule(double c, int samples, std::vector<double>& nodes, std::vector<double>& widths) {
  const double gauss = 0.5 / std::sqrt(3.0);  // node offset from an interval's middle, in its widths
  const size_t intervals = samples == 0 ? 1 : 2 * static_cast<size_t>(samples);
  nodes.resize(2 * intervals);
  widths.resize(2 * intervals);
  size_t next = 0;
  auto add = [&](double a, double b) {  // two-point Gauss-Legendre on [a, b]
    const double mid = 0.5 * (a + b), half = 0.5 * (b - a), offset = (b - a) * gauss;
    nodes[next] = mid - offset;
    nodes[next + 1] = mid + offset;
    widths[next] = widths[next + 1] = half;
    next += 2;
  };
  if (samples == 0) {
    add(0.0, 1.0);
    return;
  }
  for (int j = 0; j < samples; ++j) {
    const double s0 = 1.0 - static_cast<double>(j) / samples, s1 = 1.0 - static_cast<double>(j + 1) / samples;
    add(c * (1 - s0 * s0), c * (1 - s1 * s1));
  }
  for (int j = 0; j < samples; ++j) {
    const double s0 = static_cast<double>(j) / samples, s1 = static_cast<double>(j + 1) / samples;
    add(c + (1 - c) * s0 * s0, c + (1 - c) * s1 * s1);
  }
}

// Null vector of the 3 x 4 system [d0 d1 d2 d3] w = m: N_j = (-1)^j det(the other three columns).
Vec4 null_vector(const Vec3* d) {
  return Vec4(det3(d[1], d[2], d[3]), -det3(d[0], d[2], d[3]), det3(d[0], d[1], d[3]), -det3(d[0], d[1], d[2]));
}

// A solution of [d0 d1 d2 d3] w = m with w_j = 0 for the j of largest |N_j| (the best conditioned
// triple), by Cramer's rule.
Vec4 particular_solution(const Vec3* d, const Vec3& m, const Vec4& N) {
  int j = 0;
  for (int k = 1; k < 4; ++k)
    if (std::abs(N[k]) > std::abs(N[j])) j = k;
  int idx[3], n = 0;
  for (int k = 0; k < 4; ++k)
    if (k != j) idx[n++] = k;
  const Vec3 &a = d[idx[0]], &b = d[idx[1]], &c = d[idx[2]];
  const double inv_det = 1 / det3(a, b, c);
  Vec4 w = Vec4::Zero();
  w[idx[0]] = det3(m, b, c) * inv_det;
  w[idx[1]] = det3(a, m, c) * inv_det;
  w[idx[2]] = det3(a, b, m) * inv_det;
  return w;
}

// Total unnormalised MVC weight of the planar parallelogram q0 q1 q2 q3 seen from eta, the integral of
// 1/|x - eta| over its spherical projection: the sum of its two triangles' closed-form MVC weights.
double parallelogram_total_weight(const Vec3* q, const Vec3& eta) {
  double total = 0;
  for (const auto& tri : {std::array<int, 3>{0, 1, 2}, std::array<int, 3>{0, 2, 3}}) {
    Vec3 d[3], u[3];
    for (int k = 0; k < 3; ++k) {
      d[k] = q[tri[k]] - eta;
      u[k] = d[k].normalized();
    }
    const double det = det3(d[0], d[1], d[2]);
    if (det == 0) continue;
    const Vec3 m = spherical_mean_vector(u, 3);
    total += (det3(m, d[1], d[2]) + det3(d[0], m, d[2]) + det3(d[0], d[1], m)) / det;
  }
  return total;
}

// The same total weight by the planar-face identity (our derivation, not the paper's): on a plane at
// distance h from eta, 1/|x - eta| = (sigma . n) / h, so the integral over the projection is m . n / h,
// m the face's mean vector and n its unit normal. One mean vector of 4 arcs instead of two triangles'
// 6; eta (nearly) in the plane, where the ratio is 0/0, goes to the two triangles.
double parallelogram_total_weight_fast(const Vec3* q, const Vec3& eta, const Vec3& normal) {
  Vec3 u[4];
  double nearest = INFINITY;
  for (int k = 0; k < 4; ++k) {
    const Vec3 d = q[k] - eta;
    const double r = d.norm();
    nearest = std::min(nearest, r);
    u[k] = d / r;
  }
  const double h = (q[0] - eta).dot(normal);  // signed: positive when the face turns its back to eta
  if (!(std::abs(h) > 1e-6 * nearest)) return parallelogram_total_weight(q, eta);
  return spherical_mean_vector(u, 4).dot(normal) / h;
}

// One row of the fast grid, `Lanes` nodes v at a time (count is a multiple of the lanes): with
// x - eta = r0 + v rt, the normal m0 + v n2 and the tangent q0 + v xv,
//   regular   += wv g (c0 + v c1),   remainder += wv (g - hc / |q|^4),   g = (x - eta) . normal / |x - eta|^4,
// with one division per node. Always inlined, so each caller's instruction set compiles it.
typedef double Pair __attribute__((vector_size(16)));
typedef double Lanes4 __attribute__((vector_size(32)));
template <class Lanes>
__attribute__((always_inline)) inline Lanes load_lanes(const double* v) {
  Lanes out;
  std::memcpy(&out, v, sizeof out);
  return out;
}
template <class Lanes>
__attribute__((always_inline)) inline void grid_row_sums_lanes(const Vec3& r0, const Vec3& rt, const Vec3& m0,
                                                               const Vec3& n2, const Vec3& q0, const Vec3& xv,
                                                               double c0, double c1, double hc, const double* nv,
                                                               const double* wv, size_t count, double& regular,
                                                               double& remainder) {
  constexpr size_t L = sizeof(Lanes) / sizeof(double);
  Lanes sum_regular = {}, sum_remainder = {};
  for (size_t b = 0; b + L <= count; b += L) {
    const Lanes v = load_lanes<Lanes>(nv + b), weight = load_lanes<Lanes>(wv + b);
    const Lanes rx = r0.x() + v * rt.x(), ry = r0.y() + v * rt.y(), rz = r0.z() + v * rt.z();
    const Lanes qx = q0.x() + v * xv.x(), qy = q0.y() + v * xv.y(), qz = q0.z() + v * xv.z();
    const Lanes r2 = rx * rx + ry * ry + rz * rz, q2 = qx * qx + qy * qy + qz * qz;
    const Lanes r4 = r2 * r2, q4 = q2 * q2, inv = weight / (r4 * q4);
    const Lanes g = (rx * (m0.x() + v * n2.x()) + ry * (m0.y() + v * n2.y()) + rz * (m0.z() + v * n2.z())) * q4;
    sum_regular += inv * g * (c0 + v * c1);
    sum_remainder += inv * (g - hc * r4);
  }
  regular = remainder = 0;
  for (size_t l = 0; l < L; ++l) {
    regular += sum_regular[l];
    remainder += sum_remainder[l];
  }
}

__attribute__((target("avx2,fma"))) void grid_row_sums_avx2(const Vec3& r0, const Vec3& rt, const Vec3& m0,
                                                            const Vec3& n2, const Vec3& q0, const Vec3& xv, double c0,
                                                            double c1, double hc, const double* nv, const double* wv,
                                                            size_t count, double& regular, double& remainder) {
  grid_row_sums_lanes<Lanes4>(r0, rt, m0, n2, q0, xv, c0, c1, hc, nv, wv, count, regular, remainder);
}

void grid_row_sums(bool avx2, const Vec3& r0, const Vec3& rt, const Vec3& m0, const Vec3& n2, const Vec3& q0,
                   const Vec3& xv, double c0, double c1, double hc, const double* nv, const double* wv, size_t count,
                   double& regular, double& remainder) {
  if (avx2 && count % 4 == 0)
    grid_row_sums_avx2(r0, rt, m0, n2, q0, xv, c0, c1, hc, nv, wv, count, regular, remainder);
  else
    grid_row_sums_lanes<Pair>(r0, rt, m0, n2, q0, xv, c0, c1, hc, nv, wv, count, regular, remainder);
}

// Far field: a quad whose bounding sphere (centre, radius) is more than kFarBegin * samples diagonals
// from eta is integrated without the projection and the singularity subtraction, by a fixed 4 x 4
// Gauss-Legendre rule on the whole unit square (the integrand is smooth there); from kFarBegin to
// kFarEnd the two rules are blended smoothly, beyond kFarEnd the near rule is not evaluated at all.
// On 54-quad box cages (test_quad_mean_value_coordinates, bench_polygon_coords) max |W - W_converged|
// stays what the near rule alone gives, to 3 digits, and the near rule is skipped for most pairs.
constexpr double kFarBegin = 0.06, kFarEnd = 0.12;
constexpr int kFarNodes = 16;

// 4-point Gauss-Legendre on [0, 1]: nodes and weights.
void far_rule_1d(double* node, double* weight) {
  const double a = std::sqrt(3.0 / 7.0 - 2.0 / 7.0 * std::sqrt(6.0 / 5.0)),
               b = std::sqrt(3.0 / 7.0 + 2.0 / 7.0 * std::sqrt(6.0 / 5.0));
  const double wa = (18.0 + std::sqrt(30.0)) / 36.0, wb = (18.0 - std::sqrt(30.0)) / 36.0;
  const double xi[4] = {-b, -a, a, b}, w[4] = {wb, wa, wa, wb};
  for (int k = 0; k < 4; ++k) {
    node[k] = 0.5 * (1.0 + xi[k]);
    weight[k] = 0.5 * w[k];
  }
}

// Everything about a quad face that does not depend on the point, computed once per bind.
struct QuadFace {
  Vec3 e1, e3, t, n0, n1, n2;  // x(u, v) = p0 + u e1 + v e3 + uv t; x_u x x_v = n0 + u n1 + v n2
  double radius = 0, diagonal = 0;  // of the bounding sphere about the vertices' mean, of the quad
  // Far-field rule, structure of arrays over its nodes: position, weighted normal x_u x x_v, basis.
  double x[3][kFarNodes], normal[3][kFarNodes], phi[4][kFarNodes];
};

QuadFace quad_face(const Vec3* p) {
  QuadFace q;
  q.e1 = p[1] - p[0];
  q.e3 = p[3] - p[0];
  q.t = p[0] - p[1] + p[2] - p[3];
  q.n0 = q.e1.cross(q.e3);
  q.n1 = q.e1.cross(q.t);
  q.n2 = q.t.cross(q.e3);
  const Vec3 centre = 0.25 * (p[0] + p[1] + p[2] + p[3]);
  for (int k = 0; k < 4; ++k) q.radius = std::max(q.radius, (p[k] - centre).norm());
  q.diagonal = std::max((p[2] - p[0]).norm(), (p[3] - p[1]).norm());
  double node[4], weight[4];
  far_rule_1d(node, weight);
  for (int a = 0, k = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b, ++k) {
      const double u = node[a], v = node[b];
      const Vec3 x = p[0] + u * q.e1 + v * q.e3 + u * v * q.t;
      const Vec3 n = weight[a] * weight[b] * (q.n0 + u * q.n1 + v * q.n2);
      const Vec4 phi = bilinear_basis(u, v);
      for (int c = 0; c < 3; ++c) {
        q.x[c][k] = x[c];
        q.normal[c][k] = n[c];
      }
      for (int c = 0; c < 4; ++c) q.phi[c][k] = phi[c];
    }
  return q;
}

// The far rule's integrated weights, integral of g phi with g = (x - eta) . (x_u x x_v) / |x - eta|^4,
// over the nodes `Lanes` at a time (always inlined, so each caller's instruction set compiles it).
template <class Lanes>
__attribute__((always_inline)) inline Vec4 far_weights_lanes(const QuadFace& q, const Vec3& eta) {
  constexpr int L = sizeof(Lanes) / sizeof(double);
  const auto at = load_lanes<Lanes>;
  Lanes sum[4] = {};
  for (int k = 0; k < kFarNodes; k += L) {
    const Lanes rx = at(&q.x[0][k]) - eta.x(), ry = at(&q.x[1][k]) - eta.y(), rz = at(&q.x[2][k]) - eta.z();
    const Lanes r2 = rx * rx + ry * ry + rz * rz;
    const Lanes g = (rx * at(&q.normal[0][k]) + ry * at(&q.normal[1][k]) + rz * at(&q.normal[2][k])) / (r2 * r2);
    for (int c = 0; c < 4; ++c) sum[c] += g * at(&q.phi[c][k]);
  }
  Vec4 w = Vec4::Zero();
  for (int c = 0; c < 4; ++c)
    for (int l = 0; l < L; ++l) w[c] += sum[c][l];
  return w;
}

__attribute__((target("avx2,fma"))) Vec4 far_weights_avx2(const QuadFace& q, const Vec3& eta) {
  return far_weights_lanes<Lanes4>(q, eta);
}

Vec4 far_weights(const QuadFace& q, const Vec3& eta, bool avx2) {
  return avx2 ? far_weights_avx2(q, eta) : far_weights_lanes<Pair>(q, eta);
}

// The same by the explicit bilinear basis at every node (the reference).
Vec4 far_weights_reference(const Vec3* p, const Vec3& eta) {
  double node[4], weight[4];
  far_rule_1d(node, weight);
  Vec4 w = Vec4::Zero();
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) {
      const double su = node[a], sv = node[b];
      const Vec4 phi = bilinear_basis(su, sv);
      const Vec3 x = phi[0] * p[0] + phi[1] * p[1] + phi[2] * p[2] + phi[3] * p[3];
      const Vec3 dxu = (1 - sv) * (p[1] - p[0]) + sv * (p[2] - p[3]);
      const Vec3 dxv = (1 - su) * (p[3] - p[0]) + su * (p[2] - p[1]);
      const Vec3 r = x - eta;
      w += weight[a] * weight[b] * r.dot(dxu.cross(dxv)) / std::pow(r.squaredNorm(), 2) * phi;
    }
  return w;
}

struct Row {
  std::vector<Vec3> d, u;     // per cage vertex: v_i - eta and its direction (scratch)
  std::vector<double> r;      // per cage vertex: |v_i - eta| (scratch)
  std::vector<Vec3> edge_terms;  // fast: per cage edge, its term of the faces' mean vectors (scratch)
  Eigen::RowVectorXd w;
  bool on_surface = false;  // w is final (an interpolation on a vertex or face), not to be normalised
};

// Barycentric coordinates of eta projected onto triangle (a, b, c), and eta's distance to its plane.
Eigen::Vector3d triangle_barycentric(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& eta, double* distance) {
  const Vec3 n = (b - a).cross(c - a);
  const double area2 = n.squaredNorm();
  *distance = std::abs((eta - a).dot(n)) / std::sqrt(area2);
  const Vec3 q = eta - a;
  const double beta = (q.cross(c - a)).dot(n) / area2, gamma = ((b - a).cross(q)).dot(n) / area2;
  return Eigen::Vector3d(1 - beta - gamma, beta, gamma);
}

// Unnormalised MVC weights of one triangle (Cramer on sum w_i d_i = m). Returns false when eta is on
// the triangle (then `on` holds its barycentric coordinates).
bool triangle_weights(const Vec3* d, const Vec3* u, const Vec3& eta, const Vec3* p, double tol, Eigen::Vector3d& w,
                      Eigen::Vector3d& on) {
  const double det = det3(d[0], d[1], d[2]);  // 6 x the volume of (eta, triangle): distance x 2 area
  if (std::abs(det) <= tol * (p[1] - p[0]).cross(p[2] - p[0]).norm()) {
    double dist = 0;
    const Eigen::Vector3d bary = triangle_barycentric(p[0], p[1], p[2], eta, &dist);
    if (bary.minCoeff() >= -1e-12) {
      on = bary.cwiseMax(0.0) / bary.cwiseMax(0.0).sum();
      return false;
    }
    w.setZero();  // in the triangle's plane, beside it: it covers no solid angle
    return true;
  }
  const Vec3 m = spherical_mean_vector(u, 3);
  w = Eigen::Vector3d(det3(m, d[1], d[2]), det3(d[0], m, d[2]), det3(d[0], d[1], m)) / det;
  return true;
}

void check_faces(const Eigen::MatrixXd& CV, const Polygons& F, int samples, const char* who) {
  if (samples < 1 || samples > 256)
    throw Error(std::string(who) + ": samples must be in [1, 256], got " + std::to_string(samples));
  for (size_t f = 0; f < F.size(); ++f) {
    if (F[f].size() != 3 && F[f].size() != 4)
      throw Error(std::string(who) + ": cage face " + std::to_string(f + 1) + " has " + std::to_string(F[f].size()) +
                  " vertices (triangles and quads only)");
    for (int i : F[f])
      if (i < 0 || i >= CV.rows()) throw Error(std::string(who) + ": cage face index out of range");
  }
}

// nhat . (integrated weights) by the near rule: the singularity-subtracted graded grid at the
// projection uv (phi_c, foot: its basis and point).
template <bool fast>
double near_along_null(const std::vector<QuadFace>& quads, bool avx2, size_t f, const Vec3* p, const Vec3* d, const Vec3& eta,
                       const Eigen::Vector2d& uv, const Vec4& phi_c, const Vec3& foot, const Vec4& nhat,
                       double diagonal, int samples, std::vector<double>& nu, std::vector<double>& wu,
                       std::vector<double>& nv, std::vector<double>& wv) {
  // Singularity subtraction: w_i = phi_i(c) S + integral of g (phi_i - phi_i(c)), with the face's total
  // weight S = S_tangent + integral of (g - g_tangent), g_tangent the integrand of the tangent
  // parallelogram at the projection c (closed form S_tangent). Both integrands left for the grid
  // vanish at the peak, so its 1/distance growth near the quad is exact.
  const Vec3 xu = (1 - uv.y()) * (p[1] - p[0]) + uv.y() * (p[2] - p[3]);
  const Vec3 xv = (1 - uv.x()) * (p[3] - p[0]) + uv.x() * (p[2] - p[1]);
  const Vec3 rc = foot - eta;
  const double hc = rc.dot(xu.cross(xv));  // g_tangent = hc / |rc + xu du + xv dv|^4
  Vec3 tangent[4];
  for (int k = 0; k < 4; ++k) {
    const double cu = (k == 1 || k == 2) ? 1.0 : 0.0, cv = (k >= 2) ? 1.0 : 0.0;
    tangent[k] = foot + (cu - uv.x()) * xu + (cv - uv.y()) * xv;
  }
  const Vec3 tangent_normal = xu.cross(xv);
  const double s_tangent = fast ? parallelogram_total_weight_fast(tangent, eta, tangent_normal.normalized())
                                : parallelogram_total_weight(tangent, eta);
  // The integrals of g nhat.(phi - phi_c) and of g - g_tangent with k intervals per side.
  auto integrate = [&](int k, double& regular, double& remainder) {
    graded_rule(uv.x(), k, nu, wu);
    graded_rule(uv.y(), k, nv, wv);
    regular = remainder = 0;
    if (fast) {
      const QuadFace& q = quads[f];
      const Vec3 &e1 = q.e1, &e3 = q.e3, &t = q.t, &n0 = q.n0, &n1 = q.n1, &n2 = q.n2;
      // nhat . phi(u, v) - nhat . phi_c as a bilinear polynomial
      const double l0 = nhat[0] - nhat.dot(phi_c), lu = nhat[1] - nhat[0], lv = nhat[3] - nhat[0],
                   luv = nhat[0] - nhat[1] + nhat[2] - nhat[3];
      for (size_t a = 0; a < nu.size(); ++a) {
        const double su = nu[a];
        const Vec3 r0 = d[0] + su * e1, rt = e3 + su * t;  // x - eta = r0 + v rt
        const Vec3 m0 = n0 + su * n1;                      // normal = m0 + v n2
        const double c0 = l0 + su * lu, c1 = lv + su * luv;
        const Vec3 q0 = rc + (su - uv.x()) * xu;           // tangent: q0 + (v - v_c) xv
        double sum_regular = 0, sum_remainder = 0;
        grid_row_sums(avx2, r0, rt, m0, n2, q0 - uv.y() * xv, xv, c0, c1, hc, nv.data(), wv.data(), nv.size(),
                      sum_regular, sum_remainder);
        regular += wu[a] * sum_regular;
        remainder += wu[a] * sum_remainder;
      }
    } else {
      Vec4 basis_regular = Vec4::Zero();  // the paper's integrated bilinear weights, less phi_c S
      for (size_t a = 0; a < nu.size(); ++a)
        for (size_t b = 0; b < nv.size(); ++b) {
          const double su = nu[a], sv = nv[b], area = wu[a] * wv[b];
          const Vec4 phi = bilinear_basis(su, sv);
          const Vec3 x = phi[0] * p[0] + phi[1] * p[1] + phi[2] * p[2] + phi[3] * p[3];
          const Vec3 dxu = (1 - sv) * (p[1] - p[0]) + sv * (p[2] - p[3]);
          const Vec3 dxv = (1 - su) * (p[3] - p[0]) + su * (p[2] - p[1]);
          const Vec3 r = x - eta;
          const double dist = r.norm();
          const double g = r.dot(dxu.cross(dxv)) / (dist * dist * dist * dist);
          const Vec3 q = rc + (su - uv.x()) * xu + (sv - uv.y()) * xv;
          const double gt = q.dot(xu.cross(xv)) / std::pow(q.squaredNorm(), 2);
          basis_regular += area * g * (phi - phi_c);
          remainder += area * (g - gt);
        }
      regular = nhat.dot(basis_regular);
    }
  };
  // Adaptive count: `samples` intervals within a quad diagonal of the quad, fewer (at least 1) farther
  // away, where the integrands are smooth. Where the count steps, the two neighbouring counts are
  // blended over the last quarter of the step, so W stays smooth.
  const double wanted = std::min(samples * diagonal / std::max((foot - eta).norm(), 1e-300),
                                 static_cast<double>(samples));
  const int k0 = static_cast<int>(wanted);
  const double blend = k0 >= samples ? 0.0 : std::clamp((wanted - k0 - 0.75) / 0.25, 0.0, 1.0);
  const double t_blend = blend * blend * (3 - 2 * blend);
  double regular = 0, remainder = 0;
  integrate(k0, regular, remainder);
  if (t_blend > 0) {
    double regular1 = 0, remainder1 = 0;
    integrate(k0 + 1, regular1, remainder1);
    regular += t_blend * (regular1 - regular);
    remainder += t_blend * (remainder1 - remainder);
  }
  const double total = s_tangent + remainder;
  return nhat.dot(phi_c) * total + regular;
}


// Everything about one point: fills `row` (unnormalised weights, or the final on-surface row).
// `fast` picks the polynomial-form integrand; the reference evaluates the basis explicitly.
template <bool fast>
void qmvc_point(const Eigen::MatrixXd& CV, const Polygons& F, const PolygonEdges& edges,
                const std::vector<QuadFace>& quads, bool avx2, const Vec3& eta, int samples, double tol, std::vector<double>& nu, std::vector<double>& wu, std::vector<double>& nv, std::vector<double>& wv,
                Row& row) {
  const Eigen::Index nc = CV.rows();
  row.w.setZero(nc);
  row.on_surface = false;
  row.d.resize(static_cast<size_t>(nc));
  row.u.resize(static_cast<size_t>(nc));
  row.r.resize(static_cast<size_t>(nc));
  for (Eigen::Index i = 0; i < nc; ++i) {
    const Vec3 di = CV.row(i).transpose() - eta;
    const double r = di.norm();
    if (r <= tol) {
      row.w[i] = 1;
      row.on_surface = true;
      return;
    }
    row.d[static_cast<size_t>(i)] = di;
    row.u[static_cast<size_t>(i)] = di / r;
    row.r[static_cast<size_t>(i)] = r;
  }
  if (fast) edge_mean_terms(edges, row.u, row.edge_terms);  // each edge once, for both of its faces
  for (size_t f = 0; f < F.size(); ++f) {
    const auto& face = F[f];
    const int n = static_cast<int>(face.size());
    Vec3 p[4], d[4], u[4];
    for (int k = 0; k < n; ++k) {
      p[k] = CV.row(face[k]).transpose();
      d[k] = row.d[static_cast<size_t>(face[k])];
      u[k] = row.u[static_cast<size_t>(face[k])];
    }
    if (n == 3) {
      Eigen::Vector3d w, on;
      if (!triangle_weights(d, u, eta, p, tol, w, on)) {
        row.w.setZero();
        for (int k = 0; k < 3; ++k) row.w[face[k]] = on[k];
        row.on_surface = true;
        return;
      }
      for (int k = 0; k < 3; ++k) row.w[face[k]] += w[k];
      continue;
    }
    // Far from the quad (its bounding sphere beyond kFarBegin * samples diagonals) the fixed far rule
    // takes over, blended smoothly; beyond kFarEnd the projection and the near rule are skipped.
    const Vec3 to_centre = 0.25 * (d[0] + d[1] + d[2] + d[3]);
    double radius = 0, diagonal = 0;
    if (fast) {
      radius = quads[f].radius;
      diagonal = quads[f].diagonal;
    } else {
      for (int k = 0; k < 4; ++k) radius = std::max(radius, (d[k] - to_centre).norm());
      diagonal = std::max((p[2] - p[0]).norm(), (p[3] - p[1]).norm());
    }
    const double clearance = (to_centre.norm() - radius) / (samples * diagonal);
    const double far_s = std::clamp((clearance - kFarBegin) / (kFarEnd - kFarBegin), 0.0, 1.0);
    const double far_t = far_s * far_s * (3 - 2 * far_s);
    Eigen::Vector2d uv(0.5, 0.5);
    Vec4 phi_c = Vec4::Constant(0.25);
    Vec3 foot = Vec3::Zero();
    if (far_t < 1) {
      uv = bilinear_projection(p[0], p[1], p[2], p[3], eta);
      phi_c = bilinear_basis(uv.x(), uv.y());
      foot = phi_c[0] * p[0] + phi_c[1] * p[1] + phi_c[2] * p[2] + phi_c[3] * p[3];
      if ((foot - eta).norm() <= tol && uv.minCoeff() >= 0 && uv.maxCoeff() <= 1) {
        row.w.setZero();
        for (int k = 0; k < 4; ++k) row.w[face[k]] = phi_c[k];
        row.on_surface = true;
        return;
      }
    }
    const Vec4 N = null_vector(d);
    const double scale = row.r[static_cast<size_t>(face[0])] * row.r[static_cast<size_t>(face[1])] *
                         row.r[static_cast<size_t>(face[2])];
    if (N.cwiseAbs().maxCoeff() <= 1e-14 * scale) continue;  // in a planar quad's plane, beside it
    const Vec3 m = fast ? face_mean_vector(edges, row.edge_terms, f, 4) : spherical_mean_vector(u, 4);
    const Vec4 wp = particular_solution(d, m, N);
    const Vec4 nhat = N.normalized();
    double along_null = 0;  // nhat . (integrated weights)
    if (far_t > 0) along_null = far_t * nhat.dot(fast ? far_weights(quads[f], eta, avx2) : far_weights_reference(p, eta));
    if (far_t < 1) along_null += (1 - far_t) * near_along_null<fast>(quads, avx2, f, p, d, eta, uv, phi_c, foot, nhat, diagonal,
                                                                     samples, nu, wu, nv, wv);
    const Vec4 w = wp + (along_null - nhat.dot(wp)) * nhat;
    for (int k = 0; k < 4; ++k) row.w[face[k]] += w[k];
  }
}
void normalise(Row& row) {
  if (!row.on_surface) row.w /= row.w.sum();
}

}  // namespace

Eigen::Vector2d bilinear_projection(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& p3, const Vec3& eta) {
  const Vec3 e1 = p1 - p0, e3 = p3 - p0, t = p0 - p1 + p2 - p3, d0 = p0 - eta;
  double u = 0.5, v = 0.5;
  for (int it = 0; it < 8; ++it) {
    const Vec3 r = d0 + u * e1 + v * e3 + u * v * t;
    const Vec3 ju = e1 + v * t, jv = e3 + u * t;
    const double a = ju.squaredNorm(), b = ju.dot(jv), c = jv.squaredNorm();
    const double gu = ju.dot(r), gv = jv.dot(r);
    const double det = a * c - b * b;
    if (!(det > 0)) break;
    const double du = -(c * gu - b * gv) / det, dv = -(a * gv - b * gu) / det;
    const double u_next = std::clamp(u + du, 0.0, 1.0), v_next = std::clamp(v + dv, 0.0, 1.0);
    // A clamped step that leaves (u, v) where it is will do so again: a fixed point (most quads of a
    // cage project eta onto their border, where the unclamped step keeps pointing outside).
    const bool fixed = u_next == u && v_next == v;
    u = u_next;
    v = v_next;
    if (fixed || std::abs(du) + std::abs(dv) < 1e-15) break;
  }
  return {u, v};
}

Eigen::MatrixXd quad_mean_value_coordinates(const Eigen::MatrixXd& CV, const Polygons& F, const Eigen::MatrixXd& P,
                                            int samples, int threads, const std::function<bool(double)>& progress) {
  check_faces(CV, F, samples, "qmvc");
  const double tol = kOnSurface * bbox_diagonal(CV);
  const PolygonEdges edges = polygon_edges(F);
  std::vector<QuadFace> quads(F.size());  // per face (triangles keep an unused entry)
  for (size_t f = 0; f < F.size(); ++f)
    if (F[f].size() == 4) {
      Vec3 p[4];
      for (int k = 0; k < 4; ++k) p[k] = CV.row(F[f][k]).transpose();
      quads[f] = quad_face(p);
    }
  const bool avx2 = simd_avx2_enabled();
  Eigen::MatrixXd W(P.rows(), CV.rows());
  parallel_chunks(P.rows(), threads, 16, progress, [&](Eigen::Index begin, Eigen::Index end, int) {
    std::vector<double> nu, wu, nv, wv;
    Row row;
    // The chunk's rows first, then into W a column at a time: W is column-major, and a row written
    // straight into it touches one cache line per cage vertex.
    Eigen::MatrixXd block(end - begin, CV.rows());
    for (Eigen::Index i = begin; i < end; ++i) {
      qmvc_point<true>(CV, F, edges, quads, avx2, P.row(i).transpose(), samples, tol, nu, wu, nv, wv, row);
      normalise(row);
      block.row(i - begin) = row.w;
    }
    W.middleRows(begin, end - begin) = block;
  });
  return W;
}

Eigen::MatrixXd quad_mean_value_coordinates_reference(const Eigen::MatrixXd& CV, const Polygons& F,
                                                      const Eigen::MatrixXd& P, int samples) {
  check_faces(CV, F, samples, "qmvc");
  const double tol = kOnSurface * bbox_diagonal(CV);
  Eigen::MatrixXd W(P.rows(), CV.rows());
  std::vector<double> nu, wu, nv, wv;
  Row row;
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    qmvc_point<false>(CV, F, PolygonEdges{}, {}, false, P.row(i).transpose(), samples, tol, nu, wu, nv, wv, row);
    normalise(row);
    W.row(i) = row.w;
  }
  return W;
}

}  // namespace cw
