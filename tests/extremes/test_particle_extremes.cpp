// Particle-set extremes (scenes in tests/scenes/extremes/): coincident particles in a fluid
// and in an elastic solid, a particle that leaves the domain at run time, one particle, and
// none. Each must stay bounded.
#include "extremes.h"

namespace sph::test {
namespace {

std::string scene(const std::string& name) { return source_path("tests/scenes/extremes/" + name + ".json"); }

// The persistent id's row in a frame.
std::size_t row_of(const io::Frame& f, std::int64_t id) {
  for (const auto& a : f.arrays)
    if (a.name == "id")
      for (std::size_t i = 0; i < a.ints.size(); ++i)
        if (a.ints[i] == id) return i;
  ADD_FAILURE() << "no particle id " << id;
  return 0;
}

// Twins (pairs at distance 0) exert no force on each other (every kernel gradient is 0 at
// r = 0) but carry twice the density at their site: they push their neighbours away with the
// compression energy they hold, which the guard's margin covers. That pressure can drive the
// fluid at most at about its sound speed, c = sqrt(k) = 10 m/s; the six particles at one
// point fall freely onto the block.
TEST(CoincidentParticles, InAFluidStayBounded) {
  const Outcome o = run_case(scene("coincident_fluid"), "--every 50 --threads 1");
  expect_bounded(o, 600);
  EXPECT_EQ(o.summary["particles"]["total"], 134);
  EXPECT_LT(o.largest_speed(), 10.0);
  EXPECT_LE(o.largest_excursion(Vec3(0, 0, 0), Vec3(0.2, 0.2, 0.3)), 0.0);
  // Before anything reaches it, the cluster falls freely: at 0.05 s it is at 0.2 - g t^2 / 2.
  const io::Frame& f = o.frames.at(2);  // step 100, t = 0.05 s
  ASSERT_NEAR(f.time, 0.05, 1e-9);
  for (std::int64_t id = 128; id < 134; ++id) EXPECT_NEAR(f.points[3 * row_of(f, id) + 2], 0.2 - 0.5 * kG * 0.05 * 0.05, 1e-3);
}

// In a solid, twins are reference pairs with X_ij = 0 (no kernel gradient), and the cluster's
// every pair has zero length: its correction matrix and its A_i (Becker 2009 eq. 4) are
// zero, so it has no rotation to extract. Bounded: speeds under the P-wave speed with the
// solid's pressure, c = sqrt(c_p^2 + E / rho) = 15 m/s.
TEST(CoincidentParticles, InAnElasticSolidStayBounded) {
  const Outcome o = run_case(scene("coincident_elastic"), "--every 100 --threads 1");
  expect_bounded(o, 1500);
  EXPECT_EQ(o.summary["particles"]["total"], 132);
  EXPECT_LT(o.largest_speed(), 15.0);
  EXPECT_LE(o.largest_excursion(Vec3(0, 0, 0), Vec3(0.2, 0.2, 0.3)), 0.0);
}

// The same solid torn by any stress (tau 1 mPa): a disk never crosses a zero-length pair.
TEST(CoincidentParticles, InASolidThatShattersStayBounded) {
  const Outcome o = run_case(scene("coincident_elastic"), "--set 'materials.jelly.tearing={\"threshold\":1e-3}' --every 100 --threads 1");
  expect_bounded(o, 1500);
  EXPECT_GT(o.stat("broken_pairs"), 0);
  EXPECT_LT(o.largest_speed(), 15.0);
}

// The escape scene's bullet (id 125) is fired at 20 m/s at the x-max wall. The wall spring
// (k = 20000 1/s^2, undamped) lets it out of the domain: it turns at v / sqrt(k) = 0.141 m
// past the start of the wall's 1 cm shell, x = 0.39 + 0.141 = 0.531, then comes back at
// nearly its speed (the mirror boundary's viscosity takes a little) and bounces on between
// the walls; the weightless block stays put.
TEST(EscapingParticle, LeavesTheDomainAndTheWallSpringBringsItBack) {
  const Outcome o = run_case(scene("escape"), "--every 2 --threads 1");
  expect_bounded(o, 400);
  double x_max = 0;
  for (const auto& f : o.frames) x_max = std::max(x_max, f.points[3 * row_of(f, 125)]);
  std::printf("  the bullet got to x = %.4f (the domain ends at 0.4)\n", x_max);
  EXPECT_NEAR(x_max, 0.39 + 20 / std::sqrt(20000.0), 0.005);
  const io::Frame& last = o.frames.back();
  const std::size_t b = row_of(last, 125);
  const auto& v = *o.array(last, "velocity");
  EXPECT_GT(std::abs(v[3 * b]), 0.9 * 20);
  EXPECT_LT(o.largest_speed(), 20.0 + 1e-9);
  // Every particle but the bullet (a block at rest, weightless) stays slow.
  for (std::size_t i = 0; i < last.points.size() / 3; ++i)
    if (i != b) {
      EXPECT_LT(std::hypot(v[3 * i], v[3 * i + 1], v[3 * i + 2]), 0.1) << "particle row " << i;
    }
  EXPECT_LE(o.largest_excursion(Vec3(0, 0, 0), Vec3(0.4, 0.3, 0.3)), 0.15);
}

// Without wall springs the bullet leaves for good: it flies on at its speed, far outside the
// grid (the spatial hash clamps it into the border cells), and the run stays bounded.
TEST(EscapingParticle, WithoutWallsFliesOnAtItsSpeed) {
  const Outcome o = run_case(scene("escape"), "--set domain.wall_stiffness=0 --every 50 --threads 1");
  expect_bounded(o, 400);
  const io::Frame& last = o.frames.back();
  const std::size_t b = row_of(last, 125);
  // x = 0.31 + v t at t = 0.2 s, within 1%: only the mirror images' viscosity near the wall slows it.
  EXPECT_NEAR(last.points[3 * b], 0.31 + 20 * 0.2, 0.01 * 4.0);
  EXPECT_NEAR((*o.array(last, "velocity"))[3 * b], 20, 0.2);
}

// One particle: no neighbours, so its density is its own kernel term (below rest: no
// pressure) and it falls freely, v = g t, until it meets the floor's spring 0.2 m down at
// t = sqrt(2 * 0.2 / g) = 0.202 s; after the damped bounce it never exceeds the impact speed.
TEST(OneParticle, FallsFreelyAndBounces) {
  const Outcome o = run_case(scene("lone_particle"), "--every 50 --threads 1");
  expect_bounded(o, 2000);
  EXPECT_EQ(o.summary["particles"]["total"], 1);
  const auto time = o.stats.column("time"), speed = o.stats.column("max_speed");
  const double impact = std::sqrt(2 * 0.2 / kG);
  for (std::size_t r = 0; r < time.size(); ++r) {
    if (time[r] < impact) {
      EXPECT_NEAR(speed[r], kG * time[r], 1e-6 + 1e-3 * kG * time[r]) << "t = " << time[r];
    }
    EXPECT_LE(speed[r], kG * impact * 1.001) << "t = " << time[r];
  }
  for (const auto& f : o.frames) EXPECT_EQ((*o.array(f, "pressure"))[0], 0.0);
  EXPECT_LE(o.largest_excursion(Vec3(0, 0, 0), Vec3(0.1, 0.1, 0.3)), 0.0);
}

// No particles: every pass runs over nothing; the frames are empty and valid, and
// energy_excess is 0 (it was null: 0 / 0 with a zero margin).
TEST(NoParticles, RunsToTheEndWithEmptyFrames) {
  const Outcome o = run_case(scene("empty"), "--threads 1");
  expect_bounded(o, 100);
  EXPECT_EQ(o.summary["particles"]["total"], 0);
  EXPECT_EQ(o.energy_excess(), 0.0);
  EXPECT_EQ(o.frames.size(), 5u);
  for (const auto& f : o.frames) EXPECT_TRUE(f.points.empty());
}

}  // namespace
}  // namespace sph::test
