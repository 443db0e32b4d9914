// Uniform-grid spatial hash (counting sort) and the neighbour lists built from it.
#include "common/spatial_hash.h"

#include <omp.h>
#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

namespace sph {

namespace {
// Cells are made this much (relatively) wider than asked. Cell coordinates carry a rounding
// error of a few ulps of (x - lo) / cell_size; without slack, two particles a hair closer
// than cell_size could land two cells apart and be missed. With it, |x_i - x_j| < cell_size
// always means adjacent cells, for up to kMaxCellsPerAxis cells on an axis.
constexpr double kCellSlack = 1e-8;
constexpr double kMaxCellsPerAxis = double(1 << 20);
// Bound on the cell count: keeps cell indices in int and the cell table under ~1 GiB, and
// turns a far too small cell size into an error instead of an enormous allocation.
constexpr double kMaxCells = double(1 << 28);
}  // namespace

void SpatialHash::configure(const Vec3& lo, const Vec3& hi, Real cell_size) {
  if (!lo.allFinite() || !hi.allFinite())
    throw std::invalid_argument("SpatialHash::configure: domain bounds must be finite");
  if (!(cell_size > 0) || !std::isfinite(cell_size))
    throw std::invalid_argument("SpatialHash::configure: cell size must be positive and finite");
  std::array<int, 3> dims{};
  double cells = 1;
  for (int a = 0; a < 3; ++a) {
    if (hi[a] < lo[a]) throw std::invalid_argument("SpatialHash::configure: hi < lo");
    const double n = std::max(1.0, std::ceil((hi[a] - lo[a]) / (cell_size * (1 + kCellSlack))));
    cells *= n;
    if (cells > kMaxCells || n > kMaxCellsPerAxis)
      throw std::invalid_argument(
          "SpatialHash::configure: more than 2^28 cells or 2^20 on an axis (cell size too small)");
    dims[a] = static_cast<int>(n);
  }
  lo_ = lo;
  cell_size_ = cell_size;
  inv_cell_size_ = 1.0 / (cell_size * (1 + kCellSlack));
  dims_ = dims;
  cell_start_.assign(static_cast<std::size_t>(cells) + 1, 0);
  sorted_.clear();
  particle_cell_.clear();
}

std::array<int, 3> SpatialHash::cell_coords(const Vec3& p) const {
  std::array<int, 3> c;
  for (int a = 0; a < 3; ++a) {
    const Real t = (p[a] - lo_[a]) * inv_cell_size_;
    if (!(t >= 0))  // below the grid, or NaN: cell 0
      c[a] = 0;
    else if (t >= dims_[a])  // above the grid (or +inf): last cell
      c[a] = dims_[a] - 1;
    else
      c[a] = static_cast<int>(t);  // t in [0, dims): truncation is floor and cannot overflow
  }
  return c;
}

void SpatialHash::build(const std::vector<Vec3>& positions) {
  if (positions.size() > static_cast<std::size_t>(std::numeric_limits<Index>::max()))
    throw std::invalid_argument("SpatialHash::build: too many particles for Index");
  const Index n = static_cast<Index>(positions.size());
  const int cells = dims_[0] * dims_[1] * dims_[2];
  particle_cell_.resize(n);
#pragma omp parallel for schedule(static) if (n > 4096)
  for (Index i = 0; i < n; ++i) particle_cell_[i] = cell_index(cell_coords(positions[i]));

  // Counting sort, without a second table: count, exclusive prefix sum, scatter (which
  // advances each start to its cell's end), then shift the table one cell to the right.
  cell_start_.assign(static_cast<std::size_t>(cells) + 1, 0);
  for (Index i = 0; i < n; ++i) ++cell_start_[particle_cell_[i]];
  int sum = 0;
  for (int c = 0; c <= cells; ++c) {
    const int count = cell_start_[c];
    cell_start_[c] = sum;
    sum += count;
  }
  sorted_.resize(n);
  for (Index i = 0; i < n; ++i) sorted_[cell_start_[particle_cell_[i]]++] = i;  // ascending i: stable
  for (int c = cells; c > 0; --c) cell_start_[c] = cell_start_[c - 1];
  cell_start_[0] = 0;
}

void SpatialHash::renumber_to_sorted_order() {
  const Index n = static_cast<Index>(sorted_.size());
  for (Index k = 0; k < n; ++k) sorted_[k] = k;
}

void SpatialHash::query_aabb(const Vec3& lo, const Vec3& hi, std::vector<Index>& out) const {
  for (int a = 0; a < 3; ++a)
    if (lo[a] > hi[a]) return;  // empty box (a NaN bound fails this test and is clamped below)
  const auto c0 = cell_coords(lo), c1 = cell_coords(hi);
  for (int z = c0[2]; z <= c1[2]; ++z)
    for (int y = c0[1]; y <= c1[1]; ++y) {
      const int first = cell_index({c0[0], y, z}), last = cell_index({c1[0], y, z});
      out.insert(out.end(), sorted_.begin() + cell_start_[first], sorted_.begin() + cell_start_[last + 1]);
    }
}

namespace {
// Inside a parallel region, after every chunk of kChunk consecutive particles has filled its
// block (rows ending at offset[i + 1] within the block): places the blocks one after the
// other in chunk order, so the list does not depend on which thread filled which block.
void concatenate_blocks(NeighbourList& out, Index n, Index chunk_size, bool& too_many) {
  const Index chunks = (n + chunk_size - 1) / chunk_size;
#pragma omp single
  {
    std::uint64_t total = 0;
    for (Index chunk = 0; chunk < chunks; ++chunk) {
      out.blocks_[chunk].base = total;
      total += out.blocks_[chunk].used;
    }
    if (total > std::numeric_limits<std::uint32_t>::max()) {
      too_many = true;
    } else {
      out.index.resize(total);
      out.distance.resize(total);
    }
  }  // (implicit barrier)
  if (too_many) return;
#pragma omp for schedule(dynamic)
  for (Index chunk = 0; chunk < chunks; ++chunk) {
    const NeighbourList::Block& block = out.blocks_[chunk];
    const std::uint32_t base = static_cast<std::uint32_t>(block.base);
    const Index begin = chunk * chunk_size, end = std::min<Index>(n, begin + chunk_size);
    for (Index i = begin; i < end; ++i) out.offset[i + 1] += base;
    std::copy_n(block.index.begin(), block.used, out.index.begin() + base);
    std::copy_n(block.distance.begin(), block.used, out.distance.begin() + base);
  }
}
}  // namespace

namespace {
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
alignas(32) constexpr std::array<LeftPack, 16> kLeftPack = make_left_pack(true);
alignas(32) constexpr std::array<LeftPack, 16> kLeftPackInts = make_left_pack(false);
// Appends the lanes of (j4, d2) whose bit in `mask` is set to index[count..] and
// d2s[count..], in lane order, and returns the new count. Always stores four lanes (the
// buffers need three entries of slack): no branch on the outcome, which the neighbour tests
// make close to a coin toss.
inline std::size_t left_pack(__m128i j4, __m256d d2, int mask, Index* index, Real* d2s, std::size_t count) {
  const __m256i pack = _mm256_load_si256(reinterpret_cast<const __m256i*>(kLeftPack[mask].data()));
  _mm256_storeu_pd(d2s + count, _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(d2), pack)));
  const __m128i pack_ints = _mm_load_si128(reinterpret_cast<const __m128i*>(kLeftPackInts[mask].data()));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(index + count),
                   _mm_castps_si128(_mm_permutevar_ps(_mm_castsi128_ps(j4), pack_ints)));
  return count + static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(mask)));
}
#endif
}  // namespace


void build_neighbour_list(const SpatialHash& hash, const std::vector<Vec3>& positions, Real radius,
                          NeighbourList& out) {
  const std::vector<Index>& order = hash.sorted_indices();
  if (order.size() != positions.size())
    throw std::invalid_argument("build_neighbour_list: the hash was built from another particle set");
  // Half the cell slack is accepted over cell_size, so a radius computed along another path
  // (and an ulp larger) is not refused; the lists stay exact (see kCellSlack).
  if (!(radius <= hash.cell_size() * (1 + 0.5 * kCellSlack)))
    throw std::invalid_argument("build_neighbour_list: radius larger than the hash cell size (or NaN)");
  const Index n = static_cast<Index>(positions.size());
  const Real radius2 = radius * radius;

  // Positions gathered into hash order once, one array per coordinate, so that the
  // candidates of a row of cells are contiguous in memory and their distances vectorise.
  // (References, not a structured binding: clang 14 cannot capture those in OpenMP regions.)
  std::vector<Real>& gx = out.gathered_[0];
  std::vector<Real>& gy = out.gathered_[1];
  std::vector<Real>& gz = out.gathered_[2];
  gx.resize(n);
  gy.resize(n);
  gz.resize(n);
  out.offset.resize(static_cast<std::size_t>(n) + 1);
  out.offset[0] = 0;
  bool too_many = false;
  constexpr Index kChunk = 1024;
  const Index chunks = (n + kChunk - 1) / kChunk;
  if (out.blocks_.size() < static_cast<std::size_t>(chunks)) out.blocks_.resize(chunks);

#pragma omp parallel
  {
#pragma omp for schedule(static)
    for (Index k = 0; k < n; ++k) {
      const Vec3& p = positions[order[k]];
      gx[k] = p.x();
      gy[k] = p.y();
      gz[k] = p.z();
    }

    // Rows of the particles of one chunk [begin, end) (in index order) go to the chunk's own
    // buffer; chunks are handed out dynamically (balance) and concatenated in chunk order.
    // offset[i + 1] first holds the row's end within its chunk's buffer.
#pragma omp for schedule(dynamic)
    for (Index chunk = 0; chunk < chunks; ++chunk) {
      NeighbourList::Block& block = out.blocks_[chunk];
      const Index begin = chunk * kChunk, end = std::min<Index>(n, begin + kChunk);
      std::size_t used = 0;
      std::array<std::array<int, 2>, 9> rows;
      for (Index i = begin; i < end; ++i) {
        const Real xi = positions[i].x(), yi = positions[i].y(), zi = positions[i].z();
        const int row_count = hash.candidate_rows(positions[i], rows);
        std::size_t candidates = 0;
        for (int r = 0; r < row_count; ++r) candidates += rows[r][1] - rows[r][0];
        if (block.index.size() < used + candidates + 4) {  // + 4: left_pack's slack
          const std::size_t grown = std::max<std::size_t>(2 * block.index.size(), used + candidates + 1024);
          block.index.resize(grown);
          block.distance.resize(grown);
        }
        // d2 is summed as Eigen's squaredNorm() does, ((dx^2 + dy^2) + dz^2), so distances are
        // exactly |x_i - x_j|; the AVX2 path does the same operations four candidates at a time.
        Index* index = block.index.data() + used;
        Real* d2s = block.distance.data() + used;
        std::size_t count = 0;
        for (int r = 0; r < row_count; ++r) {
          int s = rows[r][0];
          const int last = rows[r][1];
#if defined(__AVX2__)
          const __m256d vx = _mm256_set1_pd(xi), vy = _mm256_set1_pd(yi), vz = _mm256_set1_pd(zi);
          const __m256d vr2 = _mm256_set1_pd(radius2);
          const __m128i vi = _mm_set1_epi32(i);
          for (; s + 4 <= last; s += 4) {
            const __m256d dx = _mm256_sub_pd(vx, _mm256_loadu_pd(&gx[s]));
            const __m256d dy = _mm256_sub_pd(vy, _mm256_loadu_pd(&gy[s]));
            const __m256d dz = _mm256_sub_pd(vz, _mm256_loadu_pd(&gz[s]));
            const __m256d d2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                                             _mm256_mul_pd(dz, dz));
            const __m128i j4 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(&order[s]));
            const int self = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(j4, vi)));
            const int mask = _mm256_movemask_pd(_mm256_cmp_pd(d2, vr2, _CMP_LT_OQ)) & ~self;
            count = left_pack(j4, d2, mask, index, d2s, count);
          }
#endif
          for (; s < last; ++s) {
            const Real dx = xi - gx[s], dy = yi - gy[s], dz = zi - gz[s];
            const Real d2 = dx * dx + dy * dy + dz * dz;
            const Index j = order[s];
            index[count] = j;
            d2s[count] = d2;
            count += static_cast<std::size_t>((d2 < radius2) & (j != i));
          }
        }
        // Correctly rounded square roots, vectorised by Eigen (std::sqrt's errno keeps GCC scalar).
        Eigen::Map<Eigen::ArrayXd> root(d2s, static_cast<Eigen::Index>(count));
        root = root.sqrt();
        used += count;
        out.offset[i + 1] = static_cast<std::uint32_t>(used);
      }
      block.used = used;
    }  // (implicit barrier)
    concatenate_blocks(out, n, kChunk, too_many);
  }
  if (too_many) throw std::length_error("build_neighbour_list: more than 2^32 neighbour entries");
}

void filter_neighbour_list(const NeighbourList& candidates, const std::vector<Vec3>& positions, Real radius,
                           NeighbourList& out) {
  if (candidates.offset.size() != positions.size() + 1 || candidates.index.size() != candidates.offset.back())
    throw std::invalid_argument("filter_neighbour_list: the candidates are for another particle set");
  const Index n = static_cast<Index>(positions.size());
  const Real radius2 = radius * radius;
  static_assert(sizeof(Vec3) == 3 * sizeof(Real), "positions are read as packed x, y, z triples");
  const Real* x = positions.empty() ? nullptr : positions.data()->data();  // x, y, z of particle j at 3j
  out.offset.resize(static_cast<std::size_t>(n) + 1);
  out.offset[0] = 0;
  bool too_many = false;
  constexpr Index kChunk = 1024;
  const Index chunks = (n + kChunk - 1) / kChunk;
  if (out.blocks_.size() < static_cast<std::size_t>(chunks)) out.blocks_.resize(chunks);

#if defined(__AVX2__)
  // Positions padded to 4 doubles, the vector's data 32-byte aligned (std::vector<double>
  // storage is 16-byte aligned: 4 spare doubles let the start move up to the next 32 bytes).
  out.packed_.resize(4 * static_cast<std::size_t>(n) + 4);
  Real* packed = out.packed_.data();
  packed += (4 - (reinterpret_cast<std::uintptr_t>(packed) / sizeof(Real)) % 4) % 4;
#endif
#pragma omp parallel
  {
#if defined(__AVX2__)
#pragma omp for schedule(static)
    for (Index j = 0; j < n; ++j)
      _mm256_store_pd(packed + 4 * j, _mm256_set_pd(0, x[3 * j + 2], x[3 * j + 1], x[3 * j]));
#endif
#pragma omp for schedule(dynamic)
    for (Index chunk = 0; chunk < chunks; ++chunk) {
      NeighbourList::Block& block = out.blocks_[chunk];
      const Index begin = chunk * kChunk, end = std::min<Index>(n, begin + kChunk);
      // + 4: the vector path stores four lanes past the last kept entry.
      const std::size_t capacity = candidates.offset[end] - candidates.offset[begin] + 4;
      if (block.index.size() < capacity) {
        block.index.resize(capacity);
        block.distance.resize(capacity);
      }
      std::size_t used = 0;
      for (Index i = begin; i < end; ++i) {
        const Real xi = x[3 * i], yi = x[3 * i + 1], zi = x[3 * i + 2];
        const Index* cj = candidates.index.data() + candidates.offset[i];
        const std::uint32_t m = candidates.offset[i + 1] - candidates.offset[i];
        Index* index = block.index.data() + used;
        Real* d2s = block.distance.data() + used;
        std::size_t count = 0;
        std::uint32_t k = 0;
        // d2 = ((dx^2 + dy^2) + dz^2) as in build_neighbour_list (Eigen's squaredNorm()).
#if defined(__AVX2__)
        const __m256d vx = _mm256_set1_pd(xi), vy = _mm256_set1_pd(yi), vz = _mm256_set1_pd(zi);
        const __m256d vr2 = _mm256_set1_pd(radius2);
        for (; k + 4 <= m; k += 4) {
          const __m128i j4 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(cj + k));
          // One aligned load per candidate and a transpose (measured faster than vgatherdpd
          // or scalar loads).
          const __m256d r0 = _mm256_load_pd(packed + 4 * cj[k]), r1 = _mm256_load_pd(packed + 4 * cj[k + 1]);
          const __m256d r2 = _mm256_load_pd(packed + 4 * cj[k + 2]), r3 = _mm256_load_pd(packed + 4 * cj[k + 3]);
          const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
          const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
          const __m256d dx = _mm256_sub_pd(vx, _mm256_permute2f128_pd(t0, t2, 0x20));
          const __m256d dy = _mm256_sub_pd(vy, _mm256_permute2f128_pd(t1, t3, 0x20));
          const __m256d dz = _mm256_sub_pd(vz, _mm256_permute2f128_pd(t0, t2, 0x31));
          const __m256d d2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                                           _mm256_mul_pd(dz, dz));
          const int mask = _mm256_movemask_pd(_mm256_cmp_pd(d2, vr2, _CMP_LT_OQ));
          count = left_pack(j4, d2, mask, index, d2s, count);
        }
#endif
        for (; k < m; ++k) {
          const Index j = cj[k];
          const Real dx = xi - x[3 * j], dy = yi - x[3 * j + 1], dz = zi - x[3 * j + 2];
          const Real d2 = dx * dx + dy * dy + dz * dz;
          index[count] = j;
          d2s[count] = d2;
          count += static_cast<std::size_t>(d2 < radius2);
        }
        Eigen::Map<Eigen::ArrayXd> root(d2s, static_cast<Eigen::Index>(count));
        root = root.sqrt();
        used += count;
        out.offset[i + 1] = static_cast<std::uint32_t>(used);
      }
      block.used = used;
    }  // (implicit barrier)
    concatenate_blocks(out, n, kChunk, too_many);
  }
  if (too_many) throw std::length_error("filter_neighbour_list: more than 2^32 neighbour entries");
}

namespace {
// The skin is used as if this much (relatively) smaller, so that rounding in the distances
// and displacements can never let a pair within radius escape the candidates.
constexpr double kSkinSlack = 1e-9;
}  // namespace

void SkinNeighbourLists::configure(Real radius, Real skin) {
  if (!(radius > 0) || !std::isfinite(radius) || !(skin >= 0) || !std::isfinite(skin))
    throw std::invalid_argument("SkinNeighbourLists::configure: radius must be positive, skin non-negative");
  radius_ = radius;
  skin_ = skin;
  built_ = false;
}

bool SkinNeighbourLists::needs_rebuild(const std::vector<Vec3>& positions) const {
  if (!built_ || positions.size() != built_at_.size()) return true;
  Real first = 0, second = 0;  // the two largest squared displacements
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const Real d2 = (positions[i] - built_at_[i]).squaredNorm();
    if (d2 > second) {
      if (d2 > first) {
        second = first;
        first = d2;
      } else {
        second = d2;
      }
    } else if (d2 != d2) {
      return true;  // NaN
    }
  }
  return !(std::sqrt(first) + std::sqrt(second) < skin_ * (1 - kSkinSlack));
}

void SkinNeighbourLists::rebuild(const SpatialHash& hash, const std::vector<Vec3>& positions) {
  build_neighbour_list(hash, positions, candidate_radius(), candidates_);
  built_at_ = positions;
  built_ = true;
  ++rebuilds_;
}

void SkinNeighbourLists::restore(const SpatialHash& hash, const std::vector<Vec3>& built_at, long rebuilds) {
  if (built_at.empty()) {
    built_ = false;
  } else {
    rebuild(hash, built_at);
  }
  rebuilds_ = rebuilds;
}

void SkinNeighbourLists::neighbours(const std::vector<Vec3>& positions, NeighbourList& out) const {
  if (!built_) throw std::logic_error("SkinNeighbourLists::neighbours: no candidates (rebuild first)");
  filter_neighbour_list(candidates_, positions, radius_, out);
}

}  // namespace sph
