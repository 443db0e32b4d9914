// Spatial hash and neighbour lists against a brute-force O(n^2) search.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <tuple>
#include <vector>

#include "common/neighbour_filter.h"
#include "common/spatial_hash.h"

namespace sph {
namespace {

// The documented order of neighbours: by cell (z-major linear index), then by index.
std::vector<std::vector<Index>> brute_force(const SpatialHash& hash, const std::vector<Vec3>& x, Real radius) {
  const Index n = static_cast<Index>(x.size());
  std::vector<std::vector<Index>> result(n);
  for (Index i = 0; i < n; ++i) {
    for (Index j = 0; j < n; ++j)
      if (j != i && (x[i] - x[j]).squaredNorm() < radius * radius) result[i].push_back(j);
    std::sort(result[i].begin(), result[i].end(), [&](Index a, Index b) {
      return std::make_tuple(hash.cell_index(hash.cell_coords(x[a])), a) <
             std::make_tuple(hash.cell_index(hash.cell_coords(x[b])), b);
    });
  }
  return result;
}

// Builds the hash and the list and checks them against brute force: same sets, the
// documented order, and distances equal to |x_i - x_j| exactly.
void expect_matches_brute_force(const Vec3& lo, const Vec3& hi, Real cell, Real radius,
                                const std::vector<Vec3>& x) {
  SpatialHash hash;
  hash.configure(lo, hi, cell);
  hash.build(x);
  NeighbourList list;
  build_neighbour_list(hash, x, radius, list);
  const auto expected = brute_force(hash, x, radius);
  ASSERT_EQ(list.offset.size(), x.size() + 1);
  ASSERT_EQ(list.index.size(), list.offset.back());
  ASSERT_EQ(list.distance.size(), list.index.size());
  std::size_t total = 0;
  for (Index i = 0; i < static_cast<Index>(x.size()); ++i) {
    const std::vector<Index> got(list.index.begin() + list.offset[i], list.index.begin() + list.offset[i + 1]);
    ASSERT_EQ(got, expected[i]) << "particle " << i;
    for (std::uint32_t k = list.offset[i]; k < list.offset[i + 1]; ++k)
      EXPECT_EQ(list.distance[k], (x[i] - x[list.index[k]]).norm());
    total += got.size();
  }
  EXPECT_GT(total, 0u);  // every scene here has pairs
}

std::vector<Vec3> random_points(std::size_t n, const Vec3& lo, const Vec3& hi, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::vector<Vec3> x(n);
  for (auto& p : x)
    for (int a = 0; a < 3; ++a) p[a] = std::uniform_real_distribution<Real>(lo[a], hi[a])(rng);
  return x;
}

TEST(SpatialHash, DimsAndCellCoordsByHand) {
  SpatialHash hash;
  hash.configure(Vec3(0, 0, 0), Vec3(1, 0.5, 0.3), 0.25);
  EXPECT_EQ(hash.dims(), (std::array<int, 3>{4, 2, 2}));  // 0.3 / 0.25 rounds up to 2
  EXPECT_EQ(hash.cell_coords(Vec3(0, 0, 0)), (std::array<int, 3>{0, 0, 0}));
  // Cells are 1e-8 wider than asked: a point on a nominal border stays in the lower cell.
  EXPECT_EQ(hash.cell_coords(Vec3(0.25, 0.25, 0.25)), (std::array<int, 3>{0, 0, 0}));
  EXPECT_EQ(hash.cell_coords(Vec3(0.2500001, 0.2500001, 0.25)), (std::array<int, 3>{1, 1, 0}));
  EXPECT_EQ(hash.cell_coords(Vec3(0.74, 0.1, 0.26)), (std::array<int, 3>{2, 0, 1}));
  EXPECT_EQ(hash.cell_coords(Vec3(1, 0.5, 0.5)), (std::array<int, 3>{3, 1, 1}));      // hi: last cell
  EXPECT_EQ(hash.cell_coords(Vec3(-5, 7, 1e300)), (std::array<int, 3>{0, 1, 1}));    // clamped
  const Real inf = std::numeric_limits<Real>::infinity(), nan = std::numeric_limits<Real>::quiet_NaN();
  EXPECT_EQ(hash.cell_coords(Vec3(-inf, inf, nan)), (std::array<int, 3>{0, 1, 0}));  // NaN: cell 0
  EXPECT_EQ(hash.cell_index({3, 1, 1}), 15);                                          // z-major
  EXPECT_EQ(hash.cell_index({1, 0, 1}), 9);
  hash.configure(Vec3(1, 1, 1), Vec3(1, 1, 1), 0.5);  // a point domain: one cell
  EXPECT_EQ(hash.dims(), (std::array<int, 3>{1, 1, 1}));
}

TEST(SpatialHash, ConfigureRejectsBadGrids) {
  SpatialHash hash;
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  EXPECT_THROW(hash.configure(Vec3::Zero(), Vec3::Ones(), 0), std::invalid_argument);
  EXPECT_THROW(hash.configure(Vec3::Zero(), Vec3::Ones(), -1), std::invalid_argument);
  EXPECT_THROW(hash.configure(Vec3::Zero(), Vec3::Ones(), nan), std::invalid_argument);
  EXPECT_THROW(hash.configure(Vec3::Zero(), Vec3(1, nan, 1), 0.1), std::invalid_argument);
  EXPECT_THROW(hash.configure(Vec3::Zero(), Vec3(1, -1, 1), 0.1), std::invalid_argument);
  EXPECT_THROW(hash.configure(Vec3::Zero(), Vec3::Ones(), 1e-4), std::invalid_argument);  // 1e12 cells
}

TEST(SpatialHash, CellsHoldAscendingIndicesInZMajorOrder) {
  const Vec3 lo(0, 0, 0), hi(1, 1, 1);
  const auto x = random_points(3000, Vec3::Constant(-0.2), Vec3::Constant(1.2), 1);
  SpatialHash hash;
  hash.configure(lo, hi, 0.125);
  hash.build(x);
  const auto& order = hash.sorted_indices();
  ASSERT_EQ(order.size(), x.size());
  std::vector<Index> seen(order);
  std::sort(seen.begin(), seen.end());
  for (Index i = 0; i < static_cast<Index>(x.size()); ++i) ASSERT_EQ(seen[i], i);  // a permutation
  for (std::size_t k = 1; k < order.size(); ++k) {
    const auto key = [&](Index i) { return std::make_tuple(hash.cell_index(hash.cell_coords(x[i])), i); };
    ASSERT_LT(key(order[k - 1]), key(order[k]));
  }
  // for_each_candidate yields exactly the particles of the 27 (clamped) cells around p.
  const Vec3 p(0.3, 0.99, 0.01);
  const auto c = hash.cell_coords(p);
  std::vector<Index> got, expected;
  hash.for_each_candidate(p, [&](Index j) { got.push_back(j); });
  for (Index i : order) {
    const auto ci = hash.cell_coords(x[i]);
    bool near = true;
    for (int a = 0; a < 3; ++a) near = near && std::abs(ci[a] - c[a]) <= 1;
    if (near) expected.push_back(i);
  }
  EXPECT_EQ(got, expected);
  EXPECT_FALSE(got.empty());
}

TEST(SpatialHash, RandomSetMatchesBruteForce) {
  const Vec3 lo(0, 0, 0), hi(1, 0.6, 0.8);
  expect_matches_brute_force(lo, hi, 0.1, 0.1, random_points(2500, lo, hi, 2));
}

TEST(SpatialHash, RadiusSmallerThanCell) {
  const Vec3 lo(-1, -1, -1), hi(1, 1, 1);
  expect_matches_brute_force(lo, hi, 0.25, 0.07, random_points(3000, lo, hi, 3));
}

TEST(SpatialHash, ParticlesOnCellBordersAndCoincident) {
  // Coordinates k * cell (every cell border) and k * cell / 2, with every point twice:
  // coincident pairs are neighbours at distance 0; pairs exactly `radius` apart may or may
  // not be, as |x_i - x_j|^2 < radius^2 decides in floating point (brute force decides alike).
  const Real cell = 0.1;
  std::vector<Vec3> x;
  for (int i = 0; i <= 8; ++i)
    for (int j = 0; j <= 6; ++j)
      for (int k = 0; k <= 4; ++k) {
        const Vec3 p(i * cell / 2, j * cell / 2, k * cell);
        x.push_back(p);
        x.push_back(p);
      }
  expect_matches_brute_force(Vec3::Zero(), Vec3(0.4, 0.3, 0.4), cell, cell, x);
  SpatialHash hash;
  hash.configure(Vec3::Zero(), Vec3(0.4, 0.3, 0.4), cell);
  hash.build(x);
  NeighbourList list;
  build_neighbour_list(hash, x, cell, list);
  EXPECT_EQ(list.index[list.offset[0]], 1);  // particle 0's twin comes first (same cell, lowest index)
  EXPECT_EQ(list.distance[list.offset[0]], 0.0);
}

// Pairs along x across cell borders, `cells_apart` cells minus a few ulps apart, in a grid of
// 30 cells from lo (the y and z of each pair at a cell centre).
std::vector<Vec3> pairs_a_few_ulps_under(const Vec3& lo, Real cell, int cells_apart) {
  std::mt19937_64 rng(12);
  std::uniform_int_distribution<int> k(1, 30 - 2 * cells_apart);
  std::uniform_int_distribution<int> ulps(1, 8);
  std::vector<Vec3> x;
  for (int pair = 0; pair < 3000; ++pair) {
    Real a = lo[0] + k(rng) * cell;
    for (int u = ulps(rng); u > 0; --u) a = std::nextafter(a, pair % 2 ? 1e9 : -1e9);
    Real b = a + cells_apart * cell;
    for (int u = ulps(rng); u > 0; --u) b = std::nextafter(b, -1e9);
    const Real y = lo[1] + (pair % 30) * cell + 0.5 * cell, z = lo[2] + (pair / 30 % 30) * cell + 0.5 * cell;
    x.push_back(Vec3(a, y, z));
    x.push_back(Vec3(b, y, z));
  }
  return x;
}

TEST(SpatialHash, PairsAHairCloserThanTheCellSizeAreFound) {
  // Pairs across a border, a few ulps closer than cell size = radius: rounding in the cell
  // coordinates must not put them two cells apart (it did, for ~1% of them, without slack).
  const Real cell = 1.0 / 3.0;
  const Vec3 lo(-0.7, 0.3, 0.01);
  expect_matches_brute_force(lo, lo + Vec3::Constant(30 * cell), cell, cell, pairs_a_few_ulps_under(lo, cell, 1));
}

// Cells of half the radius (the System's grid: SpatialHash::reach_for gives 2): the 5 x 5 x 5
// cells around a particle hold every neighbour, in the documented order, inside and outside
// the grid and for pairs a few ulps closer than the radius across a border.
TEST(SpatialHash, HalfCellsReachTwoCellsAndMatchBruteForce) {
  const Vec3 lo(0, 0, 0), hi(1, 0.6, 0.8);
  expect_matches_brute_force(lo, hi, 0.05, 0.1, random_points(2500, lo, hi, 2));
  expect_matches_brute_force(lo, hi, 0.05, 0.09, random_points(2500, lo, hi, 3));  // under two cells
  auto outside = random_points(2500, Vec3::Constant(-0.15), Vec3::Constant(1.15), 4);
  expect_matches_brute_force(Vec3::Zero(), Vec3::Ones(), 0.05, 0.1, outside);
  const Real cell = 1.0 / 6.0;
  const Vec3 origin(-0.7, 0.3, 0.01);
  expect_matches_brute_force(origin, origin + Vec3::Constant(30 * cell), cell, 2 * cell,
                             pairs_a_few_ulps_under(origin, cell, 2));
}

TEST(SpatialHash, ParticlesOutsideTheDomain) {
  const Vec3 lo(0, 0, 0), hi(1, 1, 1);
  // Near outside: up to one and a half cells beyond every face, so pairs straddle the border.
  auto x = random_points(2500, Vec3::Constant(-0.15), Vec3::Constant(1.15), 4);
  // Far outside: a cluster beyond each corner, far away, with neighbours among themselves.
  for (const Vec3& centre : {Vec3(-50, -50, -50), Vec3(80, 80, 80), Vec3(1e6, -3, 0.5)}) {
    const auto cluster = random_points(60, centre - Vec3::Constant(0.1), centre + Vec3::Constant(0.1), 5);
    x.insert(x.end(), cluster.begin(), cluster.end());
  }
  expect_matches_brute_force(lo, hi, 0.1, 0.1, x);
}

// The pruned rows of candidate_rows_within: each is a sub-range of the matching row of
// candidate_rows (their lengths summed as it reports them), and together they hold every
// particle within the radius, for points inside and outside the grid. For points spread
// uniformly inside it, at radius == cell size, they leave out the corners and edges of the
// 3x3x3 block beyond the sphere: 1 - (7 + 12 pi/4 + 8 pi/6) / 27 = 23.7% of the candidates.
double pruned_fraction(const std::vector<Vec3>& x, const Vec3& lo, const Vec3& hi, Real cell) {
  SpatialHash hash;
  hash.configure(lo, hi, cell);
  hash.build(x);
  const auto& order = hash.sorted_indices();
  std::array<std::array<int, 2>, 9> all;
  SpatialHash::CandidateRows pruned;
  std::size_t all_count = 0, pruned_count = 0;
  for (Index i = 0; i < static_cast<Index>(x.size()); i += 7) {
    const int n_all = hash.candidate_rows(x[i], all);
    int slots = -1;
    const int n_pruned = hash.candidate_rows_within(x[i], cell, pruned, &slots);
    EXPECT_LE(n_pruned, n_all);
    int summed = 0;  // the slots it counted are the rows' lengths
    for (int r = 0; r < n_pruned; ++r) summed += pruned[r][1] - pruned[r][0];
    EXPECT_EQ(slots, summed);
    std::vector<Index> kept;
    for (int r = 0, a = 0; r < n_pruned; ++r) {
      while (a < n_all && all[a][1] <= pruned[r][0]) ++a;  // the row of candidate_rows that holds it
      EXPECT_LT(a, n_all);
      if (a == n_all) break;
      EXPECT_LE(all[a][0], pruned[r][0]);
      EXPECT_LE(pruned[r][1], all[a][1]);
      for (int s = pruned[r][0]; s < pruned[r][1]; ++s) kept.push_back(order[s]);
      pruned_count += pruned[r][1] - pruned[r][0];
    }
    for (int r = 0; r < n_all; ++r) {
      all_count += all[r][1] - all[r][0];
      for (int s = all[r][0]; s < all[r][1]; ++s)
        if ((x[i] - x[order[s]]).squaredNorm() < cell * cell) {
          EXPECT_NE(std::find(kept.begin(), kept.end(), order[s]), kept.end()) << i << " misses " << order[s];
        }
    }
  }
  return 1.0 - static_cast<double>(pruned_count) / all_count;
}

TEST(SpatialHash, PrunedRowsKeepEveryNeighbourAndLeaveOutAQuarter) {
  const Vec3 lo(0, 0, 0), hi(1, 1, 1);
  pruned_fraction(random_points(8000, Vec3::Constant(-0.15), Vec3::Constant(1.15), 21), lo, hi, 0.1);
  const double inside = pruned_fraction(random_points(20000, lo, hi, 22), lo, hi, 0.1);
  const double expected = 1.0 - (7 + 12 * M_PI / 4 + 8 * M_PI / 6) / 27;
  // Border cells are unbounded outwards and lose less; the 10-cell grid measures 22.2%.
  EXPECT_LT(inside, expected + 0.01);
  EXPECT_GT(inside, 0.85 * expected);
}

// Far from the origin the cell edges round more coarsely (an ulp of 1e6 is 1e-10, of the
// cell 1e-17): the pruned rows keep every neighbour there too.
TEST(SpatialHash, GridFarFromTheOriginMatchesBruteForce) {
  const Vec3 lo(1e6, -2e5, 3e4), hi = lo + Vec3(0.8, 0.6, 0.5);
  const auto x = random_points(2500, lo - Vec3::Constant(0.05), hi + Vec3::Constant(0.05), 23);
  expect_matches_brute_force(lo, hi, 0.1, 0.1, x);
}

TEST(SpatialHash, GridWithOneCell) {
  const Vec3 lo(0, 0, 0), hi(0.5, 0.5, 0.5);
  const auto x = random_points(600, Vec3::Constant(-0.2), Vec3::Constant(0.7), 6);
  SpatialHash hash;
  hash.configure(lo, hi, 1.0);
  EXPECT_EQ(hash.dims(), (std::array<int, 3>{1, 1, 1}));
  expect_matches_brute_force(lo, hi, 1.0, 0.2, x);
}

TEST(SpatialHash, EmptyParticleSet) {
  SpatialHash hash;
  hash.configure(Vec3::Zero(), Vec3::Ones(), 0.1);
  const std::vector<Vec3> none;
  hash.build(none);
  NeighbourList list;
  list.index = {7};  // stale content is replaced
  build_neighbour_list(hash, none, 0.1, list);
  EXPECT_EQ(list.offset, std::vector<std::uint32_t>{0});
  EXPECT_TRUE(list.index.empty());
  std::vector<Index> out;
  hash.query_aabb(Vec3::Zero(), Vec3::Ones(), out);
  EXPECT_TRUE(out.empty());
  int calls = 0;
  hash.for_each_candidate(Vec3::Constant(0.5), [&](Index) { ++calls; });
  EXPECT_EQ(calls, 0);
}

TEST(SpatialHash, NaNPositionsHaveNoNeighbours) {
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  const Vec3 lo(0, 0, 0), hi(1, 1, 1);
  auto x = random_points(500, lo, hi, 7);
  x[10] = Vec3(nan, 0.5, 0.5);
  x[20] = Vec3(nan, nan, nan);
  x[30] = Vec3(0.05, nan, 0.95);
  SpatialHash hash;
  hash.configure(lo, hi, 0.2);
  hash.build(x);
  EXPECT_EQ(hash.cell_coords(x[30]), (std::array<int, 3>{0, 0, 4}));
  NeighbourList list;
  build_neighbour_list(hash, x, 0.2, list);
  for (Index i : {10, 20, 30}) EXPECT_EQ(list.count(i), 0u);
  for (Index j : list.index) EXPECT_TRUE(j != 10 && j != 20 && j != 30);
  expect_matches_brute_force(lo, hi, 0.2, 0.2, x);
}

TEST(SpatialHash, SameResultWithOneAndTwoThreads) {
  const Vec3 lo(0, 0, 0), hi(1, 1, 1);
  const auto x = random_points(20000, Vec3::Constant(-0.05), Vec3::Constant(1.05), 8);
  const int saved = omp_get_max_threads();
  NeighbourList lists[2];
  std::vector<Index> orders[2];
  for (int t = 0; t < 2; ++t) {
    omp_set_num_threads(t + 1);
    SpatialHash hash;
    hash.configure(lo, hi, 0.05);
    hash.build(x);
    orders[t] = hash.sorted_indices();
    build_neighbour_list(hash, x, 0.05, lists[t]);
  }
  omp_set_num_threads(saved);
  EXPECT_EQ(orders[0], orders[1]);
  EXPECT_EQ(lists[0].offset, lists[1].offset);
  EXPECT_EQ(lists[0].index, lists[1].index);
  EXPECT_EQ(lists[0].distance, lists[1].distance);
  EXPECT_GT(lists[0].index.size(), 20000u);
}

// 20,000 random points in and just around the unit cube, and a hash of 0.05 cells built
// from them (the setting of the list tests below).
struct CubeCloud {
  std::vector<Vec3> x;
  SpatialHash hash;
  explicit CubeCloud(unsigned seed) : x(random_points(20000, Vec3::Constant(-0.05), Vec3::Constant(1.05), seed)) {
    hash.configure(Vec3::Zero(), Vec3::Ones(), 0.05);
    hash.build(x);
  }
};

// The Verlet candidates are built without distances: the same rows, at 1 and 2 threads,
// and no distance array.
TEST(SpatialHash, ListWithoutDistancesHasTheSameRows) {
  const CubeCloud cloud(27);
  const auto& x = cloud.x;
  const SpatialHash& hash = cloud.hash;
  NeighbourList with;
  build_neighbour_list(hash, x, 0.05, with);
  const int saved = omp_get_max_threads();
  for (int t = 1; t <= 2; ++t) {
    omp_set_num_threads(t);
    NeighbourList without;
    build_neighbour_list(hash, x, 0.05, without, false);
    EXPECT_EQ(without.offset, with.offset) << t << " threads";
    EXPECT_EQ(without.index, with.index) << t << " threads";
    EXPECT_TRUE(without.distance.empty());
  }
  omp_set_num_threads(saved);
  EXPECT_GT(with.index.size(), 20000u);
}

// build_candidate_list tests in floats: each of its rows holds the exact row (the same
// pairs, in the same order) and at most a few more pairs, each closer than the radius plus
// the documented bound on the rounding (1e-6 relative, and about 7e-7 of the particle's
// coordinates from the grid's origin); the same at 1 and 2 threads. Returns the extra pairs.
// With `staging` > 0, built with a staging area of that capacity (each pair tested once
// where it holds the counts, see build_candidate_list).
std::size_t expect_candidates_hold_the_exact_rows(const Vec3& lo, const Vec3& hi, Real cell, Real radius,
                                                   const std::vector<Vec3>& x, std::size_t staging = 0) {
  SpatialHash hash;
  hash.configure(lo, hi, cell);
  hash.build(x);
  NeighbourList exact;
  build_neighbour_list(hash, x, radius, exact, false);
  const int saved = omp_get_max_threads();
  std::vector<NeighbourList> lists(2);
  for (int t = 1; t <= 2; ++t) {
    omp_set_num_threads(t);
    std::vector<Index> area;
    area.reserve(staging);
    build_candidate_list(hash, x, radius, lists[t - 1], staging > 0 ? &area : nullptr);
  }
  omp_set_num_threads(saved);
  EXPECT_EQ(lists[0].offset, lists[1].offset);
  EXPECT_EQ(lists[0].index, lists[1].index);
  const NeighbourList& candidates = lists[0];
  EXPECT_TRUE(candidates.distance.empty());
  EXPECT_TRUE(candidates.row_end.empty());
  std::size_t extra = 0;
  for (Index i = 0; i < static_cast<Index>(x.size()); ++i) {
    const Real extent = (x[i] - lo).cwiseAbs().maxCoeff();
    const Real bound = radius * (1 + 1e-6) + 1e-6 * (2 * extent + 3 * radius);
    std::uint32_t e = exact.offset[i];
    for (std::uint32_t k = candidates.offset[i]; k < candidates.offset[i + 1]; ++k) {
      const Index j = candidates.index[k];
      if (e < exact.offset[i + 1] && exact.index[e] == j) {
        ++e;
        continue;
      }
      ++extra;
      EXPECT_NE(j, i);
      EXPECT_LT((x[i] - x[j]).norm(), bound) << "particle " << i << ", extra candidate " << j;
    }
    EXPECT_EQ(e, exact.offset[i + 1]) << "particle " << i << " misses exact neighbours from entry " << e;
  }
  return extra;
}

// In a random cloud the pairs within the margin are a handful among 10^5 and more (rows of
// about 8 and 60 at the two radii).
// Tested from both ends (no staging area) and from one (a staging area as the filtered rows
// give one, about twice what the counts and half the rows need).
TEST(SpatialHash, CandidateListHoldsTheExactRows) {
  const CubeCloud cloud(29);
  for (const std::size_t staging : {std::size_t{0}, 80 * cloud.x.size()}) {
    EXPECT_LT(expect_candidates_hold_the_exact_rows(Vec3::Zero(), Vec3::Ones(), 0.05, 0.05, cloud.x, staging), 20u);
    EXPECT_LT(expect_candidates_hold_the_exact_rows(Vec3::Zero(), Vec3::Ones(), 0.05, 0.1, cloud.x, staging), 100u);
  }
}

// Near and far outside the grid: beyond 1e6 from its origin a particle is scanned exactly,
// nearer its coordinates widen the margin. Coincident particles and NaN positions as in the
// exact list.
TEST(SpatialHash, CandidateListOutsideTheGrid) {
  const Vec3 lo(0, 0, 0), hi(1, 1, 1);
  auto x = random_points(2500, Vec3::Constant(-0.15), Vec3::Constant(1.15), 30);
  for (const Vec3& centre : {Vec3(-50, -50, -50), Vec3(8e3, 80, 80), Vec3(3e6, -3, 0.5)}) {
    const auto cluster = random_points(60, centre - Vec3::Constant(0.1), centre + Vec3::Constant(0.1), 31);
    x.insert(x.end(), cluster.begin(), cluster.end());
  }
  // Without the particles beyond 1e6 (and the NaN), and with a staging area, each pair is
  // tested once, from either end: clusters 50 and 8e3 away, clamped into the grid's edge cells.
  std::vector<Vec3> near(x.begin(), x.end() - 60);
  near.push_back(near[7]);
  expect_candidates_hold_the_exact_rows(lo, hi, 0.1, 0.1, near, 80 * near.size());
  x.push_back(x[7]);
  x.push_back(Vec3(std::numeric_limits<Real>::quiet_NaN(), 0.5, 0.5));
  expect_candidates_hold_the_exact_rows(lo, hi, 0.1, 0.1, x);
}

// most_in_layers: the fullest run of consecutive z-layers of cells (which decides whether a
// candidate build tests each pair from one end).
TEST(SpatialHash, MostInLayersCountsTheFullestRunOfLayers) {
  SpatialHash hash;
  hash.configure(Vec3::Zero(), Vec3::Constant(5), 1);  // 5 layers of cells
  std::vector<Vec3> x;
  const std::array<int, 5> in_layer = {3, 1, 0, 5, 0};
  for (int z = 0; z < 5; ++z)
    for (int k = 0; k < in_layer[z]; ++k) x.push_back(Vec3(0.5 + 0.7 * k, 2.5, z + 0.5));
  hash.build(x);
  EXPECT_EQ(hash.most_in_layers(1), 5);
  EXPECT_EQ(hash.most_in_layers(2), 5);
  EXPECT_EQ(hash.most_in_layers(3), 6);  // layers 1 to 3
  EXPECT_EQ(hash.most_in_layers(5), 9);
  EXPECT_EQ(hash.most_in_layers(8), 9);  // (more layers than the grid has)
}

// Tested from one end, a candidate build keeps each thread's counts and found entries in
// the staging area: the same rows where the threads' entries outgrow their parts after a
// few dozen particles (and move to blocks of their own for the build) as where it holds
// everything. A staging area too small for the counts, or none, gives the rows tested from
// both ends. (The cloud's three fullest layers of rows take about 1.6 MB with the roomy
// area's guess, under the 2 MB up to which a build tests from one end: dropping the
// entries found before an overflow fails this.)
TEST(SpatialHash, CandidateListIsTheSameWhateverItsStagingHolds) {
  const CubeCloud cloud(33);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(2);
  const std::size_t n = cloud.x.size();
  const std::size_t counts = 2 * n;  // (one per particle and thread)
  auto build = [&](std::size_t capacity) {
    std::vector<Index> staging;
    staging.reserve(capacity);
    NeighbourList list;
    build_candidate_list(cloud.hash, cloud.x, 0.1, list, capacity > 0 ? &staging : nullptr);
    EXPECT_EQ(staging.capacity(), capacity);  // (used, not grown)
    return list;
  };
  const NeighbourList roomy = build(counts + 100 * n), tight = build(counts + 2 * (1024 + 2000));
  EXPECT_EQ(tight.offset, roomy.offset);
  EXPECT_EQ(tight.index, roomy.index);
  const NeighbourList none = build(0), small = build(counts);
  EXPECT_EQ(small.offset, none.offset);
  EXPECT_EQ(small.index, none.index);
  omp_set_num_threads(saved);
  EXPECT_GT(roomy.index.size(), 20 * n);
}

// Pairs a hair inside and outside the radius (1e-7 relative), at coordinates up to 60
// from the grid's origin, where a float's rounding is about 4e-6: every pair inside is a
// candidate (a float test against the radius itself would lose some; the margin keeps them).
TEST(SpatialHash, CandidateListKeepsPairsAHairInsideTheRadius) {
  const Real radius = 3;
  const Vec3 lo(-4, 2, 100), hi = lo + Vec3::Constant(60);
  std::mt19937_64 rng(32);
  std::uniform_real_distribution<Real> u(0, 1);
  std::normal_distribution<Real> g(0, 1);
  std::vector<Vec3> x;
  for (int k = 0; k < 4000; ++k) {
    const Vec3 a = lo + Vec3(u(rng), u(rng), u(rng)) * 56 + Vec3::Constant(2);
    const Vec3 dir = Vec3(g(rng), g(rng), g(rng)).normalized();
    x.push_back(a);
    x.push_back(a + dir * radius * (k % 2 ? 1 - 1e-7 : 1 + 1e-7));
  }
  SpatialHash hash;
  hash.configure(lo, hi, radius);
  hash.build(x);
  NeighbourList exact;
  build_neighbour_list(hash, x, radius, exact, false);
  std::size_t inside = 0;
  for (Index i = 2; i < static_cast<Index>(x.size()); i += 4)  // the pairs 1e-7 inside: k odd
    inside += std::count(exact.index.begin() + exact.offset[i], exact.index.begin() + exact.offset[i + 1], i + 1);
  EXPECT_EQ(inside, 2000u);
  expect_candidates_hold_the_exact_rows(lo, hi, radius, radius, x);
}

TEST(SpatialHash, QueryAabbIsASupersetFromOverlappingCellsOnly) {
  const Vec3 lo(0, 0, 0), hi(1, 1, 1);
  const auto x = random_points(4000, Vec3::Constant(-0.3), Vec3::Constant(1.3), 9);
  SpatialHash hash;
  hash.configure(lo, hi, 0.1);
  hash.build(x);
  std::mt19937_64 rng(10);
  std::uniform_real_distribution<Real> u(-0.5, 1.5);
  for (int trial = 0; trial < 50; ++trial) {
    Vec3 a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng));
    const Vec3 box_lo = a.cwiseMin(b), box_hi = a.cwiseMax(b);
    std::vector<Index> out = {-1};  // appends, keeps what was there
    hash.query_aabb(box_lo, box_hi, out);
    ASSERT_EQ(out.front(), -1);
    out.erase(out.begin());
    const auto c0 = hash.cell_coords(box_lo), c1 = hash.cell_coords(box_hi);
    std::vector<Index> inside_cells;  // every particle of the overlapped cells, in hash order
    for (Index i : hash.sorted_indices()) {
      const auto c = hash.cell_coords(x[i]);
      bool in = true;
      for (int k = 0; k < 3; ++k) in = in && c[k] >= c0[k] && c[k] <= c1[k];
      if (in) inside_cells.push_back(i);
    }
    EXPECT_EQ(out, inside_cells);
    // Geometric check, independent of cell_coords(lo/hi): the cell of each returned particle
    // (border cells reach to infinity, as clamping makes them) touches the box.
    const Real inf = std::numeric_limits<Real>::infinity();
    for (Index i : out) {
      const auto c = hash.cell_coords(x[i]);
      for (int k = 0; k < 3; ++k) {
        const Real cell_lo = c[k] == 0 ? -inf : lo[k] + c[k] * 0.1;
        const Real cell_hi = c[k] == hash.dims()[k] - 1 ? inf : lo[k] + (c[k] + 1) * 0.1;
        // 1e-7: the cells are 1e-8 wider than 0.1 (see the header), which shifts border 10 by 1e-8
        EXPECT_TRUE(cell_lo <= box_hi[k] + 1e-7 && cell_hi >= box_lo[k] - 1e-7) << "particle " << i;
      }
    }
    std::vector<Index> sorted_out(out);
    std::sort(sorted_out.begin(), sorted_out.end());
    for (Index i = 0; i < static_cast<Index>(x.size()); ++i) {
      const bool in_box = (x[i].array() >= box_lo.array()).all() && (x[i].array() <= box_hi.array()).all();
      if (in_box) {
        EXPECT_TRUE(std::binary_search(sorted_out.begin(), sorted_out.end(), i));
      }
    }
  }
  std::vector<Index> out;
  hash.query_aabb(Vec3(0.5, 0.5, 0.5), Vec3(0.4, 0.6, 0.6), out);  // lo > hi: empty box
  EXPECT_TRUE(out.empty());
}

TEST(SpatialHash, NeighbourListRejectsMismatchedInput) {
  const auto x = random_points(100, Vec3::Zero(), Vec3::Ones(), 11);
  SpatialHash hash;
  hash.configure(Vec3::Zero(), Vec3::Ones(), 0.1);
  hash.build(x);
  NeighbourList list;
  EXPECT_THROW(build_neighbour_list(hash, x, 0.2000001, list), std::invalid_argument);  // radius > 2 cells
  EXPECT_NO_THROW(build_neighbour_list(hash, x, std::nextafter(0.2, 1.0), list));  // an ulp over is fine
  EXPECT_EQ(list.offset.size(), x.size() + 1);
  const std::vector<Vec3> fewer(x.begin(), x.begin() + 50);
  EXPECT_THROW(build_neighbour_list(hash, fewer, 0.1, list), std::invalid_argument);
}

// Rows staged in storage the caller lends (the filtered rows' storage, in the System): the
// same list whether the staging area holds every chunk, some (the rest overflow into
// blocks) or none, at 1 and 2 threads, built once (no sizes from an earlier build) and
// again; with room for all, the second build stages every chunk, and no per-chunk buffer
// keeps rows after a staged build.
TEST(SpatialHash, StagedBuildHasTheSameRows) {
  const CubeCloud cloud(28);
  const auto& x = cloud.x;
  const SpatialHash& hash = cloud.hash;
  NeighbourList plain;
  build_neighbour_list(hash, x, 0.05, plain, false);
  const std::size_t total = plain.index.size();
  ASSERT_GT(total, 20000u);
  const int saved = omp_get_max_threads();
  for (int t = 1; t <= 2; ++t) {
    omp_set_num_threads(t);
    for (const std::size_t room : {std::size_t{0}, total / 2, 2 * total}) {
      std::vector<Index> staging;
      staging.reserve(room);
      NeighbourList staged;
      for (int build = 0; build < 2; ++build) {
        build_neighbour_list(hash, x, 0.05, staged, false, &staging);
        EXPECT_EQ(staged.offset, plain.offset) << t << " threads, room " << room << ", build " << build;
        EXPECT_EQ(staged.index, plain.index) << t << " threads, room " << room << ", build " << build;
        EXPECT_TRUE(staged.distance.empty());
        for (const auto& block : staged.blocks_) EXPECT_EQ(block.index.capacity(), 0u);
      }
      if (room == 2 * total) {
        for (const auto& block : staged.blocks_) EXPECT_NE(block.staged, NeighbourList::Block::kNotStaged) << t;
      }
      if (room == 0) {
        for (const auto& block : staged.blocks_) EXPECT_EQ(block.staged, NeighbourList::Block::kNotStaged) << t;
      }
    }
  }
  omp_set_num_threads(saved);
}

// --- Verlet (skin) lists ---

// Sets (sorted) of the neighbours within `radius`, by brute force, and of a list's rows;
// a list that keeps distances must have |x_i - x_j| exactly (filtered lists keep none).
std::vector<std::vector<Index>> brute_force_sets(const std::vector<Vec3>& x, Real radius) {
  const Index n = static_cast<Index>(x.size());
  std::vector<std::vector<Index>> result(n);
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j)
      if (j != i && (x[i] - x[j]).squaredNorm() < radius * radius) result[i].push_back(j);
  return result;
}

void expect_same_sets(const NeighbourList& list, const std::vector<Vec3>& x, Real radius) {
  const auto expected = brute_force_sets(x, radius);
  ASSERT_EQ(list.offset.size(), x.size() + 1);
  if (list.row_end.empty()) {  // compressed rows
    ASSERT_EQ(list.index.size(), list.offset.back());
  } else {  // rows in place: each within its slots
    ASSERT_EQ(list.row_end.size(), x.size());
    for (Index i = 0; i < static_cast<Index>(x.size()); ++i)
      ASSERT_LE(list.end(i), list.offset[i + 1]) << "particle " << i;
  }
  if (list.row_end.empty()) ASSERT_EQ(list.distance.size(), list.index.size());
  else ASSERT_TRUE(list.distance.empty());
  for (Index i = 0; i < static_cast<Index>(x.size()); ++i) {
    std::vector<Index> got(list.index.begin() + list.offset[i], list.index.begin() + list.end(i));
    for (std::uint32_t k = list.offset[i]; k < list.end(i) && !list.distance.empty(); ++k)
      ASSERT_EQ(list.distance[k], (x[i] - x[list.index[k]]).norm()) << "particle " << i;
    std::sort(got.begin(), got.end());
    ASSERT_EQ(got, expected[i]) << "particle " << i;
  }
}

struct SkinSetup {
  SpatialHash hash;
  SkinNeighbourLists lists;
  SkinSetup(const Vec3& lo, const Vec3& hi, Real radius, Real skin) {
    lists.configure(radius, skin);
    hash.configure(lo, hi, lists.candidate_radius());
  }
  void rebuild(const std::vector<Vec3>& x) {
    hash.build(x);
    lists.rebuild(hash, x);
  }
};

// Random motions that keep every displacement since the rebuild under skin / 2 (so no two
// sum to the skin): the filtered lists hold exactly the neighbour sets of a fresh search,
// step after step, and no rebuild is asked for.
TEST(SkinNeighbourLists, SameSetsAsBruteForceAfterMotionsBelowTheCriterion) {
  const Vec3 lo(0, 0, 0), hi(1, 1, 1);
  const Real radius = 0.06, skin = 0.3 * radius;
  const auto x0 = random_points(3000, Vec3::Constant(-0.02), Vec3::Constant(1.02), 21);
  SkinSetup s(lo, hi, radius, skin);
  EXPECT_TRUE(s.lists.needs_rebuild(x0));  // never built
  s.rebuild(x0);
  EXPECT_FALSE(s.lists.needs_rebuild(x0));
  std::mt19937_64 rng(22);
  std::normal_distribution<Real> normal(0, 1);
  std::uniform_real_distribution<Real> u(0, 1);
  std::vector<Vec3> x = x0;
  NeighbourList list;
  for (int step = 0; step < 12; ++step) {
    for (std::size_t i = 0; i < x.size(); ++i) {
      // A random direction and a length up to 0.499 skin from the rebuild position; every
      // few steps half the particles go to the limit, so pairs close in by almost the skin.
      Vec3 d(normal(rng), normal(rng), normal(rng));
      const Real length = (step % 3 == 2 && i % 2 == 0 ? 0.499 : 0.499 * u(rng)) * skin;
      x[i] = x0[i] + d.normalized() * length;
    }
    ASSERT_FALSE(s.lists.needs_rebuild(x)) << "step " << step;
    s.lists.neighbours(x, list);
    expect_same_sets(list, x, radius);
  }
  EXPECT_EQ(s.lists.rebuilds(), 1);
}

// Pairs just outside the candidate radius that close in: the lists stay exact while the two
// largest displacements sum to less than the skin, and a rebuild is asked for from there on.
TEST(SkinNeighbourLists, DisplacementPastTheCriterionTriggersARebuild) {
  const Vec3 lo(0, 0, 0), hi(1, 1, 1);
  const Real radius = 0.1, skin = 0.03;
  // a and b just beyond radius + skin apart (1e-5 relative, past the candidates' float
  // margin: not candidates of each other), c far away.
  const Real gap = (radius + skin) * (1 + 1e-5);
  const std::vector<Vec3> x0 = {Vec3(0.3, 0.5, 0.5), Vec3(0.3 + gap, 0.5, 0.5), Vec3(0.9, 0.9, 0.9)};
  SkinSetup s(lo, hi, radius, skin);
  s.rebuild(x0);
  NeighbourList list;
  s.lists.neighbours(x0, list);
  EXPECT_EQ(list.entries(), 0u);
  EXPECT_EQ(s.lists.candidates().index.size(), 0u);

  // One particle alone may move by almost the skin: every pair's distance changes by less.
  std::vector<Vec3> x = x0;
  x[0].x() += 0.999 * skin;
  EXPECT_FALSE(s.lists.needs_rebuild(x));
  s.lists.neighbours(x, list);
  expect_same_sets(list, x, radius);
  // By the whole skin: the global bounds ask for a rebuild; the local test finds that no
  // pair came within radius (the others are far), and keeps the candidates.
  x[0].x() = x0[0].x() + skin;
  EXPECT_TRUE(s.lists.needs_rebuild(s.lists.displacements(x, 0, 3), x.size()));
  EXPECT_FALSE(s.lists.needs_rebuild(x));

  // Both by a little more than skin / 2 towards each other: now within radius, which the
  // old candidates miss, so a rebuild must be asked for; after it the pair is found.
  x = x0;
  x[0].x() += 0.5001 * skin;
  x[1].x() -= 0.5001 * skin;
  ASSERT_LT((x[0] - x[1]).norm(), radius);
  EXPECT_TRUE(s.lists.needs_rebuild(x));
  s.lists.neighbours(x, list);
  EXPECT_EQ(list.entries(), 0u);  // (what a missed rebuild would give)
  s.rebuild(x);
  EXPECT_FALSE(s.lists.needs_rebuild(x));
  s.lists.neighbours(x, list);
  expect_same_sets(list, x, radius);
  EXPECT_EQ(list.count(0), 1u);
  EXPECT_EQ(s.lists.rebuilds(), 2);

  // Just under the criterion from the new rebuild: no rebuild.
  std::vector<Vec3> y = x;
  y[0].x() -= 0.49 * skin;
  y[1].x() += 0.49 * skin;
  EXPECT_FALSE(s.lists.needs_rebuild(y));

  // A NaN position, another particle count, or invalidate(): a rebuild.
  y = x;
  y[2].y() = std::numeric_limits<Real>::quiet_NaN();
  EXPECT_TRUE(s.lists.needs_rebuild(y));
  y = x;
  y.push_back(Vec3(0.1, 0.1, 0.1));
  EXPECT_TRUE(s.lists.needs_rebuild(y));
  EXPECT_FALSE(s.lists.needs_rebuild(x));
  s.lists.invalidate();
  EXPECT_TRUE(s.lists.needs_rebuild(x));
}

// Particles that move together change no distance: a common drift of twice the skin, plus
// relative motions that stay below the skin (the box of the displacements has a diagonal
// under it), asks for no rebuild, and the filtered lists are the brute-force sets; relative
// motions of the skin or more ask for one. Measured in parts (two ranges merged) the
// verdicts are the same.
TEST(SkinNeighbourLists, ParticlesMovingTogetherNeedNoRebuild) {
  const Vec3 lo(0, 0, 0), hi(1, 1, 1);
  const Real radius = 0.1, skin = 0.03;
  const auto x0 = random_points(3000, Vec3::Constant(0.1), Vec3::Constant(0.9), 33);
  SkinSetup s(lo, hi, radius, skin);
  s.rebuild(x0);
  const Vec3 drift = Vec3(1, -2, 2) / 3 * (2 * skin);
  std::mt19937_64 rng(34);
  std::uniform_real_distribution<Real> u(-1, 1);
  auto verdict_in_parts = [&](const std::vector<Vec3>& x) {
    const Index n = static_cast<Index>(x.size()), half = n / 2;
    SkinNeighbourLists::Displacements all = s.lists.displacements(x, half, n);
    all.merge(s.lists.displacements(x, 0, half));
    return s.lists.needs_rebuild(all, x.size());
  };
  for (const Real spread : {0.0, 0.25 * skin, 0.55 * skin}) {
    // Each coordinate of each relative motion within +-spread / sqrt(3) / 2: the box's
    // diagonal is at most spread (< skin), while the largest displacements are near 2 skin.
    std::vector<Vec3> x = x0;
    for (Vec3& p : x) p += drift + Vec3(u(rng), u(rng), u(rng)) * (spread / std::sqrt(3.0) / 2);
    EXPECT_FALSE(s.lists.needs_rebuild(x)) << spread;
    EXPECT_FALSE(verdict_in_parts(x)) << spread;
    NeighbourList list;
    s.lists.neighbours(x, list);
    expect_same_sets(list, x, radius);
  }
  // Two particles moving apart by the skin, on top of the drift: their box is a skin wide.
  std::vector<Vec3> x = x0;
  for (Vec3& p : x) p += drift;
  x[10].x() += 0.5 * skin;
  x[20].x() -= 0.5 * skin;
  EXPECT_TRUE(verdict_in_parts(x));
  x[20].x() += 0.01 * skin;  // 0.99 of it: the two may not have met anyone new
  EXPECT_FALSE(s.lists.needs_rebuild(x));
  EXPECT_FALSE(verdict_in_parts(x));
  // By the whole skin again, the local test (with the positions) finds every pair within
  // radius among the candidates all the same, and keeps them.
  x[20].x() -= 0.01 * skin;
  EXPECT_FALSE(s.lists.needs_rebuild(x));
  NeighbourList list;
  s.lists.neighbours(x, list);
  expect_same_sets(list, x, radius);
}

// lag(): how far the particles are from the positions of the rebuild (what a hash built
// then is behind by), as the last check that kept the candidates measured it. A common
// drift changes no distance, but past two candidate radii it asks for a rebuild all the same,
// which brings the lag back to 0.
TEST(SkinNeighbourLists, LagIsTheLargestDisplacementAndIsBoundedByARebuild) {
  const Real radius = 0.1, skin = 0.03;
  const auto x0 = random_points(500, Vec3::Constant(0.2), Vec3::Constant(0.8), 35);
  SkinSetup s(Vec3::Zero(), Vec3::Ones(), radius, skin);
  s.rebuild(x0);
  EXPECT_EQ(s.lists.lag(), 0);
  std::vector<Vec3> x = x0;
  x[7].x() += 0.4 * skin;
  ASSERT_FALSE(s.lists.needs_rebuild(x));
  EXPECT_NEAR(s.lists.lag(), 0.4 * skin, 1e-15);
  const Real limit = 2 * s.lists.candidate_radius();
  for (const Real d : {0.5 * limit, 0.99 * limit}) {
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = x0[i] + Vec3(d, 0, 0);
    ASSERT_FALSE(s.lists.needs_rebuild(x)) << d;
    EXPECT_NEAR(s.lists.lag(), d, 1e-12) << d;
  }
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = x0[i] + Vec3(1.01 * limit, 0, 0);
  EXPECT_TRUE(s.lists.needs_rebuild(x));
  s.rebuild(x);
  EXPECT_EQ(s.lists.lag(), 0);
  EXPECT_FALSE(s.lists.needs_rebuild(x));
}

TEST(SkinNeighbourLists, ZeroSkinRebuildsEveryTime) {
  const auto x = random_points(500, Vec3::Zero(), Vec3::Ones(), 23);
  SkinSetup s(Vec3::Zero(), Vec3::Ones(), 0.1, 0);
  s.rebuild(x);
  EXPECT_TRUE(s.lists.needs_rebuild(x));  // even without motion
  NeighbourList list;
  s.lists.neighbours(x, list);
  expect_same_sets(list, x, 0.1);
  EXPECT_THROW(s.lists.configure(0.1, -0.01), std::invalid_argument);
  EXPECT_THROW(s.lists.configure(0, 0.01), std::invalid_argument);
}

TEST(SkinNeighbourLists, FilterSameWithOneAndTwoThreadsAndKeepsCandidateOrder) {
  const Vec3 lo(0, 0, 0), hi(1, 1, 1);
  const Real radius = 0.05, skin = 0.015;
  const auto x0 = random_points(20000, Vec3::Constant(-0.05), Vec3::Constant(1.05), 24);
  SkinSetup s(lo, hi, radius, skin);
  s.rebuild(x0);
  std::vector<Vec3> x = x0;
  std::mt19937_64 rng(25);
  std::uniform_real_distribution<Real> u(-0.28 * skin, 0.28 * skin);  // |d| < 0.49 skin
  for (auto& p : x) p += Vec3(u(rng), u(rng), u(rng));
  ASSERT_FALSE(s.lists.needs_rebuild(x));
  const int saved = omp_get_max_threads();
  NeighbourList lists[2];
  for (int t = 0; t < 2; ++t) {
    omp_set_num_threads(t + 1);
    s.lists.neighbours(x, lists[t]);
  }
  omp_set_num_threads(saved);
  EXPECT_EQ(lists[0].offset, lists[1].offset);
  EXPECT_EQ(lists[0].row_end, lists[1].row_end);
  // Each row is the candidates' row with the entries at radius or beyond taken out, the
  // same whatever the thread count (the slots past a row's end are not compared).
  const NeighbourList& c = s.lists.candidates();
  for (Index i = 0; i < static_cast<Index>(x.size()); ++i)
    for (std::uint32_t k = lists[0].offset[i]; k < lists[0].end(i); ++k) ASSERT_EQ(lists[0].index[k], lists[1].index[k]);
  EXPECT_TRUE(lists[0].distance.empty());
  for (Index i = 0; i < static_cast<Index>(x.size()); ++i) {
    std::vector<Index> expected;
    for (std::uint32_t k = c.offset[i]; k < c.offset[i + 1]; ++k)
      if ((x[i] - x[c.index[k]]).squaredNorm() < radius * radius) expected.push_back(c.index[k]);
    const std::vector<Index> got(lists[0].index.begin() + lists[0].offset[i],
                                 lists[0].index.begin() + lists[0].end(i));
    ASSERT_EQ(got, expected) << "particle " << i;
  }
  EXPECT_GT(lists[0].entries(), 20000u);
}

// Given a buffer, filter_row also hands on each kept pair's squared distance, in the row's
// order: exactly (x_i - x_j).squaredNorm(), bit for bit (the density pass sums a row from
// them instead of measuring its neighbours again), and the same row as without the buffer.
// Rows of every length mod 4 go through both the vector groups and the scalar tail.
TEST(SkinNeighbourLists, FilterHandsOnTheKeptPairsSquaredDistances) {
  const Real radius = 0.1;
  const auto x = random_points(2000, Vec3::Zero(), Vec3::Ones(), 27);
  SkinSetup s(Vec3::Zero(), Vec3::Ones(), radius, 0.02);
  s.rebuild(x);
  const NeighbourList& c = s.lists.candidates();
  const Index n = static_cast<Index>(x.size());
  std::vector<Real> storage(4 * static_cast<std::size_t>(n) + 4);
  Real* packed = storage.data();
  packed += (4 - (reinterpret_cast<std::uintptr_t>(packed) / sizeof(Real)) % 4) % 4;  // 32-byte aligned
  for (Index j = 0; j < n; ++j) packed[4 * j] = x[j].x(), packed[4 * j + 1] = x[j].y(), packed[4 * j + 2] = x[j].z();
  std::array<int, 4> tails{};  // rows seen of each length mod 4
  std::size_t kept_pairs = 0;
  for (Index i = 0; i < n; ++i) {
    const std::uint32_t m = c.offset[i + 1] - c.offset[i];
    std::vector<Index> plain(m + 4), with(m + 4);
    std::vector<Real> d2(m + 3, -1);
    const std::size_t count = neighbour_filter::filter_row(packed, x[i].x(), x[i].y(), x[i].z(),
                                                           c.index.data() + c.offset[i], m, radius * radius, plain.data());
    ASSERT_EQ(neighbour_filter::filter_row(packed, x[i].x(), x[i].y(), x[i].z(), c.index.data() + c.offset[i], m,
                                           radius * radius, with.data(), d2.data()),
              count);
    for (std::size_t k = 0; k < count; ++k) {
      ASSERT_EQ(with[k], plain[k]);
      ASSERT_EQ(d2[k], (x[i] - x[with[k]]).squaredNorm()) << "particle " << i << ", pair " << k;
      ASSERT_LT(d2[k], radius * radius);
    }
    ++tails[m % 4];
    kept_pairs += count;
  }
  for (int t = 0; t < 4; ++t) EXPECT_GT(tails[t], 0) << "no row of length " << t << " mod 4";
  EXPECT_GT(kept_pairs, 10000u);
}

TEST(SkinNeighbourLists, FilterRejectsMismatchedInput) {
  const auto x = random_points(100, Vec3::Zero(), Vec3::Ones(), 26);
  SkinSetup s(Vec3::Zero(), Vec3::Ones(), 0.1, 0.02);
  NeighbourList list;
  EXPECT_THROW(s.lists.neighbours(x, list), std::logic_error);  // never built
  s.rebuild(x);
  const std::vector<Vec3> fewer(x.begin(), x.begin() + 50);
  EXPECT_THROW(filter_neighbour_list(s.lists.candidates(), fewer, 0.1, list), std::invalid_argument);
}

// The threads' runs of particles: consecutive, covering every unit once, and each within
// one unit's entries of an equal share of the row entries, also where rows differ in length.
TEST(BalancedShares, ConsecutiveRunsWithEqualShareOfTheEntries) {
  const Index n = 1000, size = 10;
  std::vector<std::uint32_t> offset(n + 1, 0);
  for (Index i = 0; i < n; ++i) offset[i + 1] = offset[i] + (i < 300 ? 40 : 5);  // long rows first
  for (int shares : {1, 2, 3, 7}) {
    Index previous = neighbour_filter::balanced_share_start(offset.data(), n, size, 0, shares);
    EXPECT_EQ(previous, 0);
    for (int s = 1; s <= shares; ++s) {
      const Index start = neighbour_filter::balanced_share_start(offset.data(), n, size, s, shares);
      ASSERT_GE(start, previous);
      const std::uint32_t entries = offset[std::min(n, start * size)] - offset[std::min(n, previous * size)];
      EXPECT_NEAR(static_cast<double>(entries), static_cast<double>(offset[n]) / shares, 40.0 * size) << shares;
      previous = start;
    }
    EXPECT_EQ(previous, n / size);  // the last run ends at the last unit
  }
  // Two threads over single rows: of the 15,500 entries, half are reached at row 194
  // (194 x 40 = 7,760), far from the even split by count at row 500.
  EXPECT_EQ(neighbour_filter::balanced_share_start(offset.data(), n, 1, 1, 2), 194);
}

// Shares a caller set (ThreadShares): each thread of a region with their thread count gets its
// own run of chunks, an empty share at n none (n not a whole number of chunks: that last
// chunk belongs to the share that ends at n); a region with another thread count falls back
// to the entries' balance. Either way every chunk goes to exactly one thread.
TEST(BalancedShares, SetSharesGiveEachChunkToOneThread) {
  constexpr Index kChunk = NeighbourList::kFilterChunk;
  const Index n = 2 * kChunk + 88;  // three chunks, the last partial
  NeighbourList rows;
  rows.offset.resize(n + 1);
  for (Index i = 0; i <= n; ++i) rows.offset[i] = static_cast<std::uint32_t>(3 * i);
  neighbour_filter::ThreadShares shares;
  shares.start = {0, kChunk, n, n};  // for 3 threads: one chunk, two, none
  for (int threads : {3, 2}) {
    std::vector<int> owner(3, 0);
    std::vector<std::pair<Index, Index>> runs(threads);
    int team = 0;
#pragma omp parallel num_threads(threads)
    {
      runs[omp_get_thread_num()] = neighbour_filter::for_each_row_chunks(true, rows, n, rows, &shares);
#pragma omp single
      team = omp_get_num_threads();
    }
    ASSERT_EQ(team, threads);
    for (const auto& [first, last] : runs)
      for (Index chunk = first; chunk < last; ++chunk) ++owner[chunk];
    EXPECT_EQ(owner, std::vector<int>(3, 1)) << threads << " threads";
    if (threads == 3) {
      EXPECT_EQ(runs[0], std::make_pair(Index{0}, Index{1}));
      EXPECT_EQ(runs[1], std::make_pair(Index{1}, Index{3}));
      EXPECT_EQ(runs[2].first, runs[2].second);
    }
  }
}

}  // namespace
}  // namespace sph
