// Small AVX2 helpers shared by the vectorised passes.
#pragma once

#if defined(__AVX2__)
#include <immintrin.h>

namespace sph::simd {

// Four rows of four doubles in, their columns out (c[k] = lane k of every row).
inline void transpose4(const __m256d r0, const __m256d r1, const __m256d r2, const __m256d r3, __m256d* c) {
  const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
  const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
  c[0] = _mm256_permute2f128_pd(t0, t2, 0x20);
  c[1] = _mm256_permute2f128_pd(t1, t3, 0x20);
  c[2] = _mm256_permute2f128_pd(t0, t2, 0x31);
  c[3] = _mm256_permute2f128_pd(t1, t3, 0x31);
}

}  // namespace sph::simd
#endif
