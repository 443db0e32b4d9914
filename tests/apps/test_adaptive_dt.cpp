// The adaptive step (solver.dt_policy "adaptive"): dt = min(dt, C dt_cfl), with dt_cfl from
// the materials' wave speeds, the flow speed, the accelerations, walls and colliders.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "cli_helpers.h"
#include "common/run_diff.h"

namespace fs = std::filesystem;

namespace sph::test {
namespace {

const std::string kAdaptive = " --set 'solver.dt_policy=\"adaptive\"'";

nlohmann::json summary_of(const TempDir& run) { return nlohmann::json::parse(read_text(run.path / "summary.json")); }

// The tip's z of a cantilever run (stats.csv) at time t, linear between rows.
double tip_z_at(const Csv& stats, double t) {
  const auto time = stats.column("time"), z = stats.column("tip_z");
  for (std::size_t r = 1; r < time.size(); ++r)
    if (time[r] >= t) return z[r - 1] + (z[r] - z[r - 1]) * (t - time[r - 1]) / (time[r] - time[r - 1]);
  return z.back();
}

// scenes/elastic/cantilever.json: E = 2e7 Pa, nu = 0.3, rho = 1000, dx = 1/120 m, no damping,
// not in pressure. Its explicit limit is dx / c_p = 50.8 us; at 5 ms a fixed step blows up
// at once, and the adaptive step takes 0.4 of the limit (20.3 us) and swings the beam as the
// scene's own 16 us step does.
TEST(AdaptiveStep, KeepsAStiffBeamStableWhereAFixedFiveMillisecondStepBlowsUp) {
  const std::string beam = source_path("scenes/elastic/cantilever.json") + " --quiet --every 100 --set solver.duration=0.12";
  TempDir fixed5("beam_fixed5"), adaptive("beam_adaptive"), reference("beam_reference");
  const CommandResult blown = run_sph("run " + beam + " --set solver.dt=0.005 --out " + fixed5.str());
  EXPECT_EQ(blown.exit_code, 3) << blown.out;
  // Warned before it ran: 5 ms is 98.4 times the beam's 50.8 us.
  EXPECT_NE(blown.out.find("warning: solver.dt = 0.005 s is past the estimated explicit limit 5.079e-05 s of the elastic "
                           "material beam (98.4 times it)"),
            std::string::npos)
      << blown.out;
  const CommandResult held = run_sph("run " + beam + " --set solver.dt=0.005" + kAdaptive + " --out " + adaptive.str());
  ASSERT_EQ(held.exit_code, 0) << held.out;
  ASSERT_EQ(run_sph("run " + beam + " --out " + reference.str()).exit_code, 0);

  const double E = 2e7, nu = 0.3, rho = 1000, dx = 1.0 / 120;
  const double c_p = std::sqrt(E * (1 - nu) / ((1 + nu) * (1 - 2 * nu) * rho));
  const auto s = summary_of(adaptive);
  EXPECT_NEAR(s["dt"].get<double>(), 0.4 * dx / c_p, 1e-12 * dx / c_p);
  EXPECT_NEAR(s["dt_max"].get<double>(), 0.4 * dx / c_p, 1e-12 * dx / c_p);
  EXPECT_DOUBLE_EQ(s["sim_time"].get<double>(), 0.12);  // the last step cut short to land on it
  EXPECT_EQ(s["dt_limited_by"]["elastic material beam"], s["steps"]);
  EXPECT_EQ(s["dt_policy"], "adaptive");

  // The tip follows the reference run to within 1% of the static deflection (18.4 mm) while
  // it falls and swings back (0.12 s, half a period of the 4.57 Hz first mode).
  const Csv a = read_csv(adaptive.path / "stats.csv"), ref = read_csv(reference.path / "stats.csv");
  const auto time = a.column("time"), z = a.column("tip_z");
  double worst = 0, deepest = 0;
  for (std::size_t r = 0; r < time.size(); ++r) {
    worst = std::max(worst, std::abs(z[r] - tip_z_at(ref, time[r])));
    deepest = std::min(deepest, z[r] - z[0]);
  }
  std::printf("  tip: largest deviation from the 16 us run %.3g mm, deepest %.3g mm\n", worst * 1e3, deepest * 1e3);
  EXPECT_LT(deepest, -0.02);  // it did swing down (about twice the static deflection)
  EXPECT_LT(worst, 0.01 * 0.0184);
}

// Where the scene's step is within every limit, the adaptive run takes it: the same steps
// and the same bits as the fixed run.
TEST(AdaptiveStep, TakesTheUsersStepWhereItIsWithinTheLimit) {
  const std::string beam = source_path("scenes/elastic/cantilever.json") + " --quiet --every 50 --set solver.duration=0.008";
  TempDir fixed("beam_fixed"), adaptive("beam_same");
  ASSERT_EQ(run_sph("run " + beam + " --out " + fixed.str()).exit_code, 0);
  ASSERT_EQ(run_sph("run " + beam + kAdaptive + " --out " + adaptive.str()).exit_code, 0);
  const auto s = summary_of(adaptive);
  EXPECT_EQ(s["steps"], 500);
  EXPECT_EQ(s["dt_min"], 1.6e-5);
  EXPECT_EQ(s["dt_max"], 1.6e-5);
  EXPECT_TRUE(s["dt_limited_by"].empty());
  EXPECT_TRUE(io::diff_runs(fixed.str(), adaptive.str(), 0).equal);
  EXPECT_EQ(summary_of(fixed)["state_hash"], s["state_hash"]);
}

// A fluid: the dam break at 2 ms (ten times its 0.2 ms) blows up with a fixed step; the
// adaptive step starts at 0.4 h / c (c = sqrt(k) = sqrt(200) m/s, h = 1 cm) and stays within
// 0.4 h / (c + |v|max) as the column runs.
TEST(AdaptiveStep, KeepsAFluidWithinItsSoundSpeedLimit) {
  const std::string dam = source_path("scenes/fluids/dam_break.json") + " --quiet --every 100 --set solver.dt=0.002 --set solver.duration=0.2";
  TempDir fixed("dam_fixed"), adaptive("dam_adaptive");
  EXPECT_EQ(run_sph("run " + dam + " --out " + fixed.str()).exit_code, 3);
  const CommandResult r = run_sph("run " + dam + kAdaptive + " --out " + adaptive.str());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto s = summary_of(adaptive);
  const double c = std::sqrt(200.0), h = 0.01;
  EXPECT_NEAR(s["dt"].get<double>(), 0.4 * h / c, 1e-12);
  EXPECT_LE(s["dt_max"].get<double>(), 0.4 * h / c * (1 + 1e-12));
  EXPECT_GT(s["dt_limited_by"]["sound speed of water"].get<long>(), 0);
  const Csv stats = read_csv(adaptive.path / "stats.csv");
  const auto dt = stats.column("dt"), v = stats.column("max_speed");
  for (std::size_t r = 1; r + 1 < dt.size(); ++r)  // the last row's step is cut to land on 0.2 s
    EXPECT_LE(dt[r], 0.4 * h / (c + v[r] - 0.1));  // (v[r] is a step later: within a dt of acceleration)
  EXPECT_GT(v.back(), 0.5);  // the column did collapse and run
}

// A step that collapses below solver.dt_min stops the run through the guard (exit 3), naming
// what limits it, instead of crawling on.
TEST(AdaptiveStep, ACollapsedStepStopsTheRun) {
  TempDir run("beam_collapse");
  const CommandResult r = run_sph("run " + source_path("scenes/elastic/cantilever.json") +
                                  " --quiet --set solver.dt=0.005 --set solver.dt_min=1e-4" + kAdaptive + " --out " +
                                  run.str());
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_NE(r.out.find("step 1: the adaptive step fell to 2.03"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("limited by elastic material beam"), std::string::npos) << r.out;
  EXPECT_EQ(summary_of(run)["status"], "unstable");
}

TEST(AdaptiveStep, BadSettingsAreRefused) {
  const std::string beam = "validate " + source_path("scenes/elastic/cantilever.json");
  CommandResult r = run_sph(beam + " --set 'solver.dt_policy=\"sometimes\"'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("solver.dt_policy"), std::string::npos) << r.out;
  r = run_sph(beam + " --set solver.courant=0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("solver.courant"), std::string::npos) << r.out;
  r = run_sph(beam + " --set solver.courant=1.5");
  EXPECT_EQ(r.exit_code, 2);
  r = run_sph(beam + " --set solver.dt_min=1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("solver.dt_min: expected at most solver.dt"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace sph::test
