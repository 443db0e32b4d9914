// Uniform grid over the domain, rebuilt every step by a counting sort of particle indices
// into cells. Particles outside the grid are clamped into its border cells; clamping never
// separates two cells that were adjacent, so neighbour queries stay exact for them too.
// Cells are internally 1e-8 (relatively) wider than cell_size, so that rounding in the cell
// coordinates can never put two particles closer than cell_size two cells apart; a point
// exactly on lo + k * cell_size therefore falls in cell k - 1.
// A NaN coordinate is put into cell 0 on that axis (it never indexes out of bounds); such a
// particle is nobody's neighbour, since every distance to it is NaN.
//
// Deterministic order: cells are visited z-major (z, then y, then x, each ascending) and
// particles within a cell in ascending index order (the counting sort is stable).
#pragma once

#include <algorithm>
#include <array>
#include <cstdlib>
#include <limits>
#include <vector>
#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include "common/local_skin_test.h"
#include "common/memory_usage.h"
#include "common/types.h"

namespace sph {

class SpatialHash {
 public:
  // Grid covering [lo, hi] (scene units) with cubic cells of side `cell_size` (>= the query
  // radius). At least one cell per axis; hi == lo on an axis gives one cell there.
  // Throws std::invalid_argument for a non-finite box, hi < lo, cell_size <= 0, or a grid of
  // more than 2^28 cells (or 2^20 on an axis). Leaves an empty (queryable) hash until build().
  void configure(const Vec3& lo, const Vec3& hi, Real cell_size);
  // The cells configure() would lay over [lo, hi] (valid bounds; not capped).
  static double cell_count(const Vec3& lo, const Vec3& hi, Real cell_size);

  // Counting sort of all positions into cells.
  void build(const std::vector<Vec3>& positions);

  // After the caller has reordered its particles into sorted_indices() order (new particle k
  // is old particle sorted_indices()[k]), renumbers the hash to match without a rebuild:
  // cells keep their particles, and sorted_indices() becomes 0, 1, 2, ...
  void renumber_to_sorted_order();

  std::array<int, 3> cell_coords(const Vec3& p) const;  // clamped into the grid
  int cell_index(const std::array<int, 3>& c) const { return (c[2] * dims_[1] + c[1]) * dims_[0] + c[0]; }

  // Calls f(j) for every particle j in the 27 cells around p (candidates: the caller checks
  // the distance), in the deterministic order above.
  template <class F>
  void for_each_candidate(const Vec3& p, F&& f) const {
    for_each_candidate_slot(p, [&](int k) { f(sorted_[k]); });
  }

  // The same walk, but f(k) gets the slot k of each candidate in sorted_indices() (the
  // particle is sorted_indices()[k]): lets a caller read data it gathered into hash order.
  template <class F>
  void for_each_candidate_slot(const Vec3& p, F&& f) const {
    const auto c = cell_coords(p);
    const int z0 = std::max(c[2] - 1, 0), z1 = std::min(c[2] + 1, dims_[2] - 1);
    const int y0 = std::max(c[1] - 1, 0), y1 = std::min(c[1] + 1, dims_[1] - 1);
    const int x0 = std::max(c[0] - 1, 0), x1 = std::min(c[0] + 1, dims_[0] - 1);
    for (int z = z0; z <= z1; ++z)
      for (int y = y0; y <= y1; ++y) {
        // Cells x0..x1 of one row are contiguous in the sorted index array.
        const int first = cell_index({x0, y, z}), last = cell_index({x1, y, z});
        for (int k = cell_start_[first]; k < cell_start_[last + 1]; ++k) f(k);
      }
  }

  // The same walk as ranges: writes the [first, last) slot ranges of the (up to 9) rows of
  // cells around p to `rows`, in the deterministic order above, and returns their number.
  int candidate_rows(const Vec3& p, std::array<std::array<int, 2>, 9>& rows) const {
    const auto c = cell_coords(p);
    const int z0 = std::max(c[2] - 1, 0), z1 = std::min(c[2] + 1, dims_[2] - 1);
    const int y0 = std::max(c[1] - 1, 0), y1 = std::min(c[1] + 1, dims_[1] - 1);
    const int x0 = std::max(c[0] - 1, 0), x1 = std::min(c[0] + 1, dims_[0] - 1);
    int count = 0;
    for (int z = z0; z <= z1; ++z)
      for (int y = y0; y <= y1; ++y)
        rows[count++] = {cell_start_[cell_index({x0, y, z})], cell_start_[cell_index({x1, y, z}) + 1]};
    return count;
  }

  // The cells candidate_rows_within reaches on each side of p's cell: 1 where radius <= the
  // cell size, 2 where it is at most twice that (a finer grid tests fewer candidates: the
  // 5x5x5 cells of half the size hold (5/6)^3 = 58% of the 3x3x3 cells' volume).
  static constexpr int kMaxReach = 2;
  using CandidateRows = std::array<std::array<int, 2>, (2 * kMaxReach + 1) * (2 * kMaxReach + 1)>;
  int reach_for(Real radius) const { return radius <= cell_width_ ? 1 : 2; }

  // The rows of cells within reach_for(radius) of p's cell (z-major, then y; each row's cells
  // contiguous in the sorted order) as [first, last) slot ranges, less the cells that hold no
  // particle closer to p than `radius`: a row whose cells' y-z slab is that far is left out,
  // and so are its end cells where they are that far. A cell's box is its grid interval,
  // unbounded on the grid's outer faces (the clamped particles), widened for rounding in the
  // cell coordinates and the box's edges (prune_margin_). What is left out could not have
  // passed a distance test against `radius`, and the rows kept are the same slots in the same
  // order: at reach 1 the lists built from them are those of candidate_rows. About a quarter
  // of the candidates of 27 cells are left out at radius == cell_size (the corners and edges
  // of the 3x3x3 block beyond the sphere). radius at most 2 cell widths (not checked here).
  // `slots`, where given, receives the rows' lengths summed (counted as they are made: the
  // caller's sum over `rows`, vectorised, loaded them whole before their stores had reached
  // the cache, and waited: 8% of a rebuild's samples). kLaterOnly: only the slots after
  // `slot`, which must be p's own slot in the hash (a particle that the hash was built
  // with): p's own row of cells from slot + 1, and the rows after it.
  template <bool kLaterOnly = false>
  int candidate_rows_within(const Vec3& p, Real radius, CandidateRows& rows, int* slots = nullptr,
                            int slot = -1) const {
    const auto c = cell_coords(p);
    const Real radius2 = radius * radius;
    const int reach = reach_for(radius);
    // gap_of(a, d): the squared distance along axis a from p to cell k = c[a] + d - kMaxReach
    // (from above to its upper face for k < c[a], from below to its lower face for k >
    // c[a]; so a grid's outer face, which no cell beyond it has, is never measured): 0 for
    // p's own cell, growing away from it, and infinite for a cell past the grid or out of
    // reach (which therefore never passes the tests below).
    constexpr int kSpan = 2 * kMaxReach + 1;
    const auto gap_of = [&](int a, int d) {
      const int k = c[a] + d - kMaxReach;
      Real g = 0;
      if (d < kMaxReach) g = std::max<Real>(0, p[a] - (lo_[a] + (k + 1) * cell_width_ + prune_margin_[a]));
      if (d > kMaxReach) g = std::max<Real>(0, lo_[a] + k * cell_width_ - prune_margin_[a] - p[a]);
      const bool exists = k >= 0 && k < dims_[a] && std::abs(d - kMaxReach) <= reach;
      return exists ? g * g : std::numeric_limits<Real>::infinity();
    };
    std::array<std::array<Real, kSpan>, 2> gap_yz;  // axes y and z (read one value at a time)
    for (int a = 1; a < 3; ++a)
      for (int d = 0; d < kSpan; ++d) gap_yz[a - 1][d] = gap_of(a, d);
    // (Rows are z-major, then y, so the later slots are in the rows from p's own on.)
    const int z0 = kLaterOnly ? c[2] : std::max(c[2] - reach, 0), z1 = std::min(c[2] + reach, dims_[2] - 1);
    const int y0 = std::max(c[1] - reach, 0), y1 = std::min(c[1] + reach, dims_[1] - 1);
    // Along x the cells kept form one run around c[0] (its own cell has no gap): its ends
    // move in past each cell too far, counted without branches (the loops that walked them
    // in mispredicted: this function took 44% of the 16k dam break's rebuild, now 34%).
    // The four gaps along x stay in registers: stored to an array and loaded two at a time,
    // they waited for both stores to reach the cache (12% of a rebuild's samples).
    static_assert(kMaxReach == 2, "the x-ends below test the two cells on each side of c[0]");
    const Real g0 = gap_of(0, 0), g1 = gap_of(0, 1), g3 = gap_of(0, 3), g4 = gap_of(0, 4);
#if defined(__AVX2__)
    const __m256d far_x = _mm256_setr_pd(g0, g1, g3, g4);
    const __m256d reach2 = _mm256_set1_pd(radius2);
#endif
    int count = 0, total = 0;
    for (int z = z0; z <= z1; ++z)
      for (int y = kLaterOnly && z == c[2] ? c[1] : y0; y <= y1; ++y) {
        const Real yz = gap_yz[0][y - c[1] + kMaxReach] + gap_yz[1][z - c[2] + kMaxReach];
#if defined(__AVX2__)
        // Lanes 0 and 1: cells c[0] - 2 and - 1 too far; lanes 2 and 3: c[0] + 1 and + 2.
        const int too_far =
            _mm256_movemask_pd(_mm256_cmp_pd(_mm256_add_pd(_mm256_set1_pd(yz), far_x), reach2, _CMP_NLT_UQ));
        const int first = c[0] - kMaxReach + __builtin_popcount(too_far & 3);
        const int last = c[0] + kMaxReach - __builtin_popcount(too_far & 12);
#else
        const int first = c[0] - kMaxReach + !(yz + g0 < radius2) + !(yz + g1 < radius2);
        const int last = c[0] + kMaxReach - !(yz + g4 < radius2) - !(yz + g3 < radius2);
#endif
        const int row = (z * dims_[1] + y) * dims_[0];
        if (yz < radius2) {
          int begin = cell_start_[row + first];
          const int end = cell_start_[row + last + 1];
          if (kLaterOnly && z == c[2] && y == c[1]) begin = slot + 1;  // (p's own row: p's cell has no gap)
          rows[count++] = {begin, end};
          total += end - begin;
        }
      }
    if (slots) *slots = total;
    return count;
  }

  // Appends to `out` every particle in the cells that the box [lo, hi] overlaps (a superset
  // of the particles inside the box), in the deterministic order above.
  void query_aabb(const Vec3& lo, const Vec3& hi, std::vector<Index>& out) const;

  // The most particles in any `layers` consecutive z-layers of cells (all of them where the
  // grid has fewer layers).
  Index most_in_layers(int layers) const;

  const std::array<int, 3>& dims() const { return dims_; }
  Real cell_size() const { return cell_size_; }
  const Vec3& origin() const { return lo_; }
  // Particle indices ordered by cell (z-major, ascending index within a cell); its size is
  // the number of particles given to the last build().
  const std::vector<Index>& sorted_indices() const { return sorted_; }

  void add_memory_usage(const std::string& prefix, MemoryUsage& out) const;

 private:
  Vec3 lo_ = Vec3::Zero();
  Real cell_size_ = 1;
  Real inv_cell_size_ = 1;
  Real cell_width_ = 1;  // the cells' true width: cell_size * (1 + the slack)
  // candidate_rows_within's margin per axis: 1e-6 cell widths, plus a few ulps of the grid's
  // coordinates (a grid far from the origin rounds its cell edges more coarsely).
  std::array<Real, 3> prune_margin_{0, 0, 0};
  std::array<int, 3> dims_{1, 1, 1};
  std::vector<int> cell_start_;      // size cells + 1: particles of cell c are sorted_[start[c], start[c+1])
  std::vector<Index> sorted_;        // particle indices ordered by cell
  std::vector<int> particle_cell_;   // scratch: cell of each particle
};

// Neighbour lists within a radius: the neighbours of i are index[offset[i] .. end(i)), in
// the hash's deterministic order, i itself excluded. A list from build_neighbour_list is
// compressed (row i ends where row i + 1 starts: row_end is empty). A filtered list is
// written straight into the candidates' storage, chunk by chunk: each chunk of
// kFilterChunk particles starts where its candidates start and packs its rows one after
// the other from there, so there is a gap only between chunks (no copy to close them), and
// the layout does not depend on the thread count.
struct NeighbourList {
  static constexpr Index kFilterChunk = 256;
  std::vector<std::uint32_t> offset;   // n + 1 entries: row starts (and, compressed, the end)
  std::vector<std::uint32_t> row_end;  // n entries for a filtered list, else empty
  std::vector<Index> index;
  // |x_i - x_j| in scene units, same layout as index; empty where not kept (the Verlet
  // candidates and the filtered lists: their readers measure each pair from the positions).
  std::vector<Real> distance;

  // Row ends: ends()[i] is where row i stops.
  const std::uint32_t* ends() const { return row_end.empty() ? offset.data() + 1 : row_end.data(); }
  std::uint32_t end(Index i) const { return ends()[i]; }
  std::size_t count(Index i) const { return end(i) - offset[i]; }
  // Entries in all rows (for a filtered list not index.size(), which has the gaps).
  std::size_t entries() const;

  // The rows and the scratch kept between builds, under prefix + ".rows" and ".scratch".
  void add_memory_usage(const std::string& prefix, MemoryUsage& out) const;

  // Scratch reused between builds (not part of the result). build_neighbour_list: positions
  // gathered into hash order (one array per coordinate), and one buffer per chunk of
  // consecutive particles for their rows (`used` entries of it are filled; `base` is where
  // they go in `index`). filter_neighbour_list: the positions packed four doubles apart.
  struct Block {
    static constexpr std::size_t kNotStaged = ~std::size_t{0};
    std::vector<Index> index;
    std::vector<Real> distance;
    std::size_t used = 0;
    std::uint64_t base = 0;
    std::size_t staged = kNotStaged;  // where its rows are in the staging area, if there
    // (`used` stays from build to build: the next staged build sizes the chunk's part by it)
  };
  std::array<std::vector<Real>, 3> gathered_;
  std::array<std::vector<float>, 3> gathered_float_;  // build_candidate_list: relative to the grid's origin
  std::vector<Index> gathered_order_;  // the hash's order, padded like gathered_
  std::vector<Real> packed_;  // filter_neighbour_list: x, y, z, 0 of particle j at 4j (32-byte aligned)
  std::vector<Block> blocks_;
};

// One pass over the hash, parallel over particles with OpenMP: the rows of each chunk of
// consecutive particle indices are filled into the chunk's own buffer, and the buffers are
// then concatenated in index order, so the result is the same whatever the thread count. j is a
// neighbour of i when j != i and |x_i - x_j|^2 < radius^2 (strictly: coincident particles
// are neighbours, those exactly `radius` apart are not). `hash` must have been built from
// `positions`, and radius <= 2 hash.cell_size() (up to 5e-9 relative over is accepted);
// otherwise std::invalid_argument. Reuses `out`'s storage.
// With `distances` false, `out.distance` is left empty (rows of indices only); then
// `staging`, when given, is storage the caller does not need until after the build (its
// contents are overwritten; its capacity is what is used): the chunks' rows wait there
// instead of in per-chunk buffers kept from build to build. The list is the same.
void build_neighbour_list(const SpatialHash& hash, const std::vector<Vec3>& positions, Real radius,
                          NeighbourList& out, bool distances = true, std::vector<Index>* staging = nullptr);

// Candidate rows for Verlet lists: what build_neighbour_list(..., false, staging) gives,
// and possibly a few more pairs, at most 1e-6 relative plus a few float ulps of the
// coordinates beyond `radius`: the distances are tested in floats, eight at a time, against
// a radius widened by a bound on their rounding (a particle more than 1e6 from the grid's
// origin is scanned exactly). A caller that filters the rows to a smaller radius, exactly,
// finds the same rows. Where `staging` holds a count per row and thread and some room,
// each pair is tested once, by its particle earlier in the hash's order, and the staging
// area holds those counts and what each thread found; else from both ends, as the exact
// scans do (the few pairs just beyond `radius` may then differ).
void build_candidate_list(const SpatialHash& hash, const std::vector<Vec3>& positions, Real radius,
                          NeighbourList& out, std::vector<Index>* staging = nullptr);

// What a staged build of a list of n rows asks of the staging area when the last build held
// `entries` (each chunk of rows asks for its last count and some slack): a staging area of at
// least this capacity places every chunk, so the build allocates nothing while the rows grow
// by less than the slack.
std::size_t staging_request(std::size_t entries, Index n);

// The entries of `candidates` (a list over the same particles) that are closer than `radius`
// at `positions` (the same test as build_neighbour_list), without distances, each row in the
// candidates' order and in place (see NeighbourList). Parallel like
// build_neighbour_list; the result does not depend on the thread count.
// std::invalid_argument when the sizes disagree.
void filter_neighbour_list(const NeighbourList& candidates, const std::vector<Vec3>& positions, Real radius,
                           NeighbourList& out);

// Readies `out` to receive the filtered rows of `candidates` (a compressed list of n rows):
// room for every candidate, and the row tables. std::invalid_argument when `candidates` is
// not such a list.
void prepare_filtered_rows(const NeighbourList& candidates, Index n, NeighbourList& out);

// Verlet (skin) neighbour lists (Verlet 1967): at a rebuild, candidates within radius + skin
// from the hash; every step, the candidates closer than radius. A pair's distance changes by
// at most |d_i - d_j|, where d are the displacements since the rebuild, so while no two of
// them differ by the skin (needs_rebuild), every pair within radius is a candidate and the
// filtered lists hold exactly the neighbours a fresh search would find (in another order).
// The candidates come from build_candidate_list, so a few pairs just beyond radius + skin
// may be among them; such a pair comes within radius only after displacements differing by
// more than the skin, which asks for a rebuild first: the filtered lists are the same.
class SkinNeighbourLists {
 public:
  // radius: the neighbour radius; skin >= 0 (0: a rebuild every time). The hash given to
  // rebuild() needs cells of at least radius + skin (candidate_radius()).
  void configure(Real radius, Real skin);
  Real radius() const { return radius_; }
  Real skin() const { return skin_; }
  Real candidate_radius() const { return radius_ + skin_; }

  // True when the candidates may miss a neighbour at `positions`: never built, another
  // particle count, or two displacements since the rebuild that may differ by the skin or
  // more (a NaN displacement counts as too large). Two bounds on max |d_i - d_j| are taken,
  // the smaller deciding: the two largest |d| summed, and the diagonal of the box that holds
  // every d (much the smaller where the particles move together: the 16k dam break then
  // rebuilds 25 times in 300 steps instead of 39). Where both bounds reach the skin, the
  // local test (LocalSkinTest) looks for a pair that really may have come within radius,
  // cell pair by cell pair: a body stretched or torn apart mostly has none. A displacement of
  // two candidate radii (kMaxLag) also asks for a rebuild (the hash's users search within
  // lag() of its positions). The verdict does not depend on the order of the particles.
  bool needs_rebuild(const std::vector<Vec3>& positions) const;
  // The same test in parts, for a caller that visits the particles anyway: the two largest
  // squared displacements since the rebuild over particles [first, last) and their box (a
  // NaN noted), the parts merged in any order, then the verdict. With the positions, gives
  // needs_rebuild(positions) exactly when the parts cover every particle (and the
  // candidates were built for as many); without, the global bounds alone decide.
  struct Displacements {
    Real first = 0, second = 0;  // the two largest squared displacements
    Vec3 lo = Vec3::Constant(std::numeric_limits<Real>::infinity());  // their box (empty: lo > hi)
    Vec3 hi = -lo;
    bool nan = false;
    void add(const Vec3& d) {
      add_squared(d.squaredNorm());
      lo = lo.cwiseMin(d);
      hi = hi.cwiseMax(d);
    }
    void add_squared(Real d2) {
      if (d2 > second) {
        if (d2 > first) {
          second = first;
          first = d2;
        } else {
          second = d2;
        }
      } else if (d2 != d2) {
        nan = true;
      }
    }
    void merge(const Displacements& o) {
      add_squared(o.first), add_squared(o.second), nan = nan || o.nan;
      lo = lo.cwiseMin(o.lo);
      hi = hi.cwiseMax(o.hi);
    }
  };
  Displacements displacements(const std::vector<Vec3>& positions, Index first, Index last) const {
    Displacements out;
    for (Index i = first; i < last; ++i) out.add(positions[i] - built_at_[i]);
    return out;
  }
  // With `positions` (those the parts were measured at), the local test as well; without,
  // the two global bounds alone.
  bool needs_rebuild(const Displacements& all, const std::vector<Vec3>& positions) const {
    return verdict(all, positions.size(), &positions);
  }
  bool needs_rebuild(const Displacements& all, std::size_t particles) const {
    return verdict(all, particles, nullptr);
  }
  // The largest displacement since the rebuild, as the last needs_rebuild() that found no
  // rebuild needed measured it (0 after a rebuild): a hash built at the rebuild finds every
  // particle within this distance of where it held it.
  Real lag() const { return lag_; }
  // Whether the last needs_rebuild() kept the candidates only by the local test (the global
  // bounds had reached the skin: the particles have moved relative to each other).
  bool kept_by_local_test() const { return kept_by_local_test_; }
  // New candidates; `hash` must have been built from `positions`. `staging`: as for
  // build_neighbour_list (the System passes the storage of this step's filtered rows, which
  // are written after the rebuild).
  void rebuild(const SpatialHash& hash, const std::vector<Vec3>& positions, std::vector<Index>* staging = nullptr);
  // Forgets the candidates (the particle set changed): the next needs_rebuild() is true.
  void invalidate() { built_ = false; }
  // The neighbours within radius at `positions` (which needs_rebuild() must have accepted).
  void neighbours(const std::vector<Vec3>& positions, NeighbourList& out) const;

  const NeighbourList& candidates() const { return candidates_; }
  long rebuilds() const { return rebuilds_; }
  // Checkpoints: the positions of the last rebuild (empty when there are no candidates).
  // restore() rebuilds from them the very candidates that rebuild made (`hash` built from
  // `built_at`), so a resumed run filters the same rows in the same order.
  const std::vector<Vec3>& built_at() const { return built_ ? built_at_ : kNoPositions; }
  void restore(const SpatialHash& hash, const std::vector<Vec3>& built_at, long rebuilds);

  void add_memory_usage(const std::string& prefix, MemoryUsage& out) const;

 private:
  Real radius_ = 0, skin_ = 0;
  bool built_ = false;
  long rebuilds_ = 0;
  NeighbourList candidates_;
  std::vector<Vec3> built_at_;  // positions at the last rebuild
  mutable Real lag_ = 0;
  mutable bool kept_by_local_test_ = false;
  LocalSkinTest local_;  // (bins built_at_ at each rebuild)
  bool verdict(const Displacements& all, std::size_t particles, const std::vector<Vec3>* positions) const;
  static inline const std::vector<Vec3> kNoPositions{};
};

}  // namespace sph
