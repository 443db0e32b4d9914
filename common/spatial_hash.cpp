// Uniform-grid spatial hash (counting sort) and the neighbour lists built from it.
#include "common/spatial_hash.h"

#include "common/neighbour_filter.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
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

// The cells configure() lays along axis a: at least one.
double cells_on_axis(const Vec3& lo, const Vec3& hi, Real cell_size, int a) {
  return std::max(1.0, std::ceil((hi[a] - lo[a]) / (cell_size * (1 + kCellSlack))));
}
}  // namespace

double SpatialHash::cell_count(const Vec3& lo, const Vec3& hi, Real cell_size) {
  double cells = 1;
  for (int a = 0; a < 3; ++a) cells *= cells_on_axis(lo, hi, cell_size, a);
  return cells;
}

void SpatialHash::configure(const Vec3& lo, const Vec3& hi, Real cell_size) {
  if (!lo.allFinite() || !hi.allFinite())
    throw std::invalid_argument("SpatialHash::configure: domain bounds must be finite");
  if (!(cell_size > 0) || !std::isfinite(cell_size))
    throw std::invalid_argument("SpatialHash::configure: cell size must be positive and finite");
  std::array<int, 3> dims{};
  double cells = 1;
  for (int a = 0; a < 3; ++a) {
    if (hi[a] < lo[a]) throw std::invalid_argument("SpatialHash::configure: hi < lo");
    const double n = cells_on_axis(lo, hi, cell_size, a);
    cells *= n;
    if (cells > kMaxCells || n > kMaxCellsPerAxis)
      throw std::invalid_argument(
          "SpatialHash::configure: more than 2^28 cells or 2^20 on an axis (cell size too small)");
    dims[a] = static_cast<int>(n);
  }
  lo_ = lo;
  cell_size_ = cell_size;
  cell_width_ = cell_size * (1 + kCellSlack);
  inv_cell_size_ = 1.0 / cell_width_;
  dims_ = dims;
  for (int a = 0; a < 3; ++a)
    prune_margin_[a] = 1e-6 * cell_width_ +
                       8 * std::numeric_limits<Real>::epsilon() * (std::abs(lo[a]) + dims[a] * cell_width_);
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

void SpatialHash::add_memory_usage(const std::string& prefix, MemoryUsage& out) const {
  out.add(prefix + ".cell_start", cell_start_);
  out.add(prefix + ".sorted", sorted_);
  out.add(prefix + ".particle_cell", particle_cell_);
}

Index SpatialHash::most_in_layers(int layers) const {
  const int layer = dims_[0] * dims_[1];
  int most = 0;
  for (int z = 0; z + layers <= dims_[2] || z == 0; ++z)
    most = std::max(most, cell_start_[std::min(dims_[2], z + layers) * layer] - cell_start_[z * layer]);
  return most;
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
void concatenate_blocks(NeighbourList& out, Index n, Index chunk_size, bool distances, const Index* staging,
                        bool& too_many) {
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
      // Grown, the list leaves an eighth more, as the filtered rows do, so that rows growing
      // between rebuilds do not allocate at each one (resize alone would hold just `total`).
      if (total > out.index.capacity()) out.index.reserve(total + total / 8);
      out.index.resize(total);
      if (distances) {
        if (total > out.distance.capacity()) out.distance.reserve(total + total / 8);
        out.distance.resize(total);
      } else {
        out.distance.clear();
      }
    }
  }  // (implicit barrier)
  if (too_many) return;
#pragma omp for schedule(dynamic)
  for (Index chunk = 0; chunk < chunks; ++chunk) {
    const NeighbourList::Block& block = out.blocks_[chunk];
    const std::uint32_t base = static_cast<std::uint32_t>(block.base);
    const Index begin = chunk * chunk_size, end = std::min<Index>(n, begin + chunk_size);
    for (Index i = begin; i < end; ++i) out.offset[i + 1] += base;
    const Index* rows = block.staged != NeighbourList::Block::kNotStaged ? staging + block.staged : block.index.data();
    std::copy_n(rows, block.used, out.index.begin() + base);
    if (distances) std::copy_n(block.distance.begin(), block.used, out.distance.begin() + base);
  }
}
}  // namespace



namespace {
constexpr Index kBuildChunk = 1024;      // rows per chunk of a build
constexpr std::size_t kChunkSlack = 512;  // entries a chunk asks for beyond its eighth more
// A chunk's request: its rows' entries at the last build, an eighth more and kChunkSlack
// (an eighth: with the local skin test, rebuilds can lie tens of steps apart, and rows grow
// between them).
std::size_t chunk_request(std::size_t used) { return used + used / 8 + kChunkSlack; }
}  // namespace

std::size_t staging_request(std::size_t entries, Index n) {  // at least the chunks' requests summed
  const std::size_t chunks = (static_cast<std::size_t>(n) + kBuildChunk - 1) / kBuildChunk;
  return entries + entries / 8 + kChunkSlack * chunks;
}

namespace {
// How a build tests its candidates: exactly in double (with or without keeping the distances),
// or in floats with a margin that keeps every pair the exact test keeps (candidate rows).
enum class Scan { kExact, kExactWithDistances, kCandidates };

// A row's slots past its end that a vector group may read (masked off): 8 floats.
constexpr Index kPad = 8;

// Exact scan of slots [s, last) for particle i at (xi, yi, zi): j kept when j != i and
// ((dx^2 + dy^2) + dz^2) < radius2 in double, as Eigen's squaredNorm() sums it (the AVX2
// path does the same operations four candidates at a time), so distances are exactly
// |x_i - x_j|. Appends to index (and d2s, when given) from count; returns the new count.
std::size_t scan_exact(const Real* gx, const Real* gy, const Real* gz, const Index* gorder, int s, int last, Index i,
                       Real xi, Real yi, Real zi, Real radius2, Index* index, Real* d2s, std::size_t count) {
#if defined(__AVX2__)
  // The vector path runs to the row's end: its last group of four masks off the lanes past
  // it (they read the next row's slots or the padding).
  const __m256d vx = _mm256_set1_pd(xi), vy = _mm256_set1_pd(yi), vz = _mm256_set1_pd(zi);
  const __m256d vr2 = _mm256_set1_pd(radius2);
  const __m128i vi = _mm_set1_epi32(i);
  for (; s < last; s += 4) {
    const __m256d dx = _mm256_sub_pd(vx, _mm256_loadu_pd(gx + s));
    const __m256d dy = _mm256_sub_pd(vy, _mm256_loadu_pd(gy + s));
    const __m256d dz = _mm256_sub_pd(vz, _mm256_loadu_pd(gz + s));
    const __m256d d2 =
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
    const __m128i j4 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(gorder + s));
    const int self = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(j4, vi)));
    const int inside = last - s >= 4 ? 0xF : (1 << (last - s)) - 1;
    const int mask = _mm256_movemask_pd(_mm256_cmp_pd(d2, vr2, _CMP_LT_OQ)) & ~self & inside;
    count = d2s ? neighbour_filter::left_pack(j4, d2, mask, index, d2s, count)
                : neighbour_filter::left_pack_indices(j4, mask, index, count);
  }
#endif
  for (; s < last; ++s) {
    const Real dx = xi - gx[s], dy = yi - gy[s], dz = zi - gz[s];
    const Real d2 = dx * dx + dy * dy + dz * dz;
    const Index j = gorder[s];
    index[count] = j;
    if (d2s) d2s[count] = d2;
    count += static_cast<std::size_t>((d2 < radius2) & (j != i));
  }
  return count;
}

#if defined(__AVX2__)
// Left-packing permutations for an 8-lane mask: the lanes whose bit is set, in ascending
// order, moved to the front.
struct alignas(32) LeftPack8 : std::array<std::int32_t, 8> {};
constexpr std::array<LeftPack8, 256> make_left_pack8() {
  std::array<LeftPack8, 256> table{};
  for (int m = 0; m < 256; ++m) {
    int out = 0;
    for (int lane = 0; lane < 8; ++lane)
      if (m & (1 << lane)) table[m][out++] = lane;
  }
  return table;
}
alignas(32) constexpr std::array<LeftPack8, 256> kLeftPack8 = make_left_pack8();
#endif

// Candidate scan of slots [s, last) in floats, eight at a time: the positions are taken
// relative to the grid's origin and rounded to floats, and j is kept when j != i and its
// float distance is below `reach2` (candidate_reach2: the radius widened by a bound on the
// rounding, so every pair the exact test keeps is kept). Same output as scan_exact's.
std::size_t scan_candidates(const float* fx, const float* fy, const float* fz, const Index* gorder, int s, int last,
                            Index i, float xi, float yi, float zi, float reach2, Index* index, std::size_t count) {
#if defined(__AVX2__)
  const __m256 vx = _mm256_set1_ps(xi), vy = _mm256_set1_ps(yi), vz = _mm256_set1_ps(zi);
  const __m256 vr2 = _mm256_set1_ps(reach2);
  const __m256i vi = _mm256_set1_epi32(i);
  for (; s < last; s += 8) {
    const __m256 dx = _mm256_sub_ps(vx, _mm256_loadu_ps(fx + s));
    const __m256 dy = _mm256_sub_ps(vy, _mm256_loadu_ps(fy + s));
    const __m256 dz = _mm256_sub_ps(vz, _mm256_loadu_ps(fz + s));
    const __m256 d2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)), _mm256_mul_ps(dz, dz));
    const __m256i j8 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(gorder + s));
    const int self = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(j8, vi)));
    const int inside = last - s >= 8 ? 0xFF : (1 << (last - s)) - 1;
    const int mask = _mm256_movemask_ps(_mm256_cmp_ps(d2, vr2, _CMP_LT_OQ)) & ~self & inside;
    const __m256i pack = _mm256_load_si256(reinterpret_cast<const __m256i*>(kLeftPack8[mask].data()));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(index + count), _mm256_permutevar8x32_epi32(j8, pack));
    count += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(mask)));
  }
#endif
  for (; s < last; ++s) {
    const float dx = xi - fx[s], dy = yi - fy[s], dz = zi - fz[s];
    const float d2 = dx * dx + dy * dy + dz * dz;
    const Index j = gorder[s];
    index[count] = j;
    count += static_cast<std::size_t>((d2 < reach2) & (j != i));
  }
  return count;
}

// Coordinates, relative to the grid's origin, beyond which the candidate scan of a particle
// falls back to the exact one (a float could not hold them, or their rounding would widen
// its rows to whole cells).
constexpr double kFloatScanLimit = 1e6;

// The float threshold for particle i's candidates, whose coordinates relative to the grid's
// origin are at most `extent` in magnitude: every j within `radius` (in double) passes.
// Rounding a coordinate to float moves it by at most 2^-24 of its magnitude (at most extent
// for i, extent + radius for such a j), and the difference's own rounding adds 2^-24 of it
// (below radius): each axis's difference is off by at most e = 2^-24 (2 extent + 3 radius),
// the distance by sqrt(3) e, and the squares and sums round by a few 2^-24 more. The
// threshold allows twice that and 1e-6 relative: a few more candidates at most.
float candidate_reach2(double extent, double radius) {
  const double e = 0x1p-24 * (2 * extent + 3 * radius);
  const double reach = radius + 2 * std::sqrt(3.0) * e;
  return static_cast<float>(reach * reach * (1 + 1e-6));
}

// Rows that build_candidate_rows_by_halves gives entries to while a thread scans one layer
// of cells lie within the next kMaxReach layers: beyond this many bytes of them, its
// scattered stores miss the core's cache, and testing each pair from both ends is faster.
// Random lattices at the dam break's density (58 candidates a particle), 2 threads, this
// host (1 MB of L2 a core): 24,000 particles (three layers' rows about 0.7 MB) 2.4 -> 2.0 ms a
// build; 97,000 (1.7 MB) 9.7 -> 8.7-9.5; 1,000,000 (8.4 MB) 99-101 -> 103-114.
constexpr std::size_t kHalvesWindowBytes = std::size_t{2} << 20;

// Whether build_candidate_rows_by_halves suits a build of n rows from `hash`: a staging area
// of `capacity` entries holds its counts and some room for each thread, and the rows it
// writes while scanning a layer (their size guessed from the staging area's) stay within
// kHalvesWindowBytes.
bool halves_fit(const SpatialHash& hash, std::size_t capacity, Index n) {
  const std::size_t threads = static_cast<std::size_t>(std::max(1, omp_get_max_threads()));
  if (n == 0 || capacity < threads * (static_cast<std::size_t>(n) + 1024)) return false;
  const std::size_t window = static_cast<std::size_t>(hash.most_in_layers(SpatialHash::kMaxReach + 1));
  return window * (capacity / static_cast<std::size_t>(n)) * sizeof(Index) <= kHalvesWindowBytes;
}

// Inside an OpenMP parallel region (its threads share the work): the positions of the
// particles into the hash's order, as build_rows sized them, and the order itself.
void gather_in_hash_order(const SpatialHash& hash, const std::vector<Vec3>& positions, bool floats, bool doubles,
                          NeighbourList& out) {
  const std::vector<Index>& order = hash.sorted_indices();
  const Vec3 origin = hash.origin();
  const Index n = static_cast<Index>(positions.size());
#pragma omp for schedule(static)
  for (Index k = 0; k < n; ++k) {
    const Vec3& p = positions[order[k]];
    if (floats) {
      const Vec3 r = p - origin;
      out.gathered_float_[0][k] = static_cast<float>(r.x());
      out.gathered_float_[1][k] = static_cast<float>(r.y());
      out.gathered_float_[2][k] = static_cast<float>(r.z());
    }
    if (doubles) {
      out.gathered_[0][k] = p.x();
      out.gathered_[1][k] = p.y();
      out.gathered_[2][k] = p.z();
    }
    out.gathered_order_[k] = order[k];
  }
}

// Candidate rows from half the pair tests: of each pair, the particle earlier in the hash's
// order tests the later one (candidate_rows_within<true>), keeps it in its row and gives
// itself to the later one's row. A row is in the hash's order (z-major cells, then slots),
// so each is what the earlier particles gave it, in their order, then what it found: each
// thread takes a run of slots in order, counts what it gives every row, and from the
// counts summed by thread each thread knows where its entries of a row go. The same rows
// at any thread count. They hold the rows of a full scan that are within the radius
// (exactly; candidate_reach2 bounds the rounding whichever end tests the pair), and of the
// few pairs just beyond it, those the earlier particle's test keeps. Inputs sized as
// build_rows sizes them (floats, no far particles); `staging` holds the counts
// (halves_fit) and then, in equal parts, each thread's found entries (the filtered rows'
// storage: about twice what they need), or where a thread outgrows its part, its block
// for this build. The 24k tear's rebuild at 2 threads: the scan 2.2 -> 1.4 ms, and placing
// the given entries 0.7 (the full scan's rows were copied into place in 0.2-0.25): about
// 2.6 -> 2.4 ms in all.
void build_candidate_rows_by_halves(const SpatialHash& hash, const std::vector<Vec3>& positions, Real radius,
                                    NeighbourList& out, std::vector<Index>& staging) {
  const Index n = static_cast<Index>(positions.size());
  const Vec3 origin = hash.origin();
  const float* fx = out.gathered_float_[0].data();
  const float* fy = out.gathered_float_[1].data();
  const float* fz = out.gathered_float_[2].data();
  const Index* gorder = out.gathered_order_.data();
  const int max_threads = std::max(1, omp_get_max_threads());
  const std::size_t counts = static_cast<std::size_t>(max_threads) * n;
  staging.resize(staging.capacity());  // (no allocation)
  Index* given = staging.data();
  const std::size_t part = (staging.size() - counts) / max_threads;
  if (out.blocks_.size() < static_cast<std::size_t>(max_threads)) out.blocks_.resize(max_threads);
  out.offset.resize(static_cast<std::size_t>(n) + 1);
  out.offset[0] = 0;
  out.row_end.clear();
  out.distance.clear();
  std::uint32_t* offset = out.offset.data();
  // given_by(u, i): thread u's count of row i's entries, then where its next one goes.
  const auto given_by = [given, n](int u, Index i) -> std::uint32_t& {
    return reinterpret_cast<std::uint32_t*>(given)[static_cast<std::size_t>(u) * n + i];
  };
  // blocks_[t].base: the entries of the rows of thread t's particles, then of those before them.
  NeighbourList::Block* blocks = out.blocks_.data();
  bool too_many = false;
#pragma omp parallel
  {
    gather_in_hash_order(hash, positions, true, false, out);
    const int threads = omp_get_num_threads(), t = omp_get_thread_num();
    const Index first = static_cast<Index>(static_cast<std::int64_t>(n) * t / threads);
    const Index last = static_cast<Index>(static_cast<std::int64_t>(n) * (t + 1) / threads);
    std::uint32_t* mine = &given_by(t, 0);  // (this thread's counts: n of them)
    std::fill_n(mine, n, 0u);
    // What this thread found, particle by particle in slot order: the count, then the entries.
    NeighbourList::Block& block = blocks[t];
    Index* found = staging.data() + counts + part * t;
    std::size_t room = part, used = 0;
#pragma omp barrier
    SpatialHash::CandidateRows rows;
    for (Index k = first; k < last; ++k) {
      const Index i = gorder[k];
      int slots = 0;
      const int row_count = hash.candidate_rows_within<true>(positions[i], radius, rows, &slots, k);
      const std::size_t need = used + 1 + static_cast<std::size_t>(slots) + kPad;
      if (need > room) {  // outgrown its part of the staging area (or its block): to the block
        // (Sized to what is needed: the vector's capacity grows geometrically, but only the
        // entries resize sets are touched, and so resident.)
        const bool from_staging = found != block.index.data();
        block.index.resize(need + 4096);
        if (from_staging) std::copy_n(found, used, block.index.begin());
        found = block.index.data();
        room = block.index.size();
      }
      Index* entries = found + used + 1;
      const Vec3 r = positions[i] - origin;
      const float reach2 = candidate_reach2(r.cwiseAbs().maxCoeff(), radius);
      const float xi = static_cast<float>(r.x()), yi = static_cast<float>(r.y()), zi = static_cast<float>(r.z());
      std::size_t count = 0;
      for (int q = 0; q < row_count; ++q)
        count = scan_candidates(fx, fy, fz, gorder, rows[q][0], rows[q][1], i, xi, yi, zi, reach2, entries, count);
      found[used] = static_cast<Index>(count);
      for (std::size_t e = 0; e < count; ++e) ++mine[entries[e]];
      offset[i + 1] = static_cast<std::uint32_t>(count);  // (for now)
      used += 1 + count;
    }
#pragma omp barrier
    // Row sizes, summed over this thread's particles (by index); then, from each thread's
    // start, each row's end and where each thread's entries of it begin.
    // (Any split of the rows would do; the slots' is at hand.)
    std::uint64_t sum = 0;
    for (Index i = first; i < last; ++i) {
      sum += offset[i + 1];
      for (int u = 0; u < threads; ++u) sum += given_by(u, i);
    }
    block.base = sum;
#pragma omp barrier
#pragma omp single
    {
      std::uint64_t total = 0;
      for (int u = 0; u < threads; ++u) {
        const std::uint64_t rows = blocks[u].base;
        blocks[u].base = total;
        total += rows;
      }
      if (total > std::numeric_limits<std::uint32_t>::max()) {
        too_many = true;
      } else {
        if (total > out.index.capacity()) out.index.reserve(total + total / 8);  // (as concatenate_blocks)
        out.index.resize(total);
      }
    }  // (implicit barrier)
    if (!too_many) {
      std::uint32_t at = static_cast<std::uint32_t>(block.base);
      for (Index i = first; i < last; ++i) {
        const std::uint32_t own = offset[i + 1];
        for (int u = 0; u < threads; ++u) {
          std::uint32_t& g = given_by(u, i);
          const std::uint32_t c = g;
          g = at;
          at += c;
        }
        at += own;
        offset[i + 1] = at;
      }
    }
#pragma omp barrier
    if (!too_many) {
      Index* index = out.index.data();
      std::size_t at = 0;
      for (Index k = first; k < last; ++k) {
        const Index i = gorder[k];
        const std::uint32_t count = static_cast<std::uint32_t>(found[at]);
        const Index* entries = found + at + 1;
        std::copy_n(entries, count, index + (offset[i + 1] - count));
        for (std::uint32_t e = 0; e < count; ++e) index[mine[entries[e]]++] = i;
        at += 1 + count;
      }
    }
  }
  // The blocks keep nothing between builds.
  for (NeighbourList::Block& b : out.blocks_)
    if (b.index.capacity() > 0) std::vector<Index>().swap(b.index);
  if (too_many) throw std::length_error("build_neighbour_list: more than 2^32 neighbour entries");
}

// build_neighbour_list and build_candidate_list (Scan says which).
void build_rows(const SpatialHash& hash, const std::vector<Vec3>& positions, Real radius, NeighbourList& out,
                Scan scan, std::vector<Index>* staging) {
  const std::vector<Index>& order = hash.sorted_indices();
  if (order.size() != positions.size())
    throw std::invalid_argument("build_neighbour_list: the hash was built from another particle set");
  // Half the cell slack is accepted over cell_size, so a radius computed along another path
  // (and an ulp larger) is not refused; the lists stay exact (see kCellSlack).
  if (!(radius <= SpatialHash::kMaxReach * hash.cell_size() * (1 + 0.5 * kCellSlack)))
    throw std::invalid_argument("build_neighbour_list: radius larger than twice the hash cell size (or NaN)");
  const Index n = static_cast<Index>(positions.size());
  const Real radius2 = radius * radius;
  const bool distances = scan == Scan::kExactWithDistances;
  const bool floats = scan == Scan::kCandidates;
  const Vec3 origin = hash.origin();

  // Positions gathered into hash order once, one array per coordinate, so that the
  // candidates of a row of cells are contiguous in memory and their distances vectorise:
  // in double for an exact scan; relative to the grid's origin in floats for a candidate
  // scan (which falls back to the exact scan, and so also gathers doubles, only for a
  // particle far outside the grid: kFloatScanLimit).
  // (References, not a structured binding: clang 14 cannot capture those in OpenMP regions.)
  std::vector<Real>& gx = out.gathered_[0];
  std::vector<Real>& gy = out.gathered_[1];
  std::vector<Real>& gz = out.gathered_[2];
  std::vector<float>& fx = out.gathered_float_[0];
  std::vector<float>& fy = out.gathered_float_[1];
  std::vector<float>& fz = out.gathered_float_[2];
  // kPad entries past the end, so that a row's last, partial group loads in bounds (its
  // lanes past the row are masked off).
  bool far_particles = false;  // (a candidate build's particles beyond kFloatScanLimit)
  if (floats) {
#pragma omp parallel for schedule(static) reduction(|| : far_particles) if (n > 4096)
    for (Index i = 0; i < n; ++i)
      far_particles = far_particles || !((positions[i] - origin).cwiseAbs().maxCoeff() < kFloatScanLimit);
    fx.resize(n + kPad, 0);
    fy.resize(n + kPad, 0);
    fz.resize(n + kPad, 0);
  }
  const bool doubles = !floats || far_particles;
  if (doubles) {
    gx.resize(n + kPad, 0);
    gy.resize(n + kPad, 0);
    gz.resize(n + kPad, 0);
  }
  std::vector<Index>& gorder = out.gathered_order_;
  gorder.resize(n + kPad, -1);
  // Candidates in floats test each pair once where the staging area holds the counts and
  // some room. The exact scans, and a candidate scan with far particles or without such a
  // staging area (the first build: counts and entries in blocks of their own raised its
  // peak resident memory by 25 bytes a particle), test each pair from both ends (below).
  if (floats && !far_particles && staging && halves_fit(hash, staging->capacity(), n)) {
    build_candidate_rows_by_halves(hash, positions, radius, out, *staging);
    return;
  }
  out.offset.resize(static_cast<std::size_t>(n) + 1);
  out.offset[0] = 0;
  out.row_end.clear();  // compressed rows
  bool too_many = false;
  constexpr Index kChunk = kBuildChunk;
  const Index chunks = (n + kChunk - 1) / kChunk;
  if (out.blocks_.size() < static_cast<std::size_t>(chunks)) out.blocks_.resize(chunks);
  // With a staging area, each chunk writes its rows straight into a part of `staging` (its
  // whole capacity; first come, first placed) sized from the chunk's rows at the last build
  // with some slack; a chunk that outgrows its part, or finds no room, moves to a block of
  // its own for this build. The blocks then hold nothing between builds; the rows reach
  // `index` in chunk order all the same.
  const bool staged = staging != nullptr && !distances;
  std::atomic<std::size_t> staging_used{0};
  if (staged) staging->resize(staging->capacity());  // (no allocation)

#pragma omp parallel
  {
    gather_in_hash_order(hash, positions, floats, doubles, out);

    // Rows of the particles of one chunk [begin, end) (in index order) go to the chunk's own
    // buffer (its part of the staging area, or its block); chunks are handed out dynamically
    // (balance) and concatenated in chunk order. offset[i + 1] first holds the row's end
    // within its chunk's buffer.
#pragma omp for schedule(dynamic)
    for (Index chunk = 0; chunk < chunks; ++chunk) {
      NeighbourList::Block& block = out.blocks_[chunk];
      Index* stage = nullptr;  // this chunk's part of the staging area, `room` entries; else its block
      std::size_t room = 0;
      block.staged = NeighbourList::Block::kNotStaged;
      if (staged) {
        const std::size_t want = chunk_request(block.used);  // block.used: the last build's
        const std::size_t at = staging_used.fetch_add(want);
        if (at + want <= staging->size()) stage = staging->data() + at, room = want, block.staged = at;
      }
      const Index begin = chunk * kChunk, end = std::min<Index>(n, begin + kChunk);
      std::size_t used = 0;
      SpatialHash::CandidateRows rows;
      for (Index i = begin; i < end; ++i) {
        int slots = 0;
        const int row_count = hash.candidate_rows_within(positions[i], radius, rows, &slots);
        const std::size_t candidates = static_cast<std::size_t>(slots);
        if (stage && used + candidates + 8 > room) {  // + 8: the packs' slack. Outgrown: to the block
          block.index.resize(std::max<std::size_t>(2 * used, used + candidates + 1024));
          std::copy_n(stage, used, block.index.begin());
          stage = nullptr;
          block.staged = NeighbourList::Block::kNotStaged;
        }
        if (!stage && block.index.size() < used + candidates + 8) {
          const std::size_t grown = std::max<std::size_t>(2 * block.index.size(), used + candidates + 1024);
          block.index.resize(grown);
          if (distances) block.distance.resize(grown);
        }
        Index* index = (stage ? stage : block.index.data()) + used;
        Real* d2s = distances ? block.distance.data() + used : nullptr;
        std::size_t count = 0;
        const Vec3 r = positions[i] - origin;
        const double extent = r.cwiseAbs().maxCoeff();
        if (floats && extent < kFloatScanLimit) {
          const float reach2 = candidate_reach2(extent, radius);
          const float xi = static_cast<float>(r.x()), yi = static_cast<float>(r.y()), zi = static_cast<float>(r.z());
          for (int k = 0; k < row_count; ++k)
            count = scan_candidates(fx.data(), fy.data(), fz.data(), gorder.data(), rows[k][0], rows[k][1], i, xi, yi,
                                    zi, reach2, index, count);
        } else {
          const Real xi = positions[i].x(), yi = positions[i].y(), zi = positions[i].z();
          for (int k = 0; k < row_count; ++k)
            count = scan_exact(gx.data(), gy.data(), gz.data(), gorder.data(), rows[k][0], rows[k][1], i, xi, yi, zi,
                               radius2, index, d2s, count);
        }
        if (distances) {
          // Correctly rounded square roots, vectorised by Eigen (std::sqrt's errno keeps GCC scalar).
          Eigen::Map<Eigen::ArrayXd> root(d2s, static_cast<Eigen::Index>(count));
          root = root.sqrt();
        }
        used += count;
        out.offset[i + 1] = static_cast<std::uint32_t>(used);
      }
      block.used = used;
    }  // (implicit barrier)
    concatenate_blocks(out, n, kChunk, distances, staged ? staging->data() : nullptr, too_many);
    // Staged, the blocks keep nothing between builds (one that overflowed, or one left by an
    // earlier build without staging).
#pragma omp for schedule(static)
    for (Index chunk = 0; chunk < static_cast<Index>(out.blocks_.size()); ++chunk)
      if (staged && out.blocks_[chunk].index.capacity() > 0) std::vector<Index>().swap(out.blocks_[chunk].index);
  }
  // The doubles a candidate build gathered for far particles are not kept.
  if (floats)
    for (auto& g : out.gathered_) std::vector<Real>().swap(g);
  if (too_many) throw std::length_error("build_neighbour_list: more than 2^32 neighbour entries");
}
}  // namespace

void build_neighbour_list(const SpatialHash& hash, const std::vector<Vec3>& positions, Real radius,
                          NeighbourList& out, bool distances, std::vector<Index>* staging) {
  build_rows(hash, positions, radius, out, distances ? Scan::kExactWithDistances : Scan::kExact, staging);
}

void build_candidate_list(const SpatialHash& hash, const std::vector<Vec3>& positions, Real radius,
                          NeighbourList& out, std::vector<Index>* staging) {
  build_rows(hash, positions, radius, out, Scan::kCandidates, staging);
}

std::size_t NeighbourList::entries() const {
  if (row_end.empty()) return offset.empty() ? 0 : offset.back();
  std::size_t total = 0;
  for (std::size_t i = 0; i < row_end.size(); ++i) total += row_end[i] - offset[i];
  return total;
}

void NeighbourList::add_memory_usage(const std::string& prefix, MemoryUsage& out) const {
  out.add(prefix + ".offset", offset);
  out.add(prefix + ".row_end", row_end);
  out.add(prefix + ".index", index);
  out.add(prefix + ".distance", distance);
  std::size_t blocks = MemoryUsage::held(blocks_);
  for (const Block& b : blocks_) blocks += MemoryUsage::held(b.index) + MemoryUsage::held(b.distance);
  out.add(prefix + ".build_blocks", blocks);
  std::size_t scratch = MemoryUsage::held(packed_);
  for (const auto& g : gathered_) scratch += MemoryUsage::held(g);
  for (const auto& g : gathered_float_) scratch += MemoryUsage::held(g);
  scratch += MemoryUsage::held(gathered_order_);
  out.add(prefix + ".build_scratch", scratch);
}

void prepare_filtered_rows(const NeighbourList& candidates, Index n, NeighbourList& out) {
  if (candidates.offset.size() != static_cast<std::size_t>(n) + 1 || !candidates.row_end.empty() ||
      candidates.index.size() != candidates.offset.back())
    throw std::invalid_argument("filter_neighbour_list: the candidates are for another particle set");
  out.offset.resize(static_cast<std::size_t>(n) + 1);
  out.offset[n] = candidates.offset[n];
  out.row_end.resize(n);
  // (resize keeps the capacity.) The next rebuild stages its rows here: this allocates only
  // when the candidates outgrow what that asks for (staging_request), and then leaves an
  // eighth more. Holding just the candidates would not do: rows grown by a few percent
  // would then send the last chunks of every rebuild to blocks of their own.
  const std::size_t request = staging_request(candidates.index.size(), n);
  if (out.index.capacity() < request) out.index.reserve(request + candidates.index.size() / 8);
  out.index.resize(candidates.index.size());
  std::vector<Real>().swap(out.distance);  // filtered rows keep no distances (filter_row)
}

void filter_neighbour_list(const NeighbourList& candidates, const std::vector<Vec3>& positions, Real radius,
                           NeighbourList& out) {
  const Index n = static_cast<Index>(positions.size());
  prepare_filtered_rows(candidates, n, out);
  const Real radius2 = radius * radius;
  // Positions padded to 4 doubles, the vector's data 32-byte aligned (std::vector<double>
  // storage is 16-byte aligned: 4 spare doubles let the start move up to the next 32 bytes).
  out.packed_.resize(4 * static_cast<std::size_t>(n) + 4);
  Real* packed = out.packed_.data();
  packed += (4 - (reinterpret_cast<std::uintptr_t>(packed) / sizeof(Real)) % 4) % 4;
#pragma omp parallel
  {
#pragma omp for schedule(static)
    for (Index j = 0; j < n; ++j) {
      const Vec3& x = positions[j];
      packed[4 * j] = x.x(), packed[4 * j + 1] = x.y(), packed[4 * j + 2] = x.z(), packed[4 * j + 3] = 0;
    }
    neighbour_filter::for_each_row(true, candidates, packed, radius2, n, out, nullptr, [](Index) {});
  }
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
  // Serial: the System measures the displacements in its leapfrog's threads instead (the
  // parts' form below) and calls this only when something touched the particles since.
  return verdict(displacements(positions, 0, static_cast<Index>(positions.size())), positions.size(), &positions);
}

namespace {
// A lag of the hash beyond this many candidate radii asks for a rebuild even where no
// neighbourhood changed: the hash's users (the tearing queries) widen their boxes by it.
constexpr double kMaxLag = 2;
}  // namespace

bool SkinNeighbourLists::verdict(const Displacements& all, std::size_t particles,
                                 const std::vector<Vec3>* positions) const {
  kept_by_local_test_ = false;
  if (!built_ || particles != built_at_.size() || all.nan) return true;
  const Real largest = std::sqrt(all.first);
  if (!(largest < kMaxLag * candidate_radius())) return true;
  const Real skin = skin_ * (1 - kSkinSlack);
  const Real largest_two = largest + std::sqrt(all.second);
  const Real box_diagonal = all.lo.x() <= all.hi.x() ? (all.hi - all.lo).norm() : 0;
  bool rebuild = !(std::min(largest_two, box_diagonal) < skin);
  if (rebuild && positions && skin_ > 0) {
    rebuild = !local_.holds(built_at_, *positions, radius_, candidate_radius());
    kept_by_local_test_ = !rebuild;
  }
  if (!rebuild) lag_ = largest;
  return rebuild;
}

void SkinNeighbourLists::rebuild(const SpatialHash& hash, const std::vector<Vec3>& positions,
                                 std::vector<Index>* staging) {
  // The filter measures every candidate again: the candidates keep no distances, and may
  // hold a few pairs just beyond the candidate radius (build_candidate_list), which the
  // filter drops (see the class comment).
  build_candidate_list(hash, positions, candidate_radius(), candidates_, staging);
  built_at_ = positions;
  built_ = true;
  local_.prepare(built_at_, candidate_radius());
  lag_ = 0;
  ++rebuilds_;
}

void SkinNeighbourLists::add_memory_usage(const std::string& prefix, MemoryUsage& out) const {
  candidates_.add_memory_usage(prefix + ".candidates", out);
  out.add(prefix + ".built_at", built_at_);
  out.add(prefix + ".local_test", local_.held_bytes());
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
