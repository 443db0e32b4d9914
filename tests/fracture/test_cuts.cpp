// Scheduled cuts and cut paths: a clean cut separates a block, a soft one leaves threads;
// momentum survives fracture.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "fracture/cut_schedule.h"
#include "fracture_helpers.h"

namespace sph::test {
namespace {

// Pairs whose segment between the particles' present positions (scene units, here metres)
// crosses the plane x = x0 (particles never sit on it).
struct Crossing {
  int pairs = 0, partly_occluded = 0;
};
Crossing crossing_pairs(System& system, Real x0) {
  const ElasticSolid& e = elastic_of(system);
  const ParticleSet& p = system.particles();
  Crossing c;
  for (std::size_t k = 0; k < e.pairs().pairs.size(); ++k) {
    if (!e.pair_alive(static_cast<Index>(k))) continue;
    const Real xa = p.position[e.particle(e.pairs().pairs[k].a)].x();
    const Real xb = p.position[e.particle(e.pairs().pairs[k].b)].x();
    if ((xa < x0) == (xb < x0)) continue;
    ++c.pairs;
    const Real a = e.visibility(static_cast<Index>(k));
    if (a > 0 && a < 1) ++c.partly_occluded;
  }
  return c;
}

TEST(ScheduledCut, ACleanCutThroughABlockLeavesTwoPieces) {
  nlohmann::json j = block_scene(10, 6, 6);
  // Right through: the disk's quarter radius at the first growth step already covers the
  // 6 x 6 section.
  j["cuts"] = {cut(Vec3(0.05, 0.03, 0.03), Vec3(1, 0, 0), 0.2, 1.0)};
  auto system = make_system(j);
  ASSERT_TRUE(has_tearing(*system));
  EXPECT_EQ(elastic_of(*system).pieces(), 1);
  const int before = crossing_pairs(*system, 0.05).pairs;
  run_steps(*system, 8);
  EXPECT_EQ(elastic_of(*system).pieces(), 2);
  EXPECT_EQ(crossing_pairs(*system, 0.05).pairs, 0);
  EXPECT_EQ(elastic_of(*system).broken_pairs(), before);
  const auto done = tearing_of(*system).take_finished();
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].source, "cut0");
  EXPECT_EQ(done[0].pairs_touched, before);
  EXPECT_EQ(done[0].pairs_broken, before);
  // Nothing is in SPH pressure: the disks' search builds the hash alone (no lists), and the
  // block at rest has not moved from where the hash holds it.
  EXPECT_EQ(system->skin_lists().rebuilds(), 0);
  EXPECT_EQ(system->neighbours().offset.size(), 0u);
  EXPECT_EQ(system->hash_lag(), 0);
}

// A block drifting at 2 m/s as one, cut across in step 151 at the plane its section x = 0.05
// has drifted to (kDrift = 0.03 m, 1.5 h, by then).
constexpr Real kCutTime = 0.015, kDrift = 2 * kCutTime;
std::unique_ptr<System> drifting_block_with_a_cut(bool in_pressure) {
  nlohmann::json j = block_scene(10, 6, 6);
  if (in_pressure) j["materials"]["jelly"]["in_pressure"] = true;
  j["bodies"][0]["velocity"] = {2, 0, 0};
  auto c = cut(Vec3(0.05 + kDrift, 0.03, 0.03), Vec3(1, 0, 0), 0.2, 1.0);
  c["time"] = kCutTime + 0.5e-4;  // made in step 151 (dt 1e-4)
  j["cuts"] = {c};
  return make_system(j);
}

// After step 150: the cut, made over the next 8 steps, breaks every pair crossing its plane.
void expect_the_cut_to_break_every_pair_across(System& system) {
  const int before = crossing_pairs(system, 0.05 + kDrift).pairs;
  ASSERT_GT(before, 0);
  run_steps(system, 8);
  EXPECT_EQ(elastic_of(system).pieces(), 2);
  const auto done = tearing_of(system).take_finished();
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].pairs_broken, before);
}

// In SPH pressure: its particles move together, so the neighbour lists (and the hash the
// disks search) are not rebuilt, and by the cut the hash holds every particle 1.5 h behind
// where it is. The disk's search reaches that far past its box (System::hash_lag): the cut
// still finds every pair across it.
TEST(ScheduledCut, ACutFindsItsPairsInABodyFarFromWhereTheHashHoldsIt) {
  auto system = drifting_block_with_a_cut(true);
  system->step();  // (the first step renumbers the particles and rebuilds)
  const long rebuilds = system->skin_lists().rebuilds();
  run_steps(*system, 149);
  ASSERT_EQ(tearing_of(*system).disks_inserted(), 0);
  ASSERT_EQ(system->skin_lists().rebuilds(), rebuilds);
  ASSERT_GT(system->hash_lag(), 1.4 * 0.02);
  expect_the_cut_to_break_every_pair_across(*system);
}

// Outside SPH pressure: no lists, and the hash alone is rebuilt whenever a particle has moved
// the skin (0.2 h) from where it holds it, so it never lags by more.
TEST(ScheduledCut, ACutFindsItsPairsInADriftingBodyOutsidePressure) {
  auto system = drifting_block_with_a_cut(false);
  const Real skin = 0.2 * 0.02;
  Real largest_lag = 0;
  for (int s = 0; s < 150; ++s) {
    system->step();
    largest_lag = std::max(largest_lag, system->hash_lag());
  }
  EXPECT_EQ(system->skin_lists().rebuilds(), 0);
  EXPECT_GT(largest_lag, 0.5 * skin);  // it did lag between rebuilds of the hash
  EXPECT_LT(largest_lag, skin);
  expect_the_cut_to_break_every_pair_across(*system);
}

TEST(ScheduledCut, ASoftCutLeavesPartlyOccludedPairsAcross) {
  nlohmann::json j = block_scene(10, 6, 6);
  // A disk whose rim falls inside the section: gamma 0.3 gives an opaque core of 0.3 k and a
  // ramp beyond, so pairs across the rim are only partly occluded.
  j["cuts"] = {cut(Vec3(0.05, 0.03, 0.03), Vec3(1, 0, 0), 0.04, 0.3)};
  auto system = make_system(j);
  run_steps(*system, 8);
  const Crossing c = crossing_pairs(*system, 0.05);
  EXPECT_GT(c.pairs, 0);
  EXPECT_GT(c.partly_occluded, 0);
  EXPECT_GT(elastic_of(*system).broken_pairs(), 0);  // the core did break some
  EXPECT_EQ(elastic_of(*system).pieces(), 1);         // held together by threads
}

// A tilted soft disk inserted at once (one growth step) gives every pair exactly the opacity
// its segment gets from the disk, at the positions of the step that inserts it, and drops
// those it makes opaque: the search finds every crossing pair, each once, and no other.
TEST(ScheduledCut, ADiskGivesEveryPairWhatItsSegmentCrossesAndNoOther) {
  nlohmann::json j = block_scene(10, 6, 6);
  const Vec3 centre(0.047, 0.031, 0.026), axis = Vec3(1, 0.4, -0.3).normalized();
  j["cuts"] = {cut(centre, axis, 0.035, 0.3, 1)};
  auto system = make_system(j);
  const ElasticSolid& e = elastic_of(*system);
  const ParticleSet& p = system->particles();
  const Real scale = system->sim_scale();
  std::map<ParticleId, Vec3> at_insertion;  // metres, by id (the step renumbers the particles)
  for (std::size_t i = 0; i < p.size(); ++i) at_insertion[p.id[i]] = p.position[i] * scale;
  system->step();
  const auto position_of = [&](Index slot) { return at_insertion.at(p.id[e.particle(slot)]); };
  const auto done = tearing_of(*system).take_finished();
  ASSERT_EQ(done.size(), 1u);
  const FractureDisk& disk = done[0].disk;  // (metres, the axis as the parser and insert normalised it)
  ASSERT_NEAR((disk.centre - centre * scale).norm(), 0, 1e-15);
  ASSERT_NEAR((disk.axis - axis).norm(), 0, 1e-15);
  int crossing = 0, partly = 0, dropped = 0;
  for (std::size_t k = 0; k < e.pairs().pairs.size(); ++k) {
    const ElasticPair& pair = e.pairs().pairs[k];
    const Real alpha =
        std::min<Real>(1, disk_opacity(disk, position_of(pair.a), position_of(pair.b)));
    ASSERT_EQ(e.visibility(static_cast<Index>(k)), alpha) << "pair " << k;
    crossing += alpha > 0, partly += alpha > 0 && alpha < 1, dropped += alpha >= 1;
  }
  EXPECT_GT(partly, 20);
  EXPECT_GT(dropped, 10);
  EXPECT_EQ(e.broken_pairs(), dropped);
  EXPECT_EQ(done[0].pairs_touched, crossing);
}

TEST(ScheduledCut, CutsAreMadeInTheStepThatReachesTheirTime) {
  nlohmann::json j = block_scene(6, 4, 4);
  auto later = cut(Vec3(0.03, 0.02, 0.02), Vec3(1, 0, 0), 0.2, 1.0, 1);
  later["time"] = 5.5e-4;  // dt 1e-4: made in the step from 5e-4 to 6e-4
  j["cuts"] = {later};
  auto system = make_system(j);
  run_steps(*system, 5);
  EXPECT_EQ(tearing_of(*system).disks_inserted(), 0);
  EXPECT_EQ(elastic_of(*system).broken_pairs(), 0);
  system->step();
  EXPECT_EQ(tearing_of(*system).disks_inserted(), 1);
  EXPECT_GT(elastic_of(*system).broken_pairs(), 0);
}

TEST(ScheduledCut, InsertRefusesADegenerateDisk) {
  nlohmann::json j = block_scene(4, 4, 4);
  j["materials"]["jelly"]["tearing"] = {{"threshold", 1e12}};  // tearable, but nothing seeds
  auto system = make_system(j);
  Tearing& t = tearing_of(*system);
  EXPECT_THROW(t.insert({Vec3::Zero(), Vec3::Zero(), 0.1, 1}, 6, "zero axis"), std::invalid_argument);
  EXPECT_THROW(t.insert({Vec3::Zero(), Vec3(1, 0, 0), 0, 1}, 6, "no radius"), std::invalid_argument);
  EXPECT_THROW(t.insert({Vec3::Zero(), Vec3(1, 0, 0), 0.1, 1.5}, 6, "rigidity"), std::invalid_argument);
  EXPECT_EQ(t.disks_inserted(), 0);
  t.insert({Vec3(0.02, 0.02, 0.02), Vec3(0, 2, 0), 0.1, 1}, 1, "scalpel");  // the axis is normalised
  system->step();
  EXPECT_EQ(t.disks_inserted(), 1);
  EXPECT_EQ(elastic_of(*system).pieces(), 2);
}

TEST(CutPath, DisksAlongThePolylineAtTheBladeTimes) {
  CutPathDesc path;
  path.name = "stroke";
  path.start = 1, path.end = 3;
  path.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0)};
  path.depth = Vec3(0, 0, -1);
  path.radius = 0.5, path.spacing = 0.5, path.rigidity = 0.7;
  const auto disks = path_disks(path);
  ASSERT_EQ(disks.size(), 5u);  // arc 0, 0.5, 1, 1.5, 2
  for (std::size_t k = 0; k < disks.size(); ++k) {
    EXPECT_NEAR(disks[k].time, 1 + k * 0.5, 1e-12);
    EXPECT_EQ(disks[k].source, "stroke");
    EXPECT_DOUBLE_EQ(disks[k].disk.rigidity, 0.7);
    EXPECT_NEAR(disks[k].disk.axis.norm(), 1, 1e-15);
    EXPECT_NEAR(disks[k].disk.axis.dot(path.depth), 0, 1e-15);  // the plane holds the depth...
  }
  EXPECT_NEAR((disks[1].disk.centre - Vec3(0.5, 0, 0)).norm(), 0, 1e-15);
  EXPECT_NEAR(std::abs(disks[1].disk.axis.dot(Vec3(1, 0, 0))), 0, 1e-15);  // ...and the tangent
  EXPECT_NEAR(std::abs(disks[1].disk.axis.y()), 1, 1e-15);
  EXPECT_NEAR((disks[3].disk.centre - Vec3(1, 0.5, 0)).norm(), 0, 1e-15);
  EXPECT_NEAR(std::abs(disks[3].disk.axis.x()), 1, 1e-15);
  EXPECT_NEAR((disks[4].disk.centre - Vec3(1, 1, 0)).norm(), 0, 1e-15);
  // The schedule hands them out step by step.
  const CutSchedule schedule({}, {path}, 1.0);
  EXPECT_EQ(schedule.due(0.9, 1.2).size(), 1u);
  EXPECT_EQ(schedule.due(1.2, 2.2).size(), 2u);
  EXPECT_EQ(schedule.due(3.0 + 1e-9, 9).size(), 0u);
}

TEST(CutPath, AStrokeAcrossTheTopSplitsABlock) {
  nlohmann::json j = block_scene(10, 6, 4);
  // From y = -0.01 to 0.07 over the block's top at x = 0.05, cutting down (-z) with disks that
  // reach the bottom.
  j["cut_paths"] = {{{"name", "scalpel"},
                     {"start", 0},
                     {"end", 4e-4},
                     {"points", {{0.05, -0.01, 0.04}, {0.05, 0.07, 0.04}}},
                     {"depth", {0, 0, -1}},
                     {"radius", 0.06},
                     {"rigidity", 1},
                     {"growth_steps", 1}}};
  auto system = make_system(j);
  run_steps(*system, 6);
  EXPECT_EQ(elastic_of(*system).pieces(), 2);
  EXPECT_EQ(crossing_pairs(*system, 0.05).pairs, 0);
}

TEST(Fracture, LinearMomentumIsConservedThroughFracture) {
  nlohmann::json j = block_scene(10, 6, 6);
  j["solver"]["steps"] = 60;
  j["cuts"] = {cut(Vec3(0.05, 0.03, 0.03), Vec3(1, 0.3, 0), 0.05, 0.5),
               cut(Vec3(0.03, 0.03, 0.03), Vec3(0, 0, 1), 0.02, 1.0)};
  auto system = make_system(j);
  ParticleSet& p = system->particles();
  // Pulled apart along x, with a drift and a spin: every pair force is at work.
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 x = p.position[i] - Vec3(0.05, 0.03, 0.03);
    p.velocity[i] = p.velocity_eval[i] = Vec3(2 * x.x() + 0.1, -3 * x.z(), 3 * x.y());
  }
  const Vec3 before = total_momentum(*system);
  Real scale = 0;
  for (std::size_t i = 0; i < p.size(); ++i) scale += p.mass[i] * p.velocity[i].norm();
  run_steps(*system, 60);
  EXPECT_GT(elastic_of(*system).broken_pairs(), 0);
  EXPECT_LT((total_momentum(*system) - before).norm(), 1e-12 * scale);
}

}  // namespace
}  // namespace sph::test
