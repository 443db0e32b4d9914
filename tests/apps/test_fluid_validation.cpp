// Fluid validation against experiment and against the physics the model must keep.
#include <gtest/gtest.h>

#include "cli_helpers.h"
#include "fluid_checks.h"

namespace sph::test {
namespace {

// Martin & Moyce 1952 (their Figure for a = 2.25 in, n^2 = 2): front Z = z/a against
// T = t sqrt(2 g / a).
void check_martin_moyce(const std::vector<std::string>& overrides) {
  const Scene scene =
      load_scene(source_path("scenes/validation/dam_break_martin_moyce.json"), default_material_registry(), overrides);
  auto system = build_system(scene);
  const Real a = scene.bodies[0].shape->max.x() - scene.bodies[0].shape->min.x();
  const Real g = -scene.solver.gravity.z(), time_unit = std::sqrt(a / (2 * g));
  struct Point { Real T, Z; };
  const Point experiment[] = {{1.219, 1.474}, {1.997, 2.292}, {2.547, 2.995}};
  for (const Point& ref : experiment) {
    while (system->time() < ref.T * time_unit - 0.5 * scene.solver.dt) system->step();
    Real front = 0;  // the leading particle, measured from the column's back wall
    for (const auto& x : system->particles().position) front = std::max(front, x.x());
    const Real Z = front / a;
    std::printf("T = %.3f: Z = %.3f, experiment %.3f (%+.1f%%)\n", ref.T, Z, ref.Z, 100 * (Z / ref.Z - 1));
    EXPECT_NEAR(Z, ref.Z, 0.15 * ref.Z) << "at T = " << ref.T;
  }
}

TEST(MartinMoyce, SurgeFrontWithinFifteenPercentOfExperiment) { check_martin_moyce({}); }

// The force sum in floats (solver.fluid_precision "single") keeps the same bounds.
TEST(MartinMoyce, SinglePrecisionForcesKeepTheFrontWithinFifteenPercent) {
  check_martin_moyce({"solver.fluid_precision=\"single\""});
}

// The whole one-second run is in tests/apps/long/.
TEST(DamBreak, DensityStaysNearRestThroughImpact) { check_dam_break_density(0.3); }
TEST(DamBreak, SinglePrecisionForcesKeepTheDensityNearRest) {
  check_dam_break_density(0.3, {"solver.fluid_precision=\"single\""});
}

}  // namespace
}  // namespace sph::test
