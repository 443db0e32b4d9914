// The fluid at rest of ../test_fluid_at_rest.cpp for its full 100,000 steps (40 s simulated,
// about 25 s of wall time on one core): labelled long.
#include "../extremes.h"

namespace sph::test {
namespace {

TEST(FluidAtRest, StaysAtRestForOneHundredThousandSteps) {
  const Outcome o = run_case(source_path("tests/scenes/extremes/fluid_at_rest.json"), "--every 1000 --threads 1");
  expect_bounded(o, 100000);
  ASSERT_EQ(o.stats.rows.size(), 101u);
  expect_at_rest(o, 0);
  EXPECT_LE(o.largest_excursion(Vec3(0, 0, 0), Vec3(0.06, 0.06, 0.2)), 0.0);
}

}  // namespace
}  // namespace sph::test
