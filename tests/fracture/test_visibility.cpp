// Visibility A_ij on the elastic pairs (paper eq. 1): stored once per pair, only growing,
// read by the kernel as a lengthened reference distance, and the end of a pair at A = 1 or
// beyond 2.5 h.
#include <gtest/gtest.h>

#include <map>
#include <numbers>

#include "common/kernels.h"
#include "fracture_helpers.h"

namespace sph::test {
namespace {

// A block that can tear (a threshold no stress reaches), so the tearing subsystem runs.
nlohmann::json tearable_block(int nx, int ny, int nz, Real threshold = 1e12) {
  nlohmann::json j = block_scene(nx, ny, nz);
  j["materials"]["jelly"]["tearing"] = {{"threshold", threshold}};
  return j;
}

using PairKey = std::pair<ParticleId, ParticleId>;
std::map<PairKey, Real> visibility_by_ids(System& system) {
  const ElasticSolid& e = elastic_of(system);
  const ParticleSet& p = system.particles();
  std::map<PairKey, Real> out;
  for (std::size_t k = 0; k < e.pairs().pairs.size(); ++k) {
    if (!e.pair_alive(static_cast<Index>(k))) continue;
    const ParticleId a = p.id[e.particle(e.pairs().pairs[k].a)], b = p.id[e.particle(e.pairs().pairs[k].b)];
    out[{std::min(a, b), std::max(a, b)}] = e.visibility(static_cast<Index>(k));
  }
  return out;
}

TEST(Visibility, LengthensTheKernelDistanceAndOnlyGrows) {
  auto system = make_system(block_scene(4, 4, 4));
  ElasticSolid& e = elastic_of(*system);
  e.update_state(*system);
  const Index k = 5;
  const Real r = (e.reference_position(e.pairs().pairs[k].b) - e.reference_position(e.pairs().pairs[k].a)).norm();
  const Real h = e.pair_support(k);
  const CubicSplineKernel kernel(h);
  EXPECT_DOUBLE_EQ(e.visibility(k), 0);
  EXPECT_DOUBLE_EQ(e.pair_kernel(k), kernel.value(r));
  e.change_visibility({{k, 0.25}}, {});
  EXPECT_DOUBLE_EQ(e.visibility(k), 0.25);
  EXPECT_DOUBLE_EQ(e.pair_kernel(k), kernel.value(r + 0.25 * h));  // paper eq. 1
  // A never decreases: a negative or zero increment changes nothing.
  e.change_visibility({{k, -0.2}, {k, 0}}, {});
  EXPECT_DOUBLE_EQ(e.visibility(k), 0.25);
  e.change_visibility({{k, 0.1}, {k, 0.15}}, {});  // increments of one call add up
  EXPECT_DOUBLE_EQ(e.visibility(k), 0.5);
  EXPECT_DOUBLE_EQ(e.pair_kernel(k), kernel.value(r + 0.5 * h));
  e.change_visibility({{k, 0.5}}, {});  // A reaches 1: torn, and its kernel is gone
  EXPECT_FALSE(e.pair_alive(k));
  EXPECT_EQ(e.pair_kernel(k), 0);
}

TEST(Visibility, APairIsDroppedExactlyAtOne) {
  auto system = make_system(block_scene(3, 3, 3));
  ElasticSolid& e = elastic_of(*system);
  e.update_state(*system);
  const long pairs = e.live_pairs();
  const Index a = e.pairs().pairs[0].a, b = e.pairs().pairs[0].b;
  const int count_a = e.pair_count(a);
  auto dropped = e.change_visibility({{0, 0.75}}, {});
  EXPECT_TRUE(dropped.empty());
  EXPECT_EQ(e.live_pairs(), pairs);
  dropped = e.change_visibility({{0, 0.25}}, {});  // 0.75 + 0.25 = 1 exactly
  ASSERT_EQ(dropped.size(), 1u);
  EXPECT_EQ(dropped[0].id, 0);
  EXPECT_EQ(e.live_pairs(), pairs - 1);
  EXPECT_FALSE(e.pair_alive(0));
  EXPECT_EQ(e.pair_count(a), count_a - 1);
  EXPECT_EQ(e.broken_pairs(), 1);
  // Gone from both neighbourhoods.
  for (Index s : {a, b})
    for (std::uint32_t k = e.pairs().offset[s]; k < e.pairs().end[s]; ++k)
      EXPECT_NE(e.pairs().other_slot[k], s == a ? b : a);
  // Increments past 1 are capped: the visibility of a kept pair stays in [0, 1].
  e.change_visibility({{1, 0.6}, {1, 0.6}}, {});
  EXPECT_EQ(e.live_pairs(), pairs - 2);
}

TEST(Visibility, APairIsDroppedBeyondTwoAndAHalfSupports) {
  for (const Real stretch : {2.49, 2.51}) {
    auto system = make_system(tearable_block(2, 1, 1));
    ElasticSolid& e = elastic_of(*system);
    ASSERT_EQ(e.pairs().pairs.size(), 1u);
    const Real h = e.pair_support(0);
    ParticleSet& p = system->particles();
    const Index moved = e.particle(e.pairs().pairs[0].b), other = e.particle(e.pairs().pairs[0].a);
    p.position[moved] = p.position[other] + Vec3(stretch * h, 0, 0);
    system->step();
    EXPECT_EQ(e.live_pairs(), stretch < 2.5 ? 1 : 0) << "at " << stretch << " h";
    EXPECT_EQ(e.broken_pairs(), stretch < 2.5 ? 0 : 1);
  }
}

// Bodies of two spacings have two kernel supports, and each pair is measured against its
// own (the elastic sweep's check pair by pair, not against one limit for all).
TEST(Visibility, EachPairIsDroppedBeyondTwoAndAHalfOfItsOwnSupport) {
  for (const int which : {0, 1})
    for (const Real stretch : {2.49, 2.51}) {
      nlohmann::json j = tearable_block(2, 1, 1);
      j["bodies"].push_back({{"name", "coarse"},
                             {"material", "jelly"},
                             {"spacing", 0.02},
                             {"shape", {{"type", "box"}, {"min", {0.5, 0.5, 0.5}}, {"max", {0.54, 0.52, 0.52}}}}});
      auto system = make_system(j);
      ElasticSolid& e = elastic_of(*system);
      ASSERT_EQ(e.pairs().pairs.size(), 2u);
      ASSERT_NE(e.pair_support(0), e.pair_support(1));
      const Real h = e.pair_support(which);
      ParticleSet& p = system->particles();
      const Index moved = e.particle(e.pairs().pairs[which].b), other = e.particle(e.pairs().pairs[which].a);
      p.position[moved] = p.position[other] + Vec3(stretch * h, 0, 0);
      system->step();
      EXPECT_EQ(e.live_pairs(), stretch < 2.5 ? 2 : 1) << "pair " << which << " at " << stretch << " h";
      EXPECT_EQ(e.pair_alive(which), stretch < 2.5);
    }
}

// A block (spacing s, supports h = 2 s: pairs up to the diagonal sqrt(3) s) turned 45 degrees
// about z and stretched by f. The sweep's quick bound on a slot's longest pair (the largest
// squared separation on each axis, summed) is then 5 f^2 s^2 against the longest pair's
// 3 f^2 s^2: at f = 1.5 both stay under 2.5 h; at 2.6 the bound passes it, the pairs are
// measured one by one and none passes; at 3 the diagonals pass. Exactly the pairs longer
// than 2.5 supports, counted one by one here, are dropped.
TEST(Visibility, ExactlyThePairsLongerThanTwoAndAHalfSupportsAreDropped) {
  for (const Real f : {1.5, 2.6, 3.0}) {
    auto system = make_system(tearable_block(4, 4, 4));
    ElasticSolid& e = elastic_of(*system);
    ParticleSet& p = system->particles();
    const Mat3 stretch = f * Eigen::AngleAxis<Real>(std::numbers::pi / 4, Vec3::UnitZ()).toRotationMatrix();
    for (Vec3& x : p.position) x = stretch * x;
    long longer = 0;
    for (std::size_t k = 0; k < e.pairs().pairs.size(); ++k) {
      const ElasticPair& pair = e.pairs().pairs[k];
      const Real length = (p.position[e.particle(pair.a)] - p.position[e.particle(pair.b)]).norm();
      longer += length > 2.5 * e.pair_support(static_cast<Index>(k));
    }
    const long pairs = static_cast<long>(e.pairs().pairs.size());
    system->step();
    EXPECT_EQ(e.broken_pairs(), longer) << "stretched " << f << " times";
    EXPECT_EQ(e.live_pairs(), pairs - longer);
    if (f < 2.8) EXPECT_EQ(longer, 0);
    else EXPECT_GT(longer, 0);
  }
}

// The break check measures a slot's pairs only when the slots have moved enough since its
// last measurement for one of them to have reached 2.5 supports. Stretched a little more at
// each update (and turned), then in one jump, a block's flagged pairs are at every update
// exactly the pairs longer than 2.5 supports, while most updates measure few slots.
TEST(Visibility, TheBreakCheckFlagsWhatMeasuringEveryPairFlags) {
  auto system = make_system(tearable_block(4, 4, 4));
  ElasticSolid& e = elastic_of(*system);
  ParticleSet& p = system->particles();
  const std::vector<Vec3> rest = p.position;
  const auto longer_pairs = [&] {
    std::vector<Index> out;
    for (std::size_t k = 0; k < e.pairs().pairs.size(); ++k) {
      const ElasticPair& pair = e.pairs().pairs[k];
      const Real length = (p.position[e.particle(pair.a)] - p.position[e.particle(pair.b)]).norm();
      if (length > 2.5 * e.pair_support(static_cast<Index>(k))) out.push_back(static_cast<Index>(k));
    }
    return out;
  };
  Vec3 centre = Vec3::Zero();
  for (const Vec3& x : rest) centre += x / static_cast<Real>(rest.size());
  // Pulled along x about the centre and flattened across: the pairs along x then grow nearly
  // as fast as the bound allows, and the quick bound on a slot's longest pair is nearly that
  // pair's length (with the deadlines set four times as far, breaks are missed here).
  const auto deform = [&](Real f, Real angle) {
    const Mat3 m = Eigen::AngleAxis<Real>(angle, Vec3::UnitZ()).toRotationMatrix() *
                   Vec3(f, 0.1, 0.1).asDiagonal();
    for (std::size_t i = 0; i < p.size(); ++i) p.position[i] = centre + m * (rest[i] - centre);
  };
  const long slots = static_cast<long>(e.slots());
  long measured_while_short = 0, flagged_updates = 0;
  for (int k = 0; k <= 500; ++k) {
    deform(1 + 0.008 * k, 0.002 * k);  // to 5 times as long, turned by 1 radian
    e.update_state(*system);
    const std::vector<Index> expected = longer_pairs();
    ASSERT_EQ(e.overstretched_pairs(), expected) << "update " << k;
    if (k < 200) measured_while_short += e.break_measurements();  // (to 2.6 times as long)
    flagged_updates += !expected.empty();
  }
  EXPECT_GT(flagged_updates, 10);
  // While every pair is well short, the bound spares most measurements (nearer the break
  // length, every slot is measured at every update).
  EXPECT_LT(measured_while_short, slots * 200 / 4);
  deform(1, 0);  // back at rest, then stretched 5 times at once: every slot is measured
  e.update_state(*system);
  EXPECT_TRUE(e.overstretched_pairs().empty());
  deform(5, 0);
  e.update_state(*system);
  EXPECT_EQ(e.break_measurements(), slots);
  EXPECT_EQ(e.overstretched_pairs(), longer_pairs());
  EXPECT_FALSE(longer_pairs().empty());
}

TEST(Visibility, ForcesStayAntisymmetricWithPartlyOccludedPairs) {
  auto system = make_system(block_scene(5, 4, 4));
  ElasticSolid& e = elastic_of(*system);
  ParticleSet& p = system->particles();
  for (std::size_t i = 0; i < p.size(); ++i) {  // a smooth, non-affine deformation
    const Vec3 x = p.position[i];
    p.position[i] += Vec3(0.05 * x.y() * x.y() / 0.04, 0.02 * x.x(), 0.03 * std::sin(20 * x.x()) * 0.01);
  }
  elastic_accelerations(*system);
  std::vector<std::pair<Index, Real>> inc;
  for (Index k = 0; k < static_cast<Index>(e.pairs().pairs.size()); k += 3) inc.emplace_back(k, 0.1 + 0.8 * (k % 7) / 7.0);
  e.change_visibility(inc, {});
  elastic_accelerations(*system);
  Vec3 sum = Vec3::Zero();
  Real magnitude = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    sum += p.mass[i] * p.acceleration[i];
    magnitude += p.mass[i] * p.acceleration[i].norm();
  }
  ASSERT_GT(magnitude, 0);
  EXPECT_LT(sum.norm(), 1e-12 * magnitude);
}

TEST(Visibility, AGrowingDiskGivesEachPairWhatOneFullInsertionGives) {
  // At rest and without gravity the particles do not move, so the disk sees the same
  // segments at every growth step.
  auto run = [](int growth_steps) {
    nlohmann::json j = tearable_block(10, 6, 6);
    j["cuts"] = {cut(Vec3(0.05, 0.03, 0.03), Vec3(1, 0.2, 0.1), 0.03, 0.4, growth_steps)};
    auto system = make_system(j);
    run_steps(*system, growth_steps + 1);
    return std::make_pair(visibility_by_ids(*system), elastic_of(*system).broken_pairs());
  };
  const auto [grown, grown_broken] = run(6);
  const auto [once, once_broken] = run(1);
  EXPECT_EQ(grown_broken, once_broken);
  EXPECT_GT(once_broken, 0);
  ASSERT_EQ(grown.size(), once.size());
  int partial = 0;
  for (const auto& [key, a] : once) {
    ASSERT_TRUE(grown.count(key));
    EXPECT_NEAR(grown.at(key), a, 1e-12);
    if (a > 0 && a < 1) ++partial;
  }
  EXPECT_GT(partial, 0);  // gamma 0.4 leaves a feathered rim of partly occluded pairs
}

}  // namespace
}  // namespace sph::test
