// Small AVX2 helpers shared by the vectorised passes.
#pragma once

#if defined(__AVX2__)
#include <immintrin.h>

#include <cstdint>

namespace sph::simd {

// The four lanes summed as (l0 + l1) + (l2 + l3): a fixed order.
inline double lane_sum(const __m256d v) {
  alignas(32) double l[4];
  _mm256_store_pd(l, v);
  return (l[0] + l[1]) + (l[2] + l[3]);
}

// The first `left` of four lanes set (all four from 4 on), by a compare in registers: built
// in memory lane by lane, as it once was, GCC merged the full quads into that path, and every
// quad's mask, stored as four 8-byte parts and loaded whole, stalled store forwarding (a
// sixth of the density pass).
inline __m256d first_lanes(std::int64_t left) {
  return _mm256_castsi256_pd(_mm256_cmpgt_epi64(_mm256_set1_epi64x(left), _mm256_setr_epi64x(0, 1, 2, 3)));
}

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
