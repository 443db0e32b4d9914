// One row of a Verlet candidate list filtered to a radius: the kernel that
// filter_neighbour_list runs for every particle, exposed so that a pass that reads the
// neighbours right away (the fluid density pass) can filter each row just before it uses
// it, while the candidates' positions are still in cache.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#if defined(__AVX2__)
#include <immintrin.h>
#endif
#include <omp.h>

#include "common/spatial_hash.h"
#include "common/types.h"

namespace sph::neighbour_filter {

#if defined(__AVX2__)
// Left-packing permutations for a 4-lane mask m: the lanes whose bit is set, in ascending
// order, moved to the front. kLeftPack: as 8 float lanes (pairs for doubles);
// kLeftPackInts: the first 4 entries for 4 int32 lanes (_mm_permutevar_ps uses the low 2 bits).
struct alignas(32) LeftPack : std::array<std::int32_t, 8> {};
constexpr std::array<LeftPack, 16> make_left_pack(bool doubles) {
  std::array<LeftPack, 16> table{};
  for (int m = 0; m < 16; ++m) {
    int out = 0;
    for (int lane = 0; lane < 4; ++lane)
      if (m & (1 << lane)) {
        if (doubles) {
          table[m][2 * out] = 2 * lane;
          table[m][2 * out + 1] = 2 * lane + 1;
        } else {
          table[m][out] = lane;
        }
        ++out;
      }
  }
  return table;
}
alignas(32) inline constexpr std::array<LeftPack, 16> kLeftPack = make_left_pack(true);
alignas(32) inline constexpr std::array<LeftPack, 16> kLeftPackInts = make_left_pack(false);

// Appends the lanes of j4 whose bit in `mask` is set to index[count..], in lane order, and
// returns the new count (stores four lanes: index needs three entries of slack).
inline std::size_t left_pack_indices(__m128i j4, int mask, Index* index, std::size_t count) {
  const __m128i pack_ints = _mm_load_si128(reinterpret_cast<const __m128i*>(kLeftPackInts[mask].data()));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(index + count),
                   _mm_castps_si128(_mm_permutevar_ps(_mm_castsi128_ps(j4), pack_ints)));
  return count + static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(mask)));
}

// Appends the lanes of (j4, d2) whose bit in `mask` is set to index[count..] and
// d2s[count..], in lane order, and returns the new count. Always stores four lanes (the
// buffers need three entries of slack): no branch on the outcome, which the neighbour tests
// make close to a coin toss.
inline std::size_t left_pack(__m128i j4, __m256d d2, int mask, Index* index, Real* d2s, std::size_t count) {
  const __m256i pack = _mm256_load_si256(reinterpret_cast<const __m256i*>(kLeftPack[mask].data()));
  _mm256_storeu_pd(d2s + count, _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(d2), pack)));
  return left_pack_indices(j4, mask, index, count);
}
#endif

// The candidates cj[0 .. m) of the particle at (xi, yi, zi) that are closer than
// sqrt(radius2), in their order, written to index[0 ..); returns how many. `packed` holds x,
// y, z and one more value of particle j at 4j (32-byte aligned; the fourth is not read).
// Writes only index[0 .. m): the vector path stores four lanes at a time, but from a count
// that is at most the candidates already read. So a row written at or before its
// candidates' start never reaches the next row's candidates' start (see NeighbourList).
// d2 = ((dx^2 + dy^2) + dz^2) as Eigen's squaredNorm() sums it: a pair is kept exactly
// when (x_i - x_j).squaredNorm() < radius2. The list keeps no distance: the passes that
// read the rows measure each pair again from the positions they load anyway (one load of 8
// bytes per slot less, and the list a third of its size). Given `d2s` (room for m + 3),
// the kept pairs' d2 go there too, in the same order, for a pass that sums the row right
// after (the density pass).
inline std::size_t filter_row(const Real* packed, Real xi, Real yi, Real zi, const Index* cj, std::uint32_t m,
                              Real radius2, Index* index, Real* d2s = nullptr) {
  std::size_t count = 0;
  std::uint32_t k = 0;
#if defined(__AVX2__)
  const __m256d vx = _mm256_set1_pd(xi), vy = _mm256_set1_pd(yi), vz = _mm256_set1_pd(zi);
  const __m256d vr2 = _mm256_set1_pd(radius2);
  for (; k + 4 <= m; k += 4) {
    const __m128i j4 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(cj + k));
    // One aligned load per candidate and a transpose (measured faster than vgatherdpd or
    // scalar loads).
    const __m256d r0 = _mm256_load_pd(packed + 4 * cj[k]), r1 = _mm256_load_pd(packed + 4 * cj[k + 1]);
    const __m256d r2 = _mm256_load_pd(packed + 4 * cj[k + 2]), r3 = _mm256_load_pd(packed + 4 * cj[k + 3]);
    const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
    const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
    const __m256d dx = _mm256_sub_pd(vx, _mm256_permute2f128_pd(t0, t2, 0x20));
    const __m256d dy = _mm256_sub_pd(vy, _mm256_permute2f128_pd(t1, t3, 0x20));
    const __m256d dz = _mm256_sub_pd(vz, _mm256_permute2f128_pd(t0, t2, 0x31));
    const __m256d d2 =
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
    const int mask = _mm256_movemask_pd(_mm256_cmp_pd(d2, vr2, _CMP_LT_OQ));
    count = d2s ? left_pack(j4, d2, mask, index, d2s, count) : left_pack_indices(j4, mask, index, count);
  }
#endif
  for (; k < m; ++k) {
    const Index j = cj[k];
    const Real dx = xi - packed[4 * j], dy = yi - packed[4 * j + 1], dz = zi - packed[4 * j + 2];
    const Real d2 = dx * dx + dy * dy + dz * dz;
    index[count] = j;
    if (d2s) d2s[count] = d2;
    count += static_cast<std::size_t>(d2 < radius2);
  }
  return count;
}

// Row i of the filtered list `out` (readied by prepare_filtered_rows): candidate row i
// filtered, placed at `cursor` (where the previous row of its chunk ended, or, for a chunk's
// first row, at its candidates' start); returns where the next row of the chunk goes.
// packed: as for filter_row, with particle i's own position at 4i.
inline std::uint32_t filter_row_into(const NeighbourList& candidates, const Real* packed, Real radius2, Index i,
                                     std::uint32_t cursor, NeighbourList& out, Real* d2s = nullptr) {
  const std::uint32_t first = candidates.offset[i];
  out.offset[i] = cursor;
  const std::size_t count = filter_row(packed, packed[4 * i], packed[4 * i + 1], packed[4 * i + 2],
                                       candidates.index.data() + first, candidates.offset[i + 1] - first, radius2,
                                       out.index.data() + cursor, d2s);
  out.row_end[i] = cursor + static_cast<std::uint32_t>(count);
  return out.row_end[i];
}

// The first unit (of `size` particles) of share `share` out of `shares`: the units split
// into consecutive runs of about equal row entries (`offset`: n + 1 row starts). Between
// rebuilds the rows stay, so each thread keeps the same particles, and what it writes for
// them stays in its core's cache, while the runs stay balanced where rows differ in length.
inline Index balanced_share_start(const std::uint32_t* offset, Index n, Index size, int share, int shares) {
  const Index units = (n + size - 1) / size;
  if (share >= shares) return units;
  const double target = static_cast<double>(offset[n]) * share / shares;
  Index lo = 0, hi = units;  // the first unit whose start reaches the target
  while (lo < hi) {
    const Index mid = lo + (hi - lo) / 2;
    if (offset[std::min(n, mid * size)] < target) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

// This thread's run [first, last) of units, inside an OpenMP parallel region (the whole
// range outside one).
inline std::pair<Index, Index> balanced_run(const std::uint32_t* offset, Index n, Index size) {
  const int thread = omp_get_thread_num(), threads = omp_get_num_threads();
  return {balanced_share_start(offset, n, size, thread, threads),
          balanced_share_start(offset, n, size, thread + 1, threads)};
}

// The particles [first, last) of this thread's balanced run of units of `size` (inside an
// OpenMP parallel region; all n outside one): a pass that packs its particles' inputs
// before it sums them packs those it will sum, so what it writes stays in its core's cache.
inline std::pair<Index, Index> balanced_particles(const std::uint32_t* offset, Index n, Index size) {
  const auto [first, last] = balanced_run(offset, n, size);
  return {std::min<Index>(n, first * size), std::min<Index>(n, last * size)};
}

// Where each thread's run of particles starts, set by a caller that weighs the particles'
// work itself (threads + 1 entries, each a whole number of kFilterChunk chunks but the last,
// n): the passes that take it give every thread the same particles.
struct ThreadShares {
  std::vector<Index> start;
  // This thread's particles [first, last), inside an OpenMP parallel region; false where the
  // region has another thread count than the shares were set for.
  bool of_this_thread(Index& first, Index& last) const {
    const int threads = omp_get_num_threads(), thread = omp_get_thread_num();
    if (start.size() != static_cast<std::size_t>(threads) + 1) return false;
    first = start[thread], last = start[thread + 1];
    return true;
  }
};

// This thread's run of chunks (of kFilterChunk particles) in for_each_row: from `shares`
// where given and set for this region, else balanced by the rows' entries.
inline std::pair<Index, Index> for_each_row_chunks(bool filter, const NeighbourList& candidates, Index n,
                                                   const NeighbourList& out, const ThreadShares* shares) {
  constexpr Index kChunk = NeighbourList::kFilterChunk;
  Index first = 0, last = 0;
  // (Rounded up: a share starts on a chunk, or is empty at n.)
  auto chunk_at = [&](Index particle) { return (particle + kChunk - 1) / kChunk; };
  if (shares && shares->of_this_thread(first, last)) return {chunk_at(first), chunk_at(last)};
  return balanced_run((filter ? candidates : out).offset.data(), n, kChunk);
}

// The particles for_each_row gives this thread's body (the same arguments).
inline std::pair<Index, Index> for_each_row_particles(bool filter, const NeighbourList& candidates, Index n,
                                                      const NeighbourList& out, const ThreadShares* shares = nullptr) {
  constexpr Index kChunk = NeighbourList::kFilterChunk;
  const auto [first, last] = for_each_row_chunks(filter, candidates, n, out, shares);
  return {std::min<Index>(n, first * kChunk), std::min<Index>(n, last * kChunk)};
}

// for_each_row (below) with body(i, d2): where the row was filtered just now and `d2s` (this
// thread's buffer of `room` entries) holds its candidates and three more, d2 points to its
// pairs' squared distances, in the row's order, as filter_row measured them; else nullptr.
template <class Body>
void for_each_measured_row(bool filter, const NeighbourList& candidates, const Real* packed, Real radius2, Index n,
                           NeighbourList& out, const ThreadShares* shares, Real* d2s, std::uint32_t room,
                           Body&& body) {
  constexpr Index kChunk = NeighbourList::kFilterChunk;
  const auto [first, last] = for_each_row_chunks(filter, candidates, n, out, shares);
  for (Index chunk = first; chunk < last; ++chunk) {
    const Index end = std::min<Index>(n, (chunk + 1) * kChunk);
    std::uint32_t cursor = filter ? candidates.offset[chunk * kChunk] : 0;
    for (Index i = chunk * kChunk; i < end; ++i) {
      Real* d2 = nullptr;
      if (filter) {
        if (d2s && candidates.offset[i + 1] - candidates.offset[i] + 3 <= room) d2 = d2s;
        cursor = filter_row_into(candidates, packed, radius2, i, cursor, out, d2);
      }
      body(i, static_cast<const Real*>(d2));
    }
  }
#pragma omp barrier
}

// Inside an OpenMP parallel region: body(i) for every particle i < n, chunk by chunk
// (kFilterChunk particles; each thread takes a run of them: from `shares` where given,
// else balanced by the rows' entries, balanced_share_start), with row i of `out` first
// filtered from `candidates` when `filter`, then a barrier. Each chunk fills only its own
// part of `out`, so the list does not depend on the schedule.
template <class Body>
void for_each_row(bool filter, const NeighbourList& candidates, const Real* packed, Real radius2, Index n,
                  NeighbourList& out, const ThreadShares* shares, Body&& body) {
  for_each_measured_row(filter, candidates, packed, radius2, n, out, shares, nullptr, 0,
                        [&](Index i, const Real*) { body(i); });
}

}  // namespace sph::neighbour_filter
