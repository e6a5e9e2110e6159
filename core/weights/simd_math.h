#pragma once
// Double-precision lane math for the GCC vector-extension kernels of Green and Somigliana coordinates
// (2 lanes SSE2 or 4 lanes AVX2): lane types, gathers, |x|, a polynomial atan2 and ln(num / den), both
// within a few ulps of libm. Always inlined, so they compile inside each kernel's target functions.
#include "core/weights/simd_lanes.h"

namespace cw::simd {

constexpr double kLanePi = 3.14159265358979323846;

template <int N>
struct Lanes {
  typedef double D __attribute__((vector_size(8 * N)));
  typedef long long I __attribute__((vector_size(8 * N)));
  typedef unsigned long long U __attribute__((vector_size(8 * N)));
};

template <class D>
__attribute__((always_inline)) inline D gather(const double* base, const int* index) {
  D v;
  for (int i = 0; i < static_cast<int>(sizeof(D) / sizeof(double)); ++i) v[i] = base[index[i]];
  return v;
}
template <class D, class I>
__attribute__((always_inline)) inline D vabs(const D& x) {
  return (D)((I)x & 0x7FFFFFFFFFFFFFFFLL);
}

// c0 + c1 z + ... + c8 z^8 (c9 z^9) in Estrin's scheme: a shorter dependency chain than Horner's.
template <class D>
__attribute__((always_inline)) inline D estrin9(const D& z, double c0, double c1, double c2, double c3, double c4,
                                                double c5, double c6, double c7, double c8) {
  const D z2 = z * z, z4 = z2 * z2;
  const D p01 = c0 + c1 * z, p23 = c2 + c3 * z, p45 = c4 + c5 * z, p67 = c6 + c7 * z;
  return (p01 + p23 * z2) + (p45 + p67 * z2) * z4 + c8 * (z4 * z4);
}
template <class D>
__attribute__((always_inline)) inline D estrin10(const D& z, double c0, double c1, double c2, double c3, double c4,
                                                 double c5, double c6, double c7, double c8, double c9) {
  const D z2 = z * z, z4 = z2 * z2;
  const D p01 = c0 + c1 * z, p23 = c2 + c3 * z, p45 = c4 + c5 * z, p67 = c6 + c7 * z, p89 = c8 + c9 * z;
  return (p01 + p23 * z2) + (p45 + p67 * z2) * z4 + p89 * (z4 * z4);
}

// atan2(y, x) in [-pi, pi]: reduce to num/den in [0, 1] (swap, x < 0 mirror), then
// atan(t) = atan(c) + atan((t - c) / (1 + t c)) with c in {0, tan(pi/8), 1} chosen so the remaining
// argument is at most tan(pi/16) ~ 0.199, where the Taylor series through t^21 is within 2e-17 relative.
// atan2(0, 0) = 0 (as libm).
template <class D, class I>
__attribute__((always_inline)) inline D vatan2(const D& y, const D& x) {
  constexpr double kTanPi16 = 0.19891236737965800691, kTan3Pi16 = 0.66817863791929891999;
  constexpr double kTanPi8 = 0.41421356237309504880;
  const D ax = vabs<D, I>(x), ay = vabs<D, I>(y);
  const I swap = ay > ax;
  const D num = swap ? ax : ay;
  D den = swap ? ay : ax;
  den = den > 0 ? den : 1.0;
  const I mid = num > kTanPi16 * den, high = num > kTan3Pi16 * den;
  const D zero = D{} + 0.0;
  D c = mid ? zero + kTanPi8 : zero, offset = mid ? zero + kLanePi / 8 : zero;
  c = high ? zero + 1.0 : c;
  offset = high ? zero + kLanePi / 4 : offset;
  const D t = (num - c * den) / (den + c * num);
  const D z = t * t;
  // atan(t) = t - t^3/3 + t^5/5 - ... (terms through t^21)
  const D p = estrin10<D>(z, -1.0 / 3, 1.0 / 5, -1.0 / 7, 1.0 / 9, -1.0 / 11, 1.0 / 13, -1.0 / 15, 1.0 / 17, -1.0 / 19,
                          1.0 / 21);
  D r = offset + (t + t * z * p);
  r = swap ? kLanePi / 2 - r : r;
  r = x < 0 ? kLanePi - r : r;
  return (D)((I)r | ((I)y & (-0x7FFFFFFFFFFFFFFFLL - 1)));  // sign of y
}

// ln(num / den) for positive normal num, den with one division: num = 2^a m, den = 2^b n with m, n in
// [1, 2); doubling m or n makes m / n lie in [sqrt(1/2), sqrt(2)], then ln(m / n) = 2 atanh(s) with
// s = (m - n) / (m + n) (m - n exact), |s| <= 0.172, series through s^19 (remainder below 3e-17
// relative); (a - b) ln 2 with ln 2 split so k * kLn2Hi is exact.
template <class D, class I, class U>
__attribute__((always_inline)) inline D vlog_ratio(const D& num, const D& den) {
  constexpr double kLn2Hi = 0.6931467056274414, kLn2Lo = 4.7493250390316726e-07;
  constexpr double kSqrt2 = 1.41421356237309504880;
  constexpr long long kMantissa = 0x000FFFFFFFFFFFFFLL, kOne = 0x3FF0000000000000LL;
  const I a = (I)num, b = (I)den;
  I k = (I)((U)a >> 52) - (I)((U)b >> 52);  // biased exponents (sign bits are 0)
  D m = (D)((a & kMantissa) | kOne), n = (D)((b & kMantissa) | kOne);
  const I m_big = m > kSqrt2 * n, n_big = n > kSqrt2 * m;
  n = m_big ? n + n : n;
  m = n_big ? m + m : m;
  k = k - m_big + n_big;  // masks are -1 where set
  // Integer -> double without AVX-512: the bit pattern of 1.5 * 2^52 + k.
  const D kd = (D)(k + 0x4338000000000000LL) - 6755399441055744.0;
  const D s = (m - n) / (m + n);
  const D z = s * s;
  const D p = estrin9<D>(z, 1.0 / 3, 1.0 / 5, 1.0 / 7, 1.0 / 9, 1.0 / 11, 1.0 / 13, 1.0 / 15, 1.0 / 17, 1.0 / 19);
  const D ln = 2.0 * s + 2.0 * s * z * p;
  return kd * kLn2Hi + (kd * kLn2Lo + ln);
}

}  // namespace cw::simd
