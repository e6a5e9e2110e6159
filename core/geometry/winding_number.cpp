#include "core/geometry/winding_number.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <thread>
#include <vector>

#include <immintrin.h>  // declares the SSE/AVX builtins used by the kernel

#include "core/base/error.h"
#include "core/base/thread_count.h"
#include "core/weights/simd_lanes.h"
#include "core/weights/weight_matrix.h"  // simd_avx2_enabled

// The SIMD kernel passes 32-byte vectors between always-inlined helpers (see mean_value_coordinates.cpp).
#pragma GCC diagnostic ignored "-Wpsabi"

namespace cw {
namespace {

using simd::sqrt_lanes;

constexpr double kPi = 3.14159265358979323846;

// Triangle corners in structure-of-arrays layout, padded to a multiple of 4 with degenerate triangles
// (all corners equal: det = 0, positive denominator, solid angle 0).
struct Corners {
  int count = 0, padded = 0;
  std::vector<double> c[9];  // c[3k + d]: coordinate d of corner k
};

template <int L>
struct DoubleLanes {
  typedef double F __attribute__((vector_size(8 * L)));
  typedef long long I __attribute__((vector_size(8 * L)));
};


// atan2(y, x) for y >= 0 in [0, pi]: octant reduction to |t| <= tan(pi/8) and a degree-17 odd
// polynomial fitted on that range (max error 2.5e-16).
template <class F, class I>
__attribute__((always_inline)) inline F vatan2_nonneg(const F& y, const F& x) {
  const F ax = x < 0 ? -x : x;
  const I y_small = y < ax;
  const F num = y_small ? y : ax;
  F den = y_small ? ax : y;
  den = den > 0 ? den : 1.0;
  const I big = num > 0.41421356237309503 * den;
  const F t = (big ? num - den : num) / (big ? num + den : den);
  const F z = t * t;
  F p = -0.024714822878007445 * z + 0.049766421245703379;
  p = p * z - 0.064898628470212952;
  p = p * z + 0.076706048152322154;
  p = p * z - 0.090892171012829148;
  p = p * z + 0.11111029070186225;
  p = p * z - 0.1428571195415711;
  p = p * z + 0.19999999965815027;
  p = p * z - 0.33333333333145149;
  F r = t + t * z * p;
  r = big ? r + kPi / 4 : r;
  r = y_small ? r : kPi / 2 - r;
  return x < 0 ? kPi - r : r;
}

template <class F>
__attribute__((always_inline)) inline F load_lanes(const Corners& k, int array, int t) {
  F v;
  std::memcpy(&v, &k.c[array][t], sizeof v);
  return v;
}

// Sum over triangles of the signed solid angle seen from p (Van Oosterom-Strackee), L lanes.
template <int L>
__attribute__((always_inline)) inline double solid_angle_sum(const Corners& k, double px, double py, double pz) {
  typedef typename DoubleLanes<L>::F F;
  typedef typename DoubleLanes<L>::I I;
  F total = {};
  for (int t = 0; t < k.padded; t += L) {
    const F ax = load_lanes<F>(k, 0, t) - px, ay = load_lanes<F>(k, 1, t) - py, az = load_lanes<F>(k, 2, t) - pz;
    const F bx = load_lanes<F>(k, 3, t) - px, by = load_lanes<F>(k, 4, t) - py, bz = load_lanes<F>(k, 5, t) - pz;
    const F cx = load_lanes<F>(k, 6, t) - px, cy = load_lanes<F>(k, 7, t) - py, cz = load_lanes<F>(k, 8, t) - pz;
    const F la = sqrt_lanes(ax * ax + ay * ay + az * az);
    const F lb = sqrt_lanes(bx * bx + by * by + bz * bz);
    const F lc = sqrt_lanes(cx * cx + cy * cy + cz * cz);
    const F det = ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx);
    const F denom = la * lb * lc + (ax * bx + ay * by + az * bz) * lc + (bx * cx + by * cy + bz * cz) * la +
                    (cx * ax + cy * ay + cz * az) * lb;
    const F adet = det < 0 ? -det : det;
    const F half = vatan2_nonneg<F, I>(adet, denom);
    // On the triangle itself (det ~ 0, denom < 0) the solid angle jumps between +2pi and -2pi;
    // counting it as 0 gives the surface value 1/2 instead of a rounding-dependent 0 or 1.
    const I on_triangle = (denom < 0) & (adet <= 1e-12 * la * lb * lc);
    total += on_triangle ? 0.0 : (det < 0 ? -2.0 * half : 2.0 * half);
  }
  double sum = 0;
  for (int l = 0; l < L; ++l) sum += total[l];
  return sum;
}

double solid_angle_sum_sse(const Corners& k, double px, double py, double pz) {
  return solid_angle_sum<2>(k, px, py, pz);
}
__attribute__((target("avx2,fma"))) double solid_angle_sum_avx2(const Corners& k, double px, double py, double pz) {
  return solid_angle_sum<4>(k, px, py, pz);
}

}  // namespace

Eigen::VectorXd winding_number(const Eigen::MatrixXd& V, const Eigen::MatrixXi& T, const Eigen::MatrixXd& P,
                               int threads) {
  if (V.cols() != 3 || T.cols() != 3 || (P.rows() > 0 && P.cols() != 3))
    throw Error("winding number needs #V x 3 vertices, #T x 3 triangles and #P x 3 points");
  for (Eigen::Index t = 0; t < T.rows(); ++t)
    for (int k = 0; k < 3; ++k)
      if (T(t, k) < 0 || T(t, k) >= V.rows())
        throw Error("triangle " + std::to_string(t + 1) + " references vertex " + std::to_string(T(t, k) + 1) +
                    " but there are only " + std::to_string(V.rows()));
  const Eigen::Index n = P.rows();
  Eigen::VectorXd W(n);
  Corners corners;
  corners.count = static_cast<int>(T.rows());
  corners.padded = (corners.count + 3) / 4 * 4;
  for (int a = 0; a < 9; ++a) corners.c[a].assign(corners.padded, 0.0);
  for (int t = 0; t < corners.count; ++t)
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) corners.c[3 * k + d][t] = V(T(t, k), d);

  const bool avx2 = simd_avx2_enabled();
  auto range = [&](Eigen::Index begin, Eigen::Index end) {
    for (Eigen::Index i = begin; i < end; ++i) {
      const double sum = avx2 ? solid_angle_sum_avx2(corners, P(i, 0), P(i, 1), P(i, 2))
                              : solid_angle_sum_sse(corners, P(i, 0), P(i, 1), P(i, 2));
      W(i) = sum / (4.0 * kPi);
    }
  };
  // At most the hardware threads (0 = all of them) and one per 64 points.
  threads = worker_thread_count(threads, n / 64);
  std::vector<std::thread> pool;
  const Eigen::Index per = (n + threads - 1) / threads;
  for (int t = 1; t < threads; ++t) pool.emplace_back(range, std::min(n, t * per), std::min(n, (t + 1) * per));
  range(0, std::min(n, per));
  for (auto& th : pool) th.join();
  return W;
}

int count_outside(const Eigen::VectorXd& winding) { return static_cast<int>((winding.array() < 0.5).count()); }

double solid_angle(const Eigen::Vector3d& p, const Eigen::Vector3d& A, const Eigen::Vector3d& B,
                   const Eigen::Vector3d& C) {
  const Eigen::Vector3d a = A - p, b = B - p, c = C - p;
  const double la = a.norm(), lb = b.norm(), lc = c.norm();
  return 2.0 * std::atan2(a.dot(b.cross(c)), la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb);
}

}  // namespace cw
