#include "common/local_skin_test.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include <omp.h>
#if defined(__AVX2__)
#include <immintrin.h>
#endif

namespace sph {

namespace {
// Rounding margins: the skin and the neighbour radius are taken this much (relatively)
// tighter than they are, the candidate radius this much looser, so that rounding in the
// displacements and distances can only ever ask for a rebuild that was not needed.
constexpr double kSlack = 1e-9;
// Cells this much wider than the candidate radius: rounding in the cell coordinates can
// never put two particles closer than the candidate radius two cells apart.
constexpr double kCellWidening = 1e-6;
constexpr Real kInf = std::numeric_limits<Real>::infinity();

// What the cell bounds compare with: the skin (candidate_radius - radius) and the radius,
// each moved by kSlack to the safe side (the bounds' rounding).
struct BoundRadii {
  Real skin, reach;
};
inline BoundRadii bound_radii(Real radius, Real candidate_radius) {
  return {(candidate_radius - radius) * (1 - kSlack), radius * (1 + kSlack)};
}

// Grows v to n elements, leaving half as much again spare when it must allocate, so that a
// grid that grows a little from rebuild to rebuild does not allocate at each one.
template <class T>
void grow(std::vector<T>& v, std::size_t n) {
  if (n > v.capacity()) v.reserve(n + n / 2);
  v.resize(n);
}

#if !defined(__AVX2__)
// The cells within two of a cell that follow it in the grid's order (itself included): each
// pair of cells once. (The AVX2 path walks the same window row by row.)
struct HalfWindow {
  std::array<std::array<int, 3>, 63> offset{};
  constexpr HalfWindow() {
    int n = 0;
    for (int oz = -2; oz <= 2; ++oz)
      for (int oy = -2; oy <= 2; ++oy)
        for (int ox = -2; ox <= 2; ++ox)
          if (oz > 0 || (oz == 0 && (oy > 0 || (oy == 0 && ox >= 0)))) offset[n++] = {ox, oy, oz};
  }
};
constexpr HalfWindow kHalfWindow;
#endif

template <bool kLo>
inline Real pick(Real a, Real b) {
  return kLo ? std::min(a, b) : std::max(a, b);
}

// A running window of +-2 cells along `axis` of the grid: out[c] = the smallest (kLo) or
// largest value of in over the cells within two of c along that axis.
template <bool kLo>
void window_of_two(const Real* in, Real* out, const std::array<int, 3>& dims, int axis) {
  const int dx = dims[0], dy = dims[1], dz = dims[2];
  if (axis == 0) {
    for (int row = 0; row < dy * dz; ++row) {
      const Real* a = in + static_cast<std::size_t>(row) * dx;
      Real* b = out + static_cast<std::size_t>(row) * dx;
      for (int x = 0; x < dx; ++x) {
        Real v = a[x];
        for (int t = std::max(0, x - 2); t <= std::min(dx - 1, x + 2); ++t) v = pick<kLo>(v, a[t]);
        b[x] = v;
      }
    }
    return;
  }
  // Along y or z: whole x-rows at a time (these vectorise).
  const int extent = axis == 1 ? dy : dz;
  const std::ptrdiff_t stride = axis == 1 ? dx : static_cast<std::ptrdiff_t>(dx) * dy;
  for (int row = 0; row < dy * dz; ++row) {
    const int at = axis == 1 ? row % dy : row / dy;
    const std::size_t base = static_cast<std::size_t>(row) * dx;
    Real* b = out + base;
    std::copy_n(in + base, dx, b);
    for (int t = std::max(0, at - 2) - at; t <= std::min(extent - 1, at + 2) - at; ++t) {
      if (t == 0) continue;
      const Real* a = in + base + t * stride;
      for (int x = 0; x < dx; ++x) b[x] = pick<kLo>(b[x], a[x]);
    }
  }
}

// For one coordinate k of the boxes (lo: kLo, else hi): the bound over the cells within two
// of each cell on the two other axes and, along k, two cells below (side 0), the same layer
// (side 1), or two cells above (side 2). work: two arrays of the grid's size.
template <bool kLo>
void merge_by_side(const Real* box, int k, const std::array<int, 3>& dims, Real* work0, Real* work1,
                   std::array<Real*, 3> side) {
  const int other0 = (k + 1) % 3, other1 = (k + 2) % 3;
  window_of_two<kLo>(box, work0, dims, other0);
  window_of_two<kLo>(work0, work1, dims, other1);
  const int dx = dims[0], dy = dims[1];
  const int count = dims[0] * dims[1] * dims[2];
  const std::ptrdiff_t stride = k == 0 ? 1 : k == 1 ? dx : static_cast<std::ptrdiff_t>(dx) * dy;
  const Real none = kLo ? kInf : -kInf;
  for (int c = 0; c < count; ++c) {
    const int at = k == 0 ? c % dx : k == 1 ? (c / dx) % dy : c / (dx * dy);
    const int extent = dims[k];
    Real below = none, above = none;
    if (at >= 1) below = work1[c - stride];
    if (at >= 2) below = pick<kLo>(below, work1[c - 2 * stride]);
    if (at + 1 < extent) above = work1[c + stride];
    if (at + 2 < extent) above = pick<kLo>(above, work1[c + 2 * stride]);
    side[0][c] = below, side[1][c] = work1[c], side[2][c] = above;
  }
}
}  // namespace

std::size_t LocalSkinTest::held_bytes() const {
  std::size_t bytes = cell_start_.capacity() * sizeof(Index) + members_.capacity() * sizeof(Index) +
                      cell_box_.capacity() * sizeof(CellBox) +
                      suspects_.capacity() * sizeof(int) + is_suspect_.capacity();
  for (int k = 0; k < 6; ++k) {
    bytes += box_[k].capacity() * sizeof(Real);
    for (const auto& side : by_side_[k]) bytes += side.capacity() * sizeof(Real);
  }
  for (const auto& w : work_) bytes += w.capacity() * sizeof(Real);
  return bytes;
}

void LocalSkinTest::prepare(const std::vector<Vec3>& built_at, Real candidate_radius) {
  usable_ = false;
  candidate_radius_ = candidate_radius;
  const Index n = static_cast<Index>(built_at.size());
  if (n == 0) return;
  Real lo0 = kInf, lo1 = kInf, lo2 = kInf, hi0 = -kInf, hi1 = -kInf, hi2 = -kInf;
  bool nan = false;
#pragma omp parallel for schedule(static) reduction(min : lo0, lo1, lo2) reduction(max : hi0, hi1, hi2) \
    reduction(|| : nan) if (n > 4096)
  for (Index i = 0; i < n; ++i) {
    const Vec3& p = built_at[i];
    nan = nan || p != p;
    lo0 = std::min(lo0, p.x()), lo1 = std::min(lo1, p.y()), lo2 = std::min(lo2, p.z());
    hi0 = std::max(hi0, p.x()), hi1 = std::max(hi1, p.y()), hi2 = std::max(hi2, p.z());
  }
  if (nan) return;
  const Real width = candidate_radius * (1 + kCellWidening);
  origin_ = Vec3(lo0, lo1, lo2);
  inv_width_ = 1 / width;
  const Vec3 extent = Vec3(hi0, hi1, hi2) - origin_;
  double cells = 1;
  for (int a = 0; a < 3; ++a) {
    const double d = std::floor(extent[a] * inv_width_) + 1;
    if (!(d < 1e6)) return;  // (also NaN)
    dims_[a] = static_cast<int>(d);
    cells *= d;
  }
  if (cells > static_cast<double>(kMaxCellsPerParticle) * n + 64) return;
  const int count = dims_[0] * dims_[1] * dims_[2];
  // Counting sort of the particles by cell (serial: once per rebuild, a small part of it).
  grow(cell_start_, static_cast<std::size_t>(count) + 1);
  std::fill(cell_start_.begin(), cell_start_.end(), 0);
  grow(members_, static_cast<std::size_t>(n));
  auto cell_of = [&](const Vec3& p) {
    int c[3];
    for (int a = 0; a < 3; ++a) c[a] = std::min(dims_[a] - 1, static_cast<int>((p[a] - origin_[a]) * inv_width_));
    return cell(c[0], c[1], c[2]);
  };
  for (Index i = 0; i < n; ++i) ++cell_start_[cell_of(built_at[i]) + 1];
  for (int c = 0; c < count; ++c) cell_start_[c + 1] += cell_start_[c];
  // Filled from each cell's end down (each cell's particles in ascending order), which
  // leaves cell_start_[c + 1] at cell c's start.
  for (Index i = n - 1; i >= 0; --i) members_[--cell_start_[cell_of(built_at[i]) + 1]] = i;
  for (int c = 0; c < count; ++c) cell_start_[c] = cell_start_[c + 1];
  cell_start_[count] = n;
  // Everything holds() works in is sized here, at the rebuild, so that the steps between
  // rebuilds allocate nothing.
  grow(cell_box_, count);
  for (int k = 0; k < 6; ++k) {
    grow(box_[k], count);
    for (auto& side : by_side_[k]) grow(side, count);
  }
  const std::size_t threads = static_cast<std::size_t>(std::max(1, omp_get_max_threads()));
  if (work_.size() < 2 * threads) work_.resize(2 * threads);
  for (auto& w : work_) grow(w, count);
  grow(is_suspect_, count);
  if (suspects_.capacity() < static_cast<std::size_t>(count)) suspects_.reserve(count + count / 2);
  usable_ = true;
}

inline bool LocalSkinTest::cells_clear(const CellBox& a, const CellBox& b, const std::array<int, 3>& o, Real radius,
                                       Real candidate_radius) {
  // Per axis, how far particles of a and b may have approached each other since the
  // rebuild (d = displacement, D = d_j - d_i for i in a, j in b): where b lies on the +k
  // side of a, only a negative D_k brings them closer; on the same layer, either sign.
  // With built separation X (|X| > candidate radius for a non-candidate), the current one
  // is at least |X| - |approach| (componentwise), and at least the cells' gap less it.
  const auto [skin, reach] = bound_radii(radius, candidate_radius);
  Real approach2 = 0, gap2 = 0;
  for (int k = 0; k < 3; ++k) {
    const Real lo_a = a.lo[k], hi_a = a.hi[k], lo_b = b.lo[k], hi_b = b.hi[k];
    Real approach;
    if (o[k] == 0) {
      approach = std::max(std::max(hi_b - lo_a, hi_a - lo_b), Real(0));
    } else if (o[k] > 0) {
      approach = std::max(hi_a - lo_b, Real(0));
    } else {
      approach = std::max(hi_b - lo_a, Real(0));
    }
    approach2 += approach * approach;
    const Real gap = (std::abs(o[k]) - 1) * candidate_radius - approach;  // (cells > candidate_radius wide)
    if (gap > 0) gap2 += gap * gap;
  }
  return approach2 < skin * skin || gap2 >= reach * reach;
}

bool LocalSkinTest::particles_hold(int a, int b, const std::vector<Vec3>& built_at, const std::vector<Vec3>& positions,
                                   Real radius, Real candidate_radius) const {
  // The cells could not tell: their particle pairs, one by one (b's particles gathered a
  // tile at a time, so that the pairs of each particle of a vectorise).
  const Real candidate2 = candidate_radius * candidate_radius * (1 - kSlack);
  const Real radius2 = radius * radius * (1 + kSlack);
  constexpr int kTile = 64;
  alignas(32) Real tile[6][kTile];
  for (Index first = cell_start_[b]; first < cell_start_[b + 1]; first += kTile) {
    const int size = static_cast<int>(std::min<Index>(kTile, cell_start_[b + 1] - first));
    for (int t = 0; t < size; ++t) {
      const Index j = members_[first + t];
      for (int k = 0; k < 3; ++k) tile[k][t] = built_at[j][k], tile[k + 3][t] = positions[j][k];
    }
    for (Index s = cell_start_[a]; s < cell_start_[a + 1]; ++s) {
      // (In one cell, each pair once: the partners after s.)
      const int from = a == b ? static_cast<int>(std::clamp<Index>(s + 1 - first, 0, size)) : 0;
      const Index i = members_[s];
      const Real X0 = built_at[i].x(), X1 = built_at[i].y(), X2 = built_at[i].z();
      const Real x0 = positions[i].x(), x1 = positions[i].y(), x2 = positions[i].z();
      int missed = 0;
      for (int t = from; t < size; ++t) {
        const Real e0 = tile[0][t] - X0, e1 = tile[1][t] - X1, e2 = tile[2][t] - X2;
        const Real f0 = tile[3][t] - x0, f1 = tile[4][t] - x1, f2 = tile[5][t] - x2;
        missed |= (e0 * e0 + e1 * e1 + e2 * e2 >= candidate2) & (f0 * f0 + f1 * f1 + f2 * f2 < radius2);
      }
      if (missed) return false;
    }
  }
  return true;
}

bool LocalSkinTest::holds(const std::vector<Vec3>& built_at, const std::vector<Vec3>& positions, Real radius,
                          Real candidate_radius) const {
  if (positions.size() != built_at.size() || !(candidate_radius > radius)) return false;
  if (!usable_ || built_at.size() != members_.size() || candidate_radius != candidate_radius_) return false;
  const int count = dims_[0] * dims_[1] * dims_[2];
  // Each cell's box of displacements.
  Real lo0 = kInf, lo1 = kInf, lo2 = kInf, hi0 = -kInf, hi1 = -kInf, hi2 = -kInf;
  bool nan = false;
#pragma omp parallel for schedule(static) reduction(min : lo0, lo1, lo2) reduction(max : hi0, hi1, hi2) \
    reduction(|| : nan) if (count > 512)
  for (int c = 0; c < count; ++c) {
    Vec3 lo = Vec3::Constant(kInf), hi = Vec3::Constant(-kInf);
    for (Index s = cell_start_[c]; s < cell_start_[c + 1]; ++s) {
      const Index i = members_[s];
      const Vec3 d = positions[i] - built_at[i];
      nan = nan || d != d;
      lo = lo.cwiseMin(d), hi = hi.cwiseMax(d);
    }
    for (int k = 0; k < 3; ++k) {
      box_[k][c] = lo[k], box_[k + 3][c] = hi[k];
      cell_box_[c].lo[k] = lo[k], cell_box_[c].hi[k] = hi[k];
    }
    lo0 = std::min(lo0, lo.x()), lo1 = std::min(lo1, lo.y()), lo2 = std::min(lo2, lo.z());
    hi0 = std::max(hi0, hi.x()), hi1 = std::max(hi1, hi.y()), hi2 = std::max(hi2, hi.z());
  }
  // Pairs three cells or more apart were over 2 candidate radii apart: the box of all
  // displacements keeps them beyond the radius while its diagonal is under 2 cr - r.
  if (nan || !((Vec3(hi0, hi1, hi2) - Vec3(lo0, lo1, lo2)).norm() < (2 * candidate_radius - radius) * (1 - kSlack)))
    return false;

  // Per axis k, the boxes merged over the cells within two of each cell, apart by side
  // along k: below, the same layer, above. A pair (i in a, j in b) can have closed in along
  // k by at most hi_a - lo_b where b lies above a, hi_b - lo_a below, and either on the same
  // layer; summed over the axes, the largest of the three for each gives a bound over every
  // cell within two of a. Where it is under the skin, none of a's pairs within two cells
  // can have come within radius (LocalSkinTest::cells_clear); the other cells are
  // suspects. Each of the six coordinates is one thread's work, from 1024 cells on (the 24k
  // tear's 2,860 cells: 0.071 ms in one thread, the hash phase 0.02 ms less in two).
  const bool in_threads = count > 1024 && work_.size() >= 2 * static_cast<std::size_t>(omp_get_max_threads());
#pragma omp parallel for schedule(static) if (in_threads)
  for (int k = 0; k < 6; ++k) {
    const int t = omp_get_thread_num();
    std::vector<Real>& w0 = work_[2 * t];
    std::vector<Real>& w1 = work_[2 * t + 1];
    const std::array<Real*, 3> side = {by_side_[k][0].data(), by_side_[k][1].data(), by_side_[k][2].data()};
    if (k < 3) {
      merge_by_side<true>(box_[k].data(), k, dims_, w0.data(), w1.data(), side);
    } else {
      merge_by_side<false>(box_[k].data(), k - 3, dims_, w0.data(), w1.data(), side);
    }
  }
  const auto [skin, reach] = bound_radii(radius, candidate_radius);
  suspects_.clear();
  for (int c = 0; c < count; ++c) {
    bool suspect = false;
    if (cell_start_[c + 1] > cell_start_[c]) {
      Real bound2 = 0;
      for (int k = 0; k < 3; ++k) {
        const Real lo = box_[k][c], hi = box_[k + 3][c];
        const Real below = by_side_[k + 3][0][c] - lo;            // hi_b - lo_a, b below
        const Real layer = std::max(by_side_[k + 3][1][c] - lo, hi - by_side_[k][1][c]);
        const Real above = hi - by_side_[k][2][c];                // hi_a - lo_b, b above
        const Real bound = std::max(std::max(below, layer), std::max(above, Real(0)));
        bound2 += bound * bound;
      }
      suspect = !(bound2 < skin * skin);
    }
    is_suspect_[c] = suspect;
    if (suspect) suspects_.push_back(c);
  }
  if (suspects_.empty()) return true;

  // Each suspect cell against the cells within two of it (a pair of suspects once, from the
  // lower of the two).
  const int dx = dims_[0], dy = dims_[1], dz = dims_[2];
#if defined(__AVX2__)
  // (cells_clear's thresholds, in lanes.)
  const __m256d zero = _mm256_setzero_pd(), none = _mm256_set1_pd(-kInf), sign = _mm256_set1_pd(-0.0);
  const __m256d one = _mm256_set1_pd(1), cr = _mm256_set1_pd(candidate_radius);
  const __m256d skin2 = _mm256_set1_pd(skin * skin), reach2 = _mm256_set1_pd(reach * reach);
#else
  (void)reach;  // (cells_clear takes the same from bound_radii)
#endif
  std::atomic<bool> missed{false};
  const Index suspects = static_cast<Index>(suspects_.size());
#pragma omp parallel for schedule(dynamic, 4) if (suspects > 8)
  for (Index s = 0; s < suspects; ++s) {
    if (missed.load(std::memory_order_relaxed)) continue;
    const int a = suspects_[s];
    const int ax = a % dx, ay = (a / dx) % dy, az = a / (dx * dy);
    const CellBox& box_a = cell_box_[a];
    bool held = true;
#if defined(__AVX2__)
    // The half window row by row along x (each row's cells are consecutive in box_), four
    // cells at a time: cells_clear's bound in lanes.
    __m256d lo_a[3], hi_a[3];
    for (int k = 0; k < 3; ++k) lo_a[k] = _mm256_set1_pd(box_a.lo[k]), hi_a[k] = _mm256_set1_pd(box_a.hi[k]);
    for (int oz = 0; oz <= 2 && held; ++oz)
      for (int oy = oz == 0 ? 0 : -2; oy <= 2 && held; ++oy) {
        const int by = ay + oy, bz = az + oz;
        if (by < 0 || by >= dy || bz >= dz) continue;
        const int row = (bz * dy + by) * dx;
        for (int ox0 = oz == 0 && oy == 0 ? 0 : -2; ox0 <= 2 && held; ox0 += 4) {
          const __m256i ox = _mm256_add_epi64(_mm256_set1_epi64x(ox0), _mm256_setr_epi64x(0, 1, 2, 3));
          const __m256i bx = _mm256_add_epi64(_mm256_set1_epi64x(ax), ox);
          // Lanes in the window (ox <= 2) and in the grid (0 <= bx < dx).
          const __m256i inside = _mm256_andnot_si256(
              _mm256_or_si256(_mm256_cmpgt_epi64(ox, _mm256_set1_epi64x(2)),
                              _mm256_or_si256(_mm256_cmpgt_epi64(_mm256_setzero_si256(), bx),
                                              _mm256_cmpgt_epi64(bx, _mm256_set1_epi64x(dx - 1)))),
              _mm256_set1_epi64x(-1));
          const int lanes = _mm256_movemask_pd(_mm256_castsi256_pd(inside));
          if (lanes == 0) continue;
          const __m256i b = _mm256_add_epi64(_mm256_set1_epi64x(row), bx);  // (lanes outside: not read)
          const __m256d oxd = _mm256_setr_pd(ox0, ox0 + 1, ox0 + 2, ox0 + 3);
          const __m256d o[3] = {oxd, _mm256_set1_pd(oy), _mm256_set1_pd(oz)};
          const __m256d in = _mm256_castsi256_pd(inside);
          __m256d approach2 = zero, gap2 = zero;
          for (int k = 0; k < 3; ++k) {
            const __m256d lo_b = _mm256_mask_i64gather_pd(zero, box_[k].data(), b, in, 8);
            const __m256d hi_b = _mm256_mask_i64gather_pd(zero, box_[k + 3].data(), b, in, 8);
            // As cells_clear: b above a (o >= 0) closes by hi_a - lo_b, below (o <= 0) by
            // hi_b - lo_a, on the same layer by either.
            const __m256d up = _mm256_cmp_pd(o[k], zero, _CMP_GE_OQ), down = _mm256_cmp_pd(o[k], zero, _CMP_LE_OQ);
            const __m256d above = _mm256_blendv_pd(none, _mm256_sub_pd(hi_a[k], lo_b), up);
            const __m256d below = _mm256_blendv_pd(none, _mm256_sub_pd(hi_b, lo_a[k]), down);
            const __m256d approach = _mm256_max_pd(_mm256_max_pd(above, below), zero);
            approach2 = _mm256_add_pd(approach2, _mm256_mul_pd(approach, approach));
            const __m256d steps = _mm256_sub_pd(_mm256_andnot_pd(sign, o[k]), one);
            const __m256d gap = _mm256_sub_pd(_mm256_mul_pd(steps, cr), approach);
            gap2 = _mm256_add_pd(gap2, _mm256_and_pd(_mm256_mul_pd(gap, gap), _mm256_cmp_pd(gap, zero, _CMP_GT_OQ)));
          }
          const __m256d clear =
              _mm256_or_pd(_mm256_cmp_pd(approach2, skin2, _CMP_LT_OQ), _mm256_cmp_pd(gap2, reach2, _CMP_GE_OQ));
          // The cells that the bound does not clear: their particle pairs one by one (a cell
          // that is no suspect clears its pairs).
          for (int open = lanes & ~_mm256_movemask_pd(clear); open != 0 && held; open &= open - 1) {
            const int b = row + ax + ox0 + __builtin_ctz(static_cast<unsigned>(open));
            held = !is_suspect_[b] || particles_hold(a, b, built_at, positions, radius, candidate_radius);
          }
        }
      }
#else
    for (const std::array<int, 3>& o : kHalfWindow.offset) {
      const int bx = ax + o[0], by = ay + o[1], bz = az + o[2];
      if (bx < 0 || by < 0 || bz < 0 || bx >= dx || by >= dy || bz >= dz) continue;
      const int b = cell(bx, by, bz);
      if (!is_suspect_[b]) continue;  // (a cell that is no suspect clears its pairs)
      if (cells_clear(box_a, cell_box_[b], o, radius, candidate_radius)) continue;
      if (!particles_hold(a, b, built_at, positions, radius, candidate_radius)) {
        held = false;
        break;
      }
    }
#endif
    if (!held) missed.store(true, std::memory_order_relaxed);
  }
  return !missed.load();
}

}  // namespace sph
