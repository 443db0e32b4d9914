// LocalSkinTest: the Verlet skin test made local (common/local_skin_test.h). Its answer must
// be sound (never "holds" while a pair that was no candidate is within the radius, checked
// against every pair), and it must keep the candidates where the global bounds cannot: a
// body stretched, or torn in two, whose halves move apart by more than the skin.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "common/local_skin_test.h"
#include "common/spatial_hash.h"

namespace sph {
namespace {

constexpr Real kRadius = 0.1, kSkin = 0.02, kCandidate = kRadius + kSkin;

// A block of lattice points (spacing 0.05, as the tearing scenes), jittered a little.
std::vector<Vec3> block(const Vec3& size, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<Real> jitter(-0.004, 0.004);
  std::vector<Vec3> x;
  const Real h = 0.05;
  for (Real z = 0; z <= size.z(); z += h)
    for (Real y = 0; y <= size.y(); y += h)
      for (Real xx = 0; xx <= size.x(); xx += h) x.emplace_back(xx + jitter(rng), y + jitter(rng), z + jitter(rng));
  return x;
}

// Whether a pair farther than the candidate radius apart at x0 is within the radius at x.
bool a_non_candidate_came_within_radius(const std::vector<Vec3>& x0, const std::vector<Vec3>& x) {
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = i + 1; j < x.size(); ++j)
      if ((x0[i] - x0[j]).squaredNorm() > kCandidate * kCandidate && (x[i] - x[j]).squaredNorm() < kRadius * kRadius)
        return true;
  return false;
}

// The box of all displacements: the global bound's view of the largest relative motion.
Real displacement_box_diagonal(const std::vector<Vec3>& x0, const std::vector<Vec3>& x) {
  Vec3 lo = Vec3::Constant(1e300), hi = -lo;
  for (std::size_t i = 0; i < x.size(); ++i) lo = lo.cwiseMin(x[i] - x0[i]), hi = hi.cwiseMax(x[i] - x0[i]);
  return (hi - lo).norm();
}

// A stretch along x by `strain`, and two halves (split at x = 0.5) moved apart by `opening`
// each: no pair closes in, yet the displacements span several skins.
TEST(LocalSkinTest, AStretchedOrTornBlockKeepsItsCandidates) {
  const auto x0 = block(Vec3(1.0, 0.5, 0.4), 1);
  for (const Real strain : {0.0, 0.03, 0.08}) {
    for (const Real opening : {0.0, 0.015, 0.025}) {  // (at most 0.13 across, under 2 cr - r)
      std::vector<Vec3> x = x0;
      for (Vec3& p : x) {
        p.x() *= 1 + strain;
        p.x() += p.x() < 0.5 ? -opening : opening;
      }
      LocalSkinTest test;
      test.prepare(x0, kCandidate);
      ASSERT_FALSE(a_non_candidate_came_within_radius(x0, x));
      if (strain + opening > 0) {
        ASSERT_GT(displacement_box_diagonal(x0, x), kSkin);  // the global test would rebuild
      }
      EXPECT_TRUE(test.holds(x0, x, kRadius, kCandidate)) << "strain " << strain << ", opening " << opening;
    }
  }
}

// The slab 0.3 < x < 0.5 squeezed to 0.6 of its width (what lies beyond it follows):
// lattice pairs 3 spacings apart across it (0.15, beyond the candidate radius) come within
// the radius. The displacements span 0.08, under 2 cr - r, so the cells must find it.
Vec3 squeeze_slab(Vec3 p) {
  if (p.x() > 0.5) {
    p.x() -= 0.08;
  } else if (p.x() > 0.3) {
    p.x() = 0.3 + 0.6 * (p.x() - 0.3);
  }
  return p;
}

TEST(LocalSkinTest, ASqueezedSlabAsksForARebuild) {
  const auto x0 = block(Vec3(0.8, 0.4, 0.4), 2);
  for (const Real drift : {0.0, 0.05}) {
    std::vector<Vec3> x = x0;
    for (Vec3& p : x) p = squeeze_slab(p) + Vec3(drift, -drift, 0);
    ASSERT_TRUE(a_non_candidate_came_within_radius(x0, x));
    ASSERT_LT(displacement_box_diagonal(x0, x), 2 * kCandidate - kRadius);
    LocalSkinTest test;
    test.prepare(x0, kCandidate);
    EXPECT_FALSE(test.holds(x0, x, kRadius, kCandidate)) << drift;
  }
}

// A pair about two cells apart (no candidate) closing in along each axis and along
// diagonals that reach the cells beside and below (the window's offsets of every sign):
// the cells' bound may clear such a pair only while the gap left between their cells
// stays at least the radius. Just past the radius apart the candidates hold; just within
// it they do not (a bound that cleared on a gap 0.7 radii wide said they did). Particle 0
// stays at the origin; 1 sits 0.99 candidate radii out along the direction, 2 at 2.01, and
// 2 moves to `distance` from 1.
TEST(LocalSkinTest, APairTwoCellsApartClosingInIsFound) {
  const std::vector<Vec3> directions = {Vec3(1, 0, 0),  Vec3(0, 1, 0),  Vec3(0, 0, 1),  Vec3(-1, 0, 0),
                                        Vec3(0, 0, -1), Vec3(-1, 1, 0), Vec3(1, -1, 1), Vec3(-1, -1, 1)};
  for (const Vec3& direction : directions)
    for (const Real distance : {0.99 * kRadius, 1.01 * kRadius}) {
      const Vec3 e = direction.normalized();
      const std::vector<Vec3> x0 = {Vec3::Zero(), 0.99 * kCandidate * e, 2.01 * kCandidate * e};
      std::vector<Vec3> x = x0;
      x[2] = x[1] + distance * e;
      ASSERT_EQ(a_non_candidate_came_within_radius(x0, x), distance < kRadius);
      LocalSkinTest test;
      test.prepare(x0, kCandidate);
      EXPECT_EQ(test.holds(x0, x, kRadius, kCandidate), distance > kRadius)
          << "direction " << direction.transpose() << ", distance " << distance;
    }
}

// Random motions of many sizes, smooth and rough, with and without a rift: whenever the
// test says the candidates hold, no pair that was no candidate is within the radius
// (checked against every pair), with one thread and with two alike. The trials are built so
// that both answers occur many times.
TEST(LocalSkinTest, NeverHoldsWhereAPairWasMissedAndAgreesAcrossThreadCounts) {
  const auto x0 = block(Vec3(0.6, 0.4, 0.3), 3);
  std::mt19937_64 rng(4);
  std::normal_distribution<Real> normal(0, 1);
  std::uniform_real_distribution<Real> u(0, 1);
  int held = 0, missed = 0;
  LocalSkinTest test;  // binned once for x0 and reused, as the lists use theirs
  test.prepare(x0, kCandidate);
  for (int trial = 0; trial < 120; ++trial) {
    const Real noise = kSkin * 0.8 * u(rng);               // rough relative motion
    const Real gradient = 0.3 * (u(rng) - 0.5);            // smooth stretch or squeeze
    const Real rift = trial % 3 == 0 ? 0.05 * u(rng) : 0;  // two halves apart
    const Vec3 drift(normal(rng), normal(rng), normal(rng));
    std::vector<Vec3> x = x0;
    for (Vec3& p : x) {
      p.x() += gradient * p.x() + (p.x() < 0.3 ? -rift : rift);
      p += noise * Vec3(normal(rng), normal(rng), normal(rng)) / std::sqrt(3.0) + 0.05 * drift;
    }
    omp_set_num_threads(1);
    const bool one = test.holds(x0, x, kRadius, kCandidate);
    omp_set_num_threads(2);
    const bool two = test.holds(x0, x, kRadius, kCandidate);
    EXPECT_EQ(one, two) << trial;
    const bool truth = a_non_candidate_came_within_radius(x0, x);
    if (one) {
      EXPECT_FALSE(truth) << "trial " << trial << ": held with a pair missed";
    }
    held += one;
    missed += truth;
  }
  EXPECT_GT(held, 20);
  EXPECT_GT(missed, 20);
}

// The lists use it: a block stretched by several skins keeps its candidates, and its
// filtered rows are those of a fresh search; squeezed until a non-candidate is within
// radius, it asks for a rebuild.
TEST(LocalSkinTest, SkinListsKeepAStretchedBlocksCandidatesAndStayExact) {
  const auto x0 = block(Vec3(1.0, 0.4, 0.3), 5);
  SkinNeighbourLists lists;
  lists.configure(kRadius, kSkin);
  SpatialHash hash;
  hash.configure(Vec3::Constant(-0.5), Vec3::Constant(1.5), lists.candidate_radius());
  hash.build(x0);
  lists.rebuild(hash, x0);
  std::vector<Vec3> x = x0;
  for (Vec3& p : x) p.x() *= 1.06;
  ASSERT_GT(displacement_box_diagonal(x0, x), 2 * kSkin);
  EXPECT_TRUE(lists.needs_rebuild(lists.displacements(x, 0, static_cast<Index>(x.size())), x.size()));  // global
  EXPECT_FALSE(lists.needs_rebuild(x));
  NeighbourList list, fresh;
  lists.neighbours(x, list);
  SpatialHash fresh_hash;
  fresh_hash.configure(Vec3::Constant(-0.5), Vec3::Constant(1.5), kRadius);
  fresh_hash.build(x);
  build_neighbour_list(fresh_hash, x, kRadius, fresh, false);
  ASSERT_EQ(list.offset.size(), fresh.offset.size());
  for (std::size_t i = 0; i + 1 < fresh.offset.size(); ++i) {
    std::vector<Index> a(list.index.begin() + list.offset[i], list.index.begin() + list.row_end[i]);
    std::vector<Index> b(fresh.index.begin() + fresh.offset[i], fresh.index.begin() + fresh.offset[i + 1]);
    std::sort(a.begin(), a.end()), std::sort(b.begin(), b.end());
    ASSERT_EQ(a, b) << "particle " << i;
  }
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = squeeze_slab(x0[i]);
  EXPECT_TRUE(lists.needs_rebuild(x));
}

}  // namespace
}  // namespace sph
