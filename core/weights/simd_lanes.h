#pragma once
// Helpers for the GCC vector-extension kernels (mean_value_coordinates, green_coordinates,
// winding_number): unaligned loads and stores of a whole vector, and the lane-wise double square
// root. Always inlined, so they compile inside each kernel's SSE / AVX2 target functions.
#include <immintrin.h>  // declares the x86 builtins below

#include <cstring>

// 32-byte vectors pass between always-inlined functions; no ABI boundary is crossed.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace cw::simd {

template <class V, class T>
__attribute__((always_inline)) inline V load(const T* p) {
  V v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

template <class V, class T>
__attribute__((always_inline)) inline void store(T* p, const V& v) {
  std::memcpy(p, &v, sizeof v);
}

// Square root of 2 or 4 double lanes.
template <class D>
__attribute__((always_inline)) inline D sqrt_lanes(const D& x) {
#if defined(__clang__)
  // clang checks a builtin's target feature in this template itself (which has none), not where it is
  // inlined; lane by lane, its vectoriser makes the same vsqrtpd inside the AVX2 kernels.
  D r;
  for (int i = 0; i < static_cast<int>(sizeof(D) / sizeof(double)); ++i) r[i] = __builtin_sqrt(x[i]);
  return r;
#else
  if constexpr (sizeof(D) == 32)
    return __builtin_ia32_sqrtpd256(x);
  else
    return __builtin_ia32_sqrtpd(x);
#endif
}

}  // namespace cw::simd
