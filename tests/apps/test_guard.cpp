// The runtime guard (apps/runner/guard.h): a run that blows up stops with exit 3 and a
// diagnostic naming the step, particle, material and quantity, its frames so far valid;
// `--on-unstable continue` runs on and still exits 3; energy rising past the budget by more
// than the margin is caught, energy within it is not.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>

#include "cli_helpers.h"
#include "common/frame_io.h"
#include "common/scene_parse.h"
#include "fluids/statistics.h"
#include "runner/build.h"
#include "runner/guard.h"

namespace sph::test {
namespace {

namespace fs = std::filesystem;

nlohmann::json summary_of(const fs::path& dir) { return nlohmann::json::parse(read_text(dir / "summary.json")); }

// jelly_drop with E = 1e9 Pa at its dt of 0.2 ms: a P-wave Courant number near 60.
const char* kTooStiff = "--set materials.jelly.youngs_modulus=1e9 --steps 400 --every 20 --quiet";

TEST(RunGuard, ABlowUpStopsWithExitThreeNamingStepParticleMaterialAndQuantity) {
  TempDir out("guard_stop");
  const auto r = run_sph("run " + source_path("scenes/elastic/jelly_drop.json") + " " + kTooStiff + " --force --out " +
                         out.str());
  EXPECT_EQ(r.exit_code, 3) << r.out;
  const auto summary = summary_of(out.path);
  EXPECT_EQ(summary["status"], "unstable");
  const std::string diagnostic = summary["diagnostic"];
  EXPECT_NE(diagnostic.find("step "), std::string::npos) << diagnostic;
  EXPECT_NE(diagnostic.find("particle id "), std::string::npos) << diagnostic;
  EXPECT_NE(diagnostic.find("(material jelly)"), std::string::npos) << diagnostic;
  EXPECT_TRUE(diagnostic.find("non-finite") != std::string::npos || diagnostic.find("energy budget") != std::string::npos)
      << diagnostic;
  EXPECT_NE(r.out.find("unstable at step"), std::string::npos) << r.out;
  EXPECT_LT(summary["steps"].get<long>(), 400);
  // Every frame written before the stop reads back whole and finite.
  const auto frames = io::read_pvd((out.path / "frames.pvd").string());
  ASSERT_GE(frames.size(), 1u);
  for (const auto& [time, file] : frames) {
    const io::Frame f = io::read_frame((out.path / file).string());
    for (const double x : f.points) ASSERT_TRUE(std::isfinite(x)) << file;
    for (const auto& a : f.arrays)
      for (const double v : a.reals) ASSERT_TRUE(std::isfinite(v)) << file << " " << a.name;
  }
}

TEST(RunGuard, OnUnstableContinueRunsToTheEndAndStillExitsThree) {
  TempDir out("guard_continue");
  const auto r = run_sph("run " + source_path("scenes/elastic/jelly_drop.json") + " " + kTooStiff +
                         " --on-unstable continue --force --out " + out.str());
  EXPECT_EQ(r.exit_code, 3) << r.out;
  const auto summary = summary_of(out.path);
  EXPECT_EQ(summary["status"], "unstable");
  EXPECT_EQ(summary["steps"].get<long>(), 400);
  EXPECT_EQ(run_sph("run " + source_path("scenes/elastic/jelly_drop.json") + " --on-unstable maybe").exit_code, 2);
}

TEST(RunGuard, AStableRunRecordsHowNearItCameToTheMargin) {
  TempDir out("guard_ok");
  const auto r = run_sph("run " + source_path("scenes/elastic/jelly_drop.json") + " --steps 200 --every 50 --quiet --force --out " +
                         out.str());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto summary = summary_of(out.path);
  EXPECT_EQ(summary["status"], "ok");
  // The drop only turns potential energy into kinetic and loses some: well under the budget.
  EXPECT_LT(summary["energy_excess"].get<double>(), 0.01);
}

// A weightless block at rest, then given kinetic energy by hand: below the margin it passes,
// above it the check fails naming the fastest particle.
TEST(RunGuard, EnergyPastTheBudgetByMoreThanTheMarginIsCaught) {
  const nlohmann::json scene = nlohmann::json::parse(R"({
    "name": "still", "solver": {"dt": 0.001, "steps": 1, "gravity": [0, 0, 0], "smoothing_radius": 0.04},
    "domain": {"min": [-1, -1, -1], "max": [1, 1, 1]},
    "materials": {"jelly": {"kind": "elastic", "youngs_modulus": 1e4, "poisson_ratio": 0.3, "density": 1000}},
    "bodies": [{"material": "jelly", "spacing": 0.02, "shape": {"type": "box", "min": [0, 0, 0], "max": [0.1, 0.1, 0.1]}}]})");
  auto system = build_system(parse_scene(scene, "still.json", default_material_registry()));
  RunGuard guard(*system, 0);
  ParticleSet& p = system->particles();
  Real mass = 0;
  for (const Real m : p.mass) mass += m;
  // Nothing moves and nothing is above the floor that counts: the margin is M (0.1 m/s)^2 / 2.
  EXPECT_NEAR(guard.margin(*system), 0.5 * mass * 0.01, 1e-12);
  std::string diagnostic;
  auto set_speed = [&](Real v) {
    for (std::size_t i = 0; i < p.size(); ++i) p.velocity_eval[i] = Vec3(v, 0, 0);
    p.velocity_eval[7] = Vec3(2 * v, 0, 0);
  };
  set_speed(0.05);  // kinetic energy about a quarter of the margin
  EXPECT_TRUE(guard.within_energy_budget(*system, 0, &diagnostic));
  EXPECT_NEAR(guard.worst_excess(), kinetic_energy(p) / guard.margin(*system), 1e-9);
  set_speed(0.2);  // about four times the margin
  EXPECT_FALSE(guard.within_energy_budget(*system, 0, &diagnostic));
  EXPECT_NE(diagnostic.find("above the energy budget"), std::string::npos) << diagnostic;
  EXPECT_NE(diagnostic.find("particle id " + std::to_string(p.id[7]) + " (material jelly)"), std::string::npos)
      << diagnostic;
  // Elastic energy counts as energy too.
  set_speed(0);
  EXPECT_FALSE(guard.within_energy_budget(*system, 2 * guard.margin(*system), &diagnostic));
  // A NaN is named with its quantity.
  p.density[3] = NAN;
  EXPECT_FALSE(RunGuard::state_is_finite(*system, &diagnostic));
  EXPECT_NE(diagnostic.find("particle id " + std::to_string(p.id[3]) + " (material jelly) has a non-finite density"),
            std::string::npos)
      << diagnostic;
}

}  // namespace
}  // namespace sph::test
