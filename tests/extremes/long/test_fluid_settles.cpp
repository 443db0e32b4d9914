// The fluid-at-rest column filled on its lattice (tests/scenes/extremes/
// fluid_at_rest_lattice.json): its weight compresses it and the cubic lattice rearranges
// (speeds of mm/s to cm/s) for about 75,000 steps; by the last fifth of its 100,000 steps it
// is at rest. Labelled long (about 30 s); the suite's own case starts from the settled state.
#include "../extremes.h"

namespace sph::test {
namespace {

TEST(FluidAtRest, FromItsLatticeSettlesWithinOneHundredThousandSteps) {
  const Outcome o = run_case(source_path("tests/scenes/extremes/fluid_at_rest_lattice.json"), "--every 1000 --threads 1");
  expect_bounded(o, 100000);
  ASSERT_EQ(o.stats.rows.size(), 101u);
  expect_at_rest(o, 80);
  // A settling column only loses energy.
  EXPECT_LE(o.energy_excess(), 0.0);
}

}  // namespace
}  // namespace sph::test
