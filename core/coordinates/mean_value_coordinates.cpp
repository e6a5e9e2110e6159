#include "core/coordinates/mean_value_coordinates.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include <immintrin.h>

#include "core/base/error.h"
#include "core/base/thread_count.h"
#include "core/geometry/mesh.h"
#include "core/weights/huge_pages.h"
#include "core/weights/simd_lanes.h"
#include "core/weights/weight_matrix.h"  // simd_avx2_enabled

// The SIMD kernels below pass 32-byte vectors between always-inlined helpers; GCC warns about the ABI
// of such (never emitted) calls at the end of the file, hence file scope.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace cw {
namespace {

using simd::load;
using simd::store;

// Tolerances, relative to the cage's bounding-box diagonal.
constexpr double kVertexEps = 1e-10;       // closer than this to a cage vertex: its indicator
constexpr double kPlaneEps = 1e-10;        // fast path: closer than this to a triangle's plane
constexpr double kReferencePlaneEps = 1e-8;  // reference: its sin(h) loses all digits below ~1e-8
constexpr double kInsideTol = 1e-9;        // barycentric slack for "projection inside the triangle"
// A float (point, triangle) pair is recomputed in double when the triangle is seen nearly edge-on:
// |det[u0 u1 u2]| < kEdgeOnTol * max_k |u_{k+1} x u_{k+2}|, i.e. the sine of the elevation of a corner
// over the plane through x and the opposite edge is below kEdgeOnTol. Float cancellation there is
// ~6e-8 / elevation, so this keeps the float weights within ~1e-6 relative.
constexpr float kEdgeOnTol = 1e-3f;
// Rows whose weights cancel (|sum w| < kCancellationLimit * sum |w|, typical outside the cage) amplify
// float rounding by the inverse ratio; they are recomputed in double.
constexpr double kCancellationLimit = 0.5;
constexpr double kPi = 3.14159265358979323846;
// Beyond kFarRadius diagonals from the cage centre the rays to the cage are so nearly parallel that
// the evaluation loses ~1e-15 (R / diag)^2 relative (1e-11 at 1e2, everything at 1e5; already at 1e3
// for a cage with a 1e-5 face). There the coordinates are continued linearly along the ray from the
// centre through their values at kFarRadius and 2 kFarRadius diagonals: partition of unity and linear
// precision stay exact, and the coordinates are affine along the ray up to O((diag / R)^2).
constexpr double kFarRadius = 1e2;

void check_inputs(const Eigen::MatrixXd& CV, const Eigen::MatrixXi& CT, const Eigen::MatrixXd& P) {
  if (CV.cols() != 3 || CV.rows() < 4) throw Error("cage must have at least 4 vertices with 3 coordinates");
  if (CT.cols() != 3 || CT.rows() < 4) throw Error("cage must be a closed triangle mesh (at least 4 triangles)");
  if (P.rows() > 0 && P.cols() != 3) throw Error("query points must have 3 coordinates");
  for (Eigen::Index t = 0; t < CT.rows(); ++t)
    for (int k = 0; k < 3; ++k)
      if (CT(t, k) < 0 || CT(t, k) >= CV.rows())
        throw Error("cage triangle " + std::to_string(t + 1) + " references vertex " + std::to_string(CT(t, k) + 1) +
                    " but the cage has " + std::to_string(CV.rows()));
  if (!CV.allFinite()) throw Error("cage has a NaN or infinite coordinate");
  if (!P.allFinite()) throw Error("a query point has a NaN or infinite coordinate");
}

// Barycentric coordinates of the projection of x onto triangle (p0,p1,p2) with unnormalised normal N.
void projected_barycentric(const Eigen::Vector3d& x, const Eigen::Vector3d p[3], const Eigen::Vector3d& N,
                           double b[3]) {
  const double nn = N.squaredNorm();
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d& a = p[(k + 1) % 3];
    const Eigen::Vector3d& c = p[(k + 2) % 3];
    b[k] = N.dot((a - x).cross(c - x)) / nn;
  }
}

// Shared on-plane handling: true when |distance to plane| <= plane_tol. Then `on_triangle` tells whether
// the projection lies inside (with b = barycentric weights, clamped and renormalised).
bool near_plane(const Eigen::Vector3d& x, const Eigen::Vector3d p[3], const Eigen::Vector3d& N, double plane_tol,
                bool& on_triangle, double b[3]) {
  const double len = N.norm();
  const double dist = N.dot(x - p[0]) / len;
  if (std::abs(dist) > plane_tol) return false;
  projected_barycentric(x, p, N, b);
  // Inside up to kInsideTol in barycentric units, or up to plane_tol in distance (b_k |N| / |edge_k| is
  // the signed distance from edge k's line): a thin triangle's barycentric slack is a tiny distance, and
  // ignoring every triangle the point is next to (the ones that dominate its weights) leaves garbage.
  on_triangle = true;
  for (int k = 0; k < 3; ++k)
    on_triangle = on_triangle && (b[k] >= -kInsideTol || b[k] * len >= -plane_tol * (p[(k + 1) % 3] - p[(k + 2) % 3]).norm());
  if (on_triangle) {
    double sum = 0;
    for (int k = 0; k < 3; ++k) sum += (b[k] = std::max(0.0, b[k]));
    for (int k = 0; k < 3; ++k) b[k] /= sum;
  }
  return true;
}

// Signed solid angle of triangle (a,b,c) seen from the origin (Van Oosterom & Strackee).
double solid_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const double la = a.norm(), lb = b.norm(), lc = c.norm();
  const double det = a.dot(b.cross(c));
  const double denom = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
  return 2.0 * std::atan2(det, denom);
}

enum class PairKind { Regular, OnTriangle, Ignore };

// Double-precision mean-vector evaluation of one (point, triangle) pair (Ju et al. section 3.2):
// m = 1/2 sum_k theta_k e_k/|e_k| with e_k = u_{k+1} x u_{k+2}; lambda_k = e_k.m / det[u0 u1 u2];
// w_k = lambda_k / d_k. det comes from the plane distance, which is exact where the u's are nearly
// coplanar. On return `omega` is the signed solid angle (for the winding number).
PairKind mvc_pair_precise(const Eigen::Vector3d& x, const Eigen::Vector3d p[3], double plane_tol, double w[3],
                          double& omega) {
  const Eigen::Vector3d N = (p[1] - p[0]).cross(p[2] - p[0]);
  if (!(N.squaredNorm() > 0)) return PairKind::Ignore;  // degenerate cage triangle: zero measure
  bool on_triangle = false;
  if (near_plane(x, p, N, plane_tol, on_triangle, w)) return on_triangle ? PairKind::OnTriangle : PairKind::Ignore;
  Eigen::Vector3d D[3], u[3];
  double d[3];
  for (int k = 0; k < 3; ++k) {
    D[k] = p[k] - x;
    d[k] = D[k].norm();
    u[k] = D[k] / d[k];
  }
  omega = solid_angle(D[0], D[1], D[2]);
  // det[u0 u1 u2] = det[p0-x, p1-x, p2-x] / (d0 d1 d2) = (p0 - x).N / (d0 d1 d2)
  const double det = D[0].dot(N) / (d[0] * d[1] * d[2]);
  Eigen::Vector3d e[3], m = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) {
    e[k] = u[(k + 1) % 3].cross(u[(k + 2) % 3]);
    const double s = e[k].norm();
    const double theta = std::atan2(s, u[(k + 1) % 3].dot(u[(k + 2) % 3]));
    if (s > 0) m += (0.5 * theta / s) * e[k];
  }
  for (int k = 0; k < 3; ++k) w[k] = e[k].dot(m) / det / d[k];
  return PairKind::Regular;
}

void write_indicator(Eigen::MatrixXd& W, Eigen::Index row, Eigen::Index col) {
  W.row(row).setZero();
  W(row, col) = 1.0;
}

// ---------------------------------------------------------------------------------------------------
// Fast path. Per point x:
//  1. per cage vertex j (double SIMD): d_j = |p_j - x|, u_j = (p_j - x) / d_j, 1/d_j, stored as float;
//  2. gather the corners' u and 1/d into per-triangle structure-of-arrays;
//  3. float SIMD kernel over triangles (mean-vector formula, solid angle, conditioning flag);
//  4. W row j = sum of its incident corner weights (a gather, no scatter); flagged pairs in double.

// Cage data shared by all threads, laid out for the kernels.
struct CageLayout {
  const Eigen::MatrixXd& CV;
  const Eigen::MatrixXi& CT;
  double diag = 0;
  int nv = 0, nv_padded = 0, nt = 0, nt_padded = 0;
  std::vector<double> x, y, z;      // cage vertices, padded to a multiple of 4 with far-away copies
  std::vector<int> corner[3];       // triangle corners, padded with triangle 0 (outputs ignored)
  std::vector<int> slot_begin;      // CSR: vertex j's corner slots k * nt_padded + t
  std::vector<int> slots;

  CageLayout(const Eigen::MatrixXd& V, const Eigen::MatrixXi& T) : CV(V), CT(T) {
    diag = bbox_diagonal(V);
    nv = static_cast<int>(V.rows());
    nv_padded = (nv + 3) / 4 * 4;
    nt = static_cast<int>(T.rows());
    nt_padded = (nt + 7) / 8 * 8;
    x.assign(nv_padded, 1e30);
    y.assign(nv_padded, 1e30);
    z.assign(nv_padded, 1e30);
    for (int j = 0; j < nv; ++j) {
      x[j] = V(j, 0);
      y[j] = V(j, 1);
      z[j] = V(j, 2);
    }
    for (int k = 0; k < 3; ++k) {
      corner[k].assign(nt_padded, T(0, k));
      for (int t = 0; t < nt; ++t) corner[k][t] = T(t, k);
    }
    std::vector<int> count(nv + 1, 0);
    for (int t = 0; t < nt; ++t)
      for (int k = 0; k < 3; ++k) ++count[T(t, k) + 1];
    slot_begin.assign(nv + 1, 0);
    for (int j = 0; j < nv; ++j) slot_begin[j + 1] = slot_begin[j] + count[j + 1];
    slots.assign(slot_begin[nv], 0);
    std::vector<int> fill(slot_begin.begin(), slot_begin.end() - 1);
    for (int t = 0; t < nt; ++t)
      for (int k = 0; k < 3; ++k) slots[fill[T(t, k)]++] = k * nt_padded + t;
  }
  void corners(Eigen::Index t, Eigen::Vector3d p[3]) const {
    for (int k = 0; k < 3; ++k) p[k] = CV.row(CT(t, k)).transpose();
  }
};

// Per-thread scratch.
struct Scratch {
  std::vector<float> vu;        // per cage vertex j: u_x, u_y, u_z, 1/d at 4j .. 4j+3
  std::vector<float> u[9];      // per triangle: u[3k + c] = component c of corner k's unit vector
  std::vector<float> inv_d[3];  // per triangle: 1/d of corner k
  std::vector<float> w;         // per triangle: 3 x nt_padded corner weights (0 where flagged)
  std::vector<int> flag;        // per triangle: nonzero = recompute in double
  float omega_sum = 0;          // sum over the unflagged triangles of the signed solid angle
  float magnitude_sum = 0;      // sum over the unflagged triangles of |w0| + |w1| + |w2|
  bool any_flag = false;        // some triangle is flagged
  std::vector<double> row;
  MeanValueFallbacks counts;
  explicit Scratch(const CageLayout& c) {
    vu.assign(4 * static_cast<size_t>(c.nv_padded), 0.0f);
    for (auto& a : u) a.assign(c.nt_padded, 0.0f);
    for (auto& a : inv_d) a.assign(c.nt_padded, 0.0f);
    w.assign(3 * c.nt_padded, 0.0f);
    flag.assign(c.nt_padded, 0);
    row.assign(c.nv, 0.0);
  }
};

template <int L>
struct Lanes {
  typedef float F __attribute__((vector_size(4 * L)));
  typedef int I __attribute__((vector_size(4 * L)));
};

// Step 1 in double precision, 2 (SSE2) or 4 (AVX) vertices at a time. Returns min_j d_j^2.
double vertex_directions_sse(const CageLayout& c, const Eigen::Vector3d& p, Scratch& s) {
  const __m128d px = _mm_set1_pd(p(0)), py = _mm_set1_pd(p(1)), pz = _mm_set1_pd(p(2)), one = _mm_set1_pd(1.0);
  __m128d dmin = _mm_set1_pd(1e300);
  for (int j = 0; j < c.nv_padded; j += 2) {
    const __m128d dx = _mm_sub_pd(_mm_loadu_pd(&c.x[j]), px), dy = _mm_sub_pd(_mm_loadu_pd(&c.y[j]), py),
                  dz = _mm_sub_pd(_mm_loadu_pd(&c.z[j]), pz);
    const __m128d d2 = _mm_add_pd(_mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy)), _mm_mul_pd(dz, dz));
    dmin = _mm_min_pd(dmin, d2);
    const __m128d inv = _mm_div_pd(one, _mm_sqrt_pd(d2));
    // (x0 x1 . .), (y0 y1 . .), ... -> AoS (x0 y0 z0 i0), (x1 y1 z1 i1)
    const __m128 ux = _mm_cvtpd_ps(_mm_mul_pd(dx, inv)), uy = _mm_cvtpd_ps(_mm_mul_pd(dy, inv));
    const __m128 uz = _mm_cvtpd_ps(_mm_mul_pd(dz, inv)), id = _mm_cvtpd_ps(inv);
    const __m128 xy = _mm_unpacklo_ps(ux, uy), zi = _mm_unpacklo_ps(uz, id);
    _mm_storeu_ps(&s.vu[4 * j], _mm_movelh_ps(xy, zi));
    _mm_storeu_ps(&s.vu[4 * j + 4], _mm_movehl_ps(zi, xy));
  }
  alignas(16) double m[2];
  _mm_store_pd(m, dmin);
  return std::min(m[0], m[1]);
}

__attribute__((target("avx2,fma"))) double vertex_directions_avx2(const CageLayout& c, const Eigen::Vector3d& p,
                                                                 Scratch& s) {
  const __m256d px = _mm256_set1_pd(p(0)), py = _mm256_set1_pd(p(1)), pz = _mm256_set1_pd(p(2)),
                one = _mm256_set1_pd(1.0);
  __m256d dmin = _mm256_set1_pd(1e300);
  for (int j = 0; j < c.nv_padded; j += 4) {
    const __m256d dx = _mm256_sub_pd(_mm256_loadu_pd(&c.x[j]), px), dy = _mm256_sub_pd(_mm256_loadu_pd(&c.y[j]), py),
                  dz = _mm256_sub_pd(_mm256_loadu_pd(&c.z[j]), pz);
    const __m256d d2 = _mm256_fmadd_pd(dz, dz, _mm256_fmadd_pd(dy, dy, _mm256_mul_pd(dx, dx)));
    dmin = _mm256_min_pd(dmin, d2);
    const __m256d inv = _mm256_div_pd(one, _mm256_sqrt_pd(d2));
    __m128 ux = _mm256_cvtpd_ps(_mm256_mul_pd(dx, inv)), uy = _mm256_cvtpd_ps(_mm256_mul_pd(dy, inv));
    __m128 uz = _mm256_cvtpd_ps(_mm256_mul_pd(dz, inv)), id = _mm256_cvtpd_ps(inv);
    _MM_TRANSPOSE4_PS(ux, uy, uz, id);  // -> AoS rows for vertices j .. j+3
    _mm_storeu_ps(&s.vu[4 * j], ux);
    _mm_storeu_ps(&s.vu[4 * j + 4], uy);
    _mm_storeu_ps(&s.vu[4 * j + 8], uz);
    _mm_storeu_ps(&s.vu[4 * j + 12], id);
  }
  alignas(32) double m[4];
  _mm256_store_pd(m, dmin);
  return std::min(std::min(m[0], m[1]), std::min(m[2], m[3]));
}


// Reciprocal and reciprocal square root: the hardware estimates (12 bits) plus one Newton step
// (~23 bits, i.e. float rounding) -- several times cheaper than a division or sqrt. These builtins are
// only expanded inside the SSE / AVX2 functions the kernel is always inlined into.
template <class F>
__attribute__((always_inline)) inline F vrcp(const F& x) {
  F r;
#if defined(__clang__)
  // clang checks a builtin's target feature in this template, not where it is inlined: exact lanes.
  for (int i = 0; i < static_cast<int>(sizeof(F) / sizeof(float)); ++i) r[i] = 1.0f / x[i];
  return r;
#else
  if constexpr (sizeof(F) == 32)
    r = __builtin_ia32_rcpps256(x);
  else
    r = __builtin_ia32_rcpps(x);
  return r * (2.0f - x * r);
#endif
}
// 1/sqrt(x) for x >= 0; x below 1e-30 is treated as 1e-30 (finite result).
template <class F>
__attribute__((always_inline)) inline F vrsqrt(const F& x_in) {
  const F x = x_in > 1e-30f ? x_in : 1e-30f;
  F y;
#if defined(__clang__)
  for (int i = 0; i < static_cast<int>(sizeof(F) / sizeof(float)); ++i) y[i] = 1.0f / __builtin_sqrtf(x[i]);
  return y;
#else
  if constexpr (sizeof(F) == 32)
    y = __builtin_ia32_rsqrtps256(x);
  else
    y = __builtin_ia32_rsqrtps(x);
  return y * (1.5f - 0.5f * x * y * y);
#endif
}

// atan2(y, x) for y >= 0, result in [0, pi]: octant reduction to |t| <= tan(pi/8), then an odd
// polynomial fitted for this range (max error 5e-9).
template <class F, class I>
__attribute__((always_inline)) inline F vatan2_nonneg(const F& y, const F& x) {
  const F ax = x < 0 ? -x : x;
  const I y_small = y < ax;
  const F num = y_small ? y : ax;
  F den = y_small ? ax : y;
  den = den > 0 ? den : 1.0f;
  const I big = num > 0.41421356237f * den;
  const F t = (big ? num - den : num) * vrcp(big ? num + den : den);
  const F z = t * t;
  const F poly = ((0.0788242842011f * z - 0.138171088573f) * z + 0.199710361942f) * z - 0.333327268162f;
  F r = t + t * z * poly;
  r = big ? r + 0.785398163397f : r;
  r = y_small ? r : 1.57079632679f - r;
  return x < 0 ? 3.14159265359f - r : r;
}

// Step 2: per triangle corner, one 16-byte load of the vertex's (u, 1/d) and a 4x4 transpose into
// the structure-of-arrays rows.
void gather_corners_sse(const CageLayout& c, Scratch& s) {
  for (int k = 0; k < 3; ++k) {
    const int* idx = c.corner[k].data();
    float *ux = s.u[3 * k].data(), *uy = s.u[3 * k + 1].data(), *uz = s.u[3 * k + 2].data(), *id = s.inv_d[k].data();
    for (int t = 0; t < c.nt_padded; t += 4) {
      __m128 r0 = _mm_loadu_ps(&s.vu[4 * idx[t]]), r1 = _mm_loadu_ps(&s.vu[4 * idx[t + 1]]);
      __m128 r2 = _mm_loadu_ps(&s.vu[4 * idx[t + 2]]), r3 = _mm_loadu_ps(&s.vu[4 * idx[t + 3]]);
      _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
      _mm_storeu_ps(ux + t, r0);
      _mm_storeu_ps(uy + t, r1);
      _mm_storeu_ps(uz + t, r2);
      _mm_storeu_ps(id + t, r3);
    }
  }
}

__attribute__((target("avx2,fma"))) void gather_corners_avx2(const CageLayout& c, Scratch& s) {
  for (int k = 0; k < 3; ++k) {
    const int* idx = c.corner[k].data();
    float *ux = s.u[3 * k].data(), *uy = s.u[3 * k + 1].data(), *uz = s.u[3 * k + 2].data(), *id = s.inv_d[k].data();
    for (int t = 0; t < c.nt_padded; t += 8) {
      // triangles t+i in the low 128-bit lane, t+4+i in the high lane; the in-lane transpose then
      // yields 8 consecutive triangles per register.
      __m256 r[4];
      for (int i = 0; i < 4; ++i)
        r[i] = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(&s.vu[4 * idx[t + i]])),
                                    _mm_loadu_ps(&s.vu[4 * idx[t + 4 + i]]), 1);
      const __m256 t0 = _mm256_unpacklo_ps(r[0], r[1]), t1 = _mm256_unpacklo_ps(r[2], r[3]);
      const __m256 t2 = _mm256_unpackhi_ps(r[0], r[1]), t3 = _mm256_unpackhi_ps(r[2], r[3]);
      _mm256_storeu_ps(ux + t, _mm256_shuffle_ps(t0, t1, _MM_SHUFFLE(1, 0, 1, 0)));
      _mm256_storeu_ps(uy + t, _mm256_shuffle_ps(t0, t1, _MM_SHUFFLE(3, 2, 3, 2)));
      _mm256_storeu_ps(uz + t, _mm256_shuffle_ps(t2, t3, _MM_SHUFFLE(1, 0, 1, 0)));
      _mm256_storeu_ps(id + t, _mm256_shuffle_ps(t2, t3, _MM_SHUFFLE(3, 2, 3, 2)));
    }
  }
}

// Step 3 for L lanes.
template <int L>
__attribute__((always_inline)) inline void triangle_kernel(const CageLayout& c, Scratch& s) {
  typedef typename Lanes<L>::F F;
  typedef typename Lanes<L>::I I;
  const int np = c.nt_padded;
  // The sums over triangles stay in registers (padding lanes masked off): no second pass per point.
  I lane;
  for (int i = 0; i < L; ++i) lane[i] = i;
  F omega_acc = {}, magnitude_acc = {};
  I flag_acc = {};
  for (int t = 0; t < np; t += L) {
    const I valid = (lane + t) < c.nt;
    const F u0x = load<F>(&s.u[0][t]), u0y = load<F>(&s.u[1][t]), u0z = load<F>(&s.u[2][t]);
    const F u1x = load<F>(&s.u[3][t]), u1y = load<F>(&s.u[4][t]), u1z = load<F>(&s.u[5][t]);
    const F u2x = load<F>(&s.u[6][t]), u2y = load<F>(&s.u[7][t]), u2z = load<F>(&s.u[8][t]);
    // e_k = u_{k+1} x u_{k+2}, c_k = u_{k+1} . u_{k+2}
    const F e0x = u1y * u2z - u1z * u2y, e0y = u1z * u2x - u1x * u2z, e0z = u1x * u2y - u1y * u2x;
    const F e1x = u2y * u0z - u2z * u0y, e1y = u2z * u0x - u2x * u0z, e1z = u2x * u0y - u2y * u0x;
    const F e2x = u0y * u1z - u0z * u1y, e2y = u0z * u1x - u0x * u1z, e2z = u0x * u1y - u0y * u1x;
    const F c0 = u1x * u2x + u1y * u2y + u1z * u2z;
    const F c1 = u2x * u0x + u2y * u0y + u2z * u0z;
    const F c2 = u0x * u1x + u0y * u1y + u0z * u1z;
    const F q0 = e0x * e0x + e0y * e0y + e0z * e0z, r0 = vrsqrt(q0), s0 = q0 * r0;  // s = |e| = sin(theta)
    const F q1 = e1x * e1x + e1y * e1y + e1z * e1z, r1 = vrsqrt(q1), s1 = q1 * r1;
    const F q2 = e2x * e2x + e2y * e2y + e2z * e2z, r2 = vrsqrt(q2), s2 = q2 * r2;
    const F det = u0x * e0x + u0y * e0y + u0z * e0z;
    // a_k = theta_k / (2 |e_k|); where |e_k| ~ 0 the edge term a_k e_k vanishes anyway
    const F a0 = 0.5f * vatan2_nonneg<F, I>(s0, c0) * r0;
    const F a1 = 0.5f * vatan2_nonneg<F, I>(s1, c1) * r1;
    const F a2 = 0.5f * vatan2_nonneg<F, I>(s2, c2) * r2;
    const F mx = a0 * e0x + a1 * e1x + a2 * e2x;
    const F my = a0 * e0y + a1 * e1y + a2 * e2y;
    const F mz = a0 * e0z + a1 * e1z + a2 * e2z;
    const F adet = det < 0 ? -det : det;
    F smax = s0 > s1 ? s0 : s1;
    smax = smax > s2 ? smax : s2;
    const I ill = ~(adet > kEdgeOnTol * smax);  // also catches NaN and all-zero
    const F inv_det = ill ? 0.0f : vrcp(ill ? 1.0f : det);  // flagged lanes give 0
    const F w0 = (e0x * mx + e0y * my + e0z * mz) * inv_det * load<F>(&s.inv_d[0][t]);
    const F w1 = (e1x * mx + e1y * my + e1z * mz) * inv_det * load<F>(&s.inv_d[1][t]);
    const F w2 = (e2x * mx + e2y * my + e2z * mz) * inv_det * load<F>(&s.inv_d[2][t]);
    store(&s.w[t], w0);
    store(&s.w[np + t], w1);
    store(&s.w[2 * np + t], w2);
    const F magnitude = (w0 < 0 ? -w0 : w0) + (w1 < 0 ? -w1 : w1) + (w2 < 0 ? -w2 : w2);
    magnitude_acc += valid ? magnitude : 0.0f;
    // solid angle: tan(omega/2) = det / (1 + c0 + c1 + c2) for unit vectors
    const F half = vatan2_nonneg<F, I>(adet, 1.0f + c0 + c1 + c2);
    omega_acc += (ill | ~valid) ? 0.0f : (det < 0 ? -2.0f * half : 2.0f * half);
    flag_acc |= ill & valid;
    std::memcpy(&s.flag[t], &ill, sizeof ill);
  }
  float om = 0, mag = 0;
  int any = 0;
  for (int i = 0; i < L; ++i) {
    om += omega_acc[i];
    mag += magnitude_acc[i];
    any |= flag_acc[i];
  }
  s.omega_sum = om;
  s.magnitude_sum = mag;
  s.any_flag = any != 0;
}

void triangle_kernel_sse(const CageLayout& c, Scratch& s) {
  gather_corners_sse(c, s);
  triangle_kernel<4>(c, s);
}
__attribute__((target("avx2,fma"))) void triangle_kernel_avx2(const CageLayout& c, Scratch& s) {
  gather_corners_avx2(c, s);
  triangle_kernel<8>(c, s);
}


// One row of W (into s.row) and the winding number for point x.
void mvc_row_fast(const CageLayout& c, const Eigen::Vector3d& x, Scratch& s, double& winding) {
  std::vector<double>& row = s.row;
  const bool avx2 = simd_avx2_enabled();
  const double min_d2 = avx2 ? vertex_directions_avx2(c, x, s) : vertex_directions_sse(c, x, s);
  const double vertex_tol = kVertexEps * c.diag;
  ++s.counts.points;
  if (min_d2 < vertex_tol * vertex_tol) {
    ++s.counts.vertex_rows;
    Eigen::Index nearest = 0;
    (c.CV.rowwise() - x.transpose()).rowwise().squaredNorm().minCoeff(&nearest);
    std::fill(row.begin(), row.end(), 0.0);
    row[nearest] = 1.0;
    winding = 0.5;
    return;
  }
  if (avx2)
    triangle_kernel_avx2(c, s);
  else
    triangle_kernel_sse(c, s);
  s.counts.pairs += c.nt;

  // Exterior points (and some points of non-convex cages) sum weights of both signs; when that
  // cancellation would amplify float rounding, the whole row is redone in double (pass 1).
  const double plane_tol = kPlaneEps * c.diag;
  for (int pass = 0; pass < 2; ++pass) {
    const bool all_double = pass == 1;
    double omega_sum = 0, magnitude = 0;
    if (all_double) {
      std::fill(row.begin(), row.end(), 0.0);
    } else {
      for (int j = 0; j < c.nv; ++j) {
        float sum = 0;
        for (int q = c.slot_begin[j]; q < c.slot_begin[j + 1]; ++q) sum += s.w[c.slots[q]];
        row[j] = sum;
      }
      omega_sum = s.omega_sum;
      magnitude = s.magnitude_sum;
    }
    for (int t = 0; t < (all_double || s.any_flag ? c.nt : 0); ++t) {
      if (!all_double && !s.flag[t]) continue;
      if (!all_double) ++s.counts.edge_on_pairs;
      Eigen::Vector3d p[3];
      c.corners(t, p);
      double w[3], omega = 0;
      const PairKind kind = mvc_pair_precise(x, p, plane_tol, w, omega);
      const int idx[3] = {c.CT(t, 0), c.CT(t, 1), c.CT(t, 2)};
      if (kind == PairKind::OnTriangle) {
        ++s.counts.surface_rows;
        std::fill(row.begin(), row.end(), 0.0);
        for (int k = 0; k < 3; ++k) row[idx[k]] = w[k];
        winding = 0.5;
        return;
      }
      if (kind == PairKind::Regular) {
        for (int k = 0; k < 3; ++k) {
          row[idx[k]] += w[k];
          magnitude += std::abs(w[k]);
        }
        omega_sum += omega;
      }
    }
    double total = 0;
    for (double v : row) total += v;
    winding = omega_sum / (4.0 * kPi);
    if (!all_double && !(std::abs(total) >= kCancellationLimit * magnitude)) {
      ++s.counts.cancelling_rows;
      continue;  // redo in double
    }
    if (!(std::abs(total) > 0) || !std::isfinite(total)) {
      // The MVC denominator vanishes at some exterior points of non-convex cages; the coordinates are
      // undefined there. Fall back to the nearest cage vertex so W stays finite.
      Eigen::Index nearest = 0;
      (c.CV.rowwise() - x.transpose()).rowwise().squaredNorm().minCoeff(&nearest);
      std::fill(row.begin(), row.end(), 0.0);
      row[nearest] = 1.0;
      return;
    }
    const double inv_total = 1.0 / total;
    for (double& v : row) v *= inv_total;
    return;
  }
}

}  // namespace

Eigen::MatrixXd mean_value_coordinates(const Eigen::MatrixXd& CV, const Eigen::MatrixXi& CT, const Eigen::MatrixXd& P,
                                       int threads, const std::function<bool(double)>& progress,
                                       Eigen::VectorXd* winding, MeanValueFallbacks* fallbacks) {
  check_inputs(CV, CT, P);
  const CageLayout cage(CV, CT);
  const Eigen::Index n = P.rows(), nc = CV.rows();
  Eigen::MatrixXd W(n, nc);
  // Fresh memory, first written by the threads below: on 4 KiB pages its page faults cost a third of
  // a 60k x 98 bind (bench_mvc BM_MvcBindRealLike).
  advise_huge_pages(W.data(), static_cast<size_t>(W.size()) * sizeof(double));
  if (winding) winding->resize(n);
  const Eigen::Vector3d centre = 0.5 * (CV.colwise().minCoeff() + CV.colwise().maxCoeff()).transpose();
  const double far = kFarRadius * cage.diag;
  constexpr Eigen::Index kChunk = 32;
  const int nthreads = worker_thread_count(threads, (n + kChunk - 1) / kChunk);
  std::vector<Scratch> scratch(nthreads, Scratch(cage));
  // A chunk's rows gather row-major, then go into the column-major W a column (32 contiguous values)
  // at a time: storing each row straight into W strides by n doubles per entry, a cache line and a
  // TLB entry per weight, which took a quarter of the bind.
  using RowBlock = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  std::vector<RowBlock> chunk_rows(static_cast<size_t>(nthreads), RowBlock(kChunk, nc));
  parallel_chunks(n, nthreads, kChunk, progress, [&](Eigen::Index begin, Eigen::Index end, int tid) {
    Scratch& s = scratch[tid];
    RowBlock& rows = chunk_rows[static_cast<size_t>(tid)];
    std::vector<double> near_row;
    for (Eigen::Index i = begin; i < end; ++i) {
      double* out = rows.row(i - begin).data();
      double wn = 0;
      const Eigen::Vector3d x = P.row(i).transpose(), offset = x - centre;
      const double r = offset.norm();
      if (r > far) {  // x = (1 - t) y1 + t y2 with y1, y2 at kFarRadius and 2 kFarRadius diagonals
        ++s.counts.far_rows;
        mvc_row_fast(cage, centre + far / r * offset, s, wn);
        near_row = s.row;
        mvc_row_fast(cage, centre + 2 * far / r * offset, s, wn);
        const double t = r / far - 1;
        for (Eigen::Index j = 0; j < nc; ++j) out[j] = (1 - t) * near_row[j] + t * s.row[j];
        wn = 0;
      } else {
        mvc_row_fast(cage, x, s, wn);
        std::copy(s.row.begin(), s.row.end(), out);
      }
      if (winding) (*winding)(i) = wn;
    }
    W.middleRows(begin, end - begin) = rows.topRows(end - begin);
  });
  if (fallbacks) {
    *fallbacks = MeanValueFallbacks{};
    for (const Scratch& s : scratch) {
      const MeanValueFallbacks& c = s.counts;
      fallbacks->points += c.points;
      fallbacks->pairs += c.pairs;
      fallbacks->edge_on_pairs += c.edge_on_pairs;
      fallbacks->cancelling_rows += c.cancelling_rows;
      fallbacks->vertex_rows += c.vertex_rows;
      fallbacks->surface_rows += c.surface_rows;
      fallbacks->far_rows += c.far_rows;
    }
  }
  return W;
}

Eigen::MatrixXd mean_value_coordinates_reference(const Eigen::MatrixXd& CV, const Eigen::MatrixXi& CT,
                                                 const Eigen::MatrixXd& P) {
  check_inputs(CV, CT, P);
  const double diag = bbox_diagonal(CV);
  const double vertex_tol = kVertexEps * diag, plane_tol = kReferencePlaneEps * diag;
  const Eigen::Index nc = CV.rows();
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(P.rows(), nc);
  std::vector<double> d(nc);
  std::vector<Eigen::Vector3d> u(nc);
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    const Eigen::Vector3d x = P.row(i).transpose();
    // "for each vertex p_j: d_j = |p_j - x|; if d_j < eps return f_j; u_j = (p_j - x) / d_j"
    Eigen::Index at_vertex = -1;
    for (Eigen::Index j = 0; j < nc && at_vertex < 0; ++j) {
      const Eigen::Vector3d D = CV.row(j).transpose() - x;
      d[j] = D.norm();
      if (d[j] < vertex_tol)
        at_vertex = j;
      else
        u[j] = D / d[j];
    }
    if (at_vertex >= 0) {
      write_indicator(W, i, at_vertex);
      continue;
    }
    bool on_triangle = false;
    for (Eigen::Index t = 0; t < CT.rows() && !on_triangle; ++t) {
      const int idx[3] = {CT(t, 0), CT(t, 1), CT(t, 2)};
      Eigen::Vector3d p[3];
      for (int k = 0; k < 3; ++k) p[k] = CV.row(idx[k]).transpose();
      const Eigen::Vector3d N = (p[1] - p[0]).cross(p[2] - p[0]);
      if (!(N.squaredNorm() > 0)) continue;
      // Replaces the pseudocode's "pi - h < eps" test, which also fires just off the face (pi - h is
      // quadratic in the distance): a distance-to-plane test, then inside/outside by barycentrics.
      double b[3];
      bool inside = false;
      if (near_plane(x, p, N, plane_tol, inside, b)) {
        if (inside) {
          W.row(i).setZero();
          for (int k = 0; k < 3; ++k) W(i, idx[k]) = b[k];
          on_triangle = true;
        }
        continue;  // on the plane but outside the triangle: it contributes nothing
      }
      double theta[3], sin_theta[3];
      double h = 0;
      for (int k = 0; k < 3; ++k) {
        const double l = (u[idx[(k + 1) % 3]] - u[idx[(k + 2) % 3]]).norm();
        theta[k] = 2.0 * std::asin(std::min(1.0, l / 2.0));
        sin_theta[k] = std::sin(theta[k]);
        h += theta[k] / 2.0;
      }
      if (std::min({sin_theta[0], sin_theta[1], sin_theta[2]}) <= 1e-15) continue;
      const double sign = u[idx[0]].dot(u[idx[1]].cross(u[idx[2]])) < 0 ? -1.0 : 1.0;
      double c[3], s[3];
      bool skip = false;
      for (int k = 0; k < 3; ++k) {
        // q = 1 + c_k; 1 - c_k^2 = q (2 - q) avoids squaring a c_k that is close to -1
        const double q = 2.0 * std::sin(h) * std::sin(h - theta[k]) / (sin_theta[(k + 1) % 3] * sin_theta[(k + 2) % 3]);
        c[k] = q - 1.0;
        s[k] = sign * std::sqrt(std::max(0.0, q * (2.0 - q)));
        if (std::abs(s[k]) <= 1e-14) skip = true;  // x on the plane of t, outside t: ignore t
      }
      if (skip) continue;
      for (int k = 0; k < 3; ++k) {
        const int kn = (k + 1) % 3, kp = (k + 2) % 3;
        W(i, idx[k]) += (theta[k] - c[kn] * theta[kp] - c[kp] * theta[kn]) / (d[idx[k]] * sin_theta[kn] * s[kp]);
      }
    }
    if (!on_triangle) W.row(i) /= W.row(i).sum();
  }
  return W;
}

}  // namespace cw
