// Arithmetic on one particle's values (Real, masks are bool) or on four particles' at once
// (Lanes, one AVX register per quantity), with the same operations, so that code templated
// on the type gives each lane the bits the scalar code gives that particle.
#pragma once

#include <cmath>
#include <type_traits>
#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include "common/types.h"

namespace sph::lanes {

// --- one particle ---
inline Real select(bool m, Real a, Real b) { return m ? a : b; }
inline bool any(bool m) { return m; }
inline bool all_of(bool m) { return m; }
inline bool is_finite(Real x) { return x - x == 0; }  // false for inf and NaN
inline Real sqrt(Real x) { return std::sqrt(x); }
inline Real abs(Real x) { return std::abs(x); }
inline Real lane(Real x, int) { return x; }
inline void store(Real x, Real* out) { out[0] = x; }
inline bool lane(bool m, int) { return m; }
constexpr int width(Real) { return 1; }
template <class T>
T from_lanes(const Real* values);  // lanes 0 .. width - 1 from values[0 ..]
template <>
inline Real from_lanes<Real>(const Real* values) {
  return values[0];
}

#if defined(__AVX2__)
// --- four particles ---
struct Mask {
  __m256d m;
};
inline Mask operator&(Mask a, Mask b) { return {_mm256_and_pd(a.m, b.m)}; }
inline Mask operator|(Mask a, Mask b) { return {_mm256_or_pd(a.m, b.m)}; }
inline Mask operator!(Mask a) { return {_mm256_xor_pd(a.m, _mm256_castsi256_pd(_mm256_set1_epi64x(-1)))}; }
inline bool any(Mask m) { return _mm256_movemask_pd(m.m) != 0; }
inline bool all_of(Mask m) { return _mm256_movemask_pd(m.m) == 15; }
inline bool lane(Mask m, int l) { return (_mm256_movemask_pd(m.m) >> l) & 1; }

struct Lanes {
  __m256d v;
  Lanes() = default;
  Lanes(Real x) : v(_mm256_set1_pd(x)) {}  // NOLINT: constants broadcast implicitly
  explicit Lanes(__m256d x) : v(x) {}
};
inline Lanes operator+(Lanes a, Lanes b) { return Lanes(_mm256_add_pd(a.v, b.v)); }
inline Lanes operator-(Lanes a, Lanes b) { return Lanes(_mm256_sub_pd(a.v, b.v)); }
inline Lanes operator*(Lanes a, Lanes b) { return Lanes(_mm256_mul_pd(a.v, b.v)); }
inline Lanes operator/(Lanes a, Lanes b) { return Lanes(_mm256_div_pd(a.v, b.v)); }
inline Lanes operator-(Lanes a) { return Lanes(_mm256_xor_pd(a.v, _mm256_set1_pd(-0.0))); }
inline Mask operator<(Lanes a, Lanes b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_LT_OQ)}; }
inline Mask operator>(Lanes a, Lanes b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_GT_OQ)}; }
inline Lanes select(Mask m, Lanes a, Lanes b) { return Lanes(_mm256_blendv_pd(b.v, a.v, m.m)); }
inline Mask is_finite(Lanes x) { return {_mm256_cmp_pd(_mm256_sub_pd(x.v, x.v), _mm256_setzero_pd(), _CMP_EQ_OQ)}; }
inline Lanes sqrt(Lanes x) { return Lanes(_mm256_sqrt_pd(x.v)); }
inline Lanes abs(Lanes x) { return Lanes(_mm256_andnot_pd(_mm256_set1_pd(-0.0), x.v)); }
inline Real lane(Lanes x, int l) {
  alignas(32) Real out[4];
  _mm256_store_pd(out, x.v);
  return out[l];
}
inline void store(Lanes x, Real* out) { _mm256_store_pd(out, x.v); }  // out 32-byte aligned
constexpr int width(Lanes) { return 4; }
template <>
inline Lanes from_lanes<Lanes>(const Real* values) {  // values 32-byte aligned
  return Lanes(_mm256_load_pd(values));
}
#endif

// The T whose lane l is value(l), put together in registers. (An array filled lane by lane
// and loaded whole is written by GCC in parts, and the load then stalls store forwarding.)
template <class T, class Value>
T from_values(Value&& value) {
#if defined(__AVX2__)
  if constexpr (std::is_same_v<T, Lanes>) return Lanes(_mm256_setr_pd(value(0), value(1), value(2), value(3)));
#endif
  return value(0);
}

}  // namespace sph::lanes
