// A fluid at rest stays at rest: the 360-particle column of tests/scenes/extremes/
// fluid_at_rest.json, started from its settled state. No spurious current, no creep, no slow
// blow-up: its largest speed stays under 1e-3 sqrt(g H) and its kinetic energy under 1e-6 of
// its potential energy above the floor, at every stats row (every 1000 steps). Here 20,000
// steps (8 s simulated; 6 s of wall time alone on one core); the full 100,000 (25 s alone,
// over a minute beside other tests) is long/test_fluid_at_rest_full.cpp, labelled long.
#include "extremes.h"

namespace sph::test {
namespace {

TEST(FluidAtRest, StaysAtRestForTwentyThousandSteps) {
  const Outcome o = run_case(source_path("tests/scenes/extremes/fluid_at_rest.json"), "--steps 20000 --every 1000 --threads 1");
  expect_bounded(o, 20000);
  EXPECT_EQ(o.summary["particles"]["total"], 360);
  ASSERT_EQ(o.stats.rows.size(), 21u);
  expect_at_rest(o, 0);
  EXPECT_LE(o.largest_excursion(Vec3(0, 0, 0), Vec3(0.06, 0.06, 0.2)), 0.0);
}

}  // namespace
}  // namespace sph::test
