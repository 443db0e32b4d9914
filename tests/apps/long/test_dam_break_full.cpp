// The FLUIDS dam break for its whole second (long: `make test-all`).
#include "../fluid_checks.h"

namespace sph::test {
namespace {

TEST(DamBreakLong, DensityStaysNearRestForTheWholeRun) { check_dam_break_density(1.0); }

}  // namespace
}  // namespace sph::test
